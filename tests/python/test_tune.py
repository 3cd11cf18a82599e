"""`quav-harness tune`: objective, search space, presets, a small study, the tuned preset, bad input.

The objective's numbers are checked against signals whose answer is known in closed
form; the small study flies real (shortened, coarse-step) flights and must beat both
its own first trial and the scenarios' own gains; the shipped preset is flown at the
plant step of the paper (dt = 1e-4 s) and must meet the targets that docs/tuning.md
says it meets, with the numbers that docs/tuning.md prints.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from quav_harness import cli
from quav_harness.flight.metrics import step_response
from quav_harness.scenario.files import builtin_preset_path, builtin_scenario, load_scenario
from quav_harness.scenario.overlay import apply_preset, overlay_scenario
from quav_harness.scenario.schema import ScenarioError
from quav_harness.scenario.sim_config import to_sim_config
from quav_harness.tune.objective import (
    Objective,
    ObjectiveError,
    aggregate,
    bang_bang_rise_time,
    load_objective,
    measure_flight,
)
from quav_harness.tune.space import (
    DEFAULT_SPACE,
    SpaceError,
    apply_bound_args,
    apply_fix_args,
    load_space,
    overlay_from_values,
    preset_toml,
    values_from_scenario,
)

try:
    import quavctl

    HAVE_EXT = hasattr(quavctl, "simulate")
except ImportError:  # pragma: no cover
    HAVE_EXT = False
needs_ext = pytest.mark.skipif(not HAVE_EXT, reason="the quavctl extension is not built")
try:
    import cmaes  # noqa: F401  (Optuna's CMA-ES sampler, the default of tune)
    import optuna  # noqa: F401

    HAVE_OPTUNA = True
except ImportError:  # pragma: no cover
    HAVE_OPTUNA = False
needs_optuna = pytest.mark.skipif(not HAVE_OPTUNA, reason="optuna and cmaes are not installed")

ROOT = Path(__file__).resolve().parents[2]
SCEN_DIR = ROOT / "python" / "quav_harness" / "scenario" / "cases"
HOLDOUTS = sorted(SCEN_DIR.glob("holdout_*.toml"))


def command() -> list[str]:
    script = Path(sys.executable).parent / "quav-harness"
    return [str(script)] if script.exists() else [sys.executable, "-m", "quav_harness.cli"]


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(command() + list(args), capture_output=True, text=True, timeout=600)


# ----------------------------------------------------------------- objective on known signals

def _flight(dt: float = 1e-3, duration: float = 20.0) -> dict[str, np.ndarray]:
    """A synthetic flight whose terms are known in closed form."""
    t = np.round(np.arange(0.0, duration + dt / 2, dt), 12)
    n = t.size
    z = np.zeros(n)
    c = {k: z.copy() for k in ("x", "y", "z", "x_d", "y_d", "z_d", "phi", "theta", "phi_cmd", "theta_cmd", "dist_z")}
    c["t"] = t
    # position error: x 0.01 sin(t) everywhere; z error 0.05 for 1 s after the drop at 10 s
    c["x"] = 0.01 * np.sin(t)
    c["z"] = np.where((t >= 10.0) & (t < 11.0), 0.05, 0.0)
    # attitude: phi error 1e-4 rad
    c["phi"] = np.full(n, 1e-4)
    # yaw: linear ramp from 0 to pi/6 over 1 s, then 1.5 deg overshoot at 3 s, then on target
    psi_d = math.pi / 6
    psi = np.minimum(t, 1.0) * psi_d
    psi = np.where((t >= 3.0) & (t < 3.5), psi_d + math.radians(1.5), psi)
    c["psi"], c["psi_d"] = psi, np.full(n, psi_d)
    # mass: 2 kg, a 0.5 kg drop at 10 s; estimate 0.03 kg high except 1 s after the drop (0.5 kg off)
    c["m"] = np.where(t < 10.0, 2.0, 1.5)
    c["m_hat"] = c["m"] + np.where((t >= 10.0) & (t < 11.0), 0.5, 0.03)
    # inputs: U1 peaks at 30 N; U2 flips every sample by 1e-2 N m from 15 s on; U3 smooth; U4 spikes at t = 0
    c["U1"] = 19.6 + 10.4 * np.exp(-t)
    c["U2"] = np.where(t >= 15.0, 1e-2 * (-1.0) ** np.arange(n), 0.0)
    c["U3"] = 0.2 * np.sin(t)
    c["U4"] = np.where(t < 0.01, 5.0, 0.1 * np.cos(t))
    return c


def test_measure_flight_terms_match_closed_forms() -> None:
    c = _flight()
    f = measure_flight(c, "syn", 9.8, Objective())
    assert f.details["mass_steps"] == [(10.0, 0.5)]
    # quiet part: t >= 5 s without [10, 13]: max |e_x| = 0.01 (sin reaches 1 there), z error excluded
    assert f.values["pos"] == pytest.approx(0.01, rel=1e-4)
    assert f.values["att"] == pytest.approx(math.degrees(1e-4), rel=1e-9)
    assert f.values["mass"] == pytest.approx(0.03, rel=1e-9)
    # the drop window: 0.05 m for a 0.5 kg drop = 0.1 m/kg
    assert f.values["drop_z"] == pytest.approx(0.1, rel=1e-9)
    # ramp: 10 % at 0.1 s, 90 % at 0.9 s
    assert f.values["yaw_rise"] == pytest.approx(0.8, abs=2e-3)
    assert f.values["yaw_overshoot"] == pytest.approx(1.5, rel=1e-6)
    assert f.ratios["yaw_overshoot"] == pytest.approx(1.5, rel=1e-6)
    assert f.ratios["drop_z"] == pytest.approx(0.1 / 0.28, rel=1e-9)
    # thrust: 30 N against 2 * 2 kg * 9.8
    assert f.usage["thrust"] == pytest.approx(30.0 / 39.2, rel=1e-6)
    # U4's spike is inside the first 50 ms: the peak after is 0.1 N m
    assert f.constraint_values["torque_U4"] == pytest.approx(0.1, rel=1e-6)
    # U2 reverses at every sample for the last 5 s of a 20 s flight: ~ 1000/s * 5/20
    assert f.constraint_values["chatter_U2"] == pytest.approx(1000.0 * 5.0 / 19.95, rel=0.01)
    # a smooth sine reverses only at its extrema: sin(t) has 6 in 0.05-20 s
    assert f.constraint_values["chatter_U3"] == pytest.approx(6 / 19.95, rel=1e-6)


def test_aggregate_is_the_worst_ratio_plus_tie_and_penalty() -> None:
    obj = Objective()
    f = measure_flight(_flight(), "syn", 9.8, obj)
    ev = aggregate([f], obj)
    ratios = list(f.ratios.values())
    assert ev.worst == pytest.approx(max(ratios))
    assert ev.worst_term == "syn:yaw_rise"  # 0.8 s against 0.4 s
    assert ev.margin == pytest.approx(1 - max(ratios))
    excess = sum(max(0.0, u - 1.0) for u in f.usage.values())
    assert excess > 0 and not ev.feasible and ev.binding_constraint == "syn:chatter_U2"
    assert ev.objective == pytest.approx(max(ratios) + 0.05 * np.mean(ratios) + 10.0 * excess)


def test_rise_time_and_bang_bang_limit() -> None:
    # the bang-bang rotation, integrated numerically, against the closed form
    jz, u, step = 8e-3, 0.3, math.pi / 6
    a = u / jz
    T = 2 * math.sqrt(step / a)
    t = np.linspace(0.0, T, 200001)
    psi = np.where(t < T / 2, 0.5 * a * t**2, step - 0.5 * a * (T - t) ** 2)
    assert step_response(t, psi, step).rise_time == pytest.approx(bang_bang_rise_time(jz, u, step), abs=1e-4)
    assert bang_bang_rise_time(jz, u, step) == pytest.approx(0.1307, abs=1e-3)  # below Table 4's 0.17 s
    assert step_response(t, psi * 0.5, step).rise_time is None  # never reaches 90 %


def test_objective_file_and_its_errors(tmp_path: Path) -> None:
    p = tmp_path / "obj.toml"
    p.write_text("[targets]\nmass_kg = 0.12\n[constraints]\ntorque_max = [2, 2, 0.5]\n"
                 "[objective]\nterms = [\"pos\", \"mass\"]\npenalty = 3\n[relaxed]\nmass = 3.75\n")
    o = load_objective(p)
    assert o.targets.mass_kg == 0.12 and o.constraints.torque_max == (2.0, 2.0, 0.5)
    assert o.relax_of("mass", 40.0) == 3.75 and o.relax_of("mass", 2.0) == 2.0 and o.relax_of("pos", 40.0) == 40.0
    assert o.terms == ("pos", "mass") and o.penalty == 3.0 and o.targets.pos_m == 0.02
    f = measure_flight(_flight(), "syn", 9.8, o)
    assert set(f.ratios) == {"pos", "mass"}
    for text, frag in (("[targets]\nmass = 1\n", "unknown key 'targets.mass'"),
                       ("[targets]\npos_m = -1\n", "targets.pos_m = -1 is outside the allowed range (0, inf)"),
                       ("[objective]\nterms = [\"speed\"]\n", "choose a non-empty subset"),
                       ("[weights]\n", "unknown table [weights]"),
                       ("[relaxed]\nspeed = 2\n", "unknown key 'relaxed.speed'"),
                       ("[relaxed]\nmass = 0.5\n", "relaxed.mass = 0.5 is outside the allowed range [1, inf)")):
        p.write_text(text)
        with pytest.raises(ObjectiveError, match=re.escape(frag)):
            load_objective(p)


def test_monte_carlo_table_and_its_errors(tmp_path: Path) -> None:
    p = tmp_path / "obj.toml"
    p.write_text("[monte_carlo]\nsamples = 32\nseed = 5\nfly_min = 0.9\n")
    mc = load_objective(p).monte_carlo
    assert (mc.samples, mc.seed, mc.fly_min, mc.diverge_max, mc.motor_tau_max) == (32, 5, 0.9, 0.01, 0.05)
    assert Objective().monte_carlo.samples == 0  # off unless asked for
    for text, frag in (("[monte_carlo]\nsample = 3\n", "unknown key 'monte_carlo.sample'"),
                       ("[monte_carlo]\nsamples = 2.5\n", "monte_carlo.samples = 2.5 must be a int"),
                       ("[monte_carlo]\nfly_min = 1.0\n", "monte_carlo.fly_min = 1.0 is outside the allowed range (0, 1)"),
                       ("[monte_carlo]\nmotor_tau_max = 2\n", "monte_carlo.motor_tau_max = 2.0 is outside")):
        p.write_text(text)
        with pytest.raises(ObjectiveError, match=re.escape(frag)):
            load_objective(p)


def test_monte_carlo_constraints_from_the_counts() -> None:
    from quav_harness.tune.objective import MonteCarloTerm, monte_carlo_flight

    mc = MonteCarloTerm(samples=40, fly_min=0.95, diverge_max=0.025)
    f = monte_carlo_flight(38, 1, 40, mc)
    assert f.constraint_values == {"mc_flies": 0.95, "mc_diverges": 0.025}
    assert f.usage["mc_flies"] == pytest.approx(1.0) and f.usage["mc_diverges"] == pytest.approx(1.0)
    bad = monte_carlo_flight(30, 4, 40, mc)
    assert bad.usage["mc_flies"] == pytest.approx(5.0) and bad.usage["mc_diverges"] == pytest.approx(4.0)
    # in a trial it is one more flight: its constraints enter the penalty, never the accuracy max
    syn = measure_flight(_flight(), "syn", 9.8, Objective())
    alone, ev = aggregate([syn], Objective()), aggregate([syn, bad], Objective())
    assert ev.violation == pytest.approx(alone.violation + (5.0 - 1.0) + (4.0 - 1.0))
    assert (ev.worst, ev.worst_term) == (alone.worst, alone.worst_term)


@needs_ext
def test_monte_carlo_term_flies_the_robustness_studys_draws(tmp_path: Path, capsys) -> None:
    """GIVEN a preset WHEN tune --evaluate flies it with the Monte Carlo term THEN the term counts the
    outcomes `robustness --preset` gives the ARSMC on the same draws (one definition of the draws,
    of the realistic limits winning over the preset's, and of 'flies')."""
    import csv

    rc = cli.main(["robustness", "--out", str(tmp_path / "r"), "--samples", "6", "--seed", "11",
                   "--controllers", "asmc-arsmc", "--preset", "paper-vehicle-tuned", "--motor-tau-max", "0.05",
                   "--no-figures", "-q"])
    assert rc == 0
    with (tmp_path / "r" / "robustness" / "flights.csv").open() as fh:
        outcomes = [row["outcome"] for row in csv.DictReader(fh)]
    assert len(outcomes) == 6
    rc = cli.main(["tune", "case1", "--evaluate", str(builtin_preset_path("paper-vehicle-tuned")), "--dt", "5e-4",
                   "--duration", "4", "--monte-carlo", "6", "--mc-seed", "11", "--out", str(tmp_path / "t")])
    assert rc == 0
    ev = json.loads((tmp_path / "t" / "evaluation.json").read_text())
    mc = next(f for f in ev["flights"] if f["scenario"] == "monte-carlo")
    assert mc["details"] == {"mc_samples": 6, "mc_flies": outcomes.count("flies"),
                             "mc_diverges": outcomes.count("diverges")}
    assert "| mc_flies [share] | >= 0.95 |" in capsys.readouterr().out


# ----------------------------------------------------------------- search space and presets

def test_default_space_is_centred_on_the_physics_guess() -> None:
    names = [p.name for p in DEFAULT_SPACE]
    assert len(names) == len(set(names)) == 28
    c = {p.name: p.centre for p in DEFAULT_SPACE}
    assert c["asmc.c1"] == pytest.approx(10.0) and c["asmc.r_xy"] == pytest.approx(2.0)
    assert c["asmc.r_z"] == pytest.approx(3.0) and c["arsmc.yaw.omega"] == pytest.approx(6.0)
    # the z floor of case 1 at the centre: |m'| / (beta_z2 g r_z) well below 0.02 m
    assert 0.05 / (c["asmc.beta2_z"] * 9.8 * c["asmc.r_z"]) < 0.002
    for p in DEFAULT_SPACE:
        p.check()


def test_space_file_bounds_and_fixes(tmp_path: Path) -> None:
    f = tmp_path / "space.toml"
    f.write_text("[asmc.c1]\nlow = 3.0\nhigh = 30.0\n[arsmc.yaw]\nnu = {fixed = 0.9}\n")
    sp = load_space(f)
    by = {p.name: p for p in sp}
    assert (by["asmc.c1"].low, by["asmc.c1"].high) == (3.0, 30.0) and by["arsmc.yaw.nu"].fixed == 0.9
    sp = apply_bound_args(sp, ["td.eps=0.01:0.05"])
    sp = apply_fix_args(sp, ["arsmc.rp.alpha=1.1"])
    by = {p.name: p for p in sp}
    assert (by["td.eps"].low, by["td.eps"].high) == (0.01, 0.05) and by["arsmc.rp.alpha"].fixed == 1.1
    bad = [
        (lambda: apply_bound_args(DEFAULT_SPACE, ["asmc.c1=5:1"]), "asmc.c1: low = 5 must be below high = 1"),
        (lambda: apply_bound_args(DEFAULT_SPACE, ["asmc.c1=0:1"]), "asmc.c1: low = 0 must be > 0 on a log scale"),
        (lambda: apply_bound_args(DEFAULT_SPACE, ["arsmc.rp.beta=0.5:1.5"]),
         "arsmc.rp.beta: high = 1.5 is outside the allowed range (0, 1)"),
        (lambda: apply_bound_args(DEFAULT_SPACE, ["asmc.c9=1:2"]), "unknown parameter 'asmc.c9'"),
        (lambda: apply_bound_args(DEFAULT_SPACE, ["asmc.c1=1"]), "must look like NAME=LOW:HIGH"),
        (lambda: apply_fix_args(DEFAULT_SPACE, ["arsmc.rp.alpha=2.5"]), "outside the allowed range (1, 2)"),
    ]
    for fn, frag in bad:
        with pytest.raises(SpaceError, match=re.escape(frag)):
            fn()


def test_values_round_trip_through_a_preset_file(tmp_path: Path) -> None:
    base = builtin_scenario(1)
    vals = {p.name: p.centre for p in DEFAULT_SPACE}
    vals["asmc.r_z"] = 4.5
    vals["arsmc.rp.k1"] = 33.0
    text = preset_toml(overlay_from_values(vals, DEFAULT_SPACE, base), ["test preset"])
    assert text.startswith("# test preset") and "[controller.asmc]" in text and "[vehicle]" not in text
    p = tmp_path / "p.toml"
    p.write_text(text)
    sc = apply_preset(base, p)
    got = values_from_scenario(sc)
    assert got == pytest.approx(vals)
    assert sc.controller.asmc.r == pytest.approx((2.0, 2.0, 4.5))
    assert sc.controller.arsmc.phi.k1 == sc.controller.arsmc.theta.k1 == 33.0
    # only gains change
    assert sc.trajectory == base.trajectory and sc.mass == base.mass and sc.sim == base.sim


def test_overlay_checks_keys_like_a_scenario_file() -> None:
    base = builtin_scenario(2)
    sc = overlay_scenario(base, {"controller": {"arsmc": {"psi": {"omega": 3.0}}}})
    assert sc.controller.arsmc.psi.omega == 3.0 and sc.controller.arsmc.psi.lam == base.controller.arsmc.psi.lam
    assert sc.controller.arsmc.phi == base.controller.arsmc.phi
    with pytest.raises(ScenarioError, match=r"p\.toml: unknown key 'controller\.asmc\.c2' in \[controller\.asmc\]"):
        overlay_scenario(base, {"controller": {"asmc": {"c2": 1.0}}}, "p.toml")
    with pytest.raises(ScenarioError, match="controller.td.eps = 'x' has the wrong type"):
        overlay_scenario(base, {"controller": {"td": {"eps": "x"}}})


# ----------------------------------------------------------------- bad input: exit 2, one line

BAD_TUNE = [
    ([], "no scenario given"),
    (["case1", "--bound", "asmc.c1=5:1"], "asmc.c1: low = 5 must be below high = 1"),
    (["case1", "--bound", "arsmc.yaw.alpha=0.5:1.5"], "arsmc.yaw.alpha: low = 0.5 is outside the allowed range (1, 2)"),
    (["case1", "--fix", "nope=1"], "unknown parameter 'nope'"),
    (["case1", "--storage", "nosuchdialect://host/db"], "cannot open the storage URL 'nosuchdialect://host/db'"),
    (["case1", "--storage", "sqlite:////nonexistent-dir-quav/x.db"], "cannot open the storage URL"),
    (["missing_scenario.toml"], "missing_scenario.toml: neither a file nor a shipped scenario; the shipped cases"),
    (["case1", "--trials", "-3"], "--trials"),
    (["case1", "--dt", "0.5"], "--dt = 0.5 is outside the allowed range (0, 0.01]"),
]


@needs_optuna
@pytest.mark.parametrize("args, fragment", BAD_TUNE, ids=[b[1][:24] for b in BAD_TUNE])
def test_invalid_tuning_input_exits_2_with_one_line(tmp_path: Path, args: list[str], fragment: str) -> None:
    trials = [] if "--trials" in args else ["--trials", "1"]
    r = run_cli("tune", *args, *trials, "--out", str(tmp_path / "t"))
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr and fragment in lines[0]
    assert not (tmp_path / "t" / "best.toml").exists()


@needs_optuna
def test_a_bad_space_or_objective_file_exits_2(tmp_path: Path) -> None:
    sp = tmp_path / "space.toml"
    sp.write_text("[asmc.c1]\nlow = 10.0\nhigh = 2.0\n")
    ob = tmp_path / "obj.toml"
    ob.write_text("[targets]\nyaw_rise_s = 0\n")
    for extra, frag in ((["--space", str(sp)], "asmc.c1: low = 10 must be below high = 2"),
                        (["--objective", str(ob)], "targets.yaw_rise_s = 0 is outside the allowed range")):
        rc = cli.main(["tune", "case1", "--trials", "1", "--out", str(tmp_path / "o"), *extra])
        assert rc == 2
    r = run_cli("tune", "case1", "--space", str(sp), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "asmc.c1: low = 10 must be below high = 2" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    # a file that is not UTF-8 text is one line too, worded as for a scenario file (common.toml_files)
    latin = tmp_path / "latin.toml"
    latin.write_bytes(b"[targets]\n# caf\xe9\n")
    for opt, kind in (("--objective", "objective"), ("--space", "space")):
        r = run_cli("tune", "case1", opt, str(latin), "--out", str(tmp_path / "o"))
        assert r.returncode == 2 and r.stderr.strip().endswith(f"{kind} file {str(latin)!r} is not UTF-8 text")
        assert len(r.stderr.strip().splitlines()) == 1


# ----------------------------------------------------------------- a small study (CI-sized)

@pytest.mark.slow
@needs_ext
@needs_optuna
def test_small_study_improves_on_the_starting_gains_and_resumes(tmp_path: Path, capsys) -> None:
    out = tmp_path / "study"
    common = ["--duration", "12", "--dt", "5e-4", "--jobs", "2", "--out", str(out), "--study", "ci"]
    assert cli.main(["tune", "case1", "case2", "--trials", "24", *common]) == 0
    text = capsys.readouterr().out
    assert "baseline (the scenarios' own gains)" in text and "[24/24] trial #" in text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n_trials"] == 24 and summary["n_complete"] + summary["n_pruned"] == 24
    best = summary["best"]["objective"]
    # the starting gains: the case files' own (Table 2) and the study's first trial (the space's centre)
    assert summary["baseline"]["objective"] is not None and best < 0.1 * summary["baseline"]["objective"]
    import csv

    rows = list(csv.DictReader((out / "trials.csv").open()))
    assert len(rows) == 24 and rows[0]["number"] == "0"
    first = float(rows[0]["objective"])
    assert best < first
    assert best == pytest.approx(min(float(r["objective"]) for r in rows if r["objective"]))
    # the preset reproduces the best trial's objective when flown again
    from quav_harness.tune.study import evaluate_gains, prepare_scenarios

    obj = Objective()
    scen = prepare_scenarios(["case1", "case2"], obj, dt=5e-4, duration=12.0)
    from quav_harness.scenario.files import load_partial

    ev = evaluate_gains(load_partial(out / "best.toml"), scen, obj)
    assert ev.objective == pytest.approx(best, rel=1e-12)
    assert (out / "pareto.png").stat().st_size > 10_000 and (out / "best.md").is_file()
    # resumable: the same command adds trials to the same study
    assert cli.main(["tune", "case1", "case2", "--trials", "2", *common]) == 0
    assert json.loads((out / "summary.json").read_text())["n_trials"] == 26
    assert "resumed" in capsys.readouterr().out
    # ... and a different setup under the same name is refused
    assert cli.main(["tune", "case1", "--trials", "1", "--duration", "12", "--dt", "5e-4", "--out", str(out),
                     "--study", "ci"]) == 2
    assert "was run with other settings (scenarios" in capsys.readouterr().err


@needs_ext
@needs_optuna
def test_diverging_trials_are_pruned_not_crashed(tmp_path: Path, capsys) -> None:
    # yaw gains pinned far out of reason: every trial's flight leaves the pruning limits
    args = ["tune", "case1", "--trials", "3", "--duration", "3", "--dt", "5e-4", "--jobs", "1",
            "--out", str(tmp_path / "p"), "--bound", "arsmc.rp.k1=1e5:1e6", "--bound", "arsmc.rp.lam=1e-4:2e-4",
            "--bound", "arsmc.rp.omega=1e4:1e5", "--fix", "arsmc.e_dot_floor=1e-5"]
    rc = cli.main(args)
    out = capsys.readouterr().out
    assert rc == 0
    summary = json.loads((tmp_path / "p" / "summary.json").read_text())
    assert summary["n_pruned"] >= 1 and "pruned: case1 diverged at t =" in out



@needs_ext
@needs_optuna
@pytest.mark.parametrize("jobs", [1, 2])
def test_ctrl_c_finishes_the_running_trials_and_writes_the_outputs(tmp_path: Path, jobs: int) -> None:
    # Ctrl-C (here: SIGINT to the main thread after the first trial's progress line) stops Optuna's
    # loop once the trials in the air are told; none is failed, every finished trial is counted and written
    import signal
    import threading

    from quav_harness.tune.flights import prepare_scenarios
    from quav_harness.tune.study import run_study
    from quav_harness.tune.trials import TuneSettings

    obj = Objective()
    scen = prepare_scenarios(["case1"], obj, dt=5e-4, duration=2.0)
    lines: list[str] = []

    def log(text: str) -> None:
        lines.append(text)
        if text.startswith("[1/"):
            signal.pthread_kill(threading.main_thread().ident or 0, signal.SIGINT)

    res = run_study(TuneSettings(scenarios=scen, objective=obj, trials=30, jobs=jobs, out_dir=tmp_path / "s"),
                    log=log)
    states = [t.state.name for t in res.study.trials]
    assert res.interrupted and "interrupted: finishing the running trials" in lines
    assert 1 <= res.n_new == len(states) < 30 and set(states) <= {"COMPLETE", "PRUNED"}
    assert res.n_new <= 1 + jobs  # the ones in the air, and at most one asked meanwhile
    summary = json.loads((tmp_path / "s" / "summary.json").read_text())
    assert summary["n_trials"] == res.n_new and (tmp_path / "s" / "best.toml").is_file()

# ----------------------------------------------------------------- presets on the CLI

@pytest.mark.parametrize("name", ["paper-vehicle-tuned", "paper-vehicle-robust", "paper-vehicle-ideal"])
def test_shipped_preset_only_sets_gains_and_the_actuator_limits(name: str) -> None:
    import tomllib

    path = builtin_preset_path(name)
    data = tomllib.loads(path.read_text())
    assert list(data) == ["controller"]
    assert set(data["controller"]) <= {"asmc", "arsmc", "td", "actuator"}
    # the vehicle's real limits from t = 0: twice the weight, 1 / 1 / 0.3 N m
    act = data["controller"]["actuator"]
    assert act["enabled"] and act["u1_max"] == 39.2 and act["torque_max"] == [1.0, 1.0, 0.3]
    for case in (1, 2, 3):
        sc = apply_preset(builtin_scenario(case), path)
        assert sc.trajectory == builtin_scenario(case).trajectory
        if HAVE_EXT:
            to_sim_config(sc, "asmc-arsmc")
    for h in HOLDOUTS:
        apply_preset(load_scenario(h), path)
    assert len(HOLDOUTS) >= 2
    with pytest.raises(ScenarioError, match="neither a file nor a shipped preset; the shipped presets are: "):
        builtin_preset_path("no-such-preset")


def test_a_bare_preset_name_reads_the_shipped_file(tmp_path: Path, monkeypatch) -> None:
    from quav_harness.scenario.files import load_partial

    monkeypatch.chdir(tmp_path)  # no such file here: the shipped one is read
    assert load_partial("paper-vehicle-ideal.toml") == load_partial(builtin_preset_path("paper-vehicle-ideal"))
    (tmp_path / "paper-vehicle-ideal.toml").write_text("[controller.asmc]\nc1 = 3.0\n")
    assert load_partial("paper-vehicle-ideal.toml") == {"controller": {"asmc": {"c1": 3.0}}}  # a local file wins
    with pytest.raises(ScenarioError, match="nope.toml: neither a file nor a shipped preset"):
        load_partial("nope.toml")


@needs_ext
def test_run_with_a_preset_flies_its_gains(tmp_path: Path) -> None:
    rc = cli.main(["run", str(HOLDOUTS[0]), "--preset", str(builtin_preset_path("paper-vehicle-tuned")),
                   "--dt", "5e-4", "--out", str(tmp_path), "--no-figures", "-q"])
    assert rc == 0
    d = json.loads((tmp_path / HOLDOUTS[0].stem / "scenario.json").read_text())
    import tomllib

    pre = tomllib.loads(builtin_preset_path("paper-vehicle-tuned").read_text())["controller"]
    assert d["controller"]["asmc"]["c1"] == pytest.approx(pre["asmc"]["c1"])
    assert d["controller"]["arsmc"]["psi"]["omega"] == pytest.approx(pre["arsmc"]["psi"]["omega"])


@needs_ext
def test_reproduce_gains_both_writes_tuned_runs_and_asks_for_the_column(tmp_path: Path, monkeypatch) -> None:
    import types

    import quav_harness.reproduce

    calls: list[tuple] = []
    seen: list[list[Path]] = []
    report = types.ModuleType("quav_harness.reproduce.report")

    def write_report(out_dir, cases, variant, recorded=None, **kw):
        calls.append((out_dir, list(cases), variant, kw))
        seen.append(sorted(recorded or {}))
        return out_dir / "report.md"

    report.write_report = write_report  # type: ignore[attr-defined]
    figures = types.ModuleType("quav_harness.reproduce.figures")
    figures.plot_case = lambda case_dir, case, controllers, recorded=None: []  # type: ignore[attr-defined]
    for name, mod in (("report", report), ("figures", figures)):
        monkeypatch.setitem(sys.modules, f"quav_harness.reproduce.{name}", mod)
        monkeypatch.setattr(quav_harness.reproduce, name, mod, raising=False)
    out = tmp_path / "r"
    assert cli.main(["reproduce", "--case", "1", "--gains", "both", "--dt", "5e-4", "--out", str(out), "-q"]) == 0
    assert calls == [(out, [1], "consistent", {"tuned_dir": out / "tuned",
                                               "tuned_label": f"`{builtin_preset_path('paper-vehicle-tuned')}`"})]
    # the report gets both sets of flights in memory (one data path)
    assert seen == [sorted(out / d / "case1" / c for d in ("", "tuned") for c in ("asmc-arsmc", "asmc-smc",
                                                                                    "asmc-bsmc")
                           if (out / d / "case1" / c).is_dir())]
    paper = json.loads((out / "case1" / "scenario.json").read_text())
    tuned = json.loads((out / "tuned" / "case1" / "scenario.json").read_text())
    assert paper["controller"]["asmc"]["c1"] == 6.0  # Table 2
    assert tuned["controller"]["asmc"]["c1"] != 6.0
    assert (out / "tuned" / "case1" / "asmc-arsmc" / "metrics.json").is_file()
    assert cli.main(["reproduce", "--case", "1", "--preset", "x.toml", "--out", str(out)]) == 2


def test_report_adds_the_tuned_column(tmp_path: Path) -> None:
    from synthetic_runs import write_run

    from quav_harness.reproduce.report import write_report

    out = tmp_path / "rep"
    for root in (out, out / "tuned"):
        write_run(root / "case1", 1, "asmc-arsmc", dt=0.01)
        write_run(root / "case2", 2, "asmc-arsmc", dt=0.01)
    m = json.loads((out / "tuned" / "case1" / "asmc-arsmc" / "metrics.json").read_text())
    m["max_abs_pos_err_after_5s_m"] = {"x": 0.01234, "y": 0.00321, "z": 0.00111}
    m["max_abs_mass_err_after_5s_kg"] = 0.07654
    (out / "tuned" / "case1" / "asmc-arsmc" / "metrics.json").write_text(json.dumps(m))
    m2 = json.loads((out / "tuned" / "case2" / "asmc-arsmc" / "metrics.json").read_text())
    m2["max_abs_z_err_m"] = {"10-13": 0.04321, "20-23": 0.05432}
    (out / "tuned" / "case2" / "asmc-arsmc" / "metrics.json").write_text(json.dumps(m2))
    text = write_report(out, [1, 2], "consistent", tuned_dir=out / "tuned", tuned_label="`t.toml`").read_text()
    assert "| Quantity | Paper | Ours, Table 2 gains | Verdict | Ours, tuned gains | Verdict (tuned) |" in text
    row = next(ln for ln in text.splitlines() if ln.startswith("| max position error after 5 s"))
    cells = [c.strip() for c in row.strip().strip("|").split(" | ")]
    assert cells[1] == "0.02" and cells[4] == "0.01234 (x 0.01234, y 0.00321, z 0.00111)"
    assert cells[5] == "meets the claim (0.617x)"
    mass = next(ln for ln in text.splitlines() if ln.startswith("| mass-estimate error after 5 s"))
    assert "0.07654" in mass and mass.rstrip(" |").endswith("meets the bound")
    z = next(ln for ln in text.splitlines() if ln.startswith("| max z error over 10-13 s"))
    assert "0.04321" in z
    assert "`t.toml`" in text
    # without the tuned folder the tables keep their four columns
    plain = write_report(out, [1, 2], "consistent").read_text()
    assert "| Quantity | Paper | Ours | Verdict |" in plain and "tuned gains" not in plain


# ----------------------------------------------------------------- the shipped preset, as documented

DOCS = ROOT / "docs" / "tuning.md"


@needs_ext
def test_ideal_preset_meets_the_targets_on_cases_1_and_2_as_documented() -> None:
    from quav_harness.scenario.files import load_partial
    from quav_harness.tune.study import evaluate_gains, prepare_scenarios

    obj = Objective()
    scen = prepare_scenarios(["case1", "case2"], obj)  # the files' dt = 1e-4 s, 30 s, sines
    assert all(ts.scenario.sim.dt == 1e-4 and ts.scenario.sim.duration == 30.0 for ts in scen)
    ev = evaluate_gains(load_partial(builtin_preset_path("paper-vehicle-ideal")), scen, obj, jobs=2)
    c1, c2 = ev.flights
    # case 1: the paper's claims
    assert c1.values["pos"] <= 0.02 and c1.values["att"] <= 0.03 and c1.values["mass"] <= 0.08
    # case 2: z error around each drop
    assert [d["t"] for d in c2.details["drops"]] == [10.0, 20.0]
    assert all(d["max_abs_ez_m"] <= 0.14 for d in c2.details["drops"])
    for f in (c1, c2):
        assert f.values["yaw_rise"] <= 0.4 and f.values["yaw_overshoot"] <= 1.0
        assert max(f.usage.values()) <= 1.0, f.usage  # thrust, torques after 50 ms, no chattering
    # docs/tuning.md prints these numbers (3 significant digits)
    doc = DOCS.read_text(encoding="utf-8")
    for v in (c1.values["pos"], c1.values["att"], c1.values["mass"], c2.values["pos"], c2.values["att"],
              c2.values["mass"], c1.values["yaw_rise"], *(d["max_abs_ez_m"] for d in c2.details["drops"])):
        assert f"{v:.3g}" in doc, v
    # the mass target is at the identifiability floor m max|Delta_z| / g (docs/tuning.md)
    for f in (c1, c2):
        assert abs(f.values["mass"] / f.details["mass_floor_kg"] - 1.0) < 0.02


@needs_ext
def test_ideal_preset_holds_up_on_the_holdout_scenarios() -> None:
    from quav_harness.scenario.files import load_partial
    from quav_harness.tune.study import evaluate_gains, prepare_scenarios

    obj = Objective()
    assert {h.stem for h in HOLDOUTS} >= {"holdout_figure8", "holdout_spiral"}
    scen = prepare_scenarios([str(h) for h in HOLDOUTS], obj)
    # other trajectories and payload profiles than cases 1-3 (a pick-up, three drops, another yaw step)
    assert all(ts.scenario.trajectory != builtin_scenario(c).trajectory for ts in scen for c in (1, 2, 3))
    ev = evaluate_gains(load_partial(builtin_preset_path("paper-vehicle-ideal")), scen, obj, jobs=2)
    for f in ev.flights:
        for term in ("pos", "att", "drop_z", "yaw_rise", "yaw_overshoot"):
            assert f.ratios[term] <= 1.0, (f.scenario, term, f.values[term])
        assert max(f.usage.values()) <= 1.0, (f.scenario, f.usage)
        assert f.values["mass"] <= 1.03 * f.details["mass_floor_kg"]


@needs_ext
def test_relaxed_scenarios_and_the_rotor_clip_constraint(tmp_path: Path) -> None:
    # a rigid-body file with 50 ms of motor lag, flown once as a primary scenario and once relaxed x4
    from quav_harness.tune.study import evaluate_gains, prepare_scenarios

    src = (Path(str(builtin_preset_path("paper-vehicle-tuned"))).parents[1]
                                        / "cases" / "case1.toml").read_text()
    text = src + '\n[plant]\nmodel = "rigid_body"\nmotor_tau = 0.05\n'
    f = tmp_path / "case1-lag.toml"
    f.write_text(text)
    # [relaxed] mass = 3: a relaxed file's mass target is at most 3 times looser, whatever its factor
    obj = Objective(relaxed_max=(("mass", 3.0),))
    scen = prepare_scenarios([str(f)], obj, dt=5e-4, duration=6.0, relaxed=[str(f), f"{f}@2"], relax=4.0)
    assert [ts.relax for ts in scen] == [1.0, 4.0, 2.0] and scen[1].label == "case1-2"
    ev = evaluate_gains({}, scen, obj)
    primary, relaxed, own = ev.flights
    assert primary.values == relaxed.values == own.values  # the same flight ...
    assert "mass" in primary.ratios
    for k, r in primary.ratios.items():      # ... scored against targets 4 (mass: 3) and 2 times looser
        assert relaxed.ratios[k] == pytest.approx(r / (3.0 if k == "mass" else 4.0), rel=1e-12)
        assert own.ratios[k] == pytest.approx(r / 2.0, rel=1e-12)
    for bad, msg in ((f"{f}@0.5", "factor 0.5 is outside the allowed range"), (f"{f}@x", "must be a number")):
        with pytest.raises(ValueError, match=msg):
            prepare_scenarios([str(f)], obj, relaxed=[bad])
    # the rigid body reports the share of plant steps with a rotor clipped, as a constraint
    assert 0.0 <= primary.constraint_values["rotor_clip"] <= 1.0
    assert primary.usage["rotor_clip"] == pytest.approx(primary.constraint_values["rotor_clip"]
                                                        / obj.constraints.rotor_clip_max)
    # eq. (4) has no rotors: no such constraint
    ev0 = evaluate_gains({}, prepare_scenarios(["case1"], obj, dt=5e-4, duration=6.0), obj)
    assert "rotor_clip" not in ev0.flights[0].usage
    with pytest.raises(ValueError, match="--relax = 0.5 is outside the allowed range"):
        prepare_scenarios(["case1"], obj, relaxed=["case1"], relax=0.5)


def test_fixed_controller_settings_are_what_every_scenario_sets_alike() -> None:
    from quav_harness.scenario.files import builtin_scenario
    from quav_harness.scenario.overlay import overlay_scenario
    from quav_harness.tune.space import fixed_controller_settings, merge_overlays

    base = builtin_scenario(1)
    act = {"u1_max": 30.0, "torque_max": [0.8, 0.8, 0.2], "tilt_max": 0.7}
    a = overlay_scenario(base, {"controller": {"asmc": {"scale_rates_by_mass": True}, "actuator": act,
                                               "windup_scale": 0.5}})
    b = overlay_scenario(base, {"controller": {"asmc": {"scale_rates_by_mass": True}, "actuator": act,
                                               "windup_scale": 0.2}})
    fixed, differing = fixed_controller_settings([a, b])
    assert fixed["controller"]["asmc"] == {"scale_rates_by_mass": True}
    assert fixed["controller"]["actuator"]["u1_max"] == 30.0 and fixed["controller"]["actuator"]["enabled"] is True
    assert differing == ["controller.windup_scale"]
    assert fixed_controller_settings([base, builtin_scenario(2)]) == ({}, [])  # the case files: Table 2 defaults
    # the tuned values win over the fixed ones, table by table
    merged = merge_overlays(fixed, {"controller": {"asmc": {"c1": 7.0}, "actuator": {"u1_max": 35.0}}})
    assert merged["controller"]["asmc"] == {"scale_rates_by_mass": True, "c1": 7.0}
    assert merged["controller"]["actuator"]["u1_max"] == 35.0 and merged["controller"]["actuator"]["tilt_max"] == 0.7
    assert fixed["controller"]["actuator"]["u1_max"] == 30.0  # inputs untouched


@needs_ext
@needs_optuna
def test_best_toml_carries_the_scenarios_fixed_controller_settings(tmp_path: Path) -> None:
    from quav_harness.scenario.files import builtin_scenario
    from quav_harness.scenario.overlay import apply_preset, overlay_scenario
    from quav_harness.scenario.writer import scenario_toml

    act = {"u1_max": 35.0, "torque_max": [1.0, 1.0, 0.3], "tilt_max": 0.8}
    files = []
    for name, by_mass in (("a", False), ("b", True)):
        sc = overlay_scenario(builtin_scenario(1), {"name": f"case1-{name}", "controller": {
            "actuator": act, "asmc": {"scale_rates_by_mass": by_mass}}})
        f = tmp_path / f"case1-{name}.toml"
        f.write_text(scenario_toml(sc))
        files.append(str(f))
    out = tmp_path / "study"
    assert cli.main(["tune", *files, "--trials", "2", "--duration", "3", "--dt", "5e-4", "--jobs", "1",
                     "--out", str(out), "--study", "fixed", "-q"]) == 0
    best = (out / "best.toml").read_text()
    assert "With the controller settings the tuning scenarios fixed: controller.actuator.enabled" in best
    assert "Not written, the tuning scenarios set them differently: controller.asmc.scale_rates_by_mass" in best
    sc = apply_preset(builtin_scenario(1), out / "best.toml")  # a plain case file flies the tuned controller
    assert sc.controller.actuator is not None and sc.controller.actuator.u1_max == 35.0
    assert sc.controller.actuator.tilt_max == 0.8 and not sc.controller.asmc.scale_rates_by_mass


@needs_optuna
def test_two_threads_never_pop_the_same_enqueued_trial(tmp_path: Path) -> None:
    # study.optimize(n_jobs=2) asks from two threads; on SQLite Optuna's WAITING -> RUNNING
    # check-and-set is not locked, so the centre trial could run twice (open_storage serialises it)
    import threading

    import optuna

    from quav_harness.tune.trials import open_storage

    optuna.logging.set_verbosity(optuna.logging.ERROR)
    for rep in range(20):
        study = optuna.create_study(storage=open_storage(f"sqlite:///{tmp_path / f's{rep}.db'}"))
        study.enqueue_trial({"x": 1.0})
        got: list[int] = []
        gate = threading.Barrier(2)

        def ask() -> None:
            gate.wait()
            got.append(study.ask().number)

        threads = [threading.Thread(target=ask) for _ in range(2)]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        assert sorted(got) == [0, 1], rep
