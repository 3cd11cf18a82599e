"""Scenario files: TOML -> typed dataclasses -> ``quavctl.SimConfig``.

A scenario describes one flight setup (vehicle, controller gains, trajectory,
mass profile, disturbance, initial state, step, duration) and the list of
attitude laws to fly it with. The file format is documented in
``docs/scenarios.md``; the shipped cases live in ``quav_harness/scenario/cases``.

Parsing is pure Python (no extension needed): every key is checked for its
name (unknown keys are rejected with the list of allowed ones), its type and,
for harness-owned settings, its range. Ranges of the simulator's own parameters
(gains, vehicle, step, ...) are checked by the C++ validation when the scenario
is turned into a ``quavctl.SimConfig``; its messages are re-labelled with the
scenario's dotted key path. Every problem raises :class:`ScenarioError` whose
message starts with that path, e.g.
``controller.arsmc.phi.alpha = 2.5 is outside the allowed range (1, 2)``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
import sys
import types
import typing
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Union

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "CONTROLLERS",
    "PRINTED_FORM_NAMES",
    "ScenarioError",
    "Scenario",
    "SimSection",
    "PlantSection",
    "PLANT_MODELS",
    "VehicleSection",
    "AsmcSection",
    "ArsmcAxisSection",
    "ArsmcSection",
    "SmcSection",
    "BsmcSection",
    "TdSection",
    "PrintedSection",
    "ControllerSection",
    "SeriesSection",
    "TrajectorySection",
    "MassSection",
    "DisturbanceSection",
    "InitialSection",
    "LimitsSection",
    "ActuatorSection",
    "MixerSection",
    "MeasurementSection",
    "parse_scenario",
    "load_scenario",
    "loads_scenario",
    "builtin_scenario_path",
    "builtin_scenario",
    "overlay_scenario",
    "load_partial",
    "apply_preset",
    "builtin_preset_path",
    "resolve_preset",
    "resolve_scenario",
    "shipped_names",
    "to_sim_config",
    "printed_forms_used",
    "scenario_to_dict",
    "schema_keys",
    "mass_at_start",
    "scenario_warnings",
    "vehicle_params",
]

#: Controllers a scenario may fly: the paper's (controllers 1, 2, 3, in its order) and the PX4-style
#: PID baseline ``pid`` (beyond the paper; include/quavctl/pid_baseline.hpp).
CONTROLLERS: tuple[str, ...] = ("asmc-smc", "asmc-bsmc", "asmc-arsmc", "pid")
_LAW_NAMES = {"asmc-arsmc": "arsmc", "asmc-smc": "smc", "asmc-bsmc": "bsmc"}

#: The printed-form switches (fields of quavctl.PrintedForms), in header order.
PRINTED_FORM_NAMES: tuple[str, ...] = (
    "td_eps_cubed",
    "ntsm_e_power",
    "sigma0_stray_omega",
    "eq18_drag_plus",
    "eq19_plus_sign",
    "eq19_no_inertia",
    "eq38_abs_s",
    "eq38_xy_swap",
    "asmc_k_for_r",
    "eq3_measured_theta",
)

VARIANTS: tuple[str, ...] = ("consistent", "as-printed")
MASS_PRESETS: tuple[str, ...] = ("case1", "case2", "case3", "case3_text", "constant")
DISTURBANCE_KINDS: tuple[str, ...] = ("sines", "bias_sines", "none", "random", "custom")
AXES6: tuple[str, ...] = ("x", "y", "z", "phi", "theta", "psi")
MAX_TERMS = 8  # SineSeries capacity in the simulator
MAX_MASS_POINTS = 32  # MassProfile capacity in the simulator


class ScenarioError(ValueError):
    """A scenario file is malformed or out of range.

    ``field`` is the dotted key path (e.g. ``controller.arsmc.phi.alpha``),
    ``str(err)`` one line that names the field and what is allowed.
    """

    def __init__(self, field_path: str, message: str) -> None:
        self.field = field_path
        text = f"{field_path}: {message}" if field_path and field_path not in message else message
        super().__init__(text)


# --------------------------------------------------------------------------------------
# Schema. Metadata per field: "unit", "doc", optionally "choices", "len", "range"
# (lo, hi, lo_inclusive, hi_inclusive) for harness-side checks. Ranges of simulator
# parameters are checked by the C++ validation (see to_sim_config).
# --------------------------------------------------------------------------------------

Vec3 = tuple[float, float, float]
Term = tuple[float, float, float]
Point = tuple[float, float]


def _f(default: Any = dataclasses.MISSING, *, unit: str = "", doc: str = "", **extra: Any) -> Any:
    md = {"unit": unit, "doc": doc, **extra}
    if isinstance(default, (list, dict)):
        value = default
        return field(default_factory=lambda: type(value)(value), metadata=md)
    if dataclasses.is_dataclass(default) and isinstance(default, type):
        return field(default_factory=default, metadata=md)
    if callable(default) and not isinstance(default, (int, float, str, bool, tuple)):
        return field(default_factory=default, metadata=md)
    return field(default=default, metadata=md)


@dataclass(frozen=True)
class SimSection:
    dt: float = _f(1e-4, unit="s", doc="plant (RK4) step; the controller runs every control_every steps")
    duration: float = _f(30.0, unit="s", doc="flight length")
    control_every: int = _f(1, unit="steps", doc="controller period in plant steps (zero-order hold between)")
    record_interval: float = _f(1e-3, unit="s", doc="recording grid; a whole multiple of dt")


#: Named rotor layouts (include/quavctl/rotor_layout.hpp, docs/allocation.md): PX4's numbering and
#: spins, and paper_x, the historical X of the mixer (PX4's Quad X with every spin reversed).
FRAMES: tuple[str, ...] = ("paper_x", "quad_x", "quad_plus", "quad_rectangle", "quad_h", "hexa_x", "octo_x")
SPINS: tuple[str, ...] = ("ccw", "cw")
MAX_ROTORS = 8


@dataclass(frozen=True)
class RotorConstantsSection:
    """The constants of every rotor of the vehicle; a ``[[vehicle.rotors]]`` entry may override them."""

    k_f: float = _f(1e-5, unit="N/(rad/s)^2", doc="thrust coefficient: f = k_f w^2")
    k_m: float = _f(1.6e-7, unit="N m/(rad/s)^2", doc="drag-torque coefficient (k_m / k_f is the torque arm)")
    f_min: float = _f(0.0, unit="N", doc="lowest thrust")
    f_max: float | None = _f(None, unit="N", doc="highest thrust (default: thrust-to-weight 2, 2 m g / N)")
    motor_tau: float | None = _f(None, unit="s", doc="rotor-speed time constant of the rigid body (default 0.02)")


@dataclass(frozen=True)
class RotorSection:
    """One rotor of ``[[vehicle.rotors]]``: where it is, where it pushes, which way it turns."""

    position: Vec3 | None = _f(None, unit="m", doc="from the CoM, body x forward, y left, z up (required)")
    spin: str | None = _f(None, doc="seen from above (required)", choices=SPINS)
    axis: Vec3 = _f((0.0, 0.0, 1.0), unit="", doc="unit thrust direction, body frame")
    k_f: float | None = _f(None, unit="N/(rad/s)^2", doc="default: [vehicle.rotor]")
    k_m: float | None = _f(None, unit="N m/(rad/s)^2", doc="default: [vehicle.rotor]")
    f_min: float | None = _f(None, unit="N", doc="default: [vehicle.rotor]")
    f_max: float | None = _f(None, unit="N", doc="default: [vehicle.rotor]")
    motor_tau: float | None = _f(None, unit="s", doc="default: [vehicle.rotor]")


@dataclass(frozen=True)
class Px4RotorSection:
    """One rotor as PX4's CA_ROTORn_* parameters give it (FRD: x forward, y right, z down), copied over."""

    px: float = _f(0.0, unit="m", doc="CA_ROTORn_PX, from the CoM")
    py: float = _f(0.0, unit="m", doc="CA_ROTORn_PY")
    pz: float = _f(0.0, unit="m", doc="CA_ROTORn_PZ")
    ax: float = _f(0.0, unit="", doc="CA_ROTORn_AX, thrust axis")
    ay: float = _f(0.0, unit="", doc="CA_ROTORn_AY")
    az: float = _f(-1.0, unit="", doc="CA_ROTORn_AZ (-1: up)")
    ct: float | None = _f(None, unit="N", doc="CA_ROTORn_CT: thrust at full command (default: [vehicle.rotor] f_max)")
    km: float = _f(0.05, unit="m", doc="CA_ROTORn_KM: moment coefficient, > 0 counter-clockwise")


