"""The robustness study and the long flight (quav_harness.studies.robustness, quav_harness.studies.longflight)."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from quav_harness import cli
from quav_harness.scenario.files import builtin_preset_path

from quav_harness.studies import longflight

from quav_harness.studies import robustness
from quav_harness.studies.robustness import RANGES, Sample, StudySettings

pytestmark = pytest.mark.slow

q = pytest.importorskip("quavctl")
if not hasattr(q, "simulate"):  # pragma: no cover
    pytest.skip("the quavctl extension is not built", allow_module_level=True)


# ------------------------------------------------------------------ sampling

def test_samples_are_seeded_and_independent_of_the_study_size() -> None:
    a = robustness.draw_samples(5, seed=7)
    b = robustness.draw_samples(12, seed=7)
    assert a == b[:5]
    assert robustness.draw_samples(5, seed=8) != a
    assert robustness.draw_sample(7, 3) == a[3]


def test_samples_stay_in_the_stated_ranges() -> None:
    samples = robustness.draw_samples(300, seed=1)
    omax = np.asarray(RANGES["offset_max"])
    kinds = set()
    for s in samples:
        assert s.case in (1, 2, 3)
        assert 0.0 <= s.disturbance_scale <= 3.0
        assert all(0.0 <= p < 2 * math.pi for ph in s.disturbance_phases for p in ph)
        assert 0.0 <= s.offset_level <= 1.0 and 0.0 <= s.noise_level <= 1.0
        assert np.all(np.abs(s.x0_offset) <= s.offset_level * omax + 1e-15)
        assert 0 <= s.delay <= 50
        m = [p[1] for p in s.mass_points]
        t = [p[0] for p in s.mass_points]
        assert 1.7 <= m[0] <= 2.3 and m[-1] >= 1.7 - 1.0 and m[-1] <= 2.3 + 0.4
        assert t == sorted(t) and t[0] == 0.0
        kinds.add(s.mass_kind)
    assert kinds == set(RANGES["mass_kinds"])
    assert len({s.case for s in samples}) == 3
    assert max(s.delay for s in samples) >= 45 and min(s.delay for s in samples) <= 5


def test_sample_config_applies_the_draw_and_the_realistic_limits() -> None:
    s = robustness.draw_sample(3, 0)
    st = StudySettings(duration=6.0)
    cfg = robustness.sample_config(s, "asmc-bsmc", st)
    assert list(cfg.validate()) == []
    act, mix = cfg.controller.actuator, cfg.controller.mixer
    assert act.enabled and act.u1_min == 1.6 and act.u1_max == 39.2 and act.tilt_max == 0.6
    np.testing.assert_array_equal(np.asarray(act.torque_max), [1.0, 1.0, 0.3])
    assert mix.enabled and mix.f_min == 0.4 and mix.f_max == 9.8
    assert cfg.controller.attitude_law == q.AttitudeLaw.bsmc
    assert cfg.dt == 2e-4 and cfg.control_every == 2 and cfg.duration == 6.0
    assert cfg.disturbance.scale == pytest.approx(s.disturbance_scale)
    assert [t[2] for t in cfg.disturbance.x.terms] == pytest.approx(list(s.disturbance_phases[0]))
    np.testing.assert_allclose(np.asarray(cfg.mass.points), np.asarray(s.mass_points))
    m = cfg.measurement
    assert m.delay == s.delay and m.seed == s.noise_seed
    assert m.pos_std == pytest.approx(0.05 * s.noise_level) and m.rate_std == pytest.approx(0.1 * s.noise_level)
    assert not cfg.x0_at_reference
    p0 = np.asarray(cfg.trajectory(0.0).p)
    np.testing.assert_allclose(np.asarray(cfg.x0)[:3] - p0, s.x0_offset[:3])
    np.testing.assert_allclose(np.asarray(cfg.x0)[3:], s.x0_offset[3:])


# ------------------------------------------------------------------ outcome definitions

def fake_result(err_z: np.ndarray, t: np.ndarray, diverged: bool = False, flags_seen: int = 0,
                u1: np.ndarray | None = None) -> Any:
    cols = list(q.column_names())
    data = np.zeros((t.size, len(cols)))
    data[:, cols.index("t")] = t
    data[:, cols.index("z")] = err_z
    data[:, cols.index("U1")] = 19.6 if u1 is None else u1
    return SimpleNamespace(columns=cols, data=data, diverged=diverged, flags_seen=flags_seen, fault_steps=0,
                           divergence_reason="tilt above limits.max_tilt" if diverged else "",
                           divergence_time=float(t[-1]) if diverged else -1.0, control_steps=t.size,
                           plant_steps=t.size, rotor_clip_steps=0,
                           torque_sat_steps=t.size // 4 if flags_seen & q.flag.SAT_U2 else 0)


def _classify(res: Any) -> robustness.FlightRecord:
    return robustness.classify(res, robustness.draw_sample(0, 0), "asmc-arsmc", StudySettings())


def test_outcome_definitions() -> None:
    t = np.linspace(0, 15, 1501)
    big_early = np.where(t < 5, 3.0, 0.2)  # off the reference before 5 s only: flies
    r = _classify(fake_result(big_early, t))
    assert r.outcome == "flies" and r.max_err_m == pytest.approx(0.2) and not r.saturates
    r = _classify(fake_result(np.where(t > 10, 0.51, 0.1), t))
    assert r.outcome == "degraded" and r.max_err_m == pytest.approx(0.51)
    r = _classify(fake_result(np.full(t.size, 0.5), t))  # the threshold itself flies
    assert r.outcome == "flies"
    r = _classify(fake_result(np.zeros(301), t[:301], diverged=True))  # stopped at 3 s
    assert r.outcome == "diverges" and math.isinf(r.max_err_m) and r.divergence_time == pytest.approx(3.0)
    u1 = np.full(t.size, 19.6)
    u1[700] = math.nan
    r = _classify(fake_result(np.zeros(t.size), t, u1=u1))
    assert r.outcome == "diverges" and r.nonfinite_u
    r = _classify(fake_result(np.zeros(t.size), t, flags_seen=q.flag.TILT_LIMIT | q.flag.EDOT_FLOOR_PHI))
    assert r.outcome == "flies" and r.saturates and r.sat_flags == ["TILT_LIMIT"]
    r = _classify(fake_result(np.zeros(t.size), t, flags_seen=q.flag.ADAPT_CLAMP | q.flag.UZ_GUARD))
    assert not r.saturates and r.adapt_clamp
    for bit in ("SAT_U1", "SAT_U2", "SAT_U3", "SAT_U4", "MOTOR_SAT"):
        assert _classify(fake_result(np.zeros(t.size), t, flags_seen=getattr(q.flag, bit))).saturates
    # the torque-limit duty is the share of controller steps with a torque limited
    assert _classify(fake_result(np.zeros(t.size), t, flags_seen=q.flag.SAT_U2)).torque_sat_share == 375 / 1501


def test_wilson_interval() -> None:
    lo, hi = robustness.wilson(0, 40)
    assert lo == 0.0 and 0.08 < hi < 0.1
    lo, hi = robustness.wilson(20, 40)
    assert lo < 0.5 < hi and hi - 0.5 == pytest.approx(0.5 - lo)
    assert robustness.wilson(40, 40)[1] == 1.0


# ------------------------------------------------------------------ a small study end to end

@pytest.fixture(scope="module")
def small_study(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int]:
    out = tmp_path_factory.mktemp("robustness")
    rc = cli.main(["robustness", "--out", str(out), "--samples", "4", "--duration", "7", "--seed", "11",
                   "--jobs", "2", "--quiet"])
    return out / "robustness", rc


def test_study_writes_its_tables_and_figure(small_study: tuple[Path, int]) -> None:
    d, rc = small_study
    assert rc == 0
    for name in ("flights.csv", "summary.csv", "summary.md", "study.json", "robustness.png"):
        assert (d / name).is_file(), name
    assert (d / "robustness.png").stat().st_size < 300_000
    flights = list(csv.DictReader((d / "flights.csv").open()))
    assert len(flights) == 4 * len(robustness.CONTROLLERS)  # 4 samples, every controller
    assert {f["controller"] for f in flights} == set(robustness.CONTROLLERS)
    assert {f["outcome"] for f in flights} <= {"flies", "degraded", "diverges"}
    # paired design: every controller flew the same draws
    by_sample: dict[str, set[tuple[str, str]]] = {}
    for f in flights:
        by_sample.setdefault(f["sample"], set()).add((f["case"], f["noise_seed"]))
    assert all(len(v) == 1 for v in by_sample.values())
    summary = list(csv.DictReader((d / "summary.csv").open()))
    for row in summary:
        n = int(row["flights"])
        assert n == 4
        assert int(row["flies"]) + int(row["degraded"]) + int(row["diverges"]) == n
        mine = [f for f in flights if f["controller"] == row["controller"]]
        assert int(row["saturates"]) == sum(int(f["saturates"]) for f in mine)
        assert int(row["flies"]) == sum(f["outcome"] == "flies" for f in mine)
    doc = json.loads((d / "study.json").read_text())
    assert doc["settings"]["samples"] == 4 and doc["settings"]["seed"] == 11
    assert doc["wall_time_s"] > 0
    md = (d / "summary.md").read_text()
    assert "| asmc-arsmc |" in md and "Wilson" in md


def test_study_records_match_a_direct_flight(small_study: tuple[Path, int]) -> None:
    d, _ = small_study
    flights = list(csv.DictReader((d / "flights.csv").open()))
    f = next(r for r in flights if r["controller"] == "asmc-smc")
    settings = StudySettings(samples=4, seed=11, duration=7.0)
    s = robustness.draw_sample(11, int(f["sample"]))
    res = q.simulate(robustness.sample_config(s, "asmc-smc", settings))
    rec = robustness.classify(res, s, "asmc-smc", settings)
    assert rec.outcome == f["outcome"]
    assert rec.max_err_m == pytest.approx(float(f["max_err_after_settle_m"]), rel=1e-9)


def test_every_sample_is_a_scenario_file_that_run_flies_again(small_study: tuple[Path, int],
                                                               tmp_path: Path) -> None:
    from quav_harness.scenario import load_scenario, to_sim_config

    d, _ = small_study
    flights = list(csv.DictReader((d / "flights.csv").open()))
    settings = StudySettings(samples=4, seed=11, duration=7.0)
    files = sorted((d / "scenarios").glob("*.toml"))
    assert [f.name for f in files] == [f"sample-{k:04d}.toml" for k in range(4)]
    s = robustness.draw_sample(11, 2)
    sc = load_scenario(files[2])
    assert sc == robustness.sample_scenario(s, settings)  # every value reads back exactly
    assert sc.controllers == robustness.CONTROLLERS and sc.controller.mixer is not None
    for c in ("asmc-arsmc", "pid"):
        a = q.simulate(to_sim_config(sc, c))
        b = q.simulate(robustness.sample_config(s, c, settings))
        np.testing.assert_array_equal(np.asarray(a.data), np.asarray(b.data))
    # `quav-harness run` on the file: the same flights as the study's rows
    assert cli.main(["-q", "run", str(files[2]), "--out", str(tmp_path), "--no-figures"]) == 0
    for row in (f for f in flights if f["sample"] == "2"):
        ts = list(csv.DictReader((tmp_path / sc.name / row["controller"] / "timeseries.csv").open()))
        last = ts[-1]
        err = math.dist([float(last[k]) for k in "xyz"], [float(last[f"{k}_d"]) for k in "xyz"])
        assert err == pytest.approx(float(row["final_err_m"]), rel=1e-6, abs=1e-8), row["controller"]


def test_the_realistic_vehicle_is_the_shipped_preset() -> None:
    from quav_harness.scenario import apply_preset, builtin_preset_path, builtin_scenario, to_sim_config

    cfg = to_sim_config(apply_preset(builtin_scenario(1), builtin_preset_path(robustness.VEHICLE_PRESET)), "pid")
    study = robustness.sample_config(robustness.draw_sample(3, 0), "pid")
    for part in ("actuator", "mixer"):
        assert repr(getattr(cfg.controller, part)) == repr(getattr(study.controller, part))
        assert repr(getattr(cfg.pid, part)) == repr(getattr(study.controller, part))  # the PID flies the same limits


def test_a_thrown_start_saturates_and_a_calm_one_does_not() -> None:
    settings = StudySettings(duration=6.0)
    calm = robustness.draw_sample(0, 0)
    calm = Sample(0, 2, 0.0, calm.disturbance_phases, "constant", ((0.0, 2.0),), 0.0, (0.0,) * 12, 0.0, 1, 0)
    rec = robustness.classify(q.simulate(robustness.sample_config(calm, "asmc-smc", settings)), calm, "asmc-smc",
                              settings)
    assert rec.outcome == "flies" and not rec.saturates and rec.max_err_m < 0.3
    thrown = Sample(1, 2, 1.0, calm.disturbance_phases, "constant", ((0.0, 2.0),), 1.0,
                    (0.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.4, -0.4, 0.0, 2.0, -2.0, 2.0), 0.0, 1, 0)
    rec = robustness.classify(q.simulate(robustness.sample_config(thrown, "asmc-smc", settings)), thrown,
                              "asmc-smc", settings)
    assert rec.saturates and "TILT_LIMIT" in rec.sat_flags
    assert rec.outcome != "diverges" and rec.fault_steps == 0


def test_rotor_lag_is_one_more_factor_and_leaves_the_other_draws_alone() -> None:
    plain = robustness.draw_samples(40, seed=5)
    lagged = robustness.draw_samples(40, seed=5, motor_tau_max=0.05)
    assert all(s.motor_tau is None for s in plain)
    taus = [s.motor_tau for s in lagged]
    assert all(t is not None and 0.0 <= t <= 0.05 for t in taus)
    assert max(t for t in taus if t is not None) - min(t for t in taus if t is not None) > 0.03  # spread over the range
    assert [dataclasses.replace(s, motor_tau=None) for s in lagged] == plain
    cfg = robustness.sample_config(lagged[0], "asmc-arsmc", StudySettings(motor_tau_max=0.05))
    assert cfg.plant_model == q.PlantModel.rigid_body and cfg.rigid_body.motor_tau == pytest.approx(taus[0])
    assert robustness.sample_config(plain[0], "asmc-arsmc").plant_model == q.PlantModel.paper


def test_a_rotor_lag_study_flies_the_rigid_body_and_bins_the_lag(tmp_path: Path) -> None:
    rc = cli.main(["robustness", "--out", str(tmp_path), "--samples", "3", "--duration", "6", "--seed", "11",
                   "--controllers", "asmc-arsmc,pid", "--motor-tau-max", "0.05", "--no-figures", "--quiet"])
    assert rc == 0
    d = tmp_path / "robustness"
    flights = list(csv.DictReader((d / "flights.csv").open()))
    assert len(flights) == 6 and all(0.0 <= float(f["motor_tau_s"]) <= 0.05 for f in flights)
    # a rotor lag changes the flight: the same draw on eq. (4) ends elsewhere
    settings = StudySettings(samples=3, seed=11, duration=6.0, motor_tau_max=0.05)
    s = robustness.draw_sample(11, 0, 0.05)
    lag = q.simulate(robustness.sample_config(s, "asmc-arsmc", settings))
    ideal = q.simulate(robustness.sample_config(dataclasses.replace(s, motor_tau=None), "asmc-arsmc", settings))
    assert not np.allclose(np.asarray(lag.column("x")), np.asarray(ideal.column("x")), rtol=0, atol=1e-6)
    md = (d / "summary.md").read_text()
    assert "rotor lag uniform in [0, 50] ms" in md and "| rotor lag [ms] |" in md
    assert json.loads((d / "study.json").read_text())["settings"]["motor_tau_max"] == 0.05


def test_robustness_command_line_errors_exit_2() -> None:
    for argv in (["--samples", "0"], ["--seed", "-1"], ["--controllers", "asmc-pid"], ["--duration", "3"],
                 ["--motor-tau-max", "-0.01"], ["--motor-tau-max", "0.5"]):
        with pytest.raises(SystemExit) as exc:
            cli.main(["robustness", *argv])
        assert exc.value.code == 2


# ------------------------------------------------------------------ the long flight (a few simulated minutes)

@pytest.fixture(scope="module")
def short_longflight(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int]:
    out = tmp_path_factory.mktemp("longflight")
    rc = cli.main(["longflight", "--out", str(out), "--hours", "0.05", "--quiet"])
    return out / "longflight", rc


def _estimates(d: Path, variant: str) -> dict[str, np.ndarray]:
    rows = list(csv.reader((d / f"estimates_{variant}.csv").open()))
    arr = np.array(rows[1:], dtype=float)
    return {name: arr[:, i] for i, name in enumerate(rows[0])}


def test_longflight_outputs(short_longflight: tuple[Path, int]) -> None:
    d, rc = short_longflight
    assert rc == 0
    for name in ("estimates_paper.csv", "estimates_bounded.csv", "scenario_paper.toml", "scenario_bounded.toml",
                 "summary.json", "summary.md", "longflight.png"):
        assert (d / name).is_file(), name
    assert (d / "longflight.png").stat().st_size < 300_000
    doc = json.loads((d / "summary.json").read_text())
    assert doc["settings"]["duration_s"] == pytest.approx(180.0)
    for v in ("paper", "bounded"):
        info = doc["variants"][v]
        assert not info["diverged"] and info["fault_steps"] == 0
        e = _estimates(d, v)
        assert e["t"][-1] == pytest.approx(180.0) and np.all(np.isfinite(e["err_m"]))
        assert e["err_m"][e["t"] > 30].max() < 0.3  # it tracks hover and circle throughout


def test_longflight_bounds_hold_and_the_paper_law_only_grows(short_longflight: tuple[Path, int]) -> None:
    d, _ = short_longflight
    paper, bounded = _estimates(d, "paper"), _estimates(d, "bounded")
    bnd = longflight.BOUNDED
    assert np.all((bounded["m_hat"] >= bnd["asmc.m_hat_min"]) & (bounded["m_hat"] <= bnd["asmc.m_hat_max"]))
    for a in "xyz":
        assert np.all(np.abs(bounded[f"dhat_{a}"]) <= bnd["asmc.delta_hat_max"][0])
    for ax in ("phi", "theta", "psi"):
        for j in range(3):
            b = bounded[f"b{j}_{ax}"]
            assert np.all((b >= 0) & (b <= bnd["arsmc.b_hat_max"]))
            # (20) without leakage: b_hat_dot = eta |.| |s| >= 0, so the paper's b_hat never decreases
            assert np.all(np.diff(paper[f"b{j}_{ax}"]) >= 0)
        assert paper[f"b0_{ax}"][-1] > 1.2 * paper[f"b0_{ax}"][len(paper["t"]) // 2]  # still growing
        assert bounded[f"b0_{ax}"][-1] < paper[f"b0_{ax}"][-1]


def test_longflight_config_variants_differ_only_in_the_bounds() -> None:
    s = longflight.LongFlightSettings(hours=0.01)
    a, b = longflight.longflight_config(s, "paper"), longflight.longflight_config(s, "bounded")
    assert a.controller.asmc.leak_m == 0.0 and a.controller.arsmc.leak_b == 0.0
    assert b.controller.asmc.leak_m == 5e-3 and b.controller.arsmc.b_hat_max == 5.0
    assert b.controller.asmc.m_hat_min == 1.0 and b.controller.asmc.m_hat_max == 4.0
    b.controller = a.controller
    assert a == b
    with pytest.raises(ValueError, match="variant"):
        longflight.longflight_config(s, "tight")


def test_longflight_scenario_file_reads_back_as_the_flight(short_longflight: tuple[Path, int]) -> None:
    from quav_harness.scenario import load_scenario, to_sim_config

    d, _ = short_longflight
    s = longflight.LongFlightSettings(hours=0.05)
    for v in longflight.VARIANTS:
        sc = load_scenario(d / f"scenario_{v}.toml")
        assert sc == longflight.longflight_scenario(s, v)
        assert to_sim_config(sc, "asmc-arsmc") == longflight.longflight_config(s, v)


def test_longflight_reference_alternates_hover_and_circle() -> None:
    tr = longflight.longflight_config(longflight.LongFlightSettings(hours=0.01), "paper").trajectory
    for t in (0.0, 600.0, 1200.0):  # hover at the origin
        np.testing.assert_allclose(np.asarray(tr(t).p), [0.0, 0.0, 1.0], atol=1e-9)
    for t in (300.0, 900.0, 1500.0):  # the full 1 m circle
        p = np.asarray(tr(t).p)
        assert math.hypot(p[0], p[1]) == pytest.approx(1.0, abs=1e-9) and p[2] == 1.0
    for t in np.linspace(0.0, 1800.0, 97):  # radius R(t) = (1 - cos(2 pi t / 600)) / 2, angle 0.5 t
        p = np.asarray(tr(float(t)).p)
        radius = (1 - math.cos(2 * math.pi * t / 600)) / 2
        np.testing.assert_allclose(p[:2], radius * np.array([math.cos(0.5 * t), math.sin(0.5 * t)]), atol=1e-9)


# ---- the mechanism of issue 21: the unbounded recursive integral, on draws no tuning used ----

def _hold_out(preset: str, controller: str, overlay: dict[str, Any] | None = None) -> tuple[int, int]:
    """(flies, diverges) of 24 draws at seed 99 (0-50 ms rotor lag, 0-20 ms delay, noise)."""
    from quav_harness.scenario.files import builtin_preset_path

    st = StudySettings(samples=24, seed=99, controllers=(controller,), preset=str(builtin_preset_path(preset)),
                       motor_tau_max=0.05)
    recs = robustness.fly_draws(overlay or {}, robustness.draw_samples(24, 99, 0.05), st, controller, threads=2)
    return sum(r.outcome == "flies" for r in recs), sum(r.outcome == "diverges" for r in recs)


def test_bounding_sigma_is_what_keeps_the_tuned_arsmc_flying() -> None:
    # GIVEN the tuned gains WHEN sigma of (12) is unbounded (the paper's law) THEN most draws diverge;
    # WHEN it is projected into [-1, 1] (the shipped preset) THEN nearly all fly (measured 5/17 and 22/2)
    free = _hold_out("paper-vehicle-tuned", "asmc-arsmc", {"controller": {"arsmc": {"sigma_max": 0.0}}})
    bounded = _hold_out("paper-vehicle-tuned", "asmc-arsmc")
    assert free[1] >= 15 and free[0] <= 7
    assert bounded[0] >= 22 and bounded[1] <= 2


def test_the_robust_preset_flies_every_hold_out_draw_and_beats_smc_and_bsmc() -> None:
    flies, diverges = _hold_out("paper-vehicle-robust", "asmc-arsmc")  # measured 24 / 0
    assert (flies, diverges) == (24, 0)
    smc, bsmc = _hold_out("paper-vehicle-robust", "asmc-smc")[0], _hold_out("paper-vehicle-robust", "asmc-bsmc")[0]
    assert flies >= max(smc, bsmc) + 3  # measured SMC 19, BSMC 17


def test_a_slower_controller_keeps_each_drawn_delay_in_seconds() -> None:
    # GIVEN the draws of seed 2024 WHEN the study flies at 250 Hz (--rate) THEN each delay is the whole
    # number of 4 ms periods nearest to the drawn time, and at the default 2.5 kHz it is the drawn count
    slow = StudySettings(control_every=20)
    for s in robustness.draw_samples(12, 2024):
        fast_sc = robustness.sample_scenario(s, StudySettings())
        slow_sc = robustness.sample_scenario(s, slow)
        assert fast_sc.measurement.delay == s.delay and fast_sc.sim.control_every == 2
        assert slow_sc.sim.control_every == 20
        assert slow_sc.measurement.delay == round(s.delay * 0.4 / 4.0)
        assert abs(slow_sc.measurement.delay * 4e-3 - s.delay * 4e-4) <= 2e-3 + 1e-12
    with pytest.raises(SystemExit) as info:
        cli.main(["robustness", "--rate", "300"])
    assert info.value.code == 2


def test_torque_limit_duty_tells_a_limit_cycle_from_a_flight() -> None:
    # GIVEN one draw with 20 ms of rotor lag WHEN the tuned rate gains (k1 / alpha = 117 rad/s, a linear
    # delay margin of 8 ms at 20 ms of lag: quav-harness margins) fly it with 20 ms of delay THEN the
    # torques sit on their limits most of the steps, and the flight still "flies"; the robust preset's
    # k1 = 80 with 10 ms of delay, and BSMC with 20 ms, keep them off (the duty column of the study)
    import dataclasses

    base = robustness.draw_samples(3, 2024, 0.05)[2]

    def duty(preset: str, controller: str, delay_periods: int) -> tuple[str, float]:
        st = StudySettings(controllers=(controller,), motor_tau_max=0.05,
                           preset=str(builtin_preset_path(preset)))
        s = dataclasses.replace(base, delay=delay_periods, motor_tau=0.02, noise_level=0.5)
        rec = robustness.fly_draws({}, [s], st, controller)[0]
        assert rec.row()["torque_sat_share"] == rec.torque_sat_share
        return rec.outcome, rec.torque_sat_share

    outcome, share = duty("paper-vehicle-tuned", "asmc-arsmc", 50)
    assert outcome == "flies" and share > 0.6          # measured 0.71
    assert duty("paper-vehicle-robust", "asmc-arsmc", 25)[1] < 0.01  # measured 0.002
    assert duty("paper-vehicle-robust", "asmc-bsmc", 50)[1] < 0.05   # measured 0.019
