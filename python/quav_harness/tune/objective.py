"""The objective of ``quav-harness tune``: worst-case margin against accuracy targets.

Per flight (one scenario, the ASMC + ARSMC controller), from the flight's C++ summary
(:func:`measure_summary`; a recording is reduced to the same summary first, :func:`measure_flight`),
every row being a plant step:

Accuracy terms (value / target = the term's *ratio*; <= 1 meets the target):

- ``pos``: max |e_x|, |e_y|, |e_z| [m] over the *quiet* part of the flight: t >=
  ``settle_s`` minus the ``event_window_s`` after each payload step;
- ``att``: max |phi - phi_cmd|, |theta - theta_cmd|, |psi - psi_d| [deg], quiet part;
- ``mass``: max |m_hat - m| [kg], quiet part;
- ``drop_z``: per payload step of |dm| kg at t_k, max |e_z| over [t_k, t_k +
  event_window_s] divided by |dm| [m/kg] (the paper's 0.14 m for 0.5 kg is
  0.28 m/kg);
- ``yaw_rise``: 10-90 % rise time [s] of psi to a constant psi_d;
- ``yaw_overshoot``: max over the flight of psi past psi_d [deg].

Constraints (value / limit = the constraint's *usage*; <= 1 is feasible):

- ``thrust``: max U1 / (``thrust_ratio`` m(0) g);
- ``torque_U2``, ``torque_U3``, ``torque_U4``: max |U_i| for t >= ``torque_skip_s``
  over ``torque_max``;
- ``chatter_U2`` .. ``chatter_U4``: sign reversals per second of the step-to-step
  increment of U_i, counting only increments larger than ``chatter_deadband`` times
  the torque limit (a smooth torque has none; a torque that flips every step has one
  per step), over ``chatter_max_per_s``;
- ``rotor_clip``: on the rigid-body plant (``[plant] model = "rigid_body"``), the share
  of plant steps in which a rotor-speed command was clipped, over ``rotor_clip_max``
  (gains that keep the rotors on their stops are not flyable, whatever the errors).
- ``mc_flies``, ``mc_diverges`` (the Monte Carlo term, ``[monte_carlo]`` with ``samples`` >
  0, :class:`MonteCarloTerm`): the trial's gains fly a fixed set of draws of the robustness
  study's distribution (common random numbers: the same draws for every trial, from a seed
  the evaluation does not use); usage = (1 - fly rate) / (1 - ``fly_min``) and divergence
  share / ``diverge_max``. A Monte Carlo flight that diverges is counted, not pruned.

Aggregate over every flight of a trial (:func:`aggregate`)::

    worst  = max over (flight, term) of ratio
    margin = 1 - worst                       (>= 0: every target met)
    J      = worst + tie_weight * mean(ratio) + penalty * sum over (flight, constraint) max(0, usage - 1)

``J`` is minimised. Terms listed in ``hard`` (e.g. ``yaw_overshoot`` when tuning for
the fastest yaw) leave the max and become constraints (usage = their ratio). A flight
that diverges makes the trial pruned (not scored).
Every number is configurable in an objective file (``--objective FILE.toml``,
see :func:`load_objective`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from quav_harness.common.errors import InputError
from quav_harness.common.toml_files import TomlFileError, read_toml
from quav_harness.flight.flight_summary import summary_of_recording
from quav_harness.flight.metrics import bang_bang_rise_time

__all__ = [
    "TERMS",
    "CONSTRAINTS",
    "ObjectiveError",
    "Targets",
    "Constraints",
    "Objective",
    "MonteCarloTerm",
    "FlightEval",
    "TrialEval",
    "load_objective",
    "for_vehicle",
    "measure_flight",
    "measure_summary",
    "summary_params",
    "aggregate",
    "monte_carlo_flight",
    "bang_bang_rise_time",
]


#: Accuracy terms, in report order.
TERMS: tuple[str, ...] = ("pos", "att", "mass", "drop_z", "yaw_rise", "yaw_overshoot")
#: Constraints, in report order.
CONSTRAINTS: tuple[str, ...] = ("thrust", "torque_U2", "torque_U3", "torque_U4", "chatter_U2", "chatter_U3",
                                "chatter_U4", "mc_flies", "mc_diverges")
UNITS: dict[str, str] = {"pos": "m", "att": "deg", "mass": "kg", "drop_z": "m/kg", "yaw_rise": "s",
                         "yaw_overshoot": "deg", "thrust": "N", "torque_U2": "N m", "torque_U3": "N m",
                         "torque_U4": "N m", "chatter_U2": "1/s", "chatter_U3": "1/s", "chatter_U4": "1/s",
                         "mc_flies": "share", "mc_diverges": "share"}


class ObjectiveError(InputError):
    """An objective file is invalid (one line naming the key)."""


@dataclass(frozen=True)
class Targets:
    """Accuracy targets (the paper's claims; docs/tuning.md)."""

    settle_s: float = 5.0              #: quiet part starts here [s]
    event_window_s: float = 3.0        #: window after each payload step [s] (10-13 s, 20-23 s in case 2)
    pos_m: float = 0.02                #: case 1: max position error after 5 s
    att_deg: float = 0.03              #: case 1: max angle error after 5 s
    mass_kg: float = 0.08              #: case 1: mass-estimate error
    drop_z_m_per_kg: float = 0.28      #: case 2: 0.14 m for a 0.5 kg drop
    yaw_rise_s: float = 0.4            #: 10-90 % rise to psi_d
    yaw_overshoot_deg: float = 1.0     #: overshoot of the yaw step


@dataclass(frozen=True)
class Constraints:
    """Flyability limits."""

    thrust_ratio: float = 2.0                                  #: max U1 <= thrust_ratio * m(0) g
    #: |U2|, |U3|, |U4| [N m]: the paper vehicle's; not given in the objective file, they are scaled
    #: to the tuned scenarios' vehicle (:func:`for_vehicle`)
    torque_max: tuple[float, float, float] = (1.0, 1.0, 0.3)
    torque_skip_s: float = 0.05                                #: torque peaks counted from here [s]
    chatter_deadband: float = 1e-4                             #: increments below this x torque limit are ignored
    chatter_max_per_s: float = 20.0                            #: allowed reversals per second per torque
    rotor_clip_max: float = 0.02                               #: rigid body: share of steps with a rotor clipped


@dataclass(frozen=True)
class MonteCarloTerm:
    """``[monte_carlo]``: the robustness study's draws that every trial flies (off with 0 samples)."""

    samples: int = 0                   #: draws per trial (0: no Monte Carlo term)
    seed: int = 1                      #: their seed (keep it apart from the seeds the result is judged at)
    motor_tau_max: float = 0.05        #: rotor lag uniform in [0, motor_tau_max] s on the rigid body
    fly_min: float = 0.95              #: the fly rate a feasible trial reaches
    diverge_max: float = 0.01          #: the divergence share a feasible trial stays within
    preset: str = ""                   #: overlaid on every draw before the trial's gains (fixed settings; "": none)

    def validate(self) -> None:
        if not (isinstance(self.samples, int) and 0 <= self.samples <= 100000):
            raise ObjectiveError(f"monte_carlo.samples = {self.samples!r} is outside the allowed range [0, 100000]")
        if not (0.0 <= self.motor_tau_max <= 0.5):
            raise ObjectiveError(f"monte_carlo.motor_tau_max = {self.motor_tau_max!r} is outside the allowed range "
                                 "[0, 0.5]")
        if not (0.0 < self.fly_min < 1.0):
            raise ObjectiveError(f"monte_carlo.fly_min = {self.fly_min!r} is outside the allowed range (0, 1)")
        if not (0.0 < self.diverge_max <= 1.0):
            raise ObjectiveError(f"monte_carlo.diverge_max = {self.diverge_max!r} is outside the allowed range (0, 1]")


@dataclass(frozen=True)
class Objective:
    targets: Targets = field(default_factory=Targets)
    constraints: Constraints = field(default_factory=Constraints)
    terms: tuple[str, ...] = TERMS     #: which accuracy terms count
    hard: tuple[str, ...] = ()         #: terms treated as constraints (ratio <= 1), not in the max
    tie_weight: float = 0.05           #: weight of the mean ratio (breaks ties of the max)
    penalty: float = 10.0              #: weight of the summed constraint excess
    prune_pos_err_m: float = 2.0       #: a tuning flight stops (trial pruned) beyond these
    prune_tilt_rad: float = 1.2
    prune_rate_rad_s: float = 50.0
    #: ``[relaxed]``: term -> the most a --relaxed scenario's target of that term is loosened,
    #: whatever its factor (e.g. mass = 3.75: m_hat within 0.3 kg however loose the rest)
    relaxed_max: tuple[tuple[str, float], ...] = ()
    monte_carlo: MonteCarloTerm = field(default_factory=MonteCarloTerm)
    #: False when the objective file gives ``constraints.torque_max`` (then it is used as given)
    torque_from_vehicle: bool = True

    def relax_of(self, term: str, factor: float) -> float:
        """The factor a relaxed scenario's ``term`` target is loosened by: ``factor``, capped by ``[relaxed]``."""
        return min(factor, dict(self.relaxed_max).get(term, math.inf))


@dataclass
class FlightEval:
    """One flight's terms and constraints (values in the units of :data:`UNITS`)."""

    scenario: str
    values: dict[str, float | None]      #: term -> value (None: does not apply, e.g. no payload step)
    ratios: dict[str, float]             #: term -> value / target (applicable, counted terms only)
    usage: dict[str, float]              #: constraint -> value / limit
    constraint_values: dict[str, float]  #: constraint -> value
    details: dict[str, Any] = field(default_factory=dict)


@dataclass
class TrialEval:
    flights: list[FlightEval]
    objective: float
    worst: float
    margin: float
    worst_term: str            #: "<scenario>:<term>"
    violation: float           #: sum of max(0, usage - 1)
    binding_constraint: str    #: "<scenario>:<constraint>" with the largest usage
    max_usage: float

    @property
    def feasible(self) -> bool:
        return self.violation <= 0.0

    def flat(self) -> dict[str, float | None]:
        """Every value as ``v:<scenario>:<term>`` / ``c:<scenario>:<constraint>`` (for storage)."""
        out: dict[str, float | None] = {}
        for f in self.flights:
            for k, v in f.values.items():
                out[f"v:{f.scenario}:{k}"] = v
            for k, v in f.constraint_values.items():
                out[f"c:{f.scenario}:{k}"] = v
        return out


# --------------------------------------------------------------------------------------
# Objective file
# --------------------------------------------------------------------------------------


def _section(cls: type, data: Mapping[str, Any], where: str) -> Any:
    fields = {f.name: f for f in dataclasses.fields(cls)}
    kw: dict[str, Any] = {}
    for k, v in data.items():
        if k not in fields:
            raise ObjectiveError(f"unknown key '{where}.{k}'; allowed keys: " + ", ".join(fields))
        default = getattr(cls(), k)
        if isinstance(default, tuple):
            if k in ("terms", "hard"):
                if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
                    raise ObjectiveError(f"{where}.{k} must be a list of term names")
                bad = [x for x in v if x not in TERMS]
                if bad or (not v and k == "terms"):
                    raise ObjectiveError(f"{where}.{k} = {v!r}: choose a{' non-empty' if k == 'terms' else ''} "
                                         "subset of " + ", ".join(TERMS))
                kw[k] = tuple(v)
                continue
            if not isinstance(v, list) or len(v) != len(default) or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
                raise ObjectiveError(f"{where}.{k} must be an array of {len(default)} numbers")
            vals = tuple(float(x) for x in v)
            if not all(math.isfinite(x) and x > 0 for x in vals):
                raise ObjectiveError(f"{where}.{k} = {list(vals)} must be positive")
            kw[k] = vals
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ObjectiveError(f"{where}.{k} = {v!r} must be a number")
        fv = float(v)
        nonneg = k in ("tie_weight", "penalty", "torque_skip_s", "settle_s", "event_window_s", "chatter_deadband")
        if not math.isfinite(fv) or fv < 0 or (fv == 0 and not nonneg):
            raise ObjectiveError(f"{where}.{k} = {v!r} is outside the allowed range "
                                 + ("[0, inf)" if nonneg else "(0, inf)"))
        kw[k] = fv
    return cls(**kw)


def load_objective(path: str | Path | None) -> Objective:
    """The default objective, or one read from a TOML file with tables ``[targets]``,
    ``[constraints]`` and ``[objective]`` (keys: the fields of :class:`Targets`,
    :class:`Constraints`, :class:`Objective`)."""
    if path is None:
        return Objective()
    p = Path(path)
    try:
        data = read_toml(p, "objective")
    except TomlFileError as exc:
        raise ObjectiveError(str(exc)) from None
    bad = [k for k in data if k not in ("targets", "constraints", "objective", "relaxed", "monte_carlo")]
    if bad:
        raise ObjectiveError(f"{p}: unknown table [{bad[0]}]; allowed: [targets], [constraints], [objective], "
                             "[relaxed], [monte_carlo]")
    try:
        t = _section(Targets, data.get("targets", {}), "targets")
        c = _section(Constraints, data.get("constraints", {}), "constraints")
        o = data.get("objective", {})
        obj_fields = {f.name for f in dataclasses.fields(Objective)} - {"targets", "constraints", "monte_carlo"}
        bad_o = [k for k in o if k not in obj_fields]
        if bad_o:
            raise ObjectiveError(f"unknown key 'objective.{bad_o[0]}'; allowed keys: " + ", ".join(sorted(obj_fields)))
        base = _section(_ObjectiveScalars, o, "objective")
        if set(base.hard) - set(base.terms):
            raise ObjectiveError(f"objective.hard = {list(base.hard)} must be a subset of objective.terms")
        if not set(base.terms) - set(base.hard):
            raise ObjectiveError("objective.hard takes every term: leave at least one term to minimise")
        caps = []
        for k, v in data.get("relaxed", {}).items():
            if k not in TERMS:
                raise ObjectiveError(f"unknown key 'relaxed.{k}'; allowed keys: " + ", ".join(TERMS))
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v >= 1):
                raise ObjectiveError(f"relaxed.{k} = {v!r} is outside the allowed range [1, inf)")
            caps.append((k, float(v)))
        mc = _monte_carlo(data.get("monte_carlo", {}))
    except ObjectiveError as exc:
        raise ObjectiveError(f"{p}: {exc}") from None
    return Objective(targets=t, constraints=c, relaxed_max=tuple(caps), monte_carlo=mc,
                     torque_from_vehicle="torque_max" not in data.get("constraints", {}), **dataclasses.asdict(base))


