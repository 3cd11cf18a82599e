"""quav_harness.linear: the PID baseline designed on eq. (4) linearized at hover (python-control)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

control = pytest.importorskip("control")
quavctl = pytest.importorskip("quavctl")

from quav_harness.studies import linear  # noqa: E402
from quav_harness.cli import main as cli_main  # noqa: E402


@pytest.fixture(scope="module")
def design() -> linear.Design:
    return linear.design()


def test_linearization_is_the_model_of_eq4() -> None:
    vp = quavctl.VehicleParams()
    A, B, m = linear.linearize_hover(vp)
    assert m == vp.mass
    assert A[3, 7] == pytest.approx(vp.gravity, rel=1e-6)    # x_dd = g theta at hover, psi = 0
    assert A[4, 6] == pytest.approx(-vp.gravity, rel=1e-6)   # y_dd = -g phi
    assert A[5, 5] == pytest.approx(-vp.trans_drag[2] / m, rel=1e-4)
    assert B[5, 0] == pytest.approx(1.0 / m, rel=1e-6)
    for i in range(3):
        assert B[9 + i, 1 + i] == pytest.approx(1.0 / vp.inertia[i], rel=1e-6)
        assert A[9 + i, 9 + i] == pytest.approx(vp.rot_drag_gain()[i] / vp.inertia[i], rel=1e-3)
    sys_nl = linear.plant_system(vp)
    assert isinstance(sys_nl, control.NonlinearIOSystem)
    assert sys_nl.ninputs == 4 and sys_nl.nstates == 12


def test_every_loop_meets_the_design_rule(design: linear.Design) -> None:
    rule = design.rule
    names = [lp.name for lp in design.loops]
    assert names == ["rate_roll", "rate_pitch", "rate_yaw", "attitude_roll", "attitude_pitch", "attitude_yaw",
                     "velocity_xy", "velocity_z", "position_xy", "position_z"]
    for lp in design.loops:
        assert lp.pm >= rule.pm_min, lp
        assert lp.wc == pytest.approx(lp.wc_target, rel=0.01), lp
        assert lp.gm_db > 6.0, lp
        assert math.isfinite(lp.rise_time) and lp.rise_time > 0
    # each outer loop crosses over `ratio` times below the loop inside it
    for inner, outer in (("rate_roll", "attitude_roll"), ("rate_yaw", "attitude_yaw"),
                         ("attitude_pitch", "velocity_xy"), ("velocity_xy", "position_xy"),
                         ("velocity_z", "position_z")):
        assert design.loop(inner).wc / design.loop(outer).wc == pytest.approx(rule.ratio, rel=0.02)
    assert design.ok()
    # measured margins (default rule): rate 74.2 deg, velocity xy 62.9 deg (the tightest)
    assert design.loop("rate_roll").pm == pytest.approx(74.2, abs=0.5)
    assert design.loop("velocity_xy").pm == pytest.approx(62.9, abs=0.5)


def test_a_slow_rule_fails_the_margin_check() -> None:
    # a 40 ms delay (a slow motor seen as a delay) leaves the 40 rad/s rate loop without margin
    d = linear.design(linear.DesignRule(delay=0.04))
    assert not d.ok()
    assert d.loop("rate_roll").pm < 45.0


def test_cpp_defaults_are_the_designed_gains(design: linear.Design) -> None:
    p = quavctl.PidParams()
    gv = linear._gain_vectors(design)
    for key in ("kp_pos", "kp_vel", "ki_vel"):
        np.testing.assert_allclose(getattr(p.position, key), gv[key], rtol=1e-5, err_msg=key)
    for key in ("kp_att", "kp_rate", "ki_rate"):
        np.testing.assert_allclose(getattr(p.attitude, key), gv[key], rtol=1e-5, err_msg=key)


def test_linear_model_predicts_the_cpp_baseline(design: linear.Design) -> None:
    """A 0.1 m altitude step flown by the C++ baseline on the nonlinear plant rises as the linear
    position_z loop predicts (control.step_info on both)."""
    cfg = quavctl.SimConfig()
    cfg.controller_kind = quavctl.ControllerKind.pid
    cfg.trajectory = quavctl.Trajectory()
    cfg.trajectory.psi = quavctl.SineSeries(offset=0.0)
    cfg.trajectory.z = quavctl.SineSeries(offset=0.1)
    cfg.mass = quavctl.MassProfile.constant(2.0)
    cfg.disturbance = quavctl.Disturbance.none()
    cfg.dt = 1e-3
    cfg.duration = 15.0
    cfg.x0_at_reference = False
    cfg.x0 = np.zeros(12)
    res = quavctl.simulate(cfg)
    assert not res.diverged and res.fault_steps == 0
    t, z = res.column("t"), res.column("z")
    info = control.step_info(z, timepts=t, final_output=0.1)
    lin = design.loop("position_z")
    assert info["RiseTime"] == pytest.approx(lin.rise_time, rel=0.05)
    assert info["Overshoot"] < lin.overshoot + 2.0


def test_cli_linear_prints_every_loop(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = cli_main(["linear", "--out", str(tmp_path), "--no-figures"])
    out = capsys.readouterr().out
    assert rc == 0
    for name in ("rate_roll", "attitude_yaw", "velocity_xy", "velocity_z", "position_xy", "position_z"):
        assert name in out
    assert "rule met" in out
    assert (tmp_path / "linear.md").exists() and (tmp_path / "linear.json").exists()
    preset = (tmp_path / "pid-designed.toml").read_text()
    assert "[controller.pid.attitude]" in preset


def test_cli_linear_bad_argument_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        cli_main(["linear", "--ratio", "1"])
    err = capsys.readouterr().err
    assert exc.value.code == 2
    assert "ratio" in err and len(err.strip().splitlines()) == 1


# ---------------------------------------------------------------- designs for a vehicle

def _no_drag(**kw: float) -> object:
    q = pytest.importorskip("quavctl")
    vp = q.VehicleParams()
    vp.trans_drag = np.zeros(3)
    vp.rot_drag = np.zeros(3)
    for k, v in kw.items():
        setattr(vp, k, v)
    return vp


def test_a_vehicle_k_times_slower_gets_gains_k_times_lower() -> None:
    # GIVEN two vehicles whose rotor lags and loop delays differ by k = 2 (no drag, which has its own
    # time scale), and which differ in size (mass, inertia: the law's gains are per unit of both),
    # with the rule's crossover bounds in the same time units
    k = 2.0
    a = linear.design(linear.DesignRule(delay=2e-3), vehicle=_no_drag(), motor_tau=0.02)
    b = linear.design(linear.DesignRule(delay=k * 2e-3, wc_rate=40.0 / k, wc_rate_yaw=20.0 / k),
                      vehicle=_no_drag(mass=1.3, inertia=np.array(
        [0.012, 0.009, 0.018])), motor_tau=k * 0.02)
    # THEN the rate crossover is lowered by the lag (40 rad/s keeps 45 deg only without it) ...
    assert a.loop("rate_roll").wc_target < 35.0 and a.loop("rate_roll").pm == pytest.approx(45.01, abs=1e-3)
    # ... and the hand scaling of time holds: crossovers / k, proportional gains / k, integral gains / k^2
    for la, lb in zip(a.loops, b.loops):
        assert lb.wc_target == pytest.approx(la.wc_target / k, rel=1e-6), la.name
        for key, ga in la.gains.items():
            power = 2 if key.startswith("ki") else 1
            assert lb.gains[key] == pytest.approx(ga / k**power, rel=1e-4), (la.name, key)
    assert a.ok() and b.ok()


def test_the_paper_vehicle_without_lag_keeps_the_shipped_design(design: linear.Design) -> None:
    d = linear.design(motor_tau=0.0)
    for la, lb in zip(design.loops, d.loops):
        assert la.gains == lb.gains


def test_cli_linear_designs_for_a_vehicle_file(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli_main(["linear", "--vehicle", "user-quad-1300g", "--motor-tau", "0.02", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "rule met" in out
    assert cli_main(["linear", "--vehicle", "no-such-vehicle"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "paper-quad" in err
