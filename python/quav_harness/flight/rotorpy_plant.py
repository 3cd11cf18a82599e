"""RotorPy's multirotor as a third-party plant for quavctl's controller (``run --plant rotorpy``).

RotorPy 3 (PyPI ``rotorpy``, the optional extra ``pip install .[rotorpy]``) integrates a
rigid body with a unit quaternion, body rates, first-order rotor-speed dynamics with time
constant ``tau_m`` and rotor-speed limits. This module flies a scenario on it with the
quavctl cascade stepped through the bindings (``quavctl.CascadeController``):

- RotorPy's frames (checked in its source, ``rotorpy/vehicles/multirotor.py``): world
  z up (weight ``[0, 0, -m g]``), quaternion ``[x, y, z, w]`` (scalar last) rotating body
  into world (``F_world = R @ F_body``), body rates ``w`` in the body frame, thrust along
  body +z. That is the frame of eq. (4) (z up, body x forward, y left, z up), so no axis is
  flipped: the controller's state is ``(p, v, eta, eta_dot)`` with
  ``eta = (phi, theta, psi)`` the ZYX angles of ``R = Rz(psi) Ry(theta) Rx(phi)`` and the
  Euler rates ``eta_dot = W(eta)^-1 w`` (:func:`euler_rates`); psi is unwrapped
  from step to step, as it is continuous in quavctl's plant.
- U1..U4 go to RotorPy as ``cmd_ctbm`` (collective thrust [N], body moments [N m]);
  RotorPy's allocation turns them into rotor speeds ``sqrt(f_k / k_eta)``, clipped to
  ``[rotor_speed_min, rotor_speed_max]``, and its motors follow with ``tau_m``.
- RotorPy has no external-force input and a fixed mass: :func:`vehicle_class` subclasses
  its ``Multirotor`` and, in the state derivative, sets ``mass`` and ``weight`` to the
  scenario's m(t) and adds the force ``m(t) Delta_xyz(t)`` (world frame) and the torque
  ``J Delta_angles(t)`` (body frame; eq. 4's angular Delta are Euler-angle accelerations,
  equal at small angles), plus quavctl's linear drags ``-k_j v_j`` (world) and
  ``sd k_i d w_i`` (body). RotorPy's own aerodynamics are off (``aero=False``): its
  coefficients are for other vehicles.
- Integration: RotorPy's own ``solve_ivp`` (RK45, adaptive, tolerances :data:`INTEGRATOR`)
  over one control period per step (``sim.dt * sim.control_every``), the command held
  (zero-order hold, as in quavctl's simulator): the input only changes at control steps,
  so a finer outer step would add solver restarts, not accuracy. ``sim.dt`` itself is
  quavctl's RK4 step and is not used by RotorPy. m(t) and Delta(t) are evaluated inside
  the derivative at absolute time, so they are not held. Rows are recorded every
  ``record_interval`` (1 ms), or every control period when that is longer.

The result has the simulator's columns (``quavctl.column_names()``, the state columns
holding the converted controller state) followed by RotorPy's own: body rates, the
quaternion, the rotor speeds and the number of rotor commands clipped at each step.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from quav_harness.scenario.schema import Scenario, ScenarioError
from quav_harness.scenario.sim_config import to_sim_config

__all__ = [
    "INTEGRATOR",
    "EXTRA_COLUMNS",
    "RotorPyPlant",
    "RotorPyConfig",
    "RotorPyResult",
    "available",
    "euler_state",
    "euler_rates",
    "body_rates",
    "quaternion",
    "quad_params",
    "vehicle_class",
]

Array = npt.NDArray[np.float64]

#: RotorPy's integrator (its Multirotor's ``integrator_kwargs``) for one hold interval.
#: scipy's default tolerances (rtol 1e-3) move the hover-with-drop error by ~1e-4 m;
#: these are tight enough that halving them changes no reported figure (docs/rotorpy.md).
INTEGRATOR: dict[str, Any] = {"method": "RK45", "rtol": 1e-6, "atol": 1e-8}

#: Columns appended after the simulator's: RotorPy's true body rates, quaternion
#: [x, y, z, w], rotor speeds [rad/s], and how many of the 4 rotor commands were clipped.
EXTRA_COLUMNS: tuple[str, ...] = ("wx", "wy", "wz", "qx", "qy", "qz", "qw",
                                  "rotor1", "rotor2", "rotor3", "rotor4", "rotors_clipped")



def available() -> bool:
    """True when the optional extra (PyPI ``rotorpy``) is importable."""
    import importlib.util

    return importlib.util.find_spec("rotorpy") is not None


# --------------------------------------------------------------------------------------
# Frames: RotorPy's (quaternion, body rates) <-> the controller's (ZYX angles, Euler rates)
# --------------------------------------------------------------------------------------

def euler_rates(eta: npt.ArrayLike, w: npt.ArrayLike) -> Array:
    """Euler rates (phi, theta, psi)_dot of ZYX angles ``eta`` from body rates ``w``
    (``quavctl.euler_rates_from_body``: w = E(eta) eta_dot, frames.hpp)."""
    import quavctl

    rates, _ = quavctl.euler_rates_from_body(np.asarray(eta, dtype=float), np.asarray(w, dtype=float))
    return np.asarray(rates, dtype=float)


def body_rates(eta: npt.ArrayLike, eta_dot: npt.ArrayLike) -> Array:
    """Body rates ``w = E(eta) eta_dot`` (the inverse of :func:`euler_rates`; ``quavctl.body_rates_from_euler``)."""
    import quavctl

    w: Array = np.asarray(quavctl.body_rates_from_euler(np.asarray(eta, dtype=float),
                                                        np.asarray(eta_dot, dtype=float)), dtype=np.float64)
    return w


def quaternion(eta: npt.ArrayLike) -> Array:
    """RotorPy's quaternion [x, y, z, w] of ZYX angles (phi, theta, psi): R = Rz(psi) Ry(theta) Rx(phi)
    (``quavctl.quaternion_from_euler``, which gives [w, x, y, z])."""
    import quavctl

    w, x, y, z = (float(a) for a in quavctl.quaternion_from_euler(np.asarray(eta, dtype=float)))
    return np.array([x, y, z, w])


def euler_state(x: npt.ArrayLike, v: npt.ArrayLike, q: npt.ArrayLike, w: npt.ArrayLike,
                psi_prev: float | None = None) -> Array:
    """The controller's 12-state (p, v, phi, theta, psi, Euler rates) of a RotorPy state
    (``quavctl.state_from_enu``: RotorPy's world is z up and its body x forward, z up, as quavctl's).

    ``psi`` is unwrapped to within pi of ``psi_prev`` when given (quavctl's psi is continuous).
    """
    import quavctl

    qx, qy, qz, qw = (float(a) for a in np.asarray(q, dtype=float))
    s, _ = quavctl.state_from_enu(np.asarray(x, dtype=float), np.asarray(v, dtype=float),
                                  np.array([qw, qx, qy, qz]), np.asarray(w, dtype=float))
    out = np.asarray(s, dtype=float).copy()
    if psi_prev is not None and math.isfinite(psi_prev):
        out[8] = psi_prev + math.remainder(out[8] - psi_prev, 2.0 * math.pi)
    return out


# --------------------------------------------------------------------------------------
# Options: the [plant] table (read tolerantly) and the command line
# --------------------------------------------------------------------------------------

def _plant_number(table: Mapping[str, Any], key: str, lo: float, lo_closed: bool) -> float | None:
    if key not in table:
        return None
    v = table[key]
    path = f"plant.{key}"
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ScenarioError(path, f"{path} = {v!r} has the wrong type: expected a number")
    f = float(v)
    if not (math.isfinite(f) and (f >= lo if lo_closed else f > lo)):
        raise ScenarioError(path, f"{path} = {f:g} is outside the allowed range {'[' if lo_closed else '('}{lo:g}, inf)")
    return f


@dataclass(frozen=True)
class RotorPyPlant:
    """RotorPy's multirotor with this scenario's vehicle; the plant adapter of :mod:`quav_harness.flight.runner`.

    ``motor_tau`` [s] is RotorPy's ``tau_m`` (0: instant rotors). Rotor limits and
    coefficients default to the scenario's ``[controller.mixer]`` (or the mixer's defaults:
    k_f 1e-5, k_m 1.6e-7, 0..9.8 N per rotor, i.e. thrust-to-weight 2 for 2 kg).
    """

    motor_tau: float = 0.0
    rotor_speed_min: float | None = None
    rotor_speed_max: float | None = None
    k_f: float | None = None
    k_m: float | None = None
    integrator: Mapping[str, Any] = dataclasses.field(default_factory=lambda: dict(INTEGRATOR))
    drag: bool = True
    name: str = "rotorpy"

    @classmethod
    def from_scenario(cls, sc: Scenario, motor_tau: float | None = None) -> RotorPyPlant:
        """Options from the scenario's ``[plant]`` section (motor_tau, k_f, k_m, w_min, w_max, drag;
        ``model`` chooses among quavctl's own plants and is not used here); ``motor_tau``
        overrides the file's. Unset: instant rotors, the mixer's rotors, drag on."""
        pl = getattr(sc, "plant", None)
        tau = motor_tau if motor_tau is not None else getattr(pl, "motor_tau", None)
        where = "--motor-tau" if motor_tau is not None else "plant.motor_tau"
        if tau is not None and not (math.isfinite(tau) and tau >= 0.0):
            raise ScenarioError(where, f"{where} = {tau:g} is outside the allowed range [0, inf)")

        def pos(key: str) -> float | None:
            v = getattr(pl, key, None)
            if v is not None and not (math.isfinite(v) and v >= 0.0):
                raise ScenarioError(f"plant.{key}", f"plant.{key} = {v:g} is outside the allowed range [0, inf)")
            return None if v is None else float(v)

        drag = getattr(pl, "drag", None)
        return cls(motor_tau=0.0 if tau is None else float(tau), rotor_speed_min=pos("w_min"),
                   rotor_speed_max=pos("w_max"), k_f=pos("k_f"), k_m=pos("k_m"),
                   drag=True if drag is None else bool(drag))

    def describe(self) -> dict[str, Any]:
        """Settings written into metrics.json."""
        return {"plant": self.name, "motor_tau_s": self.motor_tau,
                "rotorpy_integrator": dict(self.integrator)}

    def configure(self, sc: Scenario, controller: str) -> RotorPyConfig:
        return configure(sc, controller, self)

    def simulate(self, cfg: Any) -> RotorPyResult:
        if not isinstance(cfg, RotorPyConfig):
            raise TypeError(f"expected a RotorPyConfig, got {type(cfg).__name__}")
        return simulate(cfg)


# --------------------------------------------------------------------------------------
# The vehicle
# --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Rotors:
    k_f: float
    k_m: float
    w_min: float
    w_max: float


def _rotors(sc: Scenario, plant: RotorPyPlant) -> _Rotors:
    mix = sc.controller.mixer
    k_f = plant.k_f if plant.k_f is not None else (mix.k_f if mix is not None else 1e-5)
    k_m = plant.k_m if plant.k_m is not None else (mix.k_m if mix is not None else 1.6e-7)
    f_min = mix.f_min if mix is not None else 0.0
    f_max = mix.f_max if mix is not None else 9.8
    w_min = plant.rotor_speed_min if plant.rotor_speed_min is not None else math.sqrt(f_min / k_f)
    w_max = plant.rotor_speed_max if plant.rotor_speed_max is not None else math.sqrt(f_max / k_f)
    if not w_max > w_min:
        raise ScenarioError("plant.rotor_speed_max", f"plant.rotor_speed_max = {w_max:g} must be above "
                                                     f"rotor_speed_min = {w_min:g}")
    return _Rotors(k_f, k_m, w_min, w_max)


def quad_params(sc: Scenario, plant: RotorPyPlant) -> dict[str, Any]:
    """RotorPy's parameter dictionary of the scenario's vehicle (Table 1, X configuration).

    Rotors as quavctl's mixer (include/quavctl/motor_mixer.hpp): at (d/sqrt2)(sx, sy) with
    (sx, sy) = (+,-), (-,+), (+,+), (-,-) and drag-torque directions +1, +1, -1, -1.
    ``tau_m`` = 1 s when motor_tau = 0: the subclass then holds the rotors at their command,
    and the lag term, (command - speed)/tau_m, is zero.
    """
    v = sc.vehicle
    rot = _rotors(sc, plant)
    a = v.arm_length / math.sqrt(2.0)
    return {
        "mass": v.mass, "Ixx": v.inertia[0], "Iyy": v.inertia[1], "Izz": v.inertia[2],
        "Ixy": 0.0, "Ixz": 0.0, "Iyz": 0.0,
        "num_rotors": 4,
        "rotor_pos": {"r1": np.array([a, -a, 0.0]), "r2": np.array([-a, a, 0.0]),
                      "r3": np.array([a, a, 0.0]), "r4": np.array([-a, -a, 0.0])},
        "rotor_directions": np.array([1.0, 1.0, -1.0, -1.0]),
        "rotor_speed_min": rot.w_min, "rotor_speed_max": rot.w_max,
        "k_eta": rot.k_f, "k_m": rot.k_m,
        "tau_m": plant.motor_tau if plant.motor_tau > 0 else 1.0,
        "motor_noise_std": 0.0,
    }


EnvFn = Callable[[float], tuple[float, Array]]


@functools.lru_cache(maxsize=1)
def vehicle_class() -> type:
    """RotorPy's Multirotor with a time-varying mass, an external wrench and quavctl's drags.

    ImportError (naming the extra) when rotorpy is not installed.
    """
    try:
        from rotorpy.vehicles.multirotor import Multirotor  # type: ignore[import-untyped]
    except ImportError as exc:
        raise ImportError("the RotorPy plant needs the optional extra: pip install '.[rotorpy]' "
                          f"(PyPI rotorpy): {exc}") from exc

    class DisturbedMultirotor(Multirotor):  # type: ignore[misc]
        """``Multirotor`` whose state derivative also carries m(t), m Delta and J Delta (see module doc)."""

        def __init__(self, params: dict[str, Any], env: EnvFn, gravity: float, trans_drag: Array,
                     rot_drag_gain: Array, instant: bool, integrator: Mapping[str, Any]) -> None:
            super().__init__(params, control_abstraction="cmd_ctbm", aero=False, enable_ground=False,
                             integrator_kwargs=dict(integrator))
            self.g = gravity
            self._env = env
            self._trans_drag = np.asarray(trans_drag, dtype=float)
            self._rot_drag = np.asarray(rot_drag_gain, dtype=float)
            self._j = np.array([self.Ixx, self.Iyy, self.Izz], dtype=float)
            self._instant = instant
            self._integrator = dict(integrator)
            self._first_step: float | None = None
            self._t0 = 0.0

        def advance(self, state: dict[str, Any], control: dict[str, Any], t0: float, h: float
                    ) -> dict[str, Any]:
            """RotorPy's step over [t0, t0 + h] with the command held (its own solve_ivp)."""
            self._t0 = t0
            if self._first_step != h:
                # solve_ivp's own first-step guess starts at ~1e-5 s and costs 26 evaluations per
                # 1 ms; starting at the whole interval takes 7 when the error test passes (it
                # shrinks the step when not, the tolerances still hold)
                self._first_step = h
                self.integrator_kwargs = {**self._integrator, "first_step": h}
            out: dict[str, Any] = self.step(state, control, h)
            if self._instant:
                out["rotor_speeds"] = np.clip(self.get_cmd_motor_speeds(state, control),
                                              self.rotor_speed_min, self.rotor_speed_max)
            return out

        def _s_dot_fn(self, t: float, s: Array, cmd_rotor_speeds: Array) -> Array:
            m, d = self._env(self._t0 + t)
            self.mass = m
            self.weight = np.array([0.0, 0.0, -m * self.g])
            if self._instant:  # rotors at their command: the lag term (cmd - speed)/tau_m is 0
                s = s.copy()
                s[16:] = cmd_rotor_speeds
            s_dot: Array = super()._s_dot_fn(t, s, cmd_rotor_speeds)
            force = m * d[0:3] - self._trans_drag * s[3:6]        # world frame [N]
            torque = self._j * d[3:6] + self._rot_drag * s[10:13]  # body frame [N m]
            s_dot[3:6] += force / m
            s_dot[10:13] += self.inv_inertia @ torque
            return s_dot

    return DisturbedMultirotor