def for_vehicle(objective: Objective, vehicles: Sequence[Any]) -> Objective:
    """``objective`` with its torque limits scaled from the paper's vehicle to the tuned scenarios'
    (``vehicles``: their ``[vehicle]`` sections), as the realistic limits are
    (:func:`quav_harness.scenario.vehicle.scale_limits`: the weight ratio, times the arm ratio for
    roll and pitch); unchanged when the objective file gives them or the vehicle is the paper's.
    ObjectiveError when the scenarios' vehicles would need different limits."""
    from quav_harness.scenario.vehicle import scale_limits

    if not objective.torque_from_vehicle or not vehicles:
        return objective
    base = {"controller": {"actuator": {"torque_max": list(objective.constraints.torque_max)}}}
    scaled = {tuple(scale_limits(base, v)["controller"]["actuator"]["torque_max"]) for v in vehicles}
    if len(scaled) > 1:
        raise ObjectiveError("the tuned scenarios fly vehicles that need different torque limits: give "
                             "constraints.torque_max in an objective file")
    tm = scaled.pop()
    return dataclasses.replace(objective, constraints=dataclasses.replace(objective.constraints, torque_max=tm))


def _monte_carlo(data: Mapping[str, Any]) -> MonteCarloTerm:
    """``[monte_carlo]``: each key of :class:`MonteCarloTerm`, of its type, in its range."""
    d0 = MonteCarloTerm()
    kw: dict[str, Any] = {}
    for k, v in data.items():
        if not hasattr(d0, k):
            raise ObjectiveError(f"unknown key 'monte_carlo.{k}'; allowed keys: "
                                 + ", ".join(f.name for f in dataclasses.fields(MonteCarloTerm)))
        want = type(getattr(d0, k))
        ok = isinstance(v, str) if want is str else (
            isinstance(v, int) and not isinstance(v, bool) if want is int else
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v))
        if not ok:
            raise ObjectiveError(f"monte_carlo.{k} = {v!r} must be a {want.__name__}")
        kw[k] = float(v) if want is float else v
    mc = MonteCarloTerm(**kw)
    mc.validate()
    return mc