@dataclass(frozen=True)
class VehicleSection:
    mass: float = _f(2.0, unit="kg", doc="nominal mass m (the true plant's mass comes from [mass])")
    inertia: Vec3 = _f((4e-3, 4e-3, 8e-3), unit="kg m^2", doc="J_x, J_y, J_z")
    arm_length: float = _f(0.25, unit="m", doc="arm length d")
    trans_drag: Vec3 = _f((5e-4, 5e-4, 6e-4), unit="N s/m", doc="translational drag k_x, k_y, k_z")
    rot_drag: Vec3 = _f((5e-4, 5e-4, 6e-4), unit="N m s/rad per m", doc="rotational drag k_phi, k_theta, k_psi")
    gravity: float = _f(9.8, unit="m/s^2", doc="g (the paper's 9.8; simulators and PX4 use 9.81)")
    rot_drag_sign: float = _f(-1.0, unit="", doc="-1 damping (physical), +1 as printed in eq. (4)")
    inertia_products: Vec3 | None = _f(None, unit="kg m^2",
                                       doc="J_xy, J_xz, J_yz: the off-diagonal entries of the body-frame tensor "
                                           "(docs/vehicles.md: from a CAD model); the controller's model uses the "
                                           "diagonal")
    principal_axes: Vec3 | None = _f(None, unit="rad",
                                     doc="ZYX angles of the principal axes in the body frame: inertia then holds "
                                         "the principal moments")
    sensor_offset: Vec3 = _f((0.0, 0.0, 0.0), unit="m",
                             doc="the sensor (IMU / estimator) point from the CoM, body x forward, y left, z up: "
                                 "the controller sees that point's state unless measurement.offset_correction")
    frame: str = _f("paper_x", doc="a named rotor layout on arm_length (frame_size for the rectangles), when "
                                   "neither rotors nor px4_rotors is given", choices=FRAMES)
    frame_size: tuple[float, float] | None = _f(None, unit="m", doc="quad_rectangle, quad_h: rotor spacing "
                                                                    "front-rear lx and left-right ly")
    rotor: RotorConstantsSection = _f(RotorConstantsSection, doc="constants of every rotor")
    rotors: tuple[RotorSection, ...] | None = _f(None, maxlen=MAX_ROTORS, doc="the rotors, 4 to 8, each a "
                                                                             "[[vehicle.rotors]] table")
    px4_rotors: tuple[Px4RotorSection, ...] | None = _f(None, maxlen=MAX_ROTORS,
                                                        doc="the rotors as PX4's CA_ROTORn_* parameters, 4 to 8")


@dataclass(frozen=True)
class AsmcSection:
    c1: float = _f(6.0, unit="1/s", doc="reaching gain c_1 of (40), (48)")
    r: Vec3 = _f((0.005, 0.005, 0.1), unit="1/s", doc="surface gains r_x, r_y, r_z of (36)")
    beta1: Vec3 = _f((0.5, 0.5, 0.5), unit="", doc="disturbance adaptation beta_x1, beta_y1, beta_z1 of (38)")
    beta2: Vec3 = _f((0.25, 0.25, 0.25), unit="", doc="mass adaptation beta_x2, beta_y2, beta_z2 (z used)")
    m_hat0: float | None = _f(None, unit="kg", doc="initial mass estimate (default: the controller's vehicle mass)")
    delta_hat0: Vec3 = _f((0.0, 0.0, 0.0), unit="N", doc="initial force-equivalent disturbance estimates")
    # bounded adaptation (beyond the paper; None = the simulator default, which never binds in its cases)
    m_hat_min: float | None = _f(None, unit="kg", doc="projection bound of m_hat (default 0.05 m: 0.1 kg at 2 kg)")
    m_hat_max: float | None = _f(None, unit="kg", doc="projection bound of m_hat (default 50 m: 100 kg at 2 kg)")
    delta_hat_max: Vec3 | None = _f(None, unit="N", doc="bound of |Delta_hat_j| (default 500 m each: 1000 N at 2 kg)")
    leak_m: float | None = _f(None, unit="1/s", doc="sigma-modification of m_hat towards m_hat0 (default 0)")
    leak_delta: float | None = _f(None, unit="1/s", doc="sigma-modification of Delta_hat towards 0 (default 0)")
    scale_rates_by_mass: bool = _f(False, doc="adaptation rates times m_hat / m_hat0: their loop gain stays as "
                                               "tuned when the payload changes (beyond the paper)")


@dataclass(frozen=True)
class ArsmcAxisSection:
    lam: float = _f(0.5, unit="", doc="lambda of (9)")
    alpha: float = _f(1.4, unit="", doc="alpha of (9)")
    beta: float = _f(0.5, unit="", doc="beta of (12)")
    omega: float = _f(0.5, unit="", doc="omega of (11)")
    k1: float = _f(0.5, unit="", doc="linear reaching gain of (19)")
    k2: float = _f(0.5, unit="", doc="power reaching gain of (19)")
    nu: float = _f(0.8, unit="", doc="reaching exponent v of (19)")
    eta0: float = _f(0.5, unit="", doc="adaptation rate of b0_hat (20)")
    eta1: float = _f(0.5, unit="", doc="adaptation rate of b1_hat (20)")
    eta2: float = _f(0.5, unit="", doc="adaptation rate of b2_hat (20)")
    s_layer: float = _f(0.0, unit="rad", doc="boundary layer of (19): sign(s) -> sat(s/s_layer) (0: the paper's law)")


def _psi_axis() -> ArsmcAxisSection:
    return ArsmcAxisSection(lam=0.9, alpha=1.4, beta=0.1, omega=0.1, k1=0.5, k2=0.5, nu=0.8,
                            eta0=0.1, eta1=0.1, eta2=0.1)


@dataclass(frozen=True)
class ArsmcSection:
    phi: ArsmcAxisSection = _f(ArsmcAxisSection, doc="roll axis gains (Table 2)")
    theta: ArsmcAxisSection = _f(ArsmcAxisSection, doc="pitch axis gains (Table 2)")
    psi: ArsmcAxisSection = _f(_psi_axis, doc="yaw axis gains (Table 2)")
    e_dot_floor: float = _f(1e-3, unit="rad/s", doc="floor delta of |e_dot|^(1-alpha) in (18), (19)")
    b_hat_max: float | None = _f(None, unit="", doc="projection of every b_hat into [0, b_hat_max] (default 1000)")
    leak_b: float | None = _f(None, unit="1/s", doc="sigma-modification of b_hat towards 0 (default 0)")
    adapt_dead_zone: bool | None = _f(None, doc="(20) frozen while |s| <= s_layer (default false)")
    sigma_max: float | None = _f(None, unit="", doc="bound on |sigma| of (12) (default 10, as-printed 0; 0: unbounded, the paper's)")


@dataclass(frozen=True)
class SmcSection:
    c: Vec3 = _f((4.0, 4.0, 2.0), unit="1/s", doc="surface slope per axis (phi, theta, psi)")
    k: Vec3 = _f((4.0, 4.0, 2.0), unit="1/s", doc="linear reaching gain per axis")
    eta: Vec3 = _f((1.0, 1.0, 0.5), unit="rad/s^2", doc="switching gain per axis")


@dataclass(frozen=True)
class BsmcSection:
    c1: Vec3 = _f((3.0, 3.0, 1.5), unit="1/s", doc="first-step gain per axis (phi, theta, psi)")
    c2: Vec3 = _f((3.0, 3.0, 1.5), unit="1/s", doc="second-step gain per axis")
    eta: Vec3 = _f((1.0, 1.0, 0.5), unit="rad/s^2", doc="switching gain per axis")


@dataclass(frozen=True)
class PidPositionSection:
    """PID baseline, position half; ``None`` = the designed default (``quav-harness linear``)."""

    kp_pos: Vec3 | None = _f(None, unit="1/s", doc="position P per axis (x, y, z)")
    kp_vel: Vec3 | None = _f(None, unit="1/s", doc="velocity P per axis")
    ki_vel: Vec3 | None = _f(None, unit="1/s^2", doc="velocity I per axis")
    kd_vel: Vec3 | None = _f(None, unit="", doc="velocity D on the measured acceleration (default 0)")
    int_max: Vec3 | None = _f(None, unit="m/s^2", doc="bound of the velocity integrator (default 3, 3, 9.8)")
    vel_max_xy: float | None = _f(None, unit="m/s", doc="horizontal velocity setpoint limit (default 5)")
    vel_max_up: float | None = _f(None, unit="m/s", doc="climb velocity setpoint limit (default 3)")
    vel_max_down: float | None = _f(None, unit="m/s", doc="descent velocity setpoint limit (default 2)")


@dataclass(frozen=True)
class PidAttitudeSection:
    """PID baseline, attitude half (gains per unit inertia); ``None`` = the designed default."""

    kp_att: Vec3 | None = _f(None, unit="1/s", doc="attitude P per axis (roll, pitch, yaw)")
    rate_max: Vec3 | None = _f(None, unit="rad/s", doc="rate setpoint limit (default 10, 10, 5)")
    kp_rate: Vec3 | None = _f(None, unit="1/s", doc="rate P per axis")
    ki_rate: Vec3 | None = _f(None, unit="1/s^2", doc="rate I per axis")
    kd_rate: Vec3 | None = _f(None, unit="", doc="rate D on the measured angular acceleration (default 0)")
    kff_rate: Vec3 | None = _f(None, unit="1/s", doc="rate feed-forward (default 0)")
    rate_int_max: Vec3 | None = _f(None, unit="rad/s^2", doc="bound of the rate integrator (default 5)")


@dataclass(frozen=True)
class PidHteSection:
    """Hover-thrust estimator of the PID baseline (a one-state Kalman filter)."""

    enabled: bool = _f(True, doc="estimate the hover thrust (false: hover_thrust0 throughout)")
    hover_thrust0: float | None = _f(None, unit="N", doc="initial estimate (default: the model's mass times g)")
    std0: float | None = _f(None, unit="N", doc="initial standard deviation (default 2 N x m g / 19.6 N)")
    process_std: float | None = _f(None, unit="N/sqrt(s)", doc="random-walk noise (default 1 x m g / 19.6 N)")
    accel_std: float | None = _f(None, unit="m/s^2", doc="vertical acceleration noise (default 0.5)")


