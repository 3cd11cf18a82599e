"""The vehicle description of a scenario: its inertia tensor, its sensor point, its mass scale.

``[vehicle]`` describes one quadrotor (docs/vehicles.md). This module turns the description
into what the plant and the controller take:

- the inertia tensor in the body frame (FLU, about the CoM) from the diagonal, the products of
  inertia, or the principal moments with the ZYX angles of their axes
  (``J_body = R diag(J_1, J_2, J_3) R^T``); it must be symmetric, positive definite and
  physical (each principal moment at most the sum of the other two);
- the diagonal the controller's model of eq. (4) assumes (the paper's model has no products of
  inertia): the tensor's diagonal in the body frame;
- the mass scale of the vehicle against the paper's 2 kg quad, which the studies use to draw
  masses relative to the vehicle, and the realistic actuator limits scaled to it.

Pure numpy; imports nothing of the harness but the schema's section type.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from quav_harness.common.errors import InputError

if TYPE_CHECKING:
    from quav_harness.scenario.schema import VehicleSection

__all__ = ["PAPER_MASS_KG", "FRAME_ROTORS", "inertia_tensor", "model_inertia", "mass_scale", "scale_limits",
           "has_rotor_description", "rotor_count", "default_f_max", "rotor_layout", "VehicleError"]

FloatArray = npt.NDArray[np.float64]

#: The mass of the paper's vehicle (Table 1) [kg]: the studies' ranges are stated for it.
PAPER_MASS_KG = 2.0


class VehicleError(InputError):
    """A vehicle description that no rigid body has; ``field`` is the dotted key that is wrong."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(message)  # the message names the field in its own words
        self.field = field


def _rotation_zyx(angles: tuple[float, float, float]) -> FloatArray:
    phi, theta, psi = angles
    cx, sx, cy, sy, cz, sz = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    out: FloatArray = rz @ ry @ rx
    return out


def inertia_tensor(v: VehicleSection, path: str = "vehicle") -> FloatArray:
    """The body-frame inertia tensor [kg m^2] of ``v``; :class:`VehicleError` if no rigid body has it.

    ``inertia`` is the diagonal; with ``inertia_products`` (J_xy, J_xz, J_yz: the tensor's own
    off-diagonal entries, i.e. minus the integrals of x y dm, ...) the full tensor; with
    ``principal_axes`` it holds the principal moments and the angles rotate their axes into the body.
    """
    diag = np.asarray(v.inertia, dtype=float)
    if v.inertia_products is not None and v.principal_axes is not None:
        raise VehicleError(f"{path}.principal_axes", f"{path}.principal_axes and {path}.inertia_products are "
                                                     "exclusive: give the principal moments with their axes, or "
                                                     "the body-frame tensor")
    if not np.all(np.isfinite(diag) & (diag > 0)):
        i = int(np.argmin(np.isfinite(diag) & (diag > 0)))
        raise VehicleError(f"{path}.inertia[{i}]", f"{path}.inertia[{i}] = {diag[i]:g} is outside the allowed "
                                                   "range (0, inf)")
    if v.principal_axes is not None:
        ang = tuple(float(a) for a in v.principal_axes)
        if not all(math.isfinite(a) for a in ang):
            raise VehicleError(f"{path}.principal_axes", f"{path}.principal_axes = {list(ang)} must be finite")
        r = _rotation_zyx((ang[0], ang[1], ang[2]))
        tensor = r @ np.diag(diag) @ r.T
        tensor = (tensor + tensor.T) / 2
    else:
        tensor = np.diag(diag)
        if v.inertia_products is not None:
            jxy, jxz, jyz = (float(x) for x in v.inertia_products)
            if not all(math.isfinite(x) for x in (jxy, jxz, jyz)):
                raise VehicleError(f"{path}.inertia_products",
                                   f"{path}.inertia_products = {[jxy, jxz, jyz]} must be finite")
            tensor[0, 1] = tensor[1, 0] = jxy
            tensor[0, 2] = tensor[2, 0] = jxz
            tensor[1, 2] = tensor[2, 1] = jyz
    moments = np.linalg.eigvalsh(tensor)
    key = f"{path}.inertia_products" if v.inertia_products is not None else f"{path}.inertia"
    if moments[0] <= 0:
        raise VehicleError(key, f"{key}: the inertia tensor is not positive definite (principal moments "
                                f"{', '.join(f'{m:.4g}' for m in moments)} kg m^2)")
    # triangle inequality of the principal moments, with a relative slack for rounding
    if moments[2] > (moments[0] + moments[1]) * (1 + 1e-9):
        raise VehicleError(key, f"{key}: no rigid body has these principal moments ({moments[2]:.4g} > "
                                f"{moments[0]:.4g} + {moments[1]:.4g} kg m^2)")
    out: FloatArray = np.asarray(tensor, dtype=float)
    return out


def model_inertia(v: VehicleSection, path: str = "vehicle") -> tuple[float, float, float]:
    """The J_x, J_y, J_z of eq. (4) the controller assumes: the diagonal of the body-frame tensor."""
    t = inertia_tensor(v, path)
    return float(t[0, 0]), float(t[1, 1]), float(t[2, 2])


def mass_scale(v: VehicleSection) -> float:
    """The vehicle's mass over the paper's (2 kg): the studies scale their mass ranges by it."""
    return float(v.mass) / PAPER_MASS_KG


#: The paper vehicle's weight [N] and arm [m]: the realistic limits are stated for them.
_PAPER_WEIGHT_N = 2.0 * 9.8
_PAPER_ARM_M = 0.25


