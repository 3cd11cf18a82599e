"""quavctl.simulate_batch: the same flights as simulate, bit for bit, on 1 or 2 threads; the
stacked columns; the summary against the metrics computed from the full recording; bad input.

The summary is checked against the harness's numpy reduction of the full recording
(reproduce.flight_summary) field by field, and the objective and the classification (computed
once, on the summary) through their recording paths (tune.objective.measure_flight,
studies.robustness.classify), on flights chosen to exercise every branch: payload steps
(case 2), a yaw step, measurement noise, and a flight that diverges.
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
from quav_harness.flight.flight_summary import summary_of_result  # noqa: E402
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


@pytest.mark.parametrize("threads", [1, 2])
def test_summary_is_the_metrics_of_the_full_recording(configs: list[Any], sequential: list[Any],
                                                      threads: int) -> None:
    # the C++ reduction against the harness's numpy one on the recording (reproduce.flight_summary,
    # the recording path of the objective and the classification), field by field
    params = q.SummaryParams(settle_s=2.0, event_window_s=1.5, torque_skip_s=0.05,
                             chatter_deadband=np.array([1e-4, 2e-4, 3e-5]))
    summ = q.simulate_batch(configs, threads=threads, summary=params)
    assert summ["rows"].shape == (len(configs),)
    for i, res in enumerate(sequential):
        mine = summary_of_result(res, params)
        assert sorted(mine) == sorted(summ)
        for key in summ:
            got, want = np.asarray(summ[key][i]), np.asarray(mine[key][0])
            if key == "rms_pos_err_after_settle":  # summed in row order in C++, pairwise in numpy
                np.testing.assert_allclose(got, want, rtol=1e-12)
                continue
            assert got.dtype.kind == want.dtype.kind or {got.dtype.kind, want.dtype.kind} <= {"i", "u"}, key
            assert np.array_equal(got, want, equal_nan=got.dtype.kind == "f"), (i, key, got, want)
    assert summ["yaw_const_ref"][2] and summ["yaw_t90"][2] > 0  # the yaw step flight reached 90 %
    assert summ["n_steps"][1] == 1
    assert summ["diverged"][3] and summ["rows"][3] > 10


def test_robustness_record_from_a_summary_is_the_one_from_the_recording() -> None:
    # one classification (classify_summary); the recording path reduces the recording first
    settings = robustness.StudySettings(samples=3, seed=5, duration=6.0)
    pairs = [(k, c) for k in range(3) for c in robustness.CONTROLLERS]
    recs = robustness.fly_chunk((settings, tuple(pairs)))
    assert len(recs) == len(pairs)
    outcomes = set()
    for rec, (k, c) in zip(recs, pairs):
        s = robustness.draw_sample(settings.seed, k)
        full = robustness.classify(q.simulate(robustness.sample_config(s, c, settings)), s, c, settings)
        assert (full.outcome, full.saturates, full.sat_flags, full.divergence_reason, full.fault_steps,
                full.nonfinite_u, full.adapt_clamp) == (rec.outcome, rec.saturates, rec.sat_flags,
                                                         rec.divergence_reason, rec.fault_steps, rec.nonfinite_u,
                                                         rec.adapt_clamp), (k, c)
        # the errors are metres of a flight within ~1 m: equal to well below a micrometre
        assert full.max_err_m == pytest.approx(rec.max_err_m, rel=1e-12, abs=1e-12)
        assert full.final_err_m == pytest.approx(rec.final_err_m, rel=1e-12, abs=1e-12)
        assert full.torque_sat_share == pytest.approx(rec.torque_sat_share, abs=1e-12)
        assert (full.divergence_time is None) == (rec.divergence_time is None)
        outcomes.add(rec.outcome)
    assert len(outcomes) >= 2  # the draws are not all alike


def test_tuning_measure_from_a_summary_is_the_one_from_the_recording(configs: list[Any],
                                                                    sequential: list[Any]) -> None:
    # one objective (measure_summary); the recording path reduces the recording first. Flights:
    # case 1, case 2 with noise and a payload drop, a yaw step
    obj = Objective()
    summ = q.simulate_batch(configs[:3], threads=2, summary=summary_params(obj))
    for i, res in enumerate(sequential[:3]):
        full = measure_flight(res.as_dict(), f"f{i}", 9.81, obj)
        mine = measure_summary(summ, i, f"f{i}", 9.81, obj)
        assert set(mine.values) == set(full.values) and set(mine.usage) == set(full.usage)
        for k, v in mine.values.items():  # m, deg, kg, m/kg, s: tolerances far below a target's 1 %
            assert (v is None) == (full.values[k] is None), k
            if v is not None:
                assert full.values[k] == pytest.approx(v, rel=1e-12, abs=1e-12), (i, k)
        for got, want in ((full.ratios, mine.ratios), (full.usage, mine.usage),
                          (full.constraint_values, mine.constraint_values)):
            assert set(got) == set(want)
            assert all(got[k] == pytest.approx(want[k], rel=1e-12, abs=1e-12) for k in want), (i, got, want)
        assert full.details["mass_steps"] == mine.details["mass_steps"]
    assert measure_summary(summ, 1, "f1", 9.81, obj).values["drop_z"] is not None  # the drop is measured
    assert measure_summary(summ, 2, "f2", 9.81, obj).values["yaw_rise"] is not None  # and the yaw step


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
