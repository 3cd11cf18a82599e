"""The RotorPy adapter's frame conversion: quaternion + body rates -> ZYX angles + Euler rates.

Hand-made states built from rotation matrices written out here (not through the
adapter's own Euler code), checked for the signs of phi, theta, psi against eq. (4)'s
thrust direction, and the Euler rates against a finite difference of the attitude
propagated with the body rates.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from quav_harness.flight import rotorpy_plant as rp


def rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def hat(w: np.ndarray) -> np.ndarray:
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def quat_of(r: np.ndarray) -> np.ndarray:
    """RotorPy's [x, y, z, w] quaternion of a body-to-world rotation matrix."""
    return np.asarray(Rotation.from_matrix(r).as_quat())


def eq4_thrust_direction(phi: float, theta: float, psi: float) -> np.ndarray:
    """The direction cosines of U1 in eq. (4) (include/quavctl/plant.hpp)."""
    cph, sph, cth, sth, cps, sps = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                                    math.cos(psi), math.sin(psi))
    return np.array([cph * sth * cps + sph * sps, cph * sth * sps - sph * cps, cph * cth])


Z3 = np.zeros(3)


@pytest.mark.parametrize("axis, angle, expect", [
    ("x", 0.3, (0.3, 0.0, 0.0)),     # roll right-handed about body x: left side up, thrust towards -y
    ("x", -0.2, (-0.2, 0.0, 0.0)),
    ("y", 0.25, (0.0, 0.25, 0.0)),   # pitch nose down about body y (y left): thrust towards +x
    ("y", -0.4, (0.0, -0.4, 0.0)),
    ("z", 1.0, (0.0, 0.0, 1.0)),     # yaw left (counter-clockwise seen from above)
    ("z", -2.5, (0.0, 0.0, -2.5)),
])
def test_single_axis_tilts_give_the_angle_with_its_sign(axis, angle, expect):
    r = {"x": rx, "y": ry, "z": rz}[axis](angle)
    s = rp.euler_state(Z3, Z3, quat_of(r), Z3)
    np.testing.assert_allclose(s[6:9], expect, atol=1e-12)
    np.testing.assert_allclose(s[9:12], 0.0, atol=1e-15)
    # the thrust (body +z) points where eq. (4) says for these angles
    np.testing.assert_allclose(r @ np.array([0, 0, 1.0]), eq4_thrust_direction(*s[6:9]), atol=1e-12)


def test_roll_right_handed_sends_the_thrust_to_minus_y_and_pitch_to_plus_x():
    r = rx(0.3)
    assert (r @ [0, 0, 1.0])[1] < 0 and rp.euler_state(Z3, Z3, quat_of(r), Z3)[6] > 0
    r = ry(0.3)
    assert (r @ [0, 0, 1.0])[0] > 0 and rp.euler_state(Z3, Z3, quat_of(r), Z3)[7] > 0


def test_combined_tilt_is_zyx_and_position_velocity_pass_through():
    phi, theta, psi = 0.35, -0.25, 2.2
    r = rz(psi) @ ry(theta) @ rx(phi)
    x, v = np.array([1.0, -2.0, 3.0]), np.array([0.1, 0.2, -0.3])
    s = rp.euler_state(x, v, quat_of(r), Z3)
    np.testing.assert_allclose(s[0:3], x)
    np.testing.assert_allclose(s[3:6], v)
    np.testing.assert_allclose(s[6:9], [phi, theta, psi], atol=1e-12)
    np.testing.assert_allclose(r @ [0, 0, 1.0], eq4_thrust_direction(phi, theta, psi), atol=1e-12)
    np.testing.assert_allclose(rp.quaternion([phi, theta, psi]) * np.sign(quat_of(r)[3]),
                               quat_of(r) * np.sign(quat_of(r)[3]), atol=1e-12)


@pytest.mark.parametrize("eta, w", [
    ((0.0, 0.0, 0.0), (0.5, 0.0, 0.0)),
    ((0.0, 0.0, 0.0), (0.0, -0.7, 0.0)),
    ((0.0, 0.0, 0.0), (0.0, 0.0, 1.2)),
    ((0.35, -0.25, 2.2), (0.4, -0.7, 1.1)),
    ((-0.5, 0.6, -1.0), (-1.3, 0.2, -0.4)),
])
def test_euler_rates_match_a_finite_difference_of_the_attitude(eta, w):
    phi, theta, psi = eta
    r0 = rz(psi) @ ry(theta) @ rx(phi)
    w = np.asarray(w, dtype=float)
    h = 1e-6
    # body rates: dR/dt = R hat(w); central difference of the angles
    s_plus = rp.euler_state(Z3, Z3, quat_of(r0 @ expm(hat(w) * h)), w, psi)
    s_minus = rp.euler_state(Z3, Z3, quat_of(r0 @ expm(-hat(w) * h)), w, psi)
    fd = (s_plus[6:9] - s_minus[6:9]) / (2 * h)
    s0 = rp.euler_state(Z3, Z3, quat_of(r0), w, psi)
    np.testing.assert_allclose(s0[9:12], fd, atol=1e-6)
    # level: Euler rates are the body rates, sign for sign
    if eta == (0.0, 0.0, 0.0):
        np.testing.assert_allclose(s0[9:12], w, atol=1e-15)
    # body_rates is the inverse
    np.testing.assert_allclose(rp.body_rates(s0[6:9], s0[9:12]), w, atol=1e-12)


def test_psi_is_unwrapped_across_pi():
    r = rz(3.3)  # scipy reports 3.3 - 2 pi
    assert rp.euler_state(Z3, Z3, quat_of(r), Z3)[8] == pytest.approx(3.3 - 2 * math.pi)
    assert rp.euler_state(Z3, Z3, quat_of(r), Z3, psi_prev=3.1)[8] == pytest.approx(3.3)
    assert rp.euler_state(Z3, Z3, quat_of(rz(-3.3)), Z3, psi_prev=-3.1)[8] == pytest.approx(-3.3)
    assert rp.euler_state(Z3, Z3, quat_of(rz(3.3)), Z3, psi_prev=3.3 + 4 * math.pi)[8] == pytest.approx(
        3.3 + 4 * math.pi)