@dataclass(frozen=True)
class PidSection:
    """The PX4-style PID baseline (controller ``pid``; beyond the paper). It flies with the same
    [controller.model], [controller.actuator] and [controller.mixer] as the cascade."""

    position: PidPositionSection = _f(PidPositionSection, doc="position P -> velocity PID")
    attitude: PidAttitudeSection = _f(PidAttitudeSection, doc="attitude P -> rate PID")
    hte: PidHteSection = _f(PidHteSection, doc="hover-thrust estimator")
    accel_lpf_hz: float | None = _f(None, unit="Hz", doc="measured-acceleration filter cut-off (default 20)")
    dterm_lpf_hz: float | None = _f(None, unit="Hz", doc="rate-derivative filter cut-off (default 30)")


@dataclass(frozen=True)
class TdSection:
    eps: float = _f(0.04, unit="s", doc="time scale epsilon of the tracking differentiator (5)")
    step_mean_accel: bool = _f(True, doc="acceleration reference = x3's mean over the control step (false: x3, "
                               "the paper's reading, rate-sensitive; docs/rates.md)")


@dataclass(frozen=True)
class PrintedSection:
    """Per-switch overrides of the variant; ``None`` = as the variant says."""

    td_eps_cubed: bool | None = _f(None, doc="eq. (5): eps^3 in the TD's last term")
    ntsm_e_power: bool | None = _f(None, doc="eq. (9): lambda |e|^alpha sign(e_dot)")
    sigma0_stray_omega: bool | None = _f(None, doc="eqs. (13)/(14): extra 1/omega, s(0) != 0")
    eq18_drag_plus: bool | None = _f(None, doc="eq. (18): +d k_i i_dot whatever the drag sign")
    eq19_plus_sign: bool | None = _f(None, doc="eq. (19): + adaptive term (positive feedback)")
    eq19_no_inertia: bool | None = _f(None, doc="eq. (19): adaptive term not scaled by J_i")
    eq38_abs_s: bool | None = _f(None, doc="eq. (38): Delta_hat driven by |s|")
    eq38_xy_swap: bool | None = _f(None, doc="eq. (38): Delta_x by s_y, Delta_y by s_x")
    asmc_k_for_r: bool | None = _f(None, doc="eqs. (38)-(40), (48): drag k where r belongs")
    eq3_measured_theta: bool | None = _f(None, doc="eq. (3): measured theta in phi_d")


@dataclass(frozen=True)
class ActuatorSection:
    """Thrust, torque and tilt limits (beyond the paper; off unless enabled)."""

    enabled: bool = _f(True, doc="apply the limits (a section that is present is on by default)")
    u1_min: float = _f(0.0, unit="N", doc="minimum collective thrust U1")
    u1_max: float = _f(39.2, unit="N", doc="maximum collective thrust U1")
    torque_max: Vec3 = _f((1.0, 1.0, 0.3), unit="N m", doc="|U2|, |U3|, |U4| limits")
    tilt_max: float = _f(1.0, unit="rad", doc="limit of the commanded |phi_d|, |theta_d|")


@dataclass(frozen=True)
class MixerSection:
    """X-configuration motor mixer with per-motor thrust limits (beyond the paper)."""

    enabled: bool = _f(True, doc="mix U1..U4 into motor thrusts and back (a present section is on)")
    k_f: float = _f(1e-5, unit="N/(rad/s)^2", doc="thrust coefficient")
    k_m: float = _f(1.6e-7, unit="N m/(rad/s)^2", doc="drag-torque coefficient")
    f_min: float = _f(0.0, unit="N", doc="minimum thrust per motor")
    f_max: float = _f(9.8, unit="N", doc="maximum thrust per motor")


@dataclass(frozen=True)
class ControllerSection:
    variant: str = _f("consistent", doc="consistent forms, or every printed form", choices=VARIANTS)
    td_on_position: bool = _f(False, doc="derive p_d's derivatives with TDs instead of analytically")
    td_on_yaw: bool = _f(False, doc="pass psi_d through a TD")
    uz_min: float | None = _f(None, unit="N", doc="floor of the commanded vertical force U_z (default 0.05 m N: "
                                                  "0.1 N at 2 kg)")
    printed: PrintedSection = _f(PrintedSection, doc="per-switch overrides of the variant")
    model: VehicleSection | None = _f(None, doc="nominal vehicle the controller assumes (default: [vehicle])")
    asmc: AsmcSection = _f(AsmcSection, doc="position loop (ASMC) gains")
    arsmc: ArsmcSection = _f(ArsmcSection, doc="attitude loop (ARSMC) gains")
    smc: SmcSection = _f(SmcSection, doc="comparison controller 1 (SMC) gains")
    bsmc: BsmcSection = _f(BsmcSection, doc="comparison controller 2 (backstepping SMC) gains")
    td: TdSection = _f(TdSection, doc="tracking differentiator")
    pid: PidSection = _f(PidSection, doc="the PID baseline (controller \"pid\", beyond the paper)")
    actuator: ActuatorSection | None = _f(None, doc="actuator limits (default: none, the paper's actuator)")
    mixer: MixerSection | None = _f(None, doc="motor mixer (default: none)")
    windup_scale: float | None = _f(None, unit="",
                                    doc="adaptation rate factor while saturated (simulator default 0: freeze)")


@dataclass(frozen=True)
class SeriesSection:
    """f(t) = offset + rate t + sum amp sin(omega t + phase)."""

    offset: float = _f(0.0, unit="signal unit", doc="constant part")
    rate: float = _f(0.0, unit="signal unit/s", doc="linear drift")
    terms: tuple[Term, ...] = _f((), unit="(unit, rad/s, rad)", doc="[amp, omega, phase] sine terms, at most 8",
                                 maxlen=MAX_TERMS)


def _psi_series() -> SeriesSection:
    return SeriesSection(offset=math.pi / 6)


@dataclass(frozen=True)
class TrajectorySection:
    x: SeriesSection = _f(SeriesSection, unit="m", doc="x_d(t)")
    y: SeriesSection = _f(SeriesSection, unit="m", doc="y_d(t)")
    z: SeriesSection = _f(SeriesSection, unit="m", doc="z_d(t)")
    psi: SeriesSection = _f(_psi_series, unit="rad", doc="psi_d(t) (default pi/6)")


@dataclass(frozen=True)
class MassSection:
    preset: str | None = _f(None, doc="a mass profile of Section IV, or constant (neither preset nor points: "
                                      "constant vehicle.mass)", choices=MASS_PRESETS)
    value: float | None = _f(None, unit="kg", doc="the mass of preset = \"constant\" (default: vehicle.mass)")
    points: tuple[Point, ...] | None = _f(None, unit="(s, kg)", maxlen=MAX_MASS_POINTS,
                                          doc="[t, m] breakpoints, piecewise linear; equal t = a step")


@dataclass(frozen=True)
class DisturbanceSection:
    kind: str = _f("sines", doc="disturbance signals Delta_j of eq. (4)", choices=DISTURBANCE_KINDS)
    scale: float = _f(1.0, unit="", doc="factor on every channel", range=(0.0, math.inf, True, False))
    seed: int = _f(0, unit="", doc="random: seed of numpy.random.default_rng", range=(0, 2**63 - 1, True, True))
    band: tuple[float, float] = _f((0.5, 5.0), unit="rad/s", doc="random: frequency band [lo, hi]")
    rms: tuple[float, ...] = _f((0.1, 0.1, 0.1, 0.3, 0.3, 0.1), unit="m/s^2 (x,y,z), rad/s^2 (phi,theta,psi)",
                                doc="random: RMS per channel (x, y, z, phi, theta, psi), or one number", len=6,
                                scalar_ok=True)
    n_sines: int = _f(8, unit="", doc="random: sines per channel", range=(1, MAX_TERMS, True, True))
    x: SeriesSection | None = _f(None, unit="m/s^2", doc="custom: channel x")
    y: SeriesSection | None = _f(None, unit="m/s^2", doc="custom: channel y")
    z: SeriesSection | None = _f(None, unit="m/s^2", doc="custom: channel z")
    phi: SeriesSection | None = _f(None, unit="rad/s^2", doc="custom: channel phi")
    theta: SeriesSection | None = _f(None, unit="rad/s^2", doc="custom: channel theta")
    psi: SeriesSection | None = _f(None, unit="rad/s^2", doc="custom: channel psi")


@dataclass(frozen=True)
class InitialSection:
    at_reference: bool = _f(True, doc="start at rest at p_d(0), level, psi = 0")
    state: tuple[float, ...] | None = _f(None, unit="m, m/s, rad, rad/s", len=12,
                                         doc="x y z vx vy vz phi theta psi p q r (used when at_reference = false)")


