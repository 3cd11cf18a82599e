"""Tests of the frames / autopilot-interface bindings and the cascade's autopilot inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest

import quavctl as q

NAN = float("nan")


def test_px4_state_to_controller_state_and_antipodal_quaternion() -> None:
    """GIVEN PX4's NED state, level with the nose North WHEN converted THEN ENU, psi = +90 deg; -q gives the same."""
    q_ned = np.array([1.0, 0.0, 0.0, 0.0])  # FRD -> NED, [w, x, y, z]: nose North
    x, flags = q.state_from_ned(np.array([1.0, 2.0, -3.0]), np.array([0.5, 0.0, -1.0]), q_ned, np.zeros(3))
    assert flags == 0
    np.testing.assert_allclose(x[:6], [2.0, 1.0, 3.0, 0.0, 0.5, 1.0], atol=1e-12)
    assert x[8] == pytest.approx(math.pi / 2)
    x2, _ = q.state_from_ned(np.array([1.0, 2.0, -3.0]), np.array([0.5, 0.0, -1.0]), -q_ned, np.zeros(3))
    np.testing.assert_allclose(x2, x, atol=1e-12)


def test_quaternion_helpers_round_trip() -> None:
    """GIVEN ZYX angles WHEN through the bound quaternion helpers THEN back to the same angles."""
    eta = np.array([0.3, -0.2, 2.5])
    qq = q.quaternion_from_euler(eta)
    back, flags = q.euler_from_quaternion(qq)
    assert flags == 0
    np.testing.assert_allclose(back, eta, atol=1e-12)
    np.testing.assert_allclose(q.attitude_enu_to_ned(q.attitude_ned_to_enu(qq)), qq, atol=1e-12)
    assert q.yaw_ned_to_enu(0.0) == pytest.approx(math.pi / 2)


def test_sensor_point_gives_the_com_state() -> None:
    """GIVEN an estimate at a sensor 3 cm below the CoM, rolling at 2 rad/s WHEN converted THEN v_cm = v_s - R (w x r)."""
    r = np.array([0.0, 0.0, -0.03])
    w_frd = np.array([2.0, 0.0, 0.0])  # roll right
    x_s, _ = q.state_from_ned(np.zeros(3), np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]), w_frd)
    x_cm, flags = q.state_from_ned_at_sensor(np.zeros(3), np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]), w_frd, r)
    assert flags == 0
    w_flu = q.frd_to_flu(w_frd)
    # level, nose North: R_enu_flu maps body x to North (ENU y), body y to West (-x)
    v_s_body = np.cross(w_flu, r)
    assert x_cm[2] == pytest.approx(0.03)  # the CoM is 3 cm above the sensor
    assert np.linalg.norm(x_cm[3:6] + np.array([-v_s_body[1], v_s_body[0], v_s_body[2]])) < 1e-12
    assert np.linalg.norm(x_cm[3:6] - x_s[3:6]) == pytest.approx(0.06)


def test_nan_setpoint_fields_are_not_controlled() -> None:
    """GIVEN a trajectory setpoint with NaN yaw and NaN z position WHEN converted THEN held, and the cascade flies it."""
    x = np.zeros(12)
    x[2] = 1.0
    x[8] = 0.3
    ref, not_controlled = q.reference_from_setpoint(np.array([0.0, 0.0, NAN]), np.zeros(3), np.zeros(3), NAN, 0.0, x)
    assert not_controlled == (1 << 2) | 512
    assert ref.p[2] == pytest.approx(1.0)
    assert ref.psi == 0.3
    out = q.CascadeController().step(x, ref, 0.01)
    assert not out.fault


def test_normalized_setpoint_falls_back_per_part_and_validates() -> None:
    """GIVEN a NaN moment WHEN normalised THEN zero torque and the thrust kept; invalid limits raise."""
    thrust, torque, flags = q.normalized_setpoint(np.array([0.0, 0.0, -19.6]), np.array([NAN, 0.0, 0.0]), 39.2,
                                                  np.array([1.0, 1.0, 0.3]))
    assert thrust[2] == pytest.approx(-0.5)
    assert not torque.any()
    assert flags == q.flag.NON_FINITE_OUTPUT
    _, _, flags = q.normalized_setpoint(np.array([0.0, 0.0, -19.6]), np.zeros(3), 39.2, np.array([1.0, 1.0, 0.3]), 0.0)
    assert flags == q.flag.INVALID_LIMITS
    with pytest.raises(q.ParamError, match="torque_max"):
        q.normalized_setpoint(np.zeros(3), np.zeros(3), 39.2, np.array([1.0, 0.0, 0.3]))
    fx, mom = q.body_wrench_frd(np.array([19.6, 0.0, 0.0, 0.0]), np.zeros(3), np.zeros(3), np.array([0.02, 0.02, 0.04]))
    np.testing.assert_allclose(fx, [0.0, 0.0, -19.6])
    assert not mom.any()


def test_cascade_landed_freeze_and_saturation_input() -> None:
    """GIVEN a landed, disarmed vehicle below a take-off setpoint WHEN frozen THEN m_hat is held; seeding sets it."""
    c = q.CascadeController()
    ref = q.Reference(p=np.array([0.0, 0.0, 1.0]))
    x = np.zeros(12)
    for _ in range(1000):
        c.step(x, ref, 0.01, frozen=True)
    assert c.m_hat == 2.0
    for _ in range(100):
        c.step(x, ref, 0.01, saturation=q.flag.SAT_U1)
    assert c.m_hat == 2.0  # windup_scale 0: the thrust saturation freezes the estimates
    assert c.seed_hover_thrust(13.72) == 0
    assert c.m_hat == pytest.approx(1.4)
    c.rearm()
    assert c.m_hat == pytest.approx(1.4)
    out = c.step(x, ref, 0.01, state_flags=q.flag.EULER_SINGULAR)
    assert out.flags & q.flag.EULER_SINGULAR


def test_the_two_tasks_at_one_rate_are_the_cascade() -> None:
    """GIVEN the bound PositionTask and AttitudeTask and a CascadeController of the same parameters
    WHEN both fly the same states and references THEN U1..U4 agree step by step (the cascade is
    the two tasks at one rate); the command reaches the attitude task as an AttitudeCommand."""
    p = q.CascadeParams()
    c, pos, att = q.CascadeController(p), q.PositionTask(p), q.AttitudeTask(p)
    x = np.zeros(12)
    for k in range(200):
        t = k * 1e-3
        ref = q.Reference()
        ref.p = np.array([0.5 * math.sin(t), 0.3 * t, 1.0 + 0.1 * t])
        ref.psi = 0.2 * t
        x[0:3] = [0.01 * math.cos(3 * t), 0.0, 0.9]
        x[6:9] = [0.02 * math.sin(5 * t), -0.01, 0.0]
        u_c = np.asarray(c.step(x, ref, 1e-3).u)
        po = pos.step(x, ref, 1e-3)
        assert isinstance(po.command, q.AttitudeCommand)
        u_t = np.asarray(att.step(x, po.command, 1e-3).u)
        np.testing.assert_allclose(u_t, u_c, rtol=0, atol=1e-9 * (1 + np.abs(u_c).max()))
    assert math.isfinite(att.yaw_input)
