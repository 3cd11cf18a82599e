"""Flight-worthiness under faults (issue 5, acceptance 1).

Cases 1-3 from the shipped scenario files, with every controller each file
lists, flown at disturbance scale 2 with actuator limits on. The limits are
chosen to bind: a thrust ceiling of 20.5 N (4.6 % above the 19.6 N hover
thrust of the 2 kg vehicle) binds while the vehicle is heavy, until the sowing
ramp (case 1) or the controller's settling lowers the demand; the torque limits
(0.04, 0.04, 0.02) N m bind in the start transient (U2) and in the yaw response
near t = 5.1 s (U4, ARSMC and SMC). Asserted:

- every recorded U1..U4 is finite, no step faulted, the flight did not diverge;
- the recorded inputs stay within the limits, and on every recorded row a
  saturation flag is set exactly where the clamp acted (U_k sits on its bound);
- the first flagged step of a flight is the first step at which a twin flight
  without limits (identical until then) exceeds the limits, in the same channels;
- in the controller itself, SAT_Uk is set iff |u_unlimited_k| exceeds the limit,
  and u = clip(u_unlimited);
- recovery: the limits push the vehicle more than RECOVERY_M = 0.4 m off the
  reference, and within RECOVERY_S = 15 s of the last saturated row the position
  error is below 0.4 m and stays there to the end of the 30 s flight;
- the fault path through the bindings: a NaN/inf state or reference, or a bad
  dt, gives the fault flags and the finite safe output (U1 = m_hat g clipped to
  the thrust limits, zero torques), and the next valid step equals that of a
  twin controller that never saw the faulty step.
"""

from __future__ import annotations

import dataclasses
import math
from functools import lru_cache
from typing import Any

import numpy as np
import pytest

from quav_harness.scenario.files import builtin_scenario
from quav_harness.scenario.schema import ActuatorSection
from quav_harness.scenario.sim_config import to_sim_config

q = pytest.importorskip("quavctl")
if not hasattr(q, "simulate"):  # pragma: no cover
    pytest.skip("the quavctl extension is not built", allow_module_level=True)

F = q.flag
U1_MIN, U1_MAX = 0.0, 20.5
TORQUE_MAX = (0.04, 0.04, 0.02)
TILT_MAX = 1.0
DISTURBANCE_SCALE = 2.0
RECOVERY_M = 0.4
RECOVERY_S = 15.0
SAT_BITS = (F.SAT_U1, F.SAT_U2, F.SAT_U3, F.SAT_U4)

FLIGHTS = [(case, ctl) for case in (1, 2, 3) for ctl in builtin_scenario(case).controllers]


def limited_scenario(case: int, u1_max: float = U1_MAX) -> Any:
    sc = builtin_scenario(case)
    act = ActuatorSection(enabled=True, u1_min=U1_MIN, u1_max=u1_max, torque_max=TORQUE_MAX, tilt_max=TILT_MAX)
    return dataclasses.replace(
        sc,
        controller=dataclasses.replace(sc.controller, actuator=act),
        disturbance=dataclasses.replace(sc.disturbance, scale=DISTURBANCE_SCALE),
    )


@lru_cache(maxsize=None)
def flight(case: int, controller: str) -> tuple[Any, dict[str, np.ndarray]]:
    cfg = to_sim_config(limited_scenario(case), controller)
    assert cfg.controller.actuator.enabled and cfg.disturbance.scale == DISTURBANCE_SCALE
    res = q.simulate(cfg)
    return res, res.as_dict()


def pos_err(d: dict[str, np.ndarray]) -> np.ndarray:
    return np.sqrt((d["x"] - d["x_d"]) ** 2 + (d["y"] - d["y_d"]) ** 2 + (d["z"] - d["z_d"]) ** 2)


@pytest.mark.parametrize("case, controller", FLIGHTS)
def test_outputs_finite_and_within_limits(case: int, controller: str) -> None:
    res, d = flight(case, controller)
    assert not res.diverged, res.divergence_reason
    assert res.fault_steps == 0 and res.flags_seen & F.FAULT_MASK == 0
    assert d["t"][-1] == pytest.approx(30.0)
    u = np.column_stack([d[f"U{k}"] for k in range(1, 5)])
    assert np.all(np.isfinite(u))
    assert np.all(np.isfinite(res.data))
    assert u[:, 0].min() >= U1_MIN and u[:, 0].max() <= U1_MAX
    for k in range(3):
        assert np.abs(u[:, 1 + k]).max() <= TORQUE_MAX[k]