@dataclass(frozen=True)
class MeasurementSection:
    """What the controller sees: the true state plus seeded Gaussian noise, delayed (beyond the paper)."""

    pos_std: float = _f(0.0, unit="m", doc="position noise standard deviation")
    vel_std: float = _f(0.0, unit="m/s", doc="velocity noise standard deviation")
    att_std: float = _f(0.0, unit="rad", doc="attitude noise standard deviation")
    rate_std: float = _f(0.0, unit="rad/s", doc="body-rate noise standard deviation")
    seed: int = _f(1, unit="", doc="noise seed", range=(0, 2**64 - 1, True, True))
    delay: int = _f(0, unit="controller periods", doc="measurement delay")
    delay_s: float = _f(0.0, unit="s", doc="measurement delay in seconds instead of periods (interpolated between "
                                           "periods; at most 64 periods)")
    offset_correction: Vec3 = _f((0.0, 0.0, 0.0), unit="m",
                                 doc="the sensor offset the autopilot is told and subtracts (PX4 EKF2_IMU_POS_*; "
                                     "vehicle.sensor_offset when it is configured right)")


PLANT_MODELS = ("paper", "rigid_body")


@dataclass(frozen=True)
class PlantSection:
    """Which model is the true plant (beyond the paper): eq. (4), or a rigid body with rotors.

    The rotor keys apply to ``model = "rigid_body"`` only; absent, the simulator's defaults
    (include/quavctl/sim/rigid_body.hpp: thrust-to-weight 2 for the 2 kg vehicle, 20 ms lag).
    """

    model: str = _f("paper", doc="the true plant", choices=PLANT_MODELS)
    motor_tau: float | None = _f(None, unit="s", doc="rotor-speed time constant (0: instant rotors)")
    k_f: float | None = _f(None, unit="N/(rad/s)^2", doc="rotor thrust coefficient")
    k_m: float | None = _f(None, unit="N m/(rad/s)^2", doc="rotor drag-torque coefficient")
    w_min: float | None = _f(None, unit="rad/s", doc="lowest rotor speed")
    w_max: float | None = _f(None, unit="rad/s", doc="highest rotor speed")
    drag: bool | None = _f(None, doc="apply [vehicle] trans_drag and rot_drag")


@dataclass(frozen=True)
class LimitsSection:
    max_pos_err: float = _f(10.0, unit="m", doc="divergence: position error on any axis")
    max_tilt: float = _f(1.5, unit="rad", doc="divergence: |phi| or |theta|")
    max_rate: float = _f(100.0, unit="rad/s", doc="divergence: any body rate")


@dataclass(frozen=True)
class Scenario:
    name: str = _f("scenario", doc="output folder name (letters, digits, . _ -)")
    description: str = _f("", doc="free text")
    case: int = _f(0, doc="paper case number 1-3, 0 for none", range=(0, 3, True, True))
    controllers: tuple[str, ...] = _f(("asmc-arsmc",), doc="controllers to fly (the cascade's attitude laws, "
                                                            "or the PID baseline \"pid\")", choices=CONTROLLERS)
    sim: SimSection = _f(SimSection, doc="time step and duration")
    vehicle: VehicleSection = _f(VehicleSection, doc="the true plant (Table 1)")
    controller: ControllerSection = _f(ControllerSection, doc="controller gains and forms")
    trajectory: TrajectorySection = _f(TrajectorySection, doc="reference p_d(t), psi_d(t)")
    mass: MassSection = _f(MassSection, doc="true mass m(t)")
    disturbance: DisturbanceSection = _f(DisturbanceSection, doc="disturbances Delta_j")
    initial: InitialSection = _f(InitialSection, doc="initial state")
    limits: LimitsSection = _f(LimitsSection, doc="divergence limits (the run stops when exceeded)")
    measurement: MeasurementSection | None = _f(None, doc="sensor noise and delay (default: perfect)")
    plant: PlantSection = _f(PlantSection, doc="the true plant's model: eq. (4) or the rigid body")
    source: str = field(default="", compare=False, repr=False, metadata={"internal": True})


# --------------------------------------------------------------------------------------
# Generic parsing
# --------------------------------------------------------------------------------------