# --------------------------------------------------------------------------------------
# Configure and fly
# --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class RotorPyConfig:
    """A validated flight: the quavctl configuration (controller, trajectory, mass, disturbance,
    limits, measurement) and the RotorPy step."""

    scenario: Scenario
    controller: str
    plant: RotorPyPlant
    sim: Any  # quavctl.SimConfig
    h: float  # RotorPy step [s]: the control period
    control_n: int  # controller every control_n steps (1)
    record_n: int  # a row every record_n steps (record_interval / h, at least 1)
    n_steps: int


@dataclass
class RotorPyResult:
    """Duck-types ``quavctl.SimResult`` for the runner, plus RotorPy's own figures."""

    columns: list[str]
    data: Array
    diverged: bool
    divergence_time: float | None
    divergence_reason: str
    fault_steps: int
    flags_seen: int
    rotor_clip_steps: int  # control steps with a rotor command clipped
    plant_steps: int  # control steps (RotorPy steps)
    extra_metrics: dict[str, Any]


def _ratio(a: float, b: float) -> int | None:
    r = a / b
    k = round(r)
    return k if k >= 1 and abs(r - k) <= 1e-6 * r else None


def configure(sc: Scenario, controller: str, plant: RotorPyPlant) -> RotorPyConfig:
    """Validate a flight (ScenarioError naming the field); nothing is flown."""
    cfg = to_sim_config(sc, controller)
    _rotors(sc, plant)
    tc = sc.sim.dt * sc.sim.control_every
    tr = sc.sim.record_interval
    record_n = _ratio(tr, tc) if tc < tr else 1
    if record_n is None:
        raise ScenarioError("sim.record_interval",
                            f"sim.record_interval = {tr:g} s must be a whole multiple of the control period "
                            f"sim.dt * sim.control_every = {tc:g} s on the RotorPy plant")
    return RotorPyConfig(sc, controller, plant, cfg, tc, 1, record_n, int(round(sc.sim.duration / tc)))