@dataclass(frozen=True)
class _ObjectiveScalars:
    terms: tuple[str, ...] = TERMS
    hard: tuple[str, ...] = ()
    tie_weight: float = 0.05
    penalty: float = 10.0
    prune_pos_err_m: float = 2.0
    prune_tilt_rad: float = 1.2
    prune_rate_rad_s: float = 50.0


# --------------------------------------------------------------------------------------
# Measurements
# --------------------------------------------------------------------------------------


def measure_flight(cols: Mapping[str, Any], scenario: str, gravity: float, objective: Objective) -> FlightEval:
    """:func:`measure_summary` of a recorded flight (its columns at every plant step): the recording
    reduced to the batch summary (:func:`~quav_harness.flight.flight_summary.summary_of_recording`)
    and scored by the one objective."""
    summ = summary_of_recording(cols, summary_params(objective))
    return measure_summary(summ, 0, scenario, gravity, objective)


def summary_params(objective: Objective) -> Any:
    """The ``quavctl.SummaryParams`` of the objective's windows, deadbands and skipped start."""
    import quavctl

    tg, cs = objective.targets, objective.constraints
    return quavctl.SummaryParams(settle_s=tg.settle_s, event_window_s=tg.event_window_s, mass_step_min=0.01,
                                 torque_skip_s=cs.torque_skip_s,
                                 chatter_deadband=np.asarray(cs.torque_max, dtype=float) * cs.chatter_deadband)


