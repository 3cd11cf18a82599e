"""The scaling law: a preset's gains moved from one vehicle to another in the vehicles' own time scales.

Every gain of the cascade has a dimension in time, mass and angle (docs/vehicles.md, "Gains for
a vehicle"). Each law already multiplies by the vehicle's model, the ARSMC by J (eqs. 18, 19)
and the ASMC by m_hat (eqs. 40, 48), so no gain scales with the inertia itself; what changes is
how fast the vehicle can move. Per attitude axis i the law takes the time scale ratio

    k_i = max( sqrt(a_from,i / a_to,i),  tau_to / tau_from ),     a_i = torque_max_i / J_i

(control authority a in rad/s^2: the time to turn through a fixed angle goes as a^(-1/2); the
motor lag tau bounds the loop from below) and for the position loop, which rides on the tilt,

    k_p = max( k_phi, k_theta, sqrt((TW_from - 1) / (TW_to - 1)) ),     TW = u1_max / (m g).

With T the time unit, m the mass ratio mu = m_to / m_from and angles dimensionless, eqs. (9)-(21)
and (35)-(48) are unchanged when::

    ARSMC (axis i, k = k_i): lam x k^alpha, omega / k, k1 / k, k2 / k, eta0 / k^3, eta1 / k^3,
                             eta2 / k, leak_b / k; alpha, beta, nu, s_layer unchanged;
                             e_dot_floor / k_rp, sigma_max x k_rp, rate_filter_tau x k_rp
                             (k_rp = max(k_phi, k_theta))
    TD:                      eps x k_rp
    ASMC (k = k_p):          c1 / k, r / k, leak_m / k, leak_delta / k;
                             beta1 x mu / k^2 (Delta_hat is a force: m / T^2);
                             beta2 x mu / k^2 x (g_from / g_to)^2 (m_hat' = -beta2 s_z Ubar_z with
                             Ubar_z ~ g: the loop's gain is beta2 g^2 / m, a 1/T^2);
                             m_hat0, m_hat_min, m_hat_max, delta_hat0, delta_hat_max x mu
    limits:                  the target vehicle's (given, or the preset's moved by
                             :func:`target_limits`: by the ratio of the two vehicles' rotor
                             capabilities when either describes its rotors, else by
                             ``scenario.vehicle.scale_limits``' rule: weight, arm); tilt kept;
                             uz_min x the weight ratio (the 2 kg quad's defaults, m_hat bounds
                             0.1-100 kg and U_z >= 0.1 N, written out scaled when the preset
                             leaves them out).

**Authority from the rotors.** A vehicle that describes its rotors (``frame``, ``[[vehicle.rotors]]``,
``[[vehicle.px4_rotors]]``, ``[vehicle.rotor]``) has its torque limits from its layout: each axis's
authority at hover (``quavctl.ControlAllocator.authority(m g)``, from the effectiveness matrix B:
the largest torque that axis alone can add with every rotor within its thrust range) and its
largest collective thrust (``max_thrust()``), :func:`rotor_capability`. The preset's limits
move by the ratio of the two vehicles' capabilities, axis by axis (a rectangle's roll and pitch
differ by its side ratio, a hexa counts its 6 rotors), and the authority a_i of the law is that
torque over J_i. A vehicle without rotor description is the paper's X of ``arm_length`` with
rotors of thrust-to-weight 2, whose capability ratio is exactly ``scale_limits``' rule (weight
times arm for roll and pitch, weight for yaw and thrust); between two such vehicles that rule is
used as before.

For a vehicle that is the source one with time stretched by k (J k^2, g / k^2, tau k, the same
torques) every k_i = k_p = k and the scaled preset flies the time-stretched case exactly as the
source flies the original (tests/python/test_design.py). Mapping a vehicle onto itself is the
identity, bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from quav_harness.scenario.schema import VehicleSection
from quav_harness.scenario.vehicle import model_inertia
from quav_harness.scenario.vehicle_limits import plain_copy, rotor_capability, target_limits, uses_rotors

#: The rotor lag the shipped presets were tuned with (docs/rigid-body.md: 20 ms nominal).
PRESET_MOTOR_TAU_S = 0.02
#: The defaults sized for the paper's 2 kg quad (19.6 N): the simulator's m_hat projection and
#: the scenario schema's U_z floor. A preset that leaves them out is taken to mean these at 2 kg.
PAPER_MASS_KG = 2.0
PAPER_WEIGHT_N = 2.0 * 9.8
M_HAT_MIN_KG = 0.1
M_HAT_MAX_KG = 100.0
UZ_MIN_N = 0.1
AXES = ("phi", "theta", "psi")


@dataclass(frozen=True)
class TimeScales:
    """The time scale ratios of a mapping (target over source) and the mass ratio."""

    k_axis: tuple[float, float, float]   # phi, theta, psi
    k_pos: float
    mass_ratio: float
    gravity_ratio: float                 # g_from / g_to
    authority_from: tuple[float, float, float]
    authority_to: tuple[float, float, float]
    tw_from: float
    tw_to: float

    @property
    def k_rp(self) -> float:
        return max(self.k_axis[0], self.k_axis[1])


def _limits(actuator: Mapping[str, Any]) -> tuple[float, tuple[float, float, float]]:
    if "u1_max" not in actuator or "torque_max" not in actuator:
        raise ValueError("scale_preset: the actuator limits need u1_max and torque_max "
                         "(the preset's [controller.actuator], or to_actuator)")
    tm = [float(x) for x in actuator["torque_max"]]
    return float(actuator["u1_max"]), (tm[0], tm[1], tm[2])


def time_scales(from_vehicle: VehicleSection, to_vehicle: VehicleSection, from_actuator: Mapping[str, Any],
                to_actuator: Mapping[str, Any], from_motor_tau: float = PRESET_MOTOR_TAU_S,
                to_motor_tau: float = PRESET_MOTOR_TAU_S) -> TimeScales:
    """The ratios of the module's law for the two vehicles and their actuator limits.

    Without rotor descriptions the authority is each actuator's torque limit over J. When either
    vehicle describes its rotors, the target's torque limit and thrust are also bounded by the
    source's moved by the ratio of their :func:`rotor_capability` (the layouts' effectiveness
    matrices): the rotors' authority, unless ``to_actuator`` clamps tighter.
    """
    if not (from_motor_tau > 0 and to_motor_tau > 0):
        raise ValueError(f"scale_preset: motor time constants must be > 0 (got {from_motor_tau}, {to_motor_tau})")
    u_f, t_f = _limits(from_actuator)
    u_t, t_t = _limits(to_actuator)
    if uses_rotors(from_vehicle, to_vehicle):
        cf, ct = rotor_capability(from_vehicle), rotor_capability(to_vehicle)
        u_t = min(u_t, u_f * ct.max_thrust / cf.max_thrust)
        m = [min(t, tf * b / a) for t, tf, a, b in zip(t_t, t_f, cf.authority, ct.authority)]
        t_t = (m[0], m[1], m[2])
    j_f, j_t = model_inertia(from_vehicle), model_inertia(to_vehicle)
    a_f = tuple(t / j for t, j in zip(t_f, j_f))
    a_t = tuple(t / j for t, j in zip(t_t, j_t))
    lag = to_motor_tau / from_motor_tau
    k_axis = tuple(max(math.sqrt(af / at), lag) for af, at in zip(a_f, a_t))
    w_f = from_vehicle.mass * from_vehicle.gravity
    w_t = to_vehicle.mass * to_vehicle.gravity
    tw_f, tw_t = u_f / w_f, u_t / w_t
    if tw_t <= 1.0 or tw_f <= 1.0:
        raise ValueError(f"scale_preset: thrust-to-weight must exceed 1 (source {tw_f:.3g}, target {tw_t:.3g})")
    k_z = math.sqrt((tw_f - 1.0) / (tw_t - 1.0))
    k_pos = max(k_axis[0], k_axis[1], k_z)
    return TimeScales(k_axis=(k_axis[0], k_axis[1], k_axis[2]), k_pos=k_pos,
                      mass_ratio=to_vehicle.mass / from_vehicle.mass,
                      gravity_ratio=from_vehicle.gravity / to_vehicle.gravity,
                      authority_from=(a_f[0], a_f[1], a_f[2]), authority_to=(a_t[0], a_t[1], a_t[2]),
                      tw_from=tw_f, tw_to=tw_t)


def _mul(table: dict[str, Any], key: str, f: float) -> None:
    if key in table and f != 1.0:
        v = table[key]
        table[key] = [float(x) * f for x in v] if isinstance(v, list) else float(v) * f


def scale_preset(preset: Mapping[str, Any], from_vehicle: VehicleSection, to_vehicle: VehicleSection, *,
                 from_motor_tau: float = PRESET_MOTOR_TAU_S, to_motor_tau: float = PRESET_MOTOR_TAU_S,
                 to_actuator: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """``preset`` (an overlay holding ``[controller]`` gain tables, stated for ``from_vehicle``) for ``to_vehicle``.

    ``to_actuator``: the target's ``[controller.actuator]`` limits; by default the preset's moved
    by :func:`target_limits`. The mixer, if the preset has one, moves by :func:`target_limits`.
    Keys the preset does not set stay unset (the schema's defaults are Table 2's, a 2 kg value
    for the mass ones: give them in the preset to have them scaled).
    """
    out: dict[str, Any] = plain_copy(preset)
    ctl = out.setdefault("controller", {})
    if not isinstance(ctl.get("actuator"), Mapping):
        raise ValueError("scale_preset: the preset needs [controller.actuator] limits (the vehicle's authority)")
    moved = target_limits(out, from_vehicle, to_vehicle)
    new_act = dict(to_actuator) if to_actuator is not None else moved["actuator"]
    ts = time_scales(from_vehicle, to_vehicle, ctl["actuator"], new_act, from_motor_tau, to_motor_tau)
    ctl["actuator"] = {**ctl["actuator"], **plain_copy(new_act)}
    if "mixer" in moved:
        ctl["mixer"] = moved["mixer"]
    # the bounds sized for the 2 kg quad that a preset may leave at their defaults (a 30 g vehicle
    # is below the 0.1 kg m_hat floor and has a third of its weight in the 0.1 N U_z floor)
    w_ratio = (to_vehicle.mass * to_vehicle.gravity) / (from_vehicle.mass * from_vehicle.gravity)
    if ts.mass_ratio != 1.0:
        asmc = ctl.setdefault("asmc", {})
        for key, default in (("m_hat_min", M_HAT_MIN_KG), ("m_hat_max", M_HAT_MAX_KG)):
            asmc.setdefault(key, default * from_vehicle.mass / PAPER_MASS_KG)
    if w_ratio != 1.0:
        ctl.setdefault("uz_min", UZ_MIN_N * from_vehicle.mass * from_vehicle.gravity / PAPER_WEIGHT_N)
    out = apply_scales(out, ts)
    _mul(out["controller"], "uz_min", w_ratio)
    return out


def apply_scales(preset: Mapping[str, Any], ts: TimeScales) -> dict[str, Any]:
    """The gains of ``preset`` moved by the ratios ``ts`` (the module's table); limits untouched."""
    out: dict[str, Any] = plain_copy(preset)
    ctl = out.setdefault("controller", {})

    ar = ctl.get("arsmc")
    if isinstance(ar, dict):
        for i, name in enumerate(AXES):
            ax = ar.get(name)
            if not isinstance(ax, dict):
                continue
            k = ts.k_axis[i]
            alpha = float(ax.get("alpha", 1.4))
            _mul(ax, "lam", k ** alpha)
            for key in ("omega", "k1", "k2", "eta2"):
                _mul(ax, key, 1.0 / k)
            for key in ("eta0", "eta1"):
                _mul(ax, key, k ** -3)
        _mul(ar, "e_dot_floor", 1.0 / ts.k_rp)
        _mul(ar, "sigma_max", ts.k_rp)
        _mul(ar, "rate_filter_tau", ts.k_rp)
        _mul(ar, "leak_b", 1.0 / ts.k_rp)
    td = ctl.get("td")
    if isinstance(td, dict):
        _mul(td, "eps", ts.k_rp)
    asmc = ctl.get("asmc")
    if isinstance(asmc, dict):
        k, mu = ts.k_pos, ts.mass_ratio
        for key in ("c1", "r", "leak_m", "leak_delta"):
            _mul(asmc, key, 1.0 / k)
        _mul(asmc, "beta1", mu / k ** 2)
        _mul(asmc, "beta2", mu / k ** 2 * ts.gravity_ratio ** 2)
        for key in ("m_hat0", "m_hat_min", "m_hat_max", "delta_hat0", "delta_hat_max"):
            _mul(asmc, key, mu)
    return out


def stretch(preset: Mapping[str, Any], k_att: float, k_pos: float) -> dict[str, Any]:
    """``preset`` on the same vehicle with its attitude loop k_att and its position loop k_pos times slower."""
    one = (1.0, 1.0, 1.0)
    return apply_scales(preset, TimeScales(k_axis=(k_att, k_att, k_att), k_pos=k_pos, mass_ratio=1.0,
                                           gravity_ratio=1.0, authority_from=one, authority_to=one,
                                           tw_from=2.0, tw_to=2.0))