_PI_RE = re.compile(
    r"^\s*(?P<sign>[+-])?\s*(?:(?P<num>\d+(?:\.\d*)?|\.\d+)\s*\*?\s*)?pi\s*(?:/\s*(?P<den>\d+(?:\.\d*)?|\.\d+))?\s*$"
)


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _describe(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    return repr(value)


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "number"
    if isinstance(value, str):
        return "string"
    if isinstance(value, dict):
        return "table"
    if isinstance(value, list):
        return "array"
    return type(value).__name__


def _wrong_type(path: str, value: Any, expected: str) -> ScenarioError:
    return ScenarioError(path, f"{path} = {_describe(value)} has the wrong type ({_type_name(value)}): "
                               f"expected {expected}")


def _number(value: Any, path: str) -> float:
    """A finite or infinite float from a TOML number or a 'pi' expression like "pi/6"."""
    if isinstance(value, bool):
        raise _wrong_type(path, value, "a number")
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        m = _PI_RE.match(value)
        if m:
            num = float(m.group("num")) if m.group("num") else 1.0
            den = float(m.group("den")) if m.group("den") else 1.0
            if den == 0.0:
                raise ScenarioError(path, f"{path} = {value!r}: division by zero")
            v = num * math.pi / den
            return -v if m.group("sign") == "-" else v
        raise ScenarioError(path, f"{path} = {value!r} has the wrong type (string): expected a number "
                                  f"(or a multiple of pi written like \"pi/6\", \"-2*pi\", \"0.5pi/3\")")
    raise _wrong_type(path, value, "a number")


def _n(k: int) -> str:
    return f"{k} element" if k == 1 else f"{k} elements"


def _unwrap_optional(tp: Any) -> tuple[Any, bool]:
    origin = typing.get_origin(tp)
    if origin in (Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return args[0], True
    return tp, False


def _check_range(path: str, v: float | int, rng: tuple[float, float, bool, bool]) -> None:
    lo, hi, lo_in, hi_in = rng
    ok = (v >= lo if lo_in else v > lo) and (v <= hi if hi_in else v < hi)
    if not ok or (isinstance(v, float) and math.isnan(v)):
        raise ScenarioError(path, f"{path} = {v:g} is outside the allowed range {_range_text(rng)}")


def _range_text(rng: tuple[float, float, bool, bool]) -> str:
    lo, hi, lo_in, hi_in = rng

    def fmt(x: float) -> str:
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return f"{x:g}"

    return f"{'[' if lo_in else '('}{fmt(lo)}, {fmt(hi)}{']' if hi_in else ')'}"


def _convert(value: Any, tp: Any, path: str, md: typing.Mapping[str, Any]) -> Any:
    tp, optional = _unwrap_optional(tp)
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        if not isinstance(value, dict):
            raise _wrong_type(path, value, f"a table [{path}]")
        return _parse_table(value, tp, path)
    if tp is bool:
        if not isinstance(value, bool):
            raise _wrong_type(path, value, "true or false")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _wrong_type(path, value, "an integer")
        if "range" in md:
            _check_range(path, value, md["range"])
        return value
    if tp is float:
        v = _number(value, path)
        if "range" in md:
            _check_range(path, v, md["range"])
        return v
    if tp is str:
        if not isinstance(value, str):
            raise _wrong_type(path, value, "a string")
        choices = md.get("choices")
        if choices and value not in choices:
            raise ScenarioError(path, f"{path} = {value!r} is not allowed: choose one of "
                                      + ", ".join(repr(c) for c in choices))
        return value
    origin = typing.get_origin(tp)
    if origin is tuple:
        args = typing.get_args(tp)
        variadic = len(args) == 2 and args[1] is Ellipsis
        if variadic and args[0] is float and md.get("scalar_ok") and not isinstance(value, list):
            # one number for every element, e.g. rms = 0.2
            v = _number(value, path)
            items: list[Any] = [v] * int(md["len"])
        elif not isinstance(value, list):
            n = md.get("len") or (None if variadic else len(args))
            raise _wrong_type(path, value, f"an array of {n} numbers" if n else "an array")
        else:
            items = value
        if variadic:
            want = md.get("len")
            if want is not None and len(items) != want:
                raise ScenarioError(path, f"{path} has {_n(len(items))}: expected exactly {want}")
            maxlen = md.get("maxlen")
            if maxlen is not None and len(items) > maxlen:
                raise ScenarioError(path, f"{path} has {_n(len(items))}: at most {maxlen} allowed")
            sub_md = {k: v for k, v in md.items() if k in ("choices",)}
            out = tuple(_convert(it, args[0], f"{path}[{i}]", sub_md) for i, it in enumerate(items))
            choices = md.get("choices")
            if choices and len(set(out)) != len(out):
                raise ScenarioError(path, f"{path} lists an entry twice: {list(out)}")
            return out
        if len(items) != len(args):
            raise ScenarioError(path, f"{path} has {_n(len(items))}: expected exactly {len(args)}")
        return tuple(_convert(it, a, f"{path}[{i}]", {}) for i, (it, a) in enumerate(zip(items, args)))
    raise TypeError(f"unsupported schema type {tp!r} at {path}")  # pragma: no cover - schema bug


@functools.cache
def _table_schema(cls: type) -> tuple[dict[str, Any], dict[str, dataclasses.Field[Any]]]:
    """The type hints and the public fields of table class `cls` (resolved once per class:
    typing.get_type_hints was most of the time of loading a scenario)."""
    hints = typing.get_type_hints(cls)
    return hints, {f.name: f for f in dataclasses.fields(cls) if not f.metadata.get("internal")}


def _checked_keys(data: dict[str, Any], cls: type, path: str) -> tuple[dict[str, Any], dict[str, dataclasses.Field[Any]]]:
    """The type hints and the public fields of table class `cls`; ScenarioError for a key it lacks."""
    hints, fields = _table_schema(cls)
    unknown = [k for k in data if k not in fields]
    if unknown:
        key = _join(path, unknown[0])
        where = f"[{path}]" if path else "the top level"
        raise ScenarioError(key, f"unknown key {key!r} in {where}; allowed keys: " + ", ".join(fields))
    return hints, fields


def _parse_table(data: dict[str, Any], cls: type, path: str) -> Any:
    hints, fields = _checked_keys(data, cls, path)
    kwargs: dict[str, Any] = {}
    for name, value in data.items():
        f = fields[name]
        kwargs[name] = _convert(value, hints[name], _join(path, name), f.metadata)
    return cls(**kwargs)


_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")


def _check_semantics(sc: Scenario) -> None:
    """Cross-field checks owned by the harness (the simulator checks its own ranges)."""
    if not _NAME_RE.match(sc.name) or sc.name in (".", ".."):
        raise ScenarioError("name", f"name = {sc.name!r} is not allowed: use letters, digits, '.', '_' and '-' "
                                    "(it names the output folder)")
    if not sc.controllers:
        raise ScenarioError("controllers", "controllers is empty: list at least one of "
                                           + ", ".join(repr(c) for c in CONTROLLERS))
    m = sc.mass
    if m.preset is not None and m.points is not None:
        raise ScenarioError("mass.points", "mass.points and mass.preset are exclusive: give only one")
    if m.value is not None and m.preset != "constant":
        raise ScenarioError("mass.value", "mass.value is only used with preset = \"constant\"")
    if m.points is not None and len(m.points) == 0:
        raise ScenarioError("mass.points", "mass.points is empty: give 1 to 32 [t, m] breakpoints")
    d = sc.disturbance
    lo, hi = d.band
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi):
        raise ScenarioError("disturbance.band", f"disturbance.band = [{lo:g}, {hi:g}] is outside the allowed range "
                                                "0 < lo < hi < inf")
    for i, r in enumerate(d.rms):
        if not (math.isfinite(r) and r >= 0.0):
            raise ScenarioError(f"disturbance.rms[{i}]",
                                f"disturbance.rms[{i}] = {r:g} is outside the allowed range [0, inf)")
    custom = [a for a in AXES6 if getattr(d, a) is not None]
    if custom and d.kind != "custom":
        raise ScenarioError(f"disturbance.{custom[0]}",
                            f"disturbance.{custom[0]} is only used with kind = \"custom\" (kind is {d.kind!r})")
    if sc.plant.model == "paper":
        given = [f.name for f in dataclasses.fields(PlantSection) if f.name != "model"
                 and getattr(sc.plant, f.name) is not None]
        if given:
            raise ScenarioError(f"plant.{given[0]}",
                                f"plant.{given[0]} is only used with model = \"rigid_body\" (model is 'paper')")
    _check_rotors(sc.vehicle, "vehicle")
    if sc.controller.model is not None:
        _check_rotors(sc.controller.model, "controller.model")
    ini = sc.initial
    if ini.state is None and not ini.at_reference:
        raise ScenarioError("initial.state", "initial.state is missing: initial.at_reference = false needs "
                                             "initial.state = [12 numbers]")


def _check_rotors(v: VehicleSection, path: str) -> None:
    """The rotor description: one of frame / rotors / px4_rotors, 4-8 rotors, every rotor complete."""
    if v.rotors is not None and v.px4_rotors is not None:
        raise ScenarioError(f"{path}.px4_rotors", f"{path}.px4_rotors and {path}.rotors are exclusive: describe "
                                                  "the rotors one way")
    given = v.rotors if v.rotors is not None else v.px4_rotors
    key = f"{path}.rotors" if v.rotors is not None else f"{path}.px4_rotors"
    if given is not None:
        if not 4 <= len(given) <= MAX_ROTORS:
            raise ScenarioError(key, f"{key} has {_n(len(given))}: a vehicle has 4 to {MAX_ROTORS}")
        if v.frame != "paper_x" or v.frame_size is not None:
            raise ScenarioError(f"{path}.frame", f"{path}.frame is only used without {key}: the rotors say where "
                                                 "they are")
    for i, r in enumerate(v.rotors or ()):
        for name in ("position", "spin"):
            if getattr(r, name) is None:
                raise ScenarioError(f"{path}.rotors[{i}].{name}", f"{path}.rotors[{i}].{name} is missing")
    needs_size = v.frame in ("quad_rectangle", "quad_h")
    if needs_size and v.frame_size is None:
        raise ScenarioError(f"{path}.frame_size", f"{path}.frame = {v.frame!r} needs {path}.frame_size = [lx, ly] "
                                                  "(front-rear and left-right rotor spacing, m)")
    if not needs_size and v.frame_size is not None:
        raise ScenarioError(f"{path}.frame_size", f"{path}.frame_size is only used with frame = 'quad_rectangle' "
                                                  f"or 'quad_h' (frame is {v.frame!r})")


def parse_scenario(data: dict[str, Any], source: str = "") -> Scenario:
    """Build a :class:`Scenario` from a parsed TOML document (a dict)."""
    if not isinstance(data, dict):
        raise ScenarioError("", "a scenario must be a TOML table")
    # "state" given without at_reference means: start there.
    ini = data.get("initial")
    if isinstance(ini, dict) and "state" in ini and "at_reference" not in ini:
        data = {**data, "initial": {**ini, "at_reference": False}}
    sc: Scenario = _parse_table(data, Scenario, "")
    ini_s = sc.initial
    if ini_s.state is not None and ini_s.at_reference:
        raise ScenarioError("initial.state", "initial.state is given but initial.at_reference = true: "
                                             "set at_reference = false (or drop it) to use the state")
    _check_semantics(sc)
    return dataclasses.replace(sc, source=source)


def loads_scenario(text: str, source: str = "<string>") -> Scenario:
    """Parse scenario TOML text."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError("", f"{source}: TOML syntax error: {exc}") from None
    return parse_scenario(data, source)


def load_scenario(path: str | Path) -> Scenario:
    """Read and parse a scenario file."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError("", f"cannot read scenario file {str(p)!r}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ScenarioError("", f"scenario file {str(p)!r} is not UTF-8 text") from None
    return loads_scenario(text, str(p))


def builtin_scenario_path(case: int) -> Path:
    """Path of the shipped scenario file of paper case 1, 2 or 3."""
    if case not in (1, 2, 3):
        raise ValueError(f"case = {case!r} is outside the allowed range {{1, 2, 3}}")
    res = resources.files("quav_harness.scenario").joinpath("cases", f"case{case}.toml")
    return Path(str(res))


def builtin_scenario(case: int) -> Scenario:
    """The shipped scenario of paper case 1, 2 or 3 (parsed once per process: a Scenario is
    immutable, and a Monte Carlo asks for it once per flight)."""
    return _builtin_scenario(int(case)) if case in (1, 2, 3) else load_scenario(builtin_scenario_path(case))


@functools.cache
def _builtin_scenario(case: int) -> Scenario:
    return load_scenario(builtin_scenario_path(case))


# --------------------------------------------------------------------------------------
# Partial scenarios (presets): a document with some keys only, overlaid on a scenario
# --------------------------------------------------------------------------------------


def _overlay_table(obj: Any, data: dict[str, Any], cls: type, path: str) -> Any:
    hints, fields = _checked_keys(data, cls, path)
    kwargs: dict[str, Any] = {}
    for name, value in data.items():
        f = fields[name]
        tp, _ = _unwrap_optional(hints[name])
        sub = _join(path, name)
        if dataclasses.is_dataclass(tp) and isinstance(tp, type):
            if not isinstance(value, dict):
                raise _wrong_type(sub, value, f"a table [{sub}]")
            base = getattr(obj, name)
            kwargs[name] = _overlay_table(base if base is not None else tp(), value, tp, sub)
        else:
            kwargs[name] = _convert(value, hints[name], sub, f.metadata)
    return dataclasses.replace(obj, **kwargs)


def overlay_scenario(sc: Scenario, data: dict[str, Any], source: str = "") -> Scenario:
    """``sc`` with the keys of a partial scenario document replaced; every other key is kept.

    The keys are checked exactly as in a scenario file (names, types, harness ranges;
    the simulator's ranges when the result goes through :func:`to_sim_config`). A table
    that ``sc`` leaves out (e.g. ``[controller.actuator]``) starts from its defaults.
    Errors name ``source`` (the preset file) and the dotted key.
    """
    if not isinstance(data, dict):
        raise ScenarioError("", f"{source or 'a preset'}: a partial scenario must be a TOML table")
    try:
        out: Scenario = _overlay_table(sc, data, Scenario, "")
        _check_semantics(out)
    except ScenarioError as exc:
        if source and not str(exc).startswith(source):
            raise ScenarioError(exc.field, f"{source}: {exc}") from None
        raise
    return dataclasses.replace(out, source=sc.source)


def load_partial(path: str | Path) -> dict[str, Any]:
    """Read a partial scenario (preset) file as a TOML table; ScenarioError if unreadable.

    ``path`` goes through :func:`resolve_preset`: a file, or a shipped preset by name
    (``paper-vehicle-ideal`` or ``paper-vehicle-ideal.toml``).
    """
    p = resolve_preset(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError("", f"cannot read preset file {str(p)!r}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ScenarioError("", f"preset file {str(p)!r} is not UTF-8 text") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError("", f"{p}: TOML syntax error: {exc}") from None


def builtin_preset_path(name: str) -> Path:
    """Path of a shipped preset, ``quav_harness/scenario/presets/<name>.toml`` (e.g. ``paper-vehicle-tuned``)."""
    res = Path(str(resources.files("quav_harness.scenario").joinpath("presets", f"{name}.toml")))
    if not res.is_file():
        raise ScenarioError("", f"{name}: neither a file nor a shipped preset; the shipped presets "
                                f"are: {', '.join(shipped_names('presets'))}")
    return res


def shipped_names(kind: str) -> list[str]:
    """The shipped ``cases`` (case1..3 and the hold-outs) or ``presets``, by name (no ``.toml``)."""
    folder = Path(str(resources.files("quav_harness.scenario").joinpath(kind)))
    return sorted(f.stem for f in folder.glob("*.toml"))


def _resolve_shipped(arg: str | Path, kind: str) -> Path:
    path = Path(arg)
    if path.exists() or path.parent != Path("."):
        return path
    name = path.name[:-5] if path.name.endswith(".toml") else path.name
    res = Path(str(resources.files("quav_harness.scenario").joinpath(kind, f"{name}.toml")))
    if res.is_file():
        return res
    what = "scenario" if kind == "cases" else "preset"
    raise ScenarioError("", f"{arg}: neither a file nor a shipped {what}; the shipped {kind} "
                            f"are: {', '.join(shipped_names(kind))}")


def resolve_preset(arg: str | Path) -> Path:
    """A preset argument as a file: an existing path, else a shipped preset by name (with or
    without ``.toml``); ScenarioError listing the shipped presets if it is neither."""
    return _resolve_shipped(arg, "presets")


def resolve_scenario(arg: str | Path) -> Path:
    """A scenario argument as a file: an existing path, else a shipped case or hold-out by name
    (``case2``, ``case2.toml``, ``holdout_spiral``); ScenarioError listing the shipped ones if neither."""
    return _resolve_shipped(arg, "cases")


def apply_preset(sc: Scenario, preset: str | Path) -> Scenario:
    """``sc`` overlaid with a preset file (a partial scenario, e.g. gain tables only)."""
    return overlay_scenario(sc, load_partial(preset), str(preset))


def scenario_to_dict(sc: Scenario) -> dict[str, Any]:
    """The effective scenario as plain JSON-able data (None where the default applies)."""
    d = dataclasses.asdict(sc)
    d.pop("source", None)

    def fix(o: Any) -> Any:
        if isinstance(o, dict):
            return {k: fix(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [fix(v) for v in o]
        return o

    out: dict[str, Any] = fix(d)
    return out


def schema_keys(cls: type = Scenario, path: str = "") -> list[str]:
    """Every dotted key of the schema (for documentation checks)."""
    keys: list[str] = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if f.metadata.get("internal"):
            continue
        p = _join(path, f.name)
        tp, _ = _unwrap_optional(hints[f.name])
        if dataclasses.is_dataclass(tp) and isinstance(tp, type):
            keys.extend(schema_keys(tp, p))
        else:
            keys.append(p)
    return keys


# --------------------------------------------------------------------------------------
# Scenario -> quavctl.SimConfig
# --------------------------------------------------------------------------------------

# Top-level names of a quavctl.SimConfig -> scenario sections.
_TOP_MAP: dict[str, str] = {
    "plant": "vehicle",
    "controller": "controller",
    "trajectory": "trajectory",
    "mass": "mass",
    "disturbance": "disturbance",
    "limits": "limits",
    "measurement": "measurement",
    "dt": "sim.dt",
    "duration": "sim.duration",
    "control_every": "sim.control_every",
    "record_interval": "sim.record_interval",
    "x0": "initial.state",
    "controller_kind": "controllers",
    "x0_at_reference": "initial.at_reference",
    "rigid_body": "plant",
    "plant_model": "plant.model",
}
# Names of a quavctl.CascadeParams (as they may appear without "controller.").
_CONTROLLER_NAMES = frozenset({"model", "asmc", "arsmc", "smc", "bsmc", "td", "printed", "uz_min", "actuator",
                               "mixer", "windup_scale", "td_on_position", "td_on_yaw", "attitude_law", "pid"})
_ISSUE_RE = re.compile(r"^(?P<field>[A-Za-z_][\w.\[\]]*)\s*(?P<rest>(?:=|:).*)$")
_HEAD_RE = re.compile(r"^([A-Za-z_]\w*)(.*)$")


def _scenario_path(cxx_field: str, sc: Scenario | None = None) -> str:
    """The scenario key path of a field name from the C++ validation."""
    f = cxx_field.strip()
    if f.startswith("config."):
        f = f[len("config."):]
    m = _HEAD_RE.match(f)
    if not m:
        return f
    head, rest = m.group(1), m.group(2)
    if head in _CONTROLLER_NAMES:
        head, rest = "controller", "." + f
    if head == "controller":
        if rest.startswith(".attitude_law"):
            return "controllers"
        return "controller" + rest
    mapped = _TOP_MAP.get(head, head)
    path = mapped + rest
    if mapped == "mass":
        path = re.sub(r"^mass\.(?:t|m|points)\[", "mass.points[", path)
    if mapped == "disturbance" and sc is not None and sc.disturbance.kind != "custom":
        chan = rest.lstrip(".").split(".")[0].split("[")[0]
        if chan in AXES6:
            return "disturbance"
    return path


def _relabel(message: str, sc: Scenario | None = None) -> tuple[str, str]:
    """A C++ validation message with the scenario's dotted path; returns (path, message)."""
    msg = message.strip()
    m = _ISSUE_RE.match(msg)
    if not m:
        return "", msg
    path = _scenario_path(m.group("field"), sc)
    rest = m.group("rest")
    r2 = re.match(r"^=\s*(?P<val>\S+) is outside the allowed range (?P<range>.+)$", rest)
    if r2:
        return path, _range_message(path, r2.group("val"), r2.group("range"))
    return path, f"{path} {rest}"


def _quavctl() -> Any:
    try:
        import quavctl
    except ImportError as exc:  # pragma: no cover - depends on the build
        raise RuntimeError(
            "the quavctl extension is not importable (build it with `pip install -e .` in the repository): "
            f"{exc}") from exc
    return quavctl


def printed_forms_used(sc: Scenario) -> list[str]:
    """Names of the printed-form switches that are on for this scenario."""
    base = sc.controller.variant == "as-printed"
    out = []
    for name in PRINTED_FORM_NAMES:
        override = getattr(sc.controller.printed, name)
        on = base if override is None else override
        if on:
            out.append(name)
    return out


class _Setter:
    """Assign attributes of quavctl objects, turning setter errors into ScenarioError."""

    def __init__(self, sc: Scenario) -> None:
        self.sc = sc

    def __call__(self, obj: Any, attr: str, value: Any, path: str) -> None:
        try:
            setattr(obj, attr, value)
        except AttributeError:
            raise ScenarioError(path, f"{path} is not supported by the installed quavctl extension "
                                      f"(no attribute {attr!r} on {type(obj).__name__}); rebuild it") from None
        except (ValueError, TypeError) as exc:
            text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            m = _BINDING_RE.search(text)
            if m:
                # a setter that validates a whole table names the field inside it: keep that name
                inner = m.group("name").startswith(path + ".")
                where = (m.group("name") if inner else path) + (m.group("idx") or "")
                raise ScenarioError(where, _named_bounds(_range_message(where, m.group("val"), m.group("range")),
                                                         obj)) from None
            m2 = re.search(r"(is outside the allowed range .*|must be .*|is not .*)$", text)
            if m2:
                raise ScenarioError(path, _named_bounds(f"{path} = {_show(value)} {m2.group(1)}", obj)) from None
            raise ScenarioError(path, f"{path} = {_show(value)} is not accepted: {text}") from None


def _named_bounds(msg: str, obj: Any, mass: float | None = None) -> str:
    """A range named by other fields ('[m_hat_min, m_hat_max]') with their values in force; with
    the controller's vehicle ``mass``, a bound left at 0 shows the value it stands for
    (0.05 m and 50 m, include/quavctl/position_asmc.hpp)."""
    names = [n for n in ("m_hat_min", "m_hat_max") if n in msg and hasattr(obj, n)]
    relative = {"m_hat_min": 0.05, "m_hat_max": 50.0}

    def value(n: str) -> float:
        v = float(getattr(obj, n))
        return relative[n] * mass if v == 0.0 and mass is not None else v
    return msg + (f" ({', '.join(f'{n} = {value(n):g}' for n in names)} kg)" if names else "")


_BINDING_RE = re.compile(
    r"(?P<name>[A-Za-z_][\w.]*)(?P<idx>\[\d+\])?\s*=\s*(?P<val>\S+) is outside the allowed range (?P<range>.+)$")


def _range_message(path: str, value: str, rng: str) -> str:
    """'<path> = <value> is outside the allowed range (a, b)', or '... must be <rule>' for a rule."""
    rng = rng.strip()
    if rng[:1] in "([{":
        return f"{path} = {value} is outside the allowed range {rng}"
    return f"{path} = {value} must be {rng}"


def _get(obj: Any, attr: str, path: str) -> Any:
    """getattr on a quavctl object; a missing attribute means an older extension."""
    try:
        return getattr(obj, attr)
    except AttributeError:
        raise ScenarioError(path, f"{path} is not supported by the installed quavctl extension "
                                  f"(no attribute {attr!r} on {type(obj).__name__}); rebuild it") from None


def _show(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    try:
        import numpy as np

        if isinstance(value, np.ndarray):
            return "[" + ", ".join(_show(float(v)) for v in value.ravel()) + "]"
    except ImportError:  # pragma: no cover
        pass
    return str(value)


def _vec(values: typing.Sequence[float]) -> Any:
    import numpy as np

    return np.asarray(values, dtype=float)


def _apply_vehicle(q: Any, put: _Setter, vp: Any, v: VehicleSection, path: str) -> None:
    from quav_harness.scenario.vehicle import VehicleError, model_inertia

    put(vp, "mass", v.mass, f"{path}.mass")
    try:
        inertia = model_inertia(v, path)
    except VehicleError as exc:
        raise ScenarioError(exc.field, str(exc)) from None
    put(vp, "inertia", _vec(inertia), f"{path}.inertia")
    put(vp, "arm_length", v.arm_length, f"{path}.arm_length")
    put(vp, "trans_drag", _vec(v.trans_drag), f"{path}.trans_drag")
    put(vp, "rot_drag", _vec(v.rot_drag), f"{path}.rot_drag")
    put(vp, "gravity", v.gravity, f"{path}.gravity")
    put(vp, "rot_drag_sign", v.rot_drag_sign, f"{path}.rot_drag_sign")


def vehicle_params(v: VehicleSection) -> Any:
    """The ``quavctl.VehicleParams`` (the model of eq. 4) of a ``[vehicle]`` table; ScenarioError if invalid."""
    q = _quavctl()
    vp = q.VehicleParams()
    _apply_vehicle(q, _Setter(Scenario(vehicle=v)), vp, v, "vehicle")
    return vp


def _apply_plant(q: Any, put: _Setter, cfg: Any, pl: PlantSection, v: VehicleSection) -> None:
    """[plant] and the rotors of [vehicle] -> SimConfig.plant_model and SimConfig.rigid_body.

    A vehicle that describes its rotors flies them (their layout, constants and lags; [plant]
    motor_tau, if given, is every rotor's lag) with its full inertia tensor; one that does not
    flies the paper's X of arm_length with [plant]'s rotor constants, and rotors of
    thrust-to-weight 2 for its own weight unless plant.w_max says otherwise.
    """
    from quav_harness.scenario.vehicle import default_f_max, has_rotor_description, inertia_tensor, rotor_layout

    if pl.model == "paper":
        return
    rb = _get(cfg, "rigid_body", "plant")
    if has_rotor_description(v):
        given = [n for n in ("w_max", "w_min", "k_f", "k_m") if getattr(pl, n) is not None]
        if given:
            raise ScenarioError(f"plant.{given[0]}", f"plant.{given[0]} is not used when [vehicle] describes its "
                                                     "rotors: give the rotor constants in [vehicle.rotor]")
        put(rb, "layout", rotor_layout(q, v, pl.motor_tau), "vehicle.rotors")
        if pl.drag is not None:
            put(rb, "drag", pl.drag, "plant.drag")
    else:
        # w_max before w_min: each setter checks w_min < w_max against the other's current value
        k_f = pl.k_f if pl.k_f is not None else float(rb.k_f)
        f_max = default_f_max(v)
        if pl.w_max is None and k_f > 0 and math.isfinite(k_f) and f_max > 0 and math.isfinite(f_max):
            put(rb, "w_max", math.sqrt(f_max / k_f), "vehicle.mass")  # a bad k_f is named below
        for name in ("w_max", "w_min", "motor_tau", "k_f", "k_m", "drag"):
            value = getattr(pl, name)
            if value is not None:
                put(rb, name, value, f"plant.{name}")
    if v.inertia_products is not None or v.principal_axes is not None:
        try:
            put(rb, "inertia", inertia_tensor(v), "vehicle.inertia")
        except ScenarioError:
            raise
        except Exception as exc:  # a VehicleError: the same check as the model's diagonal
            raise ScenarioError(getattr(exc, "field", "vehicle.inertia"), str(exc)) from None
    issues = list(rb.validate())  # cross-field: w_min < w_max
    if issues:
        path, msg = _relabel("rigid_body." + str(issues[0]))
        raise ScenarioError(path, msg)
    put(cfg, "rigid_body", rb, "plant")
    put(cfg, "plant_model", _get(q, "PlantModel", "plant.model").rigid_body, "plant.model")


def make_series(q: Any, s: SeriesSection, path: str) -> Any:
    """A quavctl.SineSeries from a series section."""
    if len(s.terms) > MAX_TERMS:
        raise ScenarioError(f"{path}.terms", f"{path}.terms has {len(s.terms)} elements: at most {MAX_TERMS} allowed")
    for i, t in enumerate(s.terms):
        if not all(math.isfinite(x) for x in t):
            raise ScenarioError(f"{path}.terms[{i}]", f"{path}.terms[{i}] = {_show(list(t))} must be finite")
    for k in ("offset", "rate"):
        if not math.isfinite(getattr(s, k)):
            raise ScenarioError(f"{path}.{k}", f"{path}.{k} = {getattr(s, k):g} must be finite")
    try:
        return q.SineSeries(offset=s.offset, rate=s.rate, terms=[tuple(t) for t in s.terms])
    except (ValueError, TypeError) as exc:
        raise ScenarioError(path, f"{path}: {exc}") from None


def make_mass_profile(q: Any, sc: Scenario) -> Any:
    m = sc.mass
    if m.preset is None and m.points is None:
        return q.MassProfile.constant(sc.vehicle.mass)
    if m.preset is not None:
        if m.preset == "constant":
            value = sc.vehicle.mass if m.value is None else m.value
            if not (math.isfinite(value) and value > 0):
                raise ScenarioError("mass.value", f"mass.value = {value:g} is outside the allowed range (0, inf)")
            return q.MassProfile.constant(value)
        return getattr(q.MassProfile, m.preset)()
    import numpy as np

    assert m.points is not None
    pts = np.asarray(m.points, dtype=float).reshape(-1, 2)
    for k in range(pts.shape[0]):
        t, mk = pts[k]
        if not (math.isfinite(t) and t >= 0):
            raise ScenarioError(f"mass.points[{k}]", f"mass.points[{k}] time = {t:g} is outside the allowed range [0, inf)")
        if not (math.isfinite(mk) and mk > 0):
            raise ScenarioError(f"mass.points[{k}]", f"mass.points[{k}] mass = {mk:g} is outside the allowed range (0, inf)")
        if k > 0 and t < pts[k - 1, 0]:
            raise ScenarioError(f"mass.points[{k}]", f"mass.points[{k}] time = {t:g} is before the previous point's: "
                                                     "times must be non-decreasing")
    prof = q.MassProfile()
    try:
        prof.points = pts
    except (ValueError, TypeError) as exc:
        raise ScenarioError("mass.points", f"mass.points: {exc}") from None
    return prof


def mass_at_start(sc: Scenario) -> float:
    """The true mass at t = 0 [kg] of the scenario's mass profile."""
    m = sc.mass
    if m.points is not None and m.points:
        return float(m.points[0][1])
    if m.preset is None:
        return float(sc.vehicle.mass)
    if m.preset == "constant":
        return float(sc.vehicle.mass if m.value is None else m.value)
    q = _quavctl()
    return float(getattr(q.MassProfile, m.preset)()(0.0))


def scenario_warnings(sc: Scenario) -> list[str]:
    """What in a valid scenario is likely not what its author meant (one line each)."""
    out: list[str] = []
    model = sc.controller.model if sc.controller.model is not None else sc.vehicle
    where = "controller.model.mass" if sc.controller.model is not None else "vehicle.mass"
    m0 = mass_at_start(sc)
    if sc.controller.asmc.m_hat0 is None and model.mass > 0 and m0 > 0 and abs(m0 - model.mass) > 0.01 * model.mass:
        out.append(f"controller.asmc.m_hat0 defaults to {where} = {model.mass:g} kg but the mass profile starts at "
                   f"{m0:g} kg: set controller.asmc.m_hat0 (or {where}) if the controller should know")
    return out


def make_disturbance(q: Any, sc: Scenario) -> Any:
    from quav_harness.scenario import disturbances
    d = sc.disturbance
    if d.kind == "custom":
        chans = []
        for a in AXES6:
            s = getattr(d, a)
            chans.append(make_series(q, s if s is not None else SeriesSection(), f"disturbance.{a}"))
        dist = q.Disturbance()
        dist.channels = chans
        dist.scale = d.scale
        return dist
    return disturbances.make(d.kind, scale=d.scale, seed=d.seed, band=d.band, rms=d.rms, n_sines=d.n_sines)


def _apply_pid(q: Any, put: _Setter, cfg: Any, sec: PidSection, model: VehicleSection) -> None:
    """Fly the PID baseline: its gains from [controller.pid], and the cascade's model, limits and mixer."""
    pp = _get(cfg, "pid", "controller.pid")
    cp = cfg.controller
    put(pp, "model", cp.model, "controller.model")
    put(pp, "actuator", cp.actuator, "controller.actuator")
    put(pp, "mixer", cp.mixer, "controller.mixer")
    for half, cls in (("position", PidPositionSection), ("attitude", PidAttitudeSection)):
        src = getattr(sec, half)
        dst = getattr(pp, half)
        for f in dataclasses.fields(cls):
            v = getattr(src, f.name)
            if v is not None:
                put(dst, f.name, _vec(v) if isinstance(v, tuple) else v, f"controller.pid.{half}.{f.name}")
        put(pp, half, dst, f"controller.pid.{half}")
    hte = pp.hte
    th0 = sec.hte.hover_thrust0 if sec.hte.hover_thrust0 is not None else model.mass * model.gravity
    put(hte, "hover_thrust0", th0, "controller.pid.hte.hover_thrust0")
    for name in ("std0", "process_std", "accel_std"):
        if getattr(sec.hte, name) is not None:
            put(hte, name, getattr(sec.hte, name), f"controller.pid.hte.{name}")
    put(pp, "hte", hte, "controller.pid.hte")
    put(pp, "hte_enabled", sec.hte.enabled, "controller.pid.hte.enabled")
    for name in ("accel_lpf_hz", "dterm_lpf_hz"):
        if getattr(sec, name) is not None:
            put(pp, name, getattr(sec, name), f"controller.pid.{name}")
    put(pp, "dt_max", cp.dt_max, "controller.dt_max")
    put(cfg, "pid", pp, "controller.pid")
    put(cfg, "controller_kind", q.ControllerKind.pid, "controllers")


def to_sim_config(sc: Scenario, controller: str) -> Any:
    """The ``quavctl.SimConfig`` of a scenario flown with one attitude law.

    Raises :class:`ScenarioError` (dotted scenario path) on any out-of-range value.
    """
    if controller not in CONTROLLERS:
        raise ScenarioError("controllers", f"controller {controller!r} is not allowed: choose one of "
                                           + ", ".join(repr(c) for c in CONTROLLERS))
    q = _quavctl()
    put = _Setter(sc)
    cfg = q.SimConfig()

    _apply_vehicle(q, put, cfg.plant, sc.vehicle, "vehicle")

    c = sc.controller
    cp = cfg.controller
    model = c.model if c.model is not None else sc.vehicle
    _apply_vehicle(q, put, cp.model, model, "controller.model" if c.model is not None else "vehicle")

    a = c.asmc
    put(cp.asmc, "c1", a.c1, "controller.asmc.c1")
    # m_hat0 and the bounds left out are the simulator's, relative to the controller's vehicle
    # (m, 0.05 m, 50 m: include/quavctl/position_asmc.hpp); m_hat0 is the model's mass
    for name in ("m_hat_max", "m_hat_min"):
        if getattr(a, name) is not None:
            put(cp.asmc, name, getattr(a, name), f"controller.asmc.{name}")
    put(cp.asmc, "m_hat0", model.mass if a.m_hat0 is None else a.m_hat0, "controller.asmc.m_hat0")
    for name in ("r", "beta1", "beta2", "delta_hat0"):
        put(cp.asmc, name, _vec(getattr(a, name)), f"controller.asmc.{name}")
    for name in ("leak_m", "leak_delta"):
        if getattr(a, name) is not None:
            put(cp.asmc, name, getattr(a, name), f"controller.asmc.{name}")
    if a.delta_hat_max is not None:
        put(cp.asmc, "delta_hat_max", _vec(a.delta_hat_max), "controller.asmc.delta_hat_max")
    put(cp.asmc, "scale_rates_by_mass", bool(a.scale_rates_by_mass), "controller.asmc.scale_rates_by_mass")

    for axis in ("phi", "theta", "psi"):
        src: ArsmcAxisSection = getattr(c.arsmc, axis)
        dst = getattr(cp.arsmc, axis)
        for f in dataclasses.fields(ArsmcAxisSection):
            put(dst, f.name, getattr(src, f.name), f"controller.arsmc.{axis}.{f.name}")
        put(cp.arsmc, axis, dst, f"controller.arsmc.{axis}")  # harmless if returned by reference
    put(cp.arsmc, "e_dot_floor", c.arsmc.e_dot_floor, "controller.arsmc.e_dot_floor")
    if c.variant == "as-printed":  # the paper's (12) is unbounded: no default bound on sigma
        put(cp.arsmc, "sigma_max", 0.0, "controller.arsmc.sigma_max")
    for name in ("b_hat_max", "leak_b", "adapt_dead_zone", "sigma_max"):
        if getattr(c.arsmc, name) is not None:
            put(cp.arsmc, name, getattr(c.arsmc, name), f"controller.arsmc.{name}")

    for name in ("c", "k", "eta"):
        put(cp.smc, name, _vec(getattr(c.smc, name)), f"controller.smc.{name}")
    for name in ("c1", "c2", "eta"):
        put(cp.bsmc, name, _vec(getattr(c.bsmc, name)), f"controller.bsmc.{name}")
    put(cp.td, "eps", c.td.eps, "controller.td.eps")
    put(cp.td, "step_mean_accel", bool(c.td.step_mean_accel), "controller.td.step_mean_accel")

    pf = q.PrintedForms.all_as_printed() if c.variant == "as-printed" else q.PrintedForms()
    for name in PRINTED_FORM_NAMES:
        override = getattr(c.printed, name)
        if override is not None:
            put(pf, name, bool(override), f"controller.printed.{name}")
    cp.printed = pf
    if controller in _LAW_NAMES:
        cp.attitude_law = getattr(q.AttitudeLaw, _LAW_NAMES[controller])
    put(cp, "td_on_position", c.td_on_position, "controller.td_on_position")
    put(cp, "td_on_yaw", c.td_on_yaw, "controller.td_on_yaw")
    if c.uz_min is not None:
        put(cp, "uz_min", c.uz_min, "controller.uz_min")
    if c.windup_scale is not None:
        put(cp, "windup_scale", c.windup_scale, "controller.windup_scale")
    if c.actuator is not None:
        act = _get(cp, "actuator", "controller.actuator")
        put(act, "u1_max", c.actuator.u1_max, "controller.actuator.u1_max")
        put(act, "u1_min", c.actuator.u1_min, "controller.actuator.u1_min")
        put(act, "torque_max", _vec(c.actuator.torque_max), "controller.actuator.torque_max")
        put(act, "tilt_max", c.actuator.tilt_max, "controller.actuator.tilt_max")
        put(act, "enabled", c.actuator.enabled, "controller.actuator.enabled")
        put(cp, "actuator", act, "controller.actuator")
    if c.mixer is not None:
        mix = _get(cp, "mixer", "controller.mixer")
        for f in dataclasses.fields(MixerSection):
            if f.name != "enabled":
                put(mix, f.name, getattr(c.mixer, f.name), f"controller.mixer.{f.name}")
        from quav_harness.scenario.vehicle import has_rotor_description, rotor_layout

        if has_rotor_description(model):  # the controller allocates to the rotors it knows
            put(mix, "layout", rotor_layout(q, model), "controller.mixer.layout")
        put(mix, "enabled", c.mixer.enabled, "controller.mixer.enabled")
        put(cp, "mixer", mix, "controller.mixer")
    if controller == "pid":
        _apply_pid(q, put, cfg, c.pid, model)

    tr = q.Trajectory()
    for axis in ("x", "y", "z", "psi"):
        tr_series = make_series(q, getattr(sc.trajectory, axis), f"trajectory.{axis}")
        setattr(tr, axis, tr_series)
    cfg.trajectory = tr
    cfg.mass = make_mass_profile(q, sc)
    cfg.disturbance = make_disturbance(q, sc)

    s = sc.sim
    put(cfg, "dt", s.dt, "sim.dt")
    put(cfg, "control_every", s.control_every, "sim.control_every")
    put(cfg, "duration", s.duration, "sim.duration")
    put(cfg, "record_interval", s.record_interval, "sim.record_interval")
    put(cfg, "x0_at_reference", sc.initial.at_reference, "initial.at_reference")
    if sc.initial.state is not None:
        put(cfg, "x0", _vec(sc.initial.state), "initial.state")
    meas = _get(cfg, "measurement", "measurement")
    if sc.measurement is not None:
        for f in dataclasses.fields(MeasurementSection):
            value = getattr(sc.measurement, f.name)
            put(meas, f.name, _vec(value) if isinstance(value, tuple) else value, f"measurement.{f.name}")
    put(meas, "sensor_offset", _vec(sc.vehicle.sensor_offset), "vehicle.sensor_offset")
    put(cfg, "measurement", meas, "measurement")
    lim = sc.limits
    for name in ("max_pos_err", "max_tilt", "max_rate"):
        put(cfg.limits, name, getattr(lim, name), f"limits.{name}")
    _apply_plant(q, put, cfg, sc.plant, sc.vehicle)

    issues = list(cfg.validate())
    if issues:
        path, msg = _relabel(str(issues[0]), sc)
        msg = _named_bounds(msg, cp.asmc, float(cp.model.mass))
        more = f" (and {len(issues) - 1} more issue{'s' if len(issues) > 2 else ''})" if len(issues) > 1 else ""
        raise ScenarioError(path, msg + more)
    return cfg