def measure_summary(summ: Mapping[str, Any], i: int, scenario: str, gravity: float, objective: Objective
                    ) -> FlightEval:
    """The terms and constraints of flight ``i`` of ``quavctl.simulate_batch(..., summary=summary_params(objective))``
    (module doc; the one definition: a recording is scored through :func:`measure_flight`)."""
    tg, cs = objective.targets, objective.constraints
    if int(summ["rows"][i]) < 2:
        raise ValueError(f"{scenario}: the recording has {int(summ['rows'][i])} samples; a flight needs at least 2")
    if int(summ["steps_dropped"][i]):
        raise ValueError(f"{scenario}: more payload steps than a summary keeps "
                         f"({int(summ['n_steps'][i]) + int(summ['steps_dropped'][i])})")
    n_steps = int(summ["n_steps"][i])
    steps = [(float(summ["step_t"][i][k]), float(summ["step_dm"][i][k])) for k in range(n_steps)]
    values: dict[str, float | None] = {k: None for k in TERMS}
    details: dict[str, Any] = {"mass_steps": steps}
    if int(summ["rows_quiet"][i]):
        pos = [float(v) for v in summ["max_abs_pos_err_quiet"][i]]
        att = [float(np.degrees(v)) for v in summ["max_abs_att_err_quiet"][i]]
        values["pos"] = max(pos)
        values["att"] = max(att)
        values["mass"] = float(summ["max_abs_mass_err_quiet"][i])
        details["pos_xyz_m"] = pos
        details["att_deg"] = att
        details["mass_floor_kg"] = float(summ["max_abs_m_dist_z_quiet"][i]) / gravity
    drops = []
    for j, (ts, dm) in enumerate(steps):
        z = float(summ["step_max_abs_ez"][i][j])
        drops.append({"t": ts, "dm_kg": dm, "max_abs_ez_m": z, "m_per_kg": z / dm})
    if drops:
        values["drop_z"] = max(d["m_per_kg"] for d in drops)
        details["drops"] = drops
    step = float(summ["yaw_step"][i])
    if bool(summ["yaw_const_ref"][i]) and abs(step) > 1e-6:
        t10, t90 = float(summ["yaw_t10"][i]), float(summ["yaw_t90"][i])
        rt = t90 - t10 if math.isfinite(t90) and math.isfinite(t10) else None
        values["yaw_rise"] = float(summ["t_end"][i]) if rt is None else rt  # never reached 90 %: the whole flight
        values["yaw_overshoot"] = max(0.0, float(np.degrees(summ["yaw_overshoot"][i])))
        details["yaw_reached_90pct"] = rt is not None
    ratios: dict[str, float] = {}
    target_of = {"pos": tg.pos_m, "att": tg.att_deg, "mass": tg.mass_kg, "drop_z": tg.drop_z_m_per_kg,
                 "yaw_rise": tg.yaw_rise_s, "yaw_overshoot": tg.yaw_overshoot_deg}
    for k in objective.terms:
        v = values[k]
        if v is not None:
            ratios[k] = v / target_of[k]
    cvals: dict[str, float] = {}
    usage: dict[str, float] = {}
    m0 = float(summ["m0"][i])
    cvals["thrust"] = float(summ["max_u1"][i])
    usage["thrust"] = cvals["thrust"] / (cs.thrust_ratio * m0 * gravity)
    if not int(summ["rows_torque"][i]):
        raise ValueError(f"{scenario}: no row after torque_skip_s = {cs.torque_skip_s:g} s")
    details["peak_torque_incl_start_Nm"] = [float(v) for v in summ["peak_abs_u"][i][1:]]
    span = float(summ["torque_span_s"][i])
    for j, u in enumerate(("U2", "U3", "U4")):
        cvals[f"torque_{u}"] = float(summ["peak_abs_torque_late"][i][j])
        usage[f"torque_{u}"] = cvals[f"torque_{u}"] / cs.torque_max[j]
        rev = int(summ["chatter_reversals"][i][j])
        cvals[f"chatter_{u}"] = float(rev) / span if span > 0 and rev else 0.0
        usage[f"chatter_{u}"] = cvals[f"chatter_{u}"] / cs.chatter_max_per_s
    return FlightEval(scenario, values, ratios, usage, cvals, details)


