"""Linear design and analysis of the PID baseline with python-control (``quav-harness linear``).

The plant of eq. (4) is a :class:`control.NonlinearIOSystem` whose right-hand side is
``quavctl.Plant.derivative`` (the C++ model, not a copy); :func:`control.linearize` at
hover gives (A, B). Each loop of the baseline (include/quavctl/pid_baseline.hpp) is then
closed on that linear model, innermost first:

====================  =====================================  ===============================
loop                  plant seen by the loop                 law
====================  =====================================  ===============================
rate (per axis i)     U_i -> w_i: B/(s - A) of the model,    J_i (kp + ki/s), ki = kp wc/z
                      times the rotor lag and loop delay
attitude (per axis)   w_sp -> angle: T_rate(s) / s           kp_att
velocity xy           a_sp -> v_x: T_att(s) A[vx,theta]/g    kp + ki/s, ki = kp wc/z
                      / (s - A[vx,vx]), times the delay
velocity z            a_sp -> v_z: m B[vz,U1] / (s -         kp + ki/s, ki = kp wc/z
                      A[vz,vz]), times the lag and delay
position (per axis)   v_sp -> p: T_vel(s) / s                kp_pos
====================  =====================================  ===============================

Design rule (:class:`DesignRule`): the rate loop crosses over at ``wc_rate``; every outer
loop crosses over ``ratio`` times lower than the loop inside it (attitude, velocity,
position); the PI zeros sit ``pi_zero`` times below the crossover; the loop delay
(``delay``, a Pade approximation) stands for the sampling and computation of a real
autopilot. Each gain is the one that puts the loop's crossover exactly at its target
(the loop gain is linear in the gain). The rule asks for a phase margin of at least
``pm_min`` degrees in every loop; :func:`design` measures the margins with
:func:`control.margin` and the closed-loop step responses with :func:`control.step_info`.

The vehicle (``--vehicle FILE``, a vehicle file of docs/vehicles.md) enters through its model
(mass, inertia, drag, g) and its rotor lag ``motor_tau`` (a first-order lag 1 / (tau s + 1) on
every torque and on the thrust). The gains are per unit inertia and mass (the baseline's law
multiplies by J and m), so two vehicles that differ only in size get the same gains; what sets
them is the vehicle's time scales. With a lag, ``wc_rate`` (``wc_rate_yaw``) is an upper bound:
the rate loop crosses over at the highest frequency up to it where the rate loop keeps
``pm_min`` (found by bisection), and the outer loops follow by ``ratio``. So a vehicle whose
rotors and loop delay are k times slower gets crossovers k times lower, proportional gains
k times and integral gains k^2 times smaller (tests/python/test_linear.py checks that law).
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from quav_harness.common.markdown import fixed, table
from quav_harness.common.cli_args import EXIT_FAILED, EXIT_OK, EXIT_USAGE, add_quiet, exit_codes, number, out_dir

__all__ = ["DesignRule", "LoopResult", "Design", "plant_system", "linearize_hover", "design", "preset_text", "bode_curves",
           "write_report", "setup_parser", "run"]

FloatArray = npt.NDArray[np.float64]
AXES = ("roll", "pitch", "yaw")


@dataclass(frozen=True)
class DesignRule:
    """The stated design rule of the baseline (see the module docstring)."""

    wc_rate: float = 40.0          # rate-loop crossover [rad/s] (roll and pitch)
    wc_rate_yaw: float = 20.0      # yaw rate-loop crossover [rad/s] (yaw torque is weak on a real rotor)
    ratio: float = 4.0             # each outer loop's crossover is inner / ratio
    pi_zero: float = 5.0           # PI zero at crossover / pi_zero (rate and velocity loops)
    delay: float = 2e-3            # loop delay [s]: sampling + computation of a 1 kHz autopilot
    pade_order: int = 3
    pm_min: float = 45.0           # required phase margin [deg] of every loop

    def validate(self) -> None:
        for name in ("wc_rate", "wc_rate_yaw", "ratio", "pi_zero"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} = {v:g} is outside the allowed range (0, inf)")
        if self.ratio < 2:
            raise ValueError(f"ratio = {self.ratio:g} is outside the allowed range [2, inf): loops must separate")
        if not (math.isfinite(self.delay) and 0 <= self.delay <= 0.05):
            raise ValueError(f"delay = {self.delay:g} is outside the allowed range [0, 0.05]")
        if not (1 <= self.pade_order <= 8):
            raise ValueError(f"pade_order = {self.pade_order} is outside the allowed range [1, 8]")
        if not (0 < self.pm_min < 90):
            raise ValueError(f"pm_min = {self.pm_min:g} is outside the allowed range (0, 90)")


@dataclass(frozen=True)
class LoopResult:
    """Margins and step response of one loop, measured on the linear model."""

    name: str
    gains: dict[str, float]
    wc_target: float        # [rad/s]
    wc: float               # measured gain crossover [rad/s]
    pm: float               # phase margin [deg]
    gm_db: float            # gain margin [dB] (inf when the phase never crosses -180 deg)
    rise_time: float        # 10-90 % of the closed-loop step [s]
    settling_time: float    # 2 % [s]
    overshoot: float        # [%]

    def meets(self, pm_min: float) -> bool:
        return self.pm >= pm_min and abs(self.wc / self.wc_target - 1.0) < 0.01


@dataclass(frozen=True)
class Design:
    rule: DesignRule
    mass: float
    loops: tuple[LoopResult, ...]
    a: FloatArray
    b: FloatArray
    #: each loop's open-loop transfer function L(s), by loop name (for figures)
    systems: dict[str, Any] = dataclasses.field(default_factory=dict, repr=False, compare=False)
    #: the rotor lag the design assumed [s]
    motor_tau: float = 0.0

    def loop(self, name: str) -> LoopResult:
        for lp in self.loops:
            if lp.name == name:
                return lp
        raise KeyError(name)

    def ok(self) -> bool:
        return all(lp.meets(self.rule.pm_min) for lp in self.loops)


def _control() -> Any:
    import control

    return control


def _quavctl() -> Any:
    import quavctl

    return quavctl


def plant_system(vehicle: Any = None, mass: float | None = None) -> Any:
    """Eq. (4) as a control.NonlinearIOSystem: inputs U1..U4, outputs the 12 states.

    The right-hand side is ``quavctl.Plant.derivative`` with the mass ``mass``
    (default: the vehicle's) and no disturbance.
    """
    ct, q = _control(), _quavctl()
    vp = vehicle if vehicle is not None else q.VehicleParams()
    plant = q.Plant(vp)
    m = float(vp.mass if mass is None else mass)
    zero6 = np.zeros(6)

    def rhs(t: float, x: FloatArray, u: FloatArray, params: dict[str, Any]) -> FloatArray:
        return np.asarray(plant.derivative(x, u, m, zero6), dtype=float)

    states = ["x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r"]
    return ct.nlsys(rhs, None, inputs=["U1", "U2", "U3", "U4"], outputs=states, states=states, name="plant")


def linearize_hover(vehicle: Any = None, mass: float | None = None) -> tuple[FloatArray, FloatArray, float]:
    """(A, B, m) of eq. (4) linearized at hover (origin, level, psi = 0, U1 = m g)."""
    ct, q = _control(), _quavctl()
    vp = vehicle if vehicle is not None else q.VehicleParams()
    m = float(vp.mass if mass is None else mass)
    sys_nl = plant_system(vp, m)
    xeq = np.zeros(12)
    ueq = np.array([m * vp.gravity, 0.0, 0.0, 0.0])
    resid = np.asarray(sys_nl.dynamics(0.0, xeq, ueq), dtype=float)
    if np.max(np.abs(resid)) > 1e-9:
        raise RuntimeError(f"hover is not an equilibrium of the model (|dx/dt| = {np.max(np.abs(resid)):g})")
    lin = ct.linearize(sys_nl, xeq, ueq)
    return np.asarray(lin.A, dtype=float), np.asarray(lin.B, dtype=float), m


def _crossing_gain(ct: Any, loop1: Any, wc: float) -> float:
    """The gain k with |k loop1(j wc)| = 1."""
    mag = float(np.abs(loop1(1j * wc)))
    return 1.0 / mag


def _measure(ct: Any, name: str, gains: dict[str, float], loop: Any, closed: Any, wc_target: float,
             systems: dict[str, Any]) -> LoopResult:
    systems[name] = loop
    gm, pm, _wcg, wcp = ct.margin(loop)
    t_end = 40.0 / wc_target
    t = np.linspace(0.0, t_end, 4000)
    info = ct.step_info(closed, timepts=t, SettlingTimeThreshold=0.02, RiseTimeLimits=(0.1, 0.9))
    gm_db = math.inf if not math.isfinite(gm) else 20.0 * math.log10(gm)
    return LoopResult(name=name, gains=gains, wc_target=wc_target, wc=float(wcp), pm=float(pm), gm_db=gm_db,
                      rise_time=float(info["RiseTime"]), settling_time=float(info["SettlingTime"]),
                      overshoot=float(info["Overshoot"]))


def _rate_crossover(ct: Any, rule: DesignRule, open1: Any, wc_max: float) -> float:
    """The highest crossover <= wc_max where the PI rate loop ``(1 + z/s) open1`` keeps pm_min."""
    def pm_at(wc: float) -> float:
        # phase of L(j w) unwrapped along w from far below crossover (where it is near -90 deg)
        w = np.geomspace(wc * 1e-3, wc, 400)
        z = wc / rule.pi_zero
        values = np.array([complex((1 + z / (1j * x)) * open1(1j * x)) for x in w])
        phase = np.unwrap(np.angle(values))
        return 180.0 + math.degrees(float(phase[-1]))

    target = rule.pm_min + 0.01  # a hundredth of a degree above the rule, so rounding cannot fail it
    if pm_at(wc_max) >= target:
        return wc_max
    lo, hi = wc_max * 1e-3, wc_max
    if pm_at(lo) < target:
        return lo
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if pm_at(mid) >= target else (lo, mid)
    return lo


def design(rule: DesignRule | None = None, vehicle: Any = None, motor_tau: float = 0.0) -> Design:
    """Gains of every loop by the rule, with their margins and step responses.

    ``vehicle``: a ``quavctl.VehicleParams`` (default: the paper's); ``motor_tau``: its rotor lag [s].
    """
    rule = rule or DesignRule()
    rule.validate()
    if not (math.isfinite(motor_tau) and 0.0 <= motor_tau <= 1.0):
        raise ValueError(f"motor_tau = {motor_tau:g} is outside the allowed range [0, 1]")
    ct = _control()
    vp = vehicle if vehicle is not None else _quavctl().VehicleParams()
    A, B, m = linearize_hover(vp)
    g = float(vp.gravity)
    s = ct.tf("s")
    num, den = ct.pade(rule.delay, rule.pade_order) if rule.delay > 0 else ([1.0], [1.0])
    delay = ct.tf(num, den)
    # the rotor lag acts on every torque and on the thrust: the rate loops and the vertical velocity loop
    actuated = delay * ct.tf([1.0], [motor_tau, 1.0]) if motor_tau > 0 else delay
    loops: list[LoopResult] = []
    systems: dict[str, Any] = {}
    rate_closed: dict[int, Any] = {}
    att_closed: dict[int, Any] = {}
    inertia = np.asarray(vp.inertia, dtype=float)

    # rate loops: U_i -> w_i is B[9+i, 1+i] / (s - A[9+i, 9+i]); law J_i (kp + ki/s)
    wc_rates: list[float] = []
    for i in range(3):
        wc = rule.wc_rate_yaw if i == 2 else rule.wc_rate
        g_rate = B[9 + i, 1 + i] / (s - A[9 + i, 9 + i])
        if motor_tau > 0:
            wc = _rate_crossover(ct, rule, inertia[i] * g_rate * actuated, wc)
        wc_rates.append(wc)
        z = wc / rule.pi_zero
        loop1 = inertia[i] * (1 + z / s) * g_rate * actuated
        kp = _crossing_gain(ct, loop1, wc)
        loop = kp * loop1
        closed = ct.feedback(loop, 1)
        rate_closed[i] = closed
        loops.append(_measure(ct, f"rate_{AXES[i]}", {"kp_rate": kp, "ki_rate": kp * z}, loop, closed, wc, systems))

    # attitude loops: w_sp -> angle is T_rate / s; law kp_att
    for i in range(3):
        wc = wc_rates[i] / rule.ratio
        loop1 = rate_closed[i] / s
        kp = _crossing_gain(ct, loop1, wc)
        loop = ct.minreal(kp * loop1, verbose=False)
        closed = ct.feedback(loop, 1)
        att_closed[i] = closed
        loops.append(_measure(ct, f"attitude_{AXES[i]}", {"kp_att": kp}, loop, closed, wc, systems))

    # velocity loops. Horizontal: a_sp -> theta_d = a_sp / g -> T_att -> a = A[vx, theta] theta.
    wc_v = min(wc_rates[0], wc_rates[1]) / rule.ratio**2
    g_vx = att_closed[1] * (A[3, 7] / g) / (s - A[3, 3]) * delay
    g_vz = (m * B[5, 0]) / (s - A[5, 5]) * actuated
    vel_closed: dict[str, Any] = {}
    for name, g_v in (("xy", g_vx), ("z", g_vz)):
        z = wc_v / rule.pi_zero
        loop1 = (1 + z / s) * g_v
        kp = _crossing_gain(ct, loop1, wc_v)
        loop = ct.minreal(kp * loop1, verbose=False)
        closed = ct.feedback(loop, 1)
        vel_closed[name] = closed
        loops.append(_measure(ct, f"velocity_{name}", {"kp_vel": kp, "ki_vel": kp * z}, loop, closed, wc_v, systems))

    # position loops: v_sp -> p is T_vel / s; law kp_pos
    wc_p = wc_v / rule.ratio
    for name in ("xy", "z"):
        loop1 = vel_closed[name] / s
        kp = _crossing_gain(ct, loop1, wc_p)
        loop = ct.minreal(kp * loop1, verbose=False)
        closed = ct.feedback(loop, 1)
        loops.append(_measure(ct, f"position_{name}", {"kp_pos": kp}, loop, closed, wc_p, systems))

    return Design(rule=rule, mass=m, loops=tuple(loops), a=A, b=B, systems=systems, motor_tau=motor_tau)


def _gain_vectors(d: Design) -> dict[str, tuple[float, float, float]]:
    """The designed gains as the (x/roll, y/pitch, z/yaw) vectors of quavctl.PidParams."""
    out: dict[str, tuple[float, float, float]] = {}
    for key in ("kp_rate", "ki_rate"):
        out[key] = tuple(d.loop(f"rate_{a}").gains[key] for a in AXES)  # type: ignore[assignment]
    out["kp_att"] = tuple(d.loop(f"attitude_{a}").gains["kp_att"] for a in AXES)  # type: ignore[assignment]
    for key in ("kp_vel", "ki_vel"):
        xy, z = d.loop("velocity_xy").gains[key], d.loop("velocity_z").gains[key]
        out[key] = (xy, xy, z)
    xy, z = d.loop("position_xy").gains["kp_pos"], d.loop("position_z").gains["kp_pos"]
    out["kp_pos"] = (xy, xy, z)
    return out


def preset_text(d: Design) -> str:
    """A preset (partial scenario, TOML) with the designed gains of [controller.pid]."""
    gv = _gain_vectors(d)
    r = d.rule
    lines = [
        "# The PID baseline's gains designed on the linear model of eq. (4) at hover by",
        f"# `quav-harness linear` (python/quav_harness/studies/linear.py): rate crossover {r.wc_rate:g} rad/s",
        f"# (yaw {r.wc_rate_yaw:g}), each outer loop {r.ratio:g}x slower, PI zeros {r.pi_zero:g}x below",
        f"# crossover, loop delay {r.delay * 1e3:g} ms, phase margin >= {r.pm_min:g} deg in every loop.",
        "",
        "[controller.pid.position]",
    ]
    fmt = ", ".join
    for key in ("kp_pos", "kp_vel", "ki_vel"):
        lines.append(f"{key} = [{fmt(f'{v:.6g}' for v in gv[key])}]")
    lines += ["", "[controller.pid.attitude]"]
    for key in ("kp_att", "kp_rate", "ki_rate"):
        lines.append(f"{key} = [{fmt(f'{v:.6g}' for v in gv[key])}]")
    return "\n".join(lines) + "\n"


def _table(d: Design) -> str:
    rows = [[lp.name, ", ".join(f"{k} {v:.4g}" for k, v in lp.gains.items()), f"{lp.wc_target:.3g}", f"{lp.wc:.3g}",
             fixed(lp.pm, 1), fixed(lp.gm_db, 1, keep_inf=True), f"{lp.rise_time:.3g}", f"{lp.settling_time:.3g}",
             fixed(lp.overshoot, 1)] for lp in d.loops]
    return "\n".join(table(["loop", "gains", "target wc [rad/s]", "wc [rad/s]", "PM [deg]", "GM [dB]", "rise [s]",
                            "settle 2 % [s]", "overshoot [%]"], rows))


def write_report(d: Design, out: Path, figure: bool = True) -> list[Path]:
    """DIR/linear.md, linear.json, pid-designed.toml and (with figure) linear_bode.png."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    doc = {"rule": dataclasses.asdict(d.rule), "mass": d.mass, "motor_tau": d.motor_tau, "meets_rule": d.ok(),
           "loops": [dataclasses.asdict(lp) for lp in d.loops]}
    pj = out / "linear.json"
    pj.write_text(json.dumps(doc, indent=2, default=lambda o: None if o != o or o in (math.inf, -math.inf) else o)
                  + "\n")
    paths.append(pj)
    pm = out / "linear.md"
    verdict = "meets" if d.ok() else "does NOT meet"
    pm.write_text(f"# PID baseline: linear design at hover\n\nRule: {d.rule}\n\n{_table(d)}\n\n"
                  f"Every loop {verdict} the rule (crossover within 1 % of target, PM >= {d.rule.pm_min:g} deg).\n")
    paths.append(pm)
    pp = out / "pid-designed.toml"
    pp.write_text(preset_text(d))
    paths.append(pp)
    if figure:
        paths.append(_bode_figure(d, out / "linear_bode.png"))
    return paths


def bode_curves(d: Design, omega: FloatArray) -> dict[str, npt.NDArray[np.complex128]]:
    """L(j omega) of every designed open loop by label; pitch joins roll ("rate_roll/pitch")
    where the two responses are equal (a symmetric vehicle)."""
    ct = _control()
    loops = d.systems
    names: list[str] = [n for n in ("rate_roll", "rate_pitch", "rate_yaw", "attitude_roll", "attitude_pitch", "attitude_yaw",
                         "velocity_xy", "position_xy", "velocity_z", "position_z") if n in loops]
    resp: dict[str, npt.NDArray[np.complex128]] = {n: np.asarray(ct.frequency_response(loops[n], omega).complex, dtype=np.complex128).ravel()
            for n in names}
    out: dict[str, npt.NDArray[np.complex128]] = {}
    for n in names:
        if n.endswith("_pitch") and n.replace("_pitch", "_roll") in resp and np.allclose(
                resp[n], resp[n.replace("_pitch", "_roll")], rtol=1e-9, atol=0.0):
            continue
        pitch = n.replace("_roll", "_pitch")
        same = n.endswith("_roll") and pitch in resp and np.allclose(resp[n], resp[pitch], rtol=1e-9, atol=0.0)
        out[f"{n}/pitch" if same else n] = resp[n]
    return out


def _bode_figure(d: Design, path: Path) -> Path:
    """Bode plot of :func:`bode_curves`, titled, the legend beside the axes (it covers no curve)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    omega = np.logspace(-2, 3.5, 600)
    fig, (ax_m, ax_p) = plt.subplots(2, 1, figsize=(10, 7), sharex=True, layout="constrained")
    for label, h in bode_curves(d, omega).items():
        ax_m.semilogx(omega, 20 * np.log10(np.abs(h)), label=label)
        ax_p.semilogx(omega, np.degrees(np.unwrap(np.angle(h))), label=label)
    ax_m.axhline(0.0, color="k", lw=0.6, ls="--")
    ax_p.axhline(-180.0, color="k", lw=0.6, ls="--")
    ax_m.set_ylabel("|L(j omega)| [dB]")
    ax_p.set_ylabel("phase of L(j omega) [deg]")
    ax_p.set_xlabel("omega [rad/s]")
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", lw=0.3)
    ax_m.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.suptitle(f"PID baseline: open loops L(s) at hover (m = {d.mass:g} kg), every loop of the cascade")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _print(d: Design, file: Any = None) -> None:
    file = sys.stdout if file is None else file
    print(f"PID baseline, linear design at hover (m = {d.mass:g} kg, rotor lag {d.motor_tau * 1e3:g} ms): "
          f"rule {d.rule}", file=file)
    print(f"{'loop':<15} {'wc [rad/s]':>10} {'PM [deg]':>9} {'GM [dB]':>8} {'rise [s]':>9} {'settle [s]':>10}"
          f" {'OS [%]':>7}  gains", file=file)
    for lp in d.loops:
        gm = fixed(lp.gm_db, 1, keep_inf=True)
        gains = ", ".join(f"{k}={v:.4g}" for k, v in lp.gains.items())
        print(f"{lp.name:<15} {lp.wc:>10.3g} {lp.pm:>9.1f} {gm:>8} {lp.rise_time:>9.3g} {lp.settling_time:>10.3g}"
              f" {lp.overshoot:>7.1f}  {gains}", file=file)
    print(f"rule {'met' if d.ok() else 'NOT met'}: every crossover within 1 % of its target, "
          f"PM >= {d.rule.pm_min:g} deg", file=file)


def setup_parser(p: argparse.ArgumentParser) -> None:
    """``quav-harness linear``: the arguments (see :func:`run`)."""
    p.description = ("Design the PID baseline's gains on eq. (4) linearized at hover (python-control) and print "
                     "every loop's margins and step response.")
    d0 = DesignRule()
    p.add_argument("--wc-rate", type=number(float, 0, lo_closed=False), default=d0.wc_rate, metavar="W",
                   help=f"rate-loop crossover [rad/s] (default {d0.wc_rate:g})")
    p.add_argument("--wc-rate-yaw", type=number(float, 0, lo_closed=False), default=d0.wc_rate_yaw, metavar="W",
                   help=f"yaw rate-loop crossover [rad/s] (default {d0.wc_rate_yaw:g})")
    p.add_argument("--ratio", type=number(float, 2), default=d0.ratio, metavar="R",
                   help=f"crossover ratio between a loop and the one around it (default {d0.ratio:g})")
    p.add_argument("--delay", type=number(float, 0), default=d0.delay, metavar="S",
                   help=f"loop delay [s] (default {d0.delay:g})")
    p.add_argument("--vehicle", default=None, metavar="FILE",
                   help="design for this vehicle (a vehicle file or a shipped vehicle's name, docs/vehicles.md; "
                        "default: the paper's)")
    p.add_argument("--motor-tau", type=number(float, 0, 1), default=0.0, metavar="S",
                   help="the vehicle's rotor lag [s] (default 0: eq. (4)'s instant rotors)")
    p.add_argument("--out", type=out_dir, default=None, metavar="DIR",
                   help="write DIR/linear.md, linear.json, pid-designed.toml and linear_bode.png "
                        "(default: print only)")
    p.add_argument("--no-figures", action="store_true", help="no Bode figure")
    add_quiet(p, "the rule line")
    p.epilog = exit_codes("the design rule is not met (a crossover off its target or a phase margin too small)")


def run(args: argparse.Namespace) -> int:
    """``quav-harness linear``: print margins and rise times; write the report with --out."""
    d0 = DesignRule()
    rule = dataclasses.replace(d0, wc_rate=args.wc_rate, wc_rate_yaw=args.wc_rate_yaw, ratio=args.ratio,
                               delay=args.delay)
    vehicle = None
    try:
        rule.validate()
        if args.vehicle is not None:
            from quav_harness.scenario.sim_config import vehicle_params
            from quav_harness.scenario.vehicle_file import load_vehicle

            vehicle = vehicle_params(load_vehicle(args.vehicle)[0])
    except ValueError as exc:
        print(f"quav-harness linear: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    d = design(rule, vehicle=vehicle, motor_tau=args.motor_tau)
    if args.quiet:
        buf = io.StringIO()
        _print(d, file=buf)
        print(buf.getvalue().splitlines()[-1])
    else:
        _print(d)
    if args.out is not None:
        for path in write_report(d, args.out, figure=not args.no_figures):
            if not args.quiet:
                print(f"wrote {path}")
    return EXIT_OK if d.ok() else EXIT_FAILED
