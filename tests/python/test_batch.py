"""quavctl.simulate_batch: the same flights as simulate, bit for bit, on 1 or 2 threads; the
stacked columns; the summary against the metrics computed from the full recording; bad input.

The summary is checked against the harness's own measurement code run on the full
recording (studies.robustness.classify, tune.objective.measure_flight) and against direct
numpy reductions of the recorded columns, on flights chosen to exercise every branch:
payload steps (case 2), a yaw step, measurement noise, and a flight that diverges.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

q = pytest.importorskip("quavctl")
if not hasattr(q, "simulate_batch"):  # pragma: no cover
    pytest.skip("the quavctl extension is not built", allow_module_level=True)

from quav_harness.studies import robustness  # noqa: E402
from quav_harness.scenario.files import builtin_scenario
from quav_harness.scenario.sim_config import to_sim_config
from quav_harness.tune.objective import Objective, measure_flight, measure_summary, summary_params  # noqa: E402


def _configs() -> list[Any]:
    """Four short flights that differ: case 1, case 2 with noise (payload drops), a yaw step, a divergence."""
    out = []
    c1 = to_sim_config(builtin_scenario(1), "asmc-arsmc")
    c1.dt, c1.duration, c1.record_interval = 1e-3, 6.0, 1e-3
    out.append(c1)
    c2 = to_sim_config(builtin_scenario(2), "asmc-smc")
    c2.dt, c2.duration, c2.record_interval = 1e-3, 12.0, 2e-3
    c2.measurement = q.MeasurementParams(pos_std=0.01, vel_std=0.02, att_std=0.002, rate_std=0.02, seed=5, delay=3)
    out.append(c2)
    c3 = to_sim_config(builtin_scenario(2), "asmc-arsmc")  # case 2: constant psi_d = pi/6 from psi = 0
    c3.dt, c3.duration, c3.record_interval = 1e-3, 10.0, 1e-3
    out.append(c3)
    c4 = to_sim_config(builtin_scenario(1), "asmc-bsmc")  # thrown off the reference: stops mid-flight
    c4.dt, c4.duration = 1e-3, 4.0
    c4.x0_at_reference = False
    c4.x0 = np.array([0.2, 0.0, 0.5, 0.5, -0.5, 0, 0.2, -0.2, 0, 2.0, -2.0, 0])
    lim = c4.limits
    lim.max_pos_err = 0.1
    c4.limits = lim
    out.append(c4)
    return out


@pytest.fixture(scope="module")
def configs() -> list[Any]:
    return _configs()


@pytest.fixture(scope="module")
def sequential(configs: list[Any]) -> list[Any]:
    return [q.simulate(c) for c in configs]


def test_the_test_flights_cover_a_divergence_and_payload_steps(sequential: list[Any]) -> None:
    assert [r.diverged for r in sequential] == [False, False, False, True]
    assert sequential[3].divergence_time > 0.05 and sequential[3].rows > 10
    m = sequential[1].column("m")
    assert np.count_nonzero(np.abs(np.diff(m)) > 0.01) == 1  # the 10 s drop within 12 s


@pytest.mark.parametrize("threads", [1, 2])
def test_batch_results_are_the_sequential_ones_bit_for_bit(configs: list[Any], sequential: list[Any],
                                                           threads: int) -> None:
    batch = q.simulate_batch(configs, threads=threads)
    assert len(batch) == len(configs)
    for b, s in zip(batch, sequential):
        assert b.columns == s.columns
        assert b.data.shape == s.data.shape
        assert np.array_equal(b.data, s.data, equal_nan=True)
        assert (b.diverged, b.divergence_time, b.divergence_reason, b.fault_steps, b.flags_seen) == \
               (s.diverged, s.divergence_time, s.divergence_reason, s.fault_steps, s.flags_seen)


@pytest.mark.parametrize("threads", [1, 2])
def test_stacked_columns_are_the_recorded_ones(configs: list[Any], sequential: list[Any], threads: int) -> None:
    names = ["t", "z", "U1", "m_hat"]
    out = q.simulate_batch(configs, threads=threads, columns=names)
    rows = [s.rows for s in sequential]
    assert out["columns"] == names
    assert out["data"].shape == (len(configs), max(rows), len(names))
    assert list(out["rows"]) == rows
    for i, s in enumerate(sequential):
        want = np.column_stack([s.column(n) for n in names])
        assert np.array_equal(out["data"][i, : rows[i]], want, equal_nan=True)
        assert np.all(np.isnan(out["data"][i, rows[i]:]))
    assert list(out["diverged"]) == [s.diverged for s in sequential]
    assert list(out["divergence_reason"]) == [s.divergence_reason for s in sequential]
    assert list(out["fault_steps"]) == [s.fault_steps for s in sequential]
    assert list(out["flags_seen"]) == [s.flags_seen for s in sequential]
    assert math.isnan(out["divergence_time"][0]) and out["divergence_time"][3] == sequential[3].divergence_time


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.asarray(np.mod(a + math.pi, 2.0 * math.pi) - math.pi)


def _nmax(a: np.ndarray) -> float:
    return float(np.max(a)) if a.size else -math.inf


@pytest.mark.parametrize("threads", [1, 2])
def test_summary_is_the_metrics_of_the_full_recording(configs: list[Any], sequential: list[Any],
                                                      threads: int) -> None:
    params = q.SummaryParams(settle_s=2.0, event_window_s=1.5, torque_skip_s=0.05,
                             chatter_deadband=np.array([1e-4, 2e-4, 3e-5]))
    summ = q.simulate_batch(configs, threads=threads, summary=params)
    assert summ["rows"].shape == (len(configs),)
    for i, res in enumerate(sequential):
        c = res.as_dict()
        t = c["t"]
        e = np.column_stack([c["x"] - c["x_d"], c["y"] - c["y_d"], c["z"] - c["z_d"]])
        norm = np.sqrt(e[:, 0] ** 2 + e[:, 1] ** 2 + e[:, 2] ** 2)
        ea = np.abs(np.column_stack([_wrap(c["phi"] - c["phi_cmd"]), _wrap(c["theta"] - c["theta_cmd"]),
                                     _wrap(c["psi"] - c["psi_d"])]))
        merr = np.abs(c["m_hat"] - c["m"])
        late = t >= 2.0 - 1e-9
        steps = np.nonzero(np.abs(np.diff(c["m"])) > 0.01)[0] + 1
        quiet = late.copy()
        for k in steps:
            quiet &= ~((t >= t[k] - 1e-9) & (t <= t[k] + 1.5 + 1e-9))
        u = np.column_stack([c[f"U{k}"] for k in range(1, 5)])
        tl = t >= 0.05 - 1e-12

        def eq(key: str, want: Any) -> None:
            got, w = np.asarray(summ[key][i]), np.asarray(want)
            same = np.array_equal(got, w, equal_nan=got.dtype.kind == "f")
            assert same, (i, key, got, want)

        eq("rows", t.size)
        eq("t_end", t[-1])
        eq("final_err_norm", norm[-1])
        eq("max_abs_pos_err", np.max(np.abs(e), axis=0))
        eq("max_abs_mass_err", np.max(merr))
        eq("nonfinite_u", not np.all(np.isfinite(u)))
        eq("peak_abs_u", np.max(np.abs(u), axis=0))
        eq("max_u1", np.max(c["U1"]))
        eq("m0", c["m"][0])
        eq("rows_after_settle", np.count_nonzero(late))
        eq("max_err_norm_after_settle", _nmax(norm[late]))
        eq("max_abs_pos_err_after_settle", [_nmax(np.abs(e[late, j])) for j in range(3)])
        eq("max_abs_att_err_after_settle", [_nmax(ea[late, j]) for j in range(3)])
        eq("max_abs_mass_err_after_settle", _nmax(merr[late]))
        if np.any(late):
            np.testing.assert_allclose(summ["rms_pos_err_after_settle"][i], np.sqrt(np.mean(e[late] ** 2, axis=0)),
                                       rtol=1e-12)
        eq("rows_quiet", np.count_nonzero(quiet))
        eq("max_abs_pos_err_quiet", [_nmax(np.abs(e[quiet, j])) for j in range(3)])
        eq("max_abs_att_err_quiet", [_nmax(ea[quiet, j]) for j in range(3)])
        eq("max_abs_mass_err_quiet", _nmax(merr[quiet]))
        eq("max_abs_m_dist_z_quiet", _nmax(np.abs(c["m"][quiet] * c["dist_z"][quiet])))
        eq("n_steps", steps.size)
        for j, k in enumerate(steps):
            w = (t >= t[k] - 1e-9) & (t <= t[k] + 1.5 + 1e-9)
            eq("step_t", np.concatenate([t[steps], np.full(32 - steps.size, np.nan)]))
            assert summ["step_dm"][i][j] == abs(c["m"][k] - c["m"][k - 1])
            assert summ["step_max_abs_ez"][i][j] == np.max(np.abs(e[w, 2]))
        psi, psi_d = c["psi"], c["psi_d"]
        eq("yaw_const_ref", bool(np.all(psi_d == psi_d[0])))
        step = psi_d[0] - psi[0]
        eq("yaw_step", step)
        eq("yaw_overshoot", np.max(np.sign(step) * (psi - psi_d)))
        if step != 0:
            frac = np.sign(step) * (psi - psi[0]) / abs(step)
            for key, lvl in (("yaw_t10", 0.1), ("yaw_t90", 0.9)):
                hit = np.nonzero(frac >= lvl)[0]
                eq(key, t[hit[0]] if hit.size else math.nan)
        eq("rows_torque", np.count_nonzero(tl))
        eq("peak_abs_torque_late", np.max(np.abs(u[tl, 1:]), axis=0))
        db = [1e-4, 2e-4, 3e-5]
        rev = []
        for j in range(3):
            d = np.diff(u[tl, 1 + j])
            d = d[np.abs(d) > db[j]]
            s = np.sign(d)
            rev.append(int(np.count_nonzero(s[1:] != s[:-1])))
        eq("chatter_reversals", rev)
        eq("torque_span_s", t[tl][-1] - t[tl][0])
        eq("diverged", res.diverged)
        eq("divergence_reason", res.divergence_reason)
        eq("fault_steps", res.fault_steps)
        eq("flags_seen", res.flags_seen)
    assert summ["yaw_const_ref"][2] and summ["yaw_t90"][2] > 0  # the yaw step flight reached 90 %
    assert summ["n_steps"][1] == 1


def test_robustness_record_from_a_summary_is_the_one_from_the_recording() -> None:
    settings = robustness.StudySettings(samples=3, seed=5, duration=6.0)
    pairs = [(k, c) for k in range(3) for c in robustness.CONTROLLERS]
    recs = robustness.fly_chunk((settings, tuple(pairs)))
    assert len(recs) == len(pairs)
    for rec, (k, c) in zip(recs, pairs):
        s = robustness.draw_sample(settings.seed, k)
        full = robustness.classify(q.simulate(robustness.sample_config(s, c, settings)), s, c, settings)
        rec.wall_s = full.wall_s = 0.0
        assert rec == full


def test_tuning_measure_from_a_summary_is_the_one_from_the_recording(configs: list[Any],
                                                                    sequential: list[Any]) -> None:
    obj = Objective()
    summ = q.simulate_batch(configs[:3], threads=2, summary=summary_params(obj))
    for i, res in enumerate(sequential[:3]):
        cols = res.as_dict()
        full = measure_flight(cols, f"f{i}", 9.81, obj)
        mine = measure_summary(summ, i, f"f{i}", 9.81, obj)
        assert mine.values == full.values
        assert mine.ratios == full.ratios
        assert mine.usage == full.usage
        assert mine.constraint_values == full.constraint_values
        assert mine.details == full.details


def test_summary_memory_does_not_grow_with_the_flight_length() -> None:
    # a summary of a 600 s flight at dt = 1e-3 (600k rows, 370 MB as a recording) keeps none of it
    import resource

    cfg = to_sim_config(builtin_scenario(2), "asmc-arsmc")
    cfg.dt, cfg.duration = 1e-3, 30.0
    q.simulate_batch([cfg], summary=True)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    cfg.duration = 600.0
    s = q.simulate_batch([cfg], summary=True)
    grown_mb = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024
    assert s["rows"][0] == 600_001 and grown_mb < 20


def test_bad_configs_are_named_by_index_and_field(configs: list[Any]) -> None:
    bad = configs[0].copy()
    bad._set_unchecked("dt", -1.0)
    with pytest.raises(q.ParamError) as exc:
        q.simulate_batch([configs[0], bad, configs[1]])
    assert "configs[1].dt = -1 is outside the allowed range (0, 0.01]" in str(exc.value)
    assert exc.value.issues == ["configs[1].dt = -1 is outside the allowed range (0, 0.01]"]
    with pytest.raises(TypeError, match=r"configs\[1\] must be a quavctl.SimConfig, got str"):
        q.simulate_batch([configs[0], "case1"])
    with pytest.raises(ValueError, match=r"columns\[1\] = 'zz' is not a column"):
        q.simulate_batch(configs[:1], columns=["t", "zz"])
    with pytest.raises(q.ParamError, match=r"threads = -1 is outside the allowed range \[0, 1024\]"):
        q.simulate_batch(configs[:1], threads=-1)
    with pytest.raises(q.ParamError, match=r"summary.settle_s = -1 is outside"):
        sp = q.SummaryParams()
        sp._set_unchecked("settle_s", -1.0)
        q.simulate_batch(configs[:1], summary=sp)
    with pytest.raises(ValueError, match="not both"):
        q.simulate_batch(configs[:1], columns=["t"], summary=True)
    with pytest.raises(q.ParamError, match=r"chatter_deadband\[2\]"):
        q.SummaryParams(chatter_deadband=np.array([0.0, 0.0, -1.0]))
    assert q.simulate_batch([]) == []
    assert q.simulate_batch([], summary=True)["rows"].shape == (0,)