def _check(x12: Array, w: Array, p_d: Array, lim: Any) -> str:
    """The simulator's divergence tests (body rates for its rate test)."""
    if not (np.all(np.isfinite(x12)) and np.all(np.isfinite(w))):
        return "non-finite state"
    if np.any(np.abs(x12[0:3] - p_d) > lim.max_pos_err):
        return "position error above limits.max_pos_err"
    if abs(x12[6]) > lim.max_tilt or abs(x12[7]) > lim.max_tilt:
        return "tilt above limits.max_tilt"
    if np.any(np.abs(w) > lim.max_rate):
        return "body rate above limits.max_rate"
    return ""


def _row(t: float, x12: Array, ref: Any, out: Any, flags: int, m: float, dist: Array) -> dict[str, float]:
    """One recorded row by column name (the simulator's record(), include/quavctl/sim/simulator.hpp)."""
    r: dict[str, float] = {"t": t}
    for i, k in enumerate(("x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r")):
        r[k] = float(x12[i])
    for i, a in enumerate("xyz"):
        r[f"{a}_d"] = float(ref.p[i])
        r[f"v{a}_d"] = float(ref.v[i])
        r[f"a{a}_d"] = float(ref.a[i])
    r["psi_d"] = float(ref.psi)
    r["phi_cmd"] = float(out.command.phi_d)
    r["theta_cmd"] = float(out.command.theta_d)
    att_ref, att, pos = out.attitude_ref, out.attitude, out.position
    for i, a in enumerate(("phi", "theta", "psi")):
        r[f"{a}_ref"] = float(att_ref.angle[i])
        r[f"{a}_ref_dot"] = float(att_ref.rate[i])
        r[f"e_{a}"] = float(att.e[i])
        r[f"edot_{a}"] = float(att.e_dot[i])
        r[f"eps_{a}"] = float(att.eps[i])
        r[f"s_{a}"] = float(att.s[i])
        r[f"sigma_{a}"] = float(att.sigma[i])
        for j in range(3):
            r[f"b{j}_{a}"] = float(att.b_hat[i, j])
        r[f"dist_{a}"] = float(dist[3 + i])
    u = out.u
    for i in range(4):
        r[f"U{i + 1}"] = float(u[i])
    for i, a in enumerate("xyz"):
        r[f"U{a}"] = float(pos.force[i])
        r[f"dhat_{a}"] = float(pos.delta_hat[i])
        r[f"s_{a}"] = float(pos.s[i])
        r[f"dist_{a}"] = float(dist[i])
    r["m"] = m
    r["m_hat"] = float(pos.m_hat)
    r["flags"] = float(flags)
    return r