def scale_limits(overlay: Mapping[str, Any], v: VehicleSection) -> dict[str, Any]:
    """A preset's actuator and mixer limits, stated for the paper's 2 kg X, for vehicle ``v``.

    Forces (``u1_min``, ``u1_max``, the mixer's ``f_min``, ``f_max``) scale with the weight
    ratio ``m g / (2 kg 9.8 m/s^2)`` (the same thrust-to-weight); roll and pitch torques with
    the weight ratio times the arm ratio ``d / 0.25 m`` (the same differential thrust at the
    rotors); the yaw torque with the weight ratio (the same drag-to-thrust ratio k_m / k_f).
    Tilt and the rest are kept. For the paper's vehicle every factor is exactly 1.
    """
    w = float(v.mass) * float(v.gravity) / _PAPER_WEIGHT_N
    arm = float(v.arm_length) / _PAPER_ARM_M
    out: dict[str, Any] = {k: (dict(t) if isinstance(t, Mapping) else t) for k, t in overlay.items()}
    ctl = out.get("controller")
    if not isinstance(ctl, Mapping):
        return out
    ctl = {k: (dict(t) if isinstance(t, Mapping) else t) for k, t in ctl.items()}
    act = ctl.get("actuator")
    if isinstance(act, dict):
        for key in ("u1_min", "u1_max"):
            if key in act:
                act[key] = float(act[key]) * w
        if "torque_max" in act:
            tm = [float(x) for x in act["torque_max"]]
            act["torque_max"] = [tm[0] * w * arm, tm[1] * w * arm, tm[2] * w]
    mix = ctl.get("mixer")
    if isinstance(mix, dict):
        for key in ("f_min", "f_max"):
            if key in mix:
                mix[key] = float(mix[key]) * w
    out["controller"] = ctl
    return out


#: Rotors of each named frame (the layouts of include/quavctl/rotor_layout.hpp).
FRAME_ROTORS = {"paper_x": 4, "quad_x": 4, "quad_plus": 4, "quad_rectangle": 4, "quad_h": 4, "hexa_x": 6, "octo_x": 8}


def has_rotor_description(v: VehicleSection) -> bool:
    """True when ``v`` describes its rotors (a frame other than the default X, a rotor list, PX4's
    parameters, or any ``[vehicle.rotor]`` constant); False: the paper's X of ``arm_length``."""
    from quav_harness.scenario.schema import RotorConstantsSection

    return (v.rotors is not None or v.px4_rotors is not None or v.frame != "paper_x"
            or v.rotor != RotorConstantsSection())


def rotor_count(v: VehicleSection) -> int:
    """The number of rotors ``v`` describes (its list, or its named frame's)."""
    if v.rotors is not None:
        return len(v.rotors)
    if v.px4_rotors is not None:
        return len(v.px4_rotors)
    return FRAME_ROTORS[v.frame]


def default_f_max(v: VehicleSection) -> float:
    """A rotor's highest thrust when the description does not give it: thrust-to-weight 2."""
    return 2.0 * float(v.mass) * float(v.gravity) / rotor_count(v)


def rotor_layout(q: Any, v: VehicleSection, motor_tau: float | None = None) -> Any:
    """The ``quavctl.RotorLayout`` of ``v``'s rotor description (:func:`has_rotor_description`).

    ``motor_tau`` (``[plant] motor_tau``), if given, is every rotor's lag.
    """
    rc = v.rotor
    f_max = rc.f_max if rc.f_max is not None else default_f_max(v)
    tau = motor_tau if motor_tau is not None else (rc.motor_tau if rc.motor_tau is not None else 0.02)
    like = q.Rotor(k_f=rc.k_f, k_m=rc.k_m, f_min=rc.f_min, f_max=f_max, motor_tau=tau)
    if v.rotors is not None:
        rotors = []
        for r in v.rotors:
            assert r.position is not None and r.spin is not None  # checked when the file was parsed
            rotors.append(q.Rotor(
                position=np.asarray(r.position, dtype=float), axis=np.asarray(r.axis, dtype=float),
                spin=1 if r.spin == "ccw" else -1,
                k_f=rc.k_f if r.k_f is None else r.k_f, k_m=rc.k_m if r.k_m is None else r.k_m,
                f_min=rc.f_min if r.f_min is None else r.f_min, f_max=f_max if r.f_max is None else r.f_max,
                motor_tau=tau if (motor_tau is not None or r.motor_tau is None) else r.motor_tau))
        layout = q.RotorLayout()
        layout.rotors = rotors
        return layout
    if v.px4_rotors is not None:
        px4 = [q.Px4Rotor(px=r.px, py=r.py, pz=r.pz, ax=r.ax, ay=r.ay, az=r.az,
                          ct=f_max if r.ct is None else r.ct, km=r.km) for r in v.px4_rotors]
        layout = q.RotorLayout.from_px4(px4, k_f=rc.k_f, motor_tau=tau)
        layout.rotors = [dataclass_copy(q, rot, f_min=rc.f_min) for rot in layout.rotors]
        return layout
    make = getattr(q.RotorLayout, v.frame)
    if v.frame in ("quad_rectangle", "quad_h"):
        assert v.frame_size is not None  # checked when the file was parsed
        return make(float(v.frame_size[0]), float(v.frame_size[1]), like)
    return make(float(v.arm_length), like)


def dataclass_copy(q: Any, rotor: Any, **changes: Any) -> Any:
    """A copy of a bound ``quavctl.Rotor`` with ``changes`` set."""
    out = rotor.copy()
    for k, val in changes.items():
        setattr(out, k, val)
    return out