@pytest.mark.parametrize("case, controller", FLIGHTS)
def test_saturation_is_flagged_where_the_clamp_acts(case: int, controller: str) -> None:
    res, d = flight(case, controller)
    flags = d["flags"].astype(np.int64)
    seen = int(res.flags_seen)
    # the thrust ceiling and the roll-torque limit bind in every one of these flights
    assert seen & F.SAT_U1 and seen & F.SAT_U2
    assert np.any(flags & F.SAT_U1)
    # every flag on a recorded row is in flags_seen (the OR over all steps)
    assert np.all((flags & ~seen) == 0)
    # a row's flags are the OR since the previous row: wherever the recorded U_k sits
    # on its bound (the clamp's value) the row carries SAT_Uk, and it may carry it
    # for a clamp between rows too
    u1 = d["U1"]
    on_bound = (u1 == U1_MAX) | (u1 == U1_MIN)
    assert on_bound.any()
    assert np.all((flags[on_bound] & F.SAT_U1) != 0)
    assert np.count_nonzero(flags & F.SAT_U1) >= np.count_nonzero(on_bound)
    for k in range(3):
        uk_on = np.abs(d[f"U{k + 2}"]) == TORQUE_MAX[k]
        assert np.all((flags[uk_on] & SAT_BITS[k + 1]) != 0)


@pytest.mark.parametrize("case, controller", FLIGHTS)
def test_recovers_once_the_demand_is_within_the_limits(case: int, controller: str) -> None:
    res, d = flight(case, controller)
    t, e = d["t"], pos_err(d)
    sat_rows = (d["flags"].astype(np.int64) & F.SAT_MASK) != 0
    t_last = float(t[sat_rows].max())
    assert t_last <= t[-1] - RECOVERY_S, f"still saturating at t = {t_last:.2f} s"
    # the limits do push the vehicle off the reference ...
    assert e[t <= t_last + RECOVERY_S].max() > RECOVERY_M
    # ... and it comes back: below RECOVERY_M within RECOVERY_S of the last saturation, for good
    late_bad = np.nonzero((e >= RECOVERY_M) & (t >= t_last))[0]
    t_back = float(t[late_bad[-1]]) if late_bad.size else t_last
    assert t_back - t_last <= RECOVERY_S, f"error above {RECOVERY_M} m until t = {t_back:.2f} s"
    assert e[t >= t_last + RECOVERY_S].max() < RECOVERY_M


@pytest.mark.parametrize("which", ["thrust", "torque"])
@pytest.mark.parametrize("case", [1, 3])
def test_first_saturation_matches_an_unlimited_twin(case: int, which: str) -> None:
    # torque: a thrust ceiling that never binds, so the first clamp is a torque's
    u1_max = U1_MAX if which == "thrust" else 1000.0
    sc = limited_scenario(case, u1_max)
    sc = dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, duration=0.3, record_interval=sc.sim.dt))
    cfg_lim = to_sim_config(sc, "asmc-arsmc")
    cfg_free = cfg_lim.copy()
    act = cfg_free.controller.actuator
    act.enabled = False
    cfg_free.controller.actuator = act
    lim, free = q.simulate(cfg_lim).as_dict(), q.simulate(cfg_free).as_dict()
    flags = lim["flags"].astype(np.int64)
    first = int(np.argmax((flags & F.SAT_MASK) != 0))
    assert flags[first] & F.SAT_MASK
    u_lim = np.column_stack([lim[f"U{k}"] for k in range(1, 5)])
    u_free = np.column_stack([free[f"U{k}"] for k in range(1, 5)])
    np.testing.assert_array_equal(u_lim[:first], u_free[:first])  # identical flights until the first clamp
    lo = np.array([U1_MIN, -TORQUE_MAX[0], -TORQUE_MAX[1], -TORQUE_MAX[2]])
    hi = np.array([u1_max, *TORQUE_MAX])
    beyond = (u_free[first] < lo) | (u_free[first] > hi)
    flagged = np.array([bool(flags[first] & b) for b in SAT_BITS])
    np.testing.assert_array_equal(flagged, beyond)
    np.testing.assert_array_equal(u_lim[first], np.clip(u_free[first], lo, hi))
    if which == "torque":
        assert first > 0 and not flagged[0]


def test_controller_flags_iff_the_unlimited_input_exceeds_the_limits() -> None:
    cp = q.CascadeParams()
    cp.actuator = q.ActuatorLimits(enabled=True, u1_min=16.0, u1_max=21.0, torque_max=np.array([0.02, 0.02, 0.01]),
                                   tilt_max=0.3)
    ctl = q.CascadeController(cp)
    lo = np.array([16.0, -0.02, -0.02, -0.01])
    hi = np.array([21.0, 0.02, 0.02, 0.01])
    rng = np.random.default_rng(5)
    counts = np.zeros(4, dtype=int)
    tilt = 0
    ref = q.Reference()
    for _ in range(3000):
        x = np.concatenate([rng.normal(0, 0.3, 3), rng.normal(0, 0.5, 3), rng.normal(0, 0.1, 3), rng.normal(0, 0.5, 3)])
        ref.p = rng.normal(0, 0.3, 3)
        ref.psi = float(rng.uniform(-1, 1))
        out = ctl.step(x, ref, 1e-3)
        assert not out.fault
        uu, u = np.asarray(out.u_unlimited), np.asarray(out.u)
        beyond = (uu < lo) | (uu > hi)
        flagged = np.array([bool(out.flags & b) for b in SAT_BITS])
        np.testing.assert_array_equal(flagged, beyond)
        np.testing.assert_array_equal(u, np.clip(uu, lo, hi))
        counts += flagged
        if out.flags & F.TILT_LIMIT:
            tilt += 1
            assert max(abs(out.command.phi_d), abs(out.command.theta_d)) == pytest.approx(0.3)
        else:
            assert max(abs(out.command.phi_d), abs(out.command.theta_d)) <= 0.3
    assert np.all(counts > 0) and np.all(counts < 3000) and tilt > 0  # every limit bound sometimes, not always


