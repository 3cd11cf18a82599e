"""The flights of a tuning trial: the scenarios prepared for tuning and their scores.

:func:`prepare_scenarios` loads the scenarios (a file or a shipped one by name) with the
tuning overrides and pruning limits; :func:`evaluate_gains` flies them with one set of
gains as one batch in summary mode and scores them (:mod:`quav_harness.tune.objective`);
:func:`fly_monte_carlo` adds the Monte Carlo term.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quav_harness.common.errors import InputError
from quav_harness.scenario.files import builtin_scenario, load_scenario, resolve_scenario
from quav_harness.scenario.overlay import overlay_scenario
from quav_harness.scenario.schema import Scenario
from quav_harness.scenario.sim_config import to_sim_config
from quav_harness.studies.robustness import StudySettings, draw_samples, fly_draws
from quav_harness.tune.objective import (
    FlightEval,
    Objective,
    TrialEval,
    aggregate,
    measure_summary,
    monte_carlo_flight,
    summary_params,
)

__all__ = ['TuneError', 'FlightDiverged', 'TuneScenario', 'prepare_scenarios', 'evaluate_gains', 'fly_monte_carlo', 'CONTROLLER']

#: The law the tuner tunes (the paper's controller 3).
CONTROLLER = "asmc-arsmc"



class TuneError(InputError):
    """Invalid tuning input (one line)."""


class FlightDiverged(RuntimeError):
    def __init__(self, scenario: str, t: float | None, reason: str) -> None:
        self.scenario, self.time, self.reason = scenario, t, reason
        at = "n/a" if t is None else f"{t:.3f}"
        super().__init__(f"{scenario} diverged at t = {at} s ({reason})")


@dataclass(frozen=True)
class TuneScenario:
    """A scenario prepared for tuning flights: step-rate recording, pruning limits, overrides."""

    label: str
    source: str
    scenario: Scenario
    gravity: float
    relax: float = 1.0  #: accuracy ratios are divided by this (``--relaxed``: targets relax times looser)


def _builtin_or_file(arg: str) -> Scenario:
    """A scenario argument: a file, or a shipped case or hold-out by name (scenario.files.resolve_scenario)."""
    p = Path(arg)
    if not p.exists() and p.name.removesuffix(".toml") in ("case1", "case2", "case3"):
        return builtin_scenario(int(p.name.removesuffix(".toml")[-1]))  # parsed once per process
    return load_scenario(resolve_scenario(arg))


def _relaxed_factor(arg: str, default: float) -> tuple[str, float]:
    """``FILE.toml@K`` -> (FILE.toml, K); a bare file takes ``default`` (--relax)."""
    path, at, k = arg.rpartition("@")
    if not at or Path(arg).exists():
        return arg, default
    try:
        factor = float(k)
    except ValueError:
        raise TuneError(f"--relaxed {arg}: the factor after '@' must be a number >= 1") from None
    if not (math.isfinite(factor) and factor >= 1):
        raise TuneError(f"--relaxed {arg}: factor {factor:g} is outside the allowed range [1, inf)")
    return path, factor


def prepare_scenarios(
    paths: Sequence[str],
    objective: Objective,
    dt: float | None = None,
    duration: float | None = None,
    disturbance: str | None = None,
    disturbance_scale: float | None = None,
    relaxed: Sequence[str] = (),
    relax: float = 1.0,
) -> list[TuneScenario]:
    """Load the scenarios (paths, or ``case1``..``case3`` for the shipped ones) for tuning flights.

    ``relaxed`` scenarios are flown after ``paths`` and scored against targets ``relax``
    times looser (their accuracy ratios divided by ``relax``; constraints and pruning as
    for every flight): e.g. 50 ms of motor lag, where the paper's claims are out of reach
    but the gains must still fly well. ``FILE.toml@K`` gives one file its own factor K;
    the objective's ``[relaxed]`` table caps the factor per term (:meth:`Objective.relax_of`).
    Raises TuneError for an empty list or a bad factor and ScenarioError for a bad file.
    """
    if not paths:
        raise TuneError("no scenario given: list at least one SCENARIO.toml (or case1, case2, case3)")
    if dt is not None and not (math.isfinite(dt) and 0 < dt <= 0.01):
        raise TuneError(f"--dt = {dt:g} is outside the allowed range (0, 0.01]")
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise TuneError(f"--duration = {duration:g} is outside the allowed range (0, inf)")
    if not (math.isfinite(relax) and relax >= 1):
        raise TuneError(f"--relax = {relax:g} is outside the allowed range [1, inf)")
    out: list[TuneScenario] = []
    seen: dict[str, int] = {}
    for arg, factor in [(a, 1.0) for a in paths] + [_relaxed_factor(a, relax) for a in relaxed]:
        sc = _builtin_or_file(arg)
        sim = sc.sim
        step = sim.dt if dt is None else dt
        sim = dataclasses.replace(sim, dt=step, record_interval=step,
                                  duration=sim.duration if duration is None else duration)
        lim = sc.limits
        lim = dataclasses.replace(lim, max_pos_err=min(lim.max_pos_err, objective.prune_pos_err_m),
                                  max_tilt=min(lim.max_tilt, objective.prune_tilt_rad),
                                  max_rate=min(lim.max_rate, objective.prune_rate_rad_s))
        dist = sc.disturbance
        if disturbance is not None:
            dist = dataclasses.replace(dist, kind=disturbance)
        if disturbance_scale is not None:
            dist = dataclasses.replace(dist, scale=disturbance_scale)
        sc = dataclasses.replace(sc, sim=sim, limits=lim, disturbance=dist, controllers=(CONTROLLER,))
        n = seen.get(sc.name, 0)
        seen[sc.name] = n + 1
        label = sc.name if n == 0 else f"{sc.name}-{n + 1}"
        to_sim_config(sc, CONTROLLER)  # validate before any flight
        out.append(TuneScenario(label, str(arg), sc, float(sc.vehicle.gravity), factor))
    return out


def _scored(f: FlightEval, ts: TuneScenario, objective: Objective, plant_steps: int, clip_steps: int) -> FlightEval:
    """``f`` with the rigid body's rotor-clip constraint and a --relaxed scenario's looser targets."""
    if ts.scenario.plant.model == "rigid_body":  # share of plant steps with a rotor command clipped
        share = clip_steps / plant_steps if plant_steps else 0.0
        f.constraint_values["rotor_clip"] = share
        f.usage["rotor_clip"] = share / objective.constraints.rotor_clip_max
    if ts.relax != 1.0:
        f.ratios = {k: r / objective.relax_of(k, ts.relax) for k, r in f.ratios.items()}
    return f


def evaluate_gains(overlay: Mapping[str, Any], scenarios: Sequence[TuneScenario], objective: Objective,
                   jobs: int = 1) -> TrialEval:
    """Fly every scenario with the gains and aggregate; FlightDiverged on divergence.

    The flights run as one batch on ``jobs`` C++ threads (``quavctl.simulate_batch``) in
    summary mode: the objective's numbers are reduced while each flight runs
    (:func:`~quav_harness.tune.objective.measure_summary`), so a trial holds no recording. A flight with a non-finite measured value counts as diverged.
    """
    import quavctl

    configs = []
    for ts in scenarios:
        sc = overlay_scenario(ts.scenario, dict(overlay), "gains") if overlay else ts.scenario
        configs.append(to_sim_config(sc, CONTROLLER))
    summ = quavctl.simulate_batch(configs, threads=max(1, min(jobs, len(configs))),
                                  summary=summary_params(objective))
    flights = []
    for i, ts in enumerate(scenarios):
        if bool(summ["diverged"][i]):
            raise FlightDiverged(ts.label, float(summ["divergence_time"][i]), str(summ["divergence_reason"][i]))
        used = ("max_abs_pos_err_quiet", "max_abs_att_err_quiet", "max_abs_mass_err_quiet", "max_abs_m_dist_z_quiet",
                "yaw_overshoot", "max_u1", "peak_abs_u", "peak_abs_torque_late")
        vals = np.concatenate([np.ravel(np.asarray(summ[k][i], dtype=float)) for k in used]
                              + [np.asarray(summ["step_max_abs_ez"][i][: int(summ["n_steps"][i])], dtype=float)])
        if bool(summ["nonfinite_u"][i]) or np.any(np.isnan(vals)) or np.any(vals == math.inf):
            raise FlightDiverged(ts.label, None, "non-finite recording")
        flights.append(_scored(measure_summary(summ, i, ts.label, ts.gravity, objective), ts, objective,
                               int(summ["plant_steps"][i]), int(summ["rotor_clip_steps"][i])))
    if objective.monte_carlo.samples > 0:
        flights.append(fly_monte_carlo(overlay, objective, jobs))
    return aggregate(flights, objective)


def fly_monte_carlo(overlay: Mapping[str, Any], objective: Objective, jobs: int = 1) -> FlightEval:
    """The Monte Carlo term (objective.py): ``objective.monte_carlo``'s draws of the robustness
    study (quav_harness.studies.robustness), the same for every trial, flown by the ARSMC
    cascade with the trial's gains over the term's preset."""
    mc = objective.monte_carlo
    st = StudySettings(samples=mc.samples, seed=mc.seed, controllers=(CONTROLLER,), preset=mc.preset or None,
                       motor_tau_max=mc.motor_tau_max)
    recs = fly_draws(overlay, _draws(mc.samples, mc.seed, mc.motor_tau_max), st, CONTROLLER, threads=jobs)
    return monte_carlo_flight(sum(r.outcome == "flies" for r in recs), sum(r.outcome == "diverges" for r in recs),
                              len(recs), mc)


@functools.lru_cache(maxsize=4)
def _draws(n: int, seed: int, motor_tau_max: float) -> tuple[Any, ...]:
    """The term's draws, made once per process (every trial flies the same ones)."""
    return tuple(draw_samples(n, seed, motor_tau_max))