def monte_carlo_flight(flies: int, diverges: int, n: int, mc: MonteCarloTerm) -> FlightEval:
    """The Monte Carlo term as a pseudo-flight ``monte-carlo`` with the two constraints (module doc)."""
    rate, div = flies / n, diverges / n
    return FlightEval("monte-carlo", values={}, ratios={},
                      usage={"mc_flies": (1.0 - rate) / (1.0 - mc.fly_min), "mc_diverges": div / mc.diverge_max},
                      constraint_values={"mc_flies": rate, "mc_diverges": div},
                      details={"mc_samples": n, "mc_flies": flies, "mc_diverges": diverges})


def aggregate(flights: Sequence[FlightEval], objective: Objective) -> TrialEval:
    """Combine flights into the trial's objective (module doc)."""
    hard = set(objective.hard)
    pairs = [(f"{f.scenario}:{k}", r) for f in flights for k, r in f.ratios.items() if k not in hard]
    if not pairs:
        raise ValueError("no accuracy term applies to these flights: nothing to tune for")
    worst_term, worst = max(pairs, key=lambda kv: kv[1])
    mean = float(np.mean([r for _, r in pairs]))
    uses = [(f"{f.scenario}:{k}", u) for f in flights for k, u in f.usage.items()]
    uses += [(f"{f.scenario}:{k}", r) for f in flights for k, r in f.ratios.items() if k in hard]
    violation = float(sum(max(0.0, u - 1.0) for _, u in uses))
    bind, max_use = max(uses, key=lambda kv: kv[1]) if uses else ("", 0.0)
    j = worst + objective.tie_weight * mean + objective.penalty * violation
    if not math.isfinite(j):
        j = math.inf
    return TrialEval(list(flights), float(j), float(worst), float(1.0 - worst), worst_term, violation, bind,
                     float(max_use))