def simulate(c: RotorPyConfig) -> RotorPyResult:
    """Fly a configured flight on RotorPy (ImportError naming the extra when it is missing)."""
    import quavctl

    cls = vehicle_class()
    cpu0 = time.thread_time()
    sc, cfg = c.scenario, c.sim
    mass_fn, dist_fn, traj = cfg.mass, cfg.disturbance, cfg.trajectory

    def env(t: float) -> tuple[float, Array]:
        return float(mass_fn(t)), np.asarray(dist_fn(t), dtype=float)

    vp = sc.vehicle
    inertia = np.asarray(vp.inertia, dtype=float)
    on = 1.0 if c.plant.drag else 0.0
    rot_gain = on * vp.rot_drag_sign * np.asarray(vp.rot_drag, dtype=float) * vp.arm_length
    params = quad_params(sc, c.plant)
    vehicle = cls(params, env, vp.gravity, on * np.asarray(vp.trans_drag, dtype=float), rot_gain,
                  c.plant.motor_tau == 0.0, c.plant.integrator)

    # initial state: at rest at p_d(0), level, psi = 0, or the scenario's 12-state
    if sc.initial.at_reference:
        x0 = np.zeros(12)
        x0[0:3] = np.asarray(traj(0.0).p, dtype=float)
    else:
        assert sc.initial.state is not None
        x0 = np.asarray(sc.initial.state, dtype=float)
    m0 = float(mass_fn(0.0))
    w_hover = math.sqrt(m0 * vp.gravity / (4.0 * params["k_eta"]))
    w_hover = min(max(w_hover, params["rotor_speed_min"]), params["rotor_speed_max"])
    state: dict[str, Any] = {"x": x0[0:3].copy(), "v": x0[3:6].copy(), "q": quaternion(x0[6:9]),
                             "w": body_rates(x0[6:9], x0[9:12]), "wind": np.zeros(3),
                             "rotor_speeds": np.full(4, w_hover)}

    ctl = quavctl.CascadeController()
    ctl.set_params(cfg.controller)
    sensor = quavctl.Measurement(cfg.measurement)
    lim = cfg.limits
    names = list(quavctl.column_names())
    columns = names + list(EXTRA_COLUMNS)
    tc = c.h * c.control_n

    rows: list[list[float]] = []
    out: Any = None
    control: dict[str, Any] = {}
    flags_row = 0
    flags_seen = 0
    fault_steps = 0
    n_ctl = 0
    n_ctl_clipped = 0
    clipped = 0
    psi_prev: float | None = x0[8]
    diverged, t_div, reason = False, None, ""

    def record(t: float, x12: Array, ref: Any) -> None:
        m, d = env(t)
        r = _row(t, x12, ref, out, flags_row, m, d)
        rows.append([r[n] for n in names]
                    + [float(a) for a in state["w"]] + [float(a) for a in state["q"]]
                    + [float(a) for a in state["rotor_speeds"]] + [float(clipped)])

    for k in range(c.n_steps + 1):
        t = k * c.h
        ref = traj(t)
        x12 = euler_state(state["x"], state["v"], state["q"], state["w"], psi_prev)
        psi_prev = float(x12[8])
        if k % c.control_n == 0:
            out = ctl.step(sensor(x12), ref, tc)
            if out.fault:
                fault_steps += 1
            flags_seen |= int(out.flags)
            flags_row |= int(out.flags)
            u = np.asarray(out.u, dtype=float)
            control = {"cmd_thrust": float(u[0]), "cmd_moment": u[1:4].copy()}
            cmd = vehicle.get_cmd_motor_speeds(state, control)
            clipped = int(np.count_nonzero((cmd < params["rotor_speed_min"]) | (cmd > params["rotor_speed_max"])))
            n_ctl += 1
            n_ctl_clipped += clipped > 0
        why = _check(x12, np.asarray(state["w"], dtype=float), np.asarray(ref.p, dtype=float), lim)
        if why:
            diverged, t_div, reason = True, t, why
            record(t, x12, ref)
            break
        if k % c.record_n == 0 or k == c.n_steps:
            record(t, x12, ref)
            flags_row = 0
        if k == c.n_steps:
            break
        try:
            state = vehicle.advance(state, control, t, c.h)
        except (ValueError, FloatingPointError, np.linalg.LinAlgError) as exc:  # a blown-up state
            diverged, t_div, reason = True, t + c.h, f"RotorPy integration failed: {exc}"
            break

    data = np.asarray(rows, dtype=float).reshape(-1, len(columns))
    extra = {"rotor_clip_fraction": (n_ctl_clipped / n_ctl) if n_ctl else 0.0,
             "rotorpy_step_s": c.h, "control_period_s": tc,
             # CPU time of this thread: the cost of the flight whatever else the machine runs
             "cpu_time_s": time.thread_time() - cpu0, "rotorpy_steps": k}
    act = sc.controller.actuator
    if act is not None and act.enabled and data.size:
        u1 = data[:, names.index("U1")]
        extra["u1_at_max_fraction"] = float(np.mean(u1 >= act.u1_max - 1e-9))
    return RotorPyResult(columns, data, diverged, t_div, reason, fault_steps, flags_seen, n_ctl_clipped, n_ctl, extra)
