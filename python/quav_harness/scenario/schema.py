"""The scenario schema: the typed, frozen dataclasses of a scenario file and its constants.

A scenario describes one flight setup (vehicle, controller gains, trajectory,
mass profile, disturbance, initial state, step, duration) and the list of
attitude laws to fly it with. The file format is documented in
``docs/scenarios.md``; the shipped cases live in ``quav_harness/scenario/cases``.

This module holds the tables only (field types, defaults, units, harness ranges in the
fields' metadata) and :class:`ScenarioError`. The rest of a scenario's way is one module
each: :mod:`~quav_harness.scenario.validate` (a TOML table -> a checked :class:`Scenario`),
:mod:`~quav_harness.scenario.files` (scenario and preset files, the shipped ones by name),
:mod:`~quav_harness.scenario.overlay` (partial scenarios laid over one),
:mod:`~quav_harness.scenario.relabel` (the C++ validation's messages in the scenario's key
paths) and :mod:`~quav_harness.scenario.sim_config` (a scenario -> ``quavctl.SimConfig``).
Every problem raises :class:`ScenarioError` whose message starts with the dotted key path, e.g.
``controller.arsmc.phi.alpha = 2.5 is outside the allowed range (1, 2)``.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import dataclass, field
from typing import Any, Union

from quav_harness.common.errors import InputError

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
    "scenario_to_dict",
    "schema_keys",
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


class ScenarioError(InputError):
    """A scenario file is malformed or out of range.

    ``field`` is the dotted key path (e.g. ``controller.arsmc.phi.alpha``),
    ``str(err)`` one line that names the field and what is allowed.
    """

    def __init__(self, field_path: str, message: str) -> None:
        super().__init__(message, field=field_path)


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
    rate_filter_tau: float | None = _f(None, unit="s", doc="first-order low-pass of the measured Euler rates (default 0: off, the paper's law)")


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
# Walking the schema
# --------------------------------------------------------------------------------------


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _unwrap_optional(tp: Any) -> tuple[Any, bool]:
    origin = typing.get_origin(tp)
    if origin in (Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return args[0], True
    return tp, False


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