# ------------------------------------------------------------------ fault path

def _limited_params() -> Any:
    cp = q.CascadeParams()
    cp.actuator = q.ActuatorLimits(enabled=True, u1_min=1.6, u1_max=39.2, torque_max=np.array([1.0, 1.0, 0.3]),
                                   tilt_max=0.6)
    return cp


def _inputs(n: int, seed: int = 3) -> list[tuple[np.ndarray, Any, float]]:
    traj = q.Trajectory.case1()
    rng = np.random.default_rng(seed)
    steps = []
    for k in range(n):
        t = 1e-3 * k
        ref = traj(t)
        x = np.zeros(12)
        x[:3] = np.asarray(ref.p) + rng.normal(0, 0.02, 3)
        x[3:] = rng.normal(0, 0.05, 9)
        steps.append((x, ref, 1e-3))
    return steps


def _corrupt(kind: str, x: np.ndarray, ref: Any, dt: float) -> tuple[np.ndarray, Any, float, int]:
    x = x.copy()
    ref = ref.copy()
    if kind == "nan-state":
        x[7] = math.nan
        return x, ref, dt, F.NON_FINITE_STATE
    if kind == "inf-state":
        x[2] = -math.inf
        return x, ref, dt, F.NON_FINITE_STATE
    if kind == "nan-reference":
        ref.p = np.array([0.0, math.nan, 0.0])
        return x, ref, dt, F.NON_FINITE_REFERENCE
    if kind == "inf-reference":
        ref.psi_ddot = math.inf
        return x, ref, dt, F.NON_FINITE_REFERENCE
    if kind == "both":
        x[0] = math.nan
        ref.psi = math.nan
        return x, ref, math.nan, F.NON_FINITE_STATE | F.NON_FINITE_REFERENCE | F.BAD_DT
    bad_dt = {"zero-dt": 0.0, "negative-dt": -1e-3, "nan-dt": math.nan, "inf-dt": math.inf, "long-dt": 0.5}[kind]
    return x, ref, bad_dt, F.BAD_DT


FAULTS = ["nan-state", "inf-state", "nan-reference", "inf-reference", "both", "zero-dt", "negative-dt", "nan-dt",
          "inf-dt", "long-dt"]


@pytest.mark.parametrize("kind", FAULTS)
def test_fault_gives_the_safe_output_and_the_next_step_matches_a_twin(kind: str) -> None:
    cp = _limited_params()
    a, b = q.CascadeController(cp), q.CascadeController(cp)
    steps = _inputs(400)
    faulty_at = {150, 151, 152, 300}  # a burst and a single fault
    for k, (x, ref, dt) in enumerate(steps):
        if k in faulty_at:
            m_before = a.m_hat
            xb, rb, dtb, expected = _corrupt(kind, x, ref, dt)
            out = a.step(xb, rb, dtb)
            assert out.fault
            assert out.flags & expected == expected
            u = np.asarray(out.u)
            assert np.all(np.isfinite(u))
            assert u[0] == pytest.approx(min(max(m_before * cp.model.gravity, 1.6), 39.2), rel=1e-15)
            np.testing.assert_array_equal(u[1:], 0.0)
            assert a.m_hat == m_before  # the faulty step moved no estimate
            continue  # the twin never sees it
        oa, ob = a.step(x, ref, dt), b.step(x, ref, dt)
        assert not oa.fault
        np.testing.assert_array_equal(np.asarray(oa.u), np.asarray(ob.u))
        assert oa.flags == ob.flags
        np.testing.assert_array_equal(np.asarray(oa.attitude.b_hat), np.asarray(ob.attitude.b_hat))
        np.testing.assert_array_equal(np.asarray(oa.attitude.sigma), np.asarray(ob.attitude.sigma))
        assert a.m_hat == b.m_hat


@pytest.mark.parametrize("law", ["arsmc", "smc", "bsmc"])
def test_fault_path_for_every_attitude_law(law: str) -> None:
    cp = _limited_params()
    cp.attitude_law = getattr(q.AttitudeLaw, law)
    a, b = q.CascadeController(cp), q.CascadeController(cp)
    for k, (x, ref, dt) in enumerate(_inputs(120, seed=11)):
        if k == 60:
            out = a.step(np.full(12, math.nan), ref, dt)
            assert out.fault and out.flags & F.NON_FINITE_STATE and np.all(np.isfinite(np.asarray(out.u)))
            continue
        np.testing.assert_array_equal(np.asarray(a.step(x, ref, dt).u), np.asarray(b.step(x, ref, dt).u))
