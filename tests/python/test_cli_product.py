"""The harness as a user meets it (issue 26): no traceback and no silent wrong run for the
inputs a new user tried, one way to name the shipped files, pure machine-readable output,
messages that give the numbers.

GIVEN a command line WHEN it runs THEN it does what was asked or exits 2 with one line on
stderr naming what is wrong, before any work.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from quav_harness import cli
from quav_harness.scenario.files import builtin_preset_path, resolve_scenario, shipped_names
from quav_harness.scenario.schema import ScenarioError

try:
    import quavctl

    HAVE_EXT = hasattr(quavctl, "simulate")
except ImportError:  # pragma: no cover
    HAVE_EXT = False
try:
    import optuna  # noqa: F401

    HAVE_OPTUNA = True
except ImportError:  # pragma: no cover
    HAVE_OPTUNA = False
needs_ext = pytest.mark.skipif(not HAVE_EXT, reason="the quavctl extension is not built")
needs_optuna = pytest.mark.skipif(not HAVE_OPTUNA, reason="optuna is not installed")

SHORT = ["--duration", "3", "--dt", "5e-4", "--jobs", "1"]


def command() -> list[str]:
    script = Path(sys.executable).parent / "quav-harness"
    return [str(script)] if script.exists() else [sys.executable, "-m", "quav_harness.cli"]


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(command() + list(args), capture_output=True, text=True, timeout=600, cwd=cwd)


def one_line_error(r: subprocess.CompletedProcess[str], fragment: str) -> str:
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr and fragment in lines[0], lines[0]
    return lines[0]


# ----------------------------------------------------------------- names: one resolver


def test_a_shipped_scenario_resolves_by_name_with_or_without_toml(tmp_path: Path) -> None:
    assert shipped_names("cases") == ["case1", "case2", "case3", "holdout_figure8", "holdout_spiral"]
    assert resolve_scenario("case2") == resolve_scenario("case2.toml")
    assert resolve_scenario("holdout_spiral").name == "holdout_spiral.toml"
    own = tmp_path / "case2.toml"
    own.write_text('name = "mine"\n')
    assert resolve_scenario(own) == own  # a file wins over a shipped name
    with pytest.raises(ScenarioError, match="case9: neither a file nor a shipped scenario; the shipped cases are: "
                                            "case1, case2, case3, holdout_figure8, holdout_spiral"):
        resolve_scenario("case9")


@needs_ext
@pytest.mark.parametrize("scenario", ["case2", "case2.toml"])
def test_run_takes_a_shipped_case_and_a_preset_by_name(tmp_path: Path, scenario: str) -> None:
    out = tmp_path / "o"
    rc = cli.main(["run", scenario, "--preset", "paper-vehicle-tuned", "--duration", "1", "--no-figures",
                   "--no-timeseries", "-q", "--out", str(out)])
    assert rc == 0
    metrics = json.loads((out / "case2" / "asmc-arsmc" / "metrics.json").read_text())
    assert metrics["scenario_source"].endswith("case2.toml")


@pytest.mark.parametrize("args, fragment", [
    (["run", "case9"], "case9: neither a file nor a shipped scenario; the shipped cases are: case1, case2"),
    (["run", "case1", "--preset", "tuned"],
     "tuned: neither a file nor a shipped preset; the shipped presets are: "),
    (["reproduce", "--gains", "tuned", "--preset", "tuned"], "paper-vehicle-ideal, paper-vehicle-robust"),
])
def test_an_unknown_name_lists_the_shipped_ones(tmp_path: Path, args: list[str], fragment: str) -> None:
    one_line_error(run_cli(*args, "--out", str(tmp_path / "o")), fragment)
    assert not (tmp_path / "o").exists()


@needs_ext
@needs_optuna
def test_tune_evaluate_takes_a_preset_by_name(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = cli.main(["tune", "case1.toml", "--evaluate", "paper-vehicle-tuned", "--duration", "2", "--dt", "5e-4",
                   "--out", str(tmp_path / "e")])
    assert rc == 0
    doc = json.loads((tmp_path / "e" / "evaluation.json").read_text())
    assert doc["preset"] == "paper-vehicle-tuned" and np.isfinite(doc["objective"])


# ----------------------------------------------------------------- tune: samplers, start, conflicts


@needs_ext
@needs_optuna
@pytest.mark.filterwarnings("error::FutureWarning")  # Optuna 5: constraints_func is deprecated
def test_tpe_with_no_feasible_trial_writes_its_outputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    obj = tmp_path / "obj.toml"
    obj.write_text("[constraints]\nthrust_ratio = 1.0001\n")  # hover alone uses it all: nothing is feasible
    out = tmp_path / "tpe"
    rc = cli.main(["tune", "case1", "--sampler", "tpe", "--trials", "3", *SHORT, "--objective", str(obj),
                   "--out", str(out)])
    text = capsys.readouterr().out
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n_complete"] >= 1 and summary["best"]["feasible"] is False
    assert (out / "best.toml").is_file() and (out / "best.md").is_file()
    # the progress line names the best trial once one completed (not "no complete trial yet")
    progress = [ln for ln in text.splitlines() if ln.startswith("[")]
    assert progress and all("no complete trial yet" not in ln for ln in progress[1:])
    assert "(no feasible trial yet)" in progress[-1] and "no trial met every constraint" in text
    # the constraints are the trials' own (Trial.set_constraint), as the TPE sampler reads them
    import optuna as op

    study = op.load_study(study_name="quavctl-tune", storage=f"sqlite:///{out / 'study.db'}")
    done = [t for t in study.trials if t.state == op.trial.TrialState.COMPLETE]
    assert done and all(t.constraints and max(t.constraints.values()) > 0 for t in done)


@needs_ext
@needs_optuna
def test_start_preset_keeps_its_fixed_settings(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    flight = ["--duration", "4", "--dt", "5e-4"]
    assert cli.main(["tune", "case1", "--evaluate", "paper-vehicle-tuned", *flight, "--out", str(tmp_path / "e")]) == 0
    evaluated = json.loads((tmp_path / "e" / "evaluation.json").read_text())["objective"]
    capsys.readouterr()
    out = tmp_path / "s"
    assert cli.main(["tune", "case1", "--start", "paper-vehicle-tuned", "--trials", "2", *flight, "--jobs", "1",
                     "--out", str(out)]) == 0
    import optuna as op

    study = op.load_study(study_name="quavctl-tune", storage=f"sqlite:///{out / 'study.db'}")
    start = [t for t in study.trials if str(t.user_attrs.get("origin", "")).startswith("--start")]
    assert len(start) == 1 and start[0].value == pytest.approx(evaluated, rel=1e-12)
    best = (out / "best.toml").read_text()
    assert "scale_rates_by_mass = true" in best and "[controller.actuator]" in best


@needs_optuna
@pytest.mark.parametrize("args, fragment", [
    (["--evaluate", "--list-space"], "--evaluate and --list-space cannot go together"),
    (["--evaluate", "--trials", "50"], "--evaluate cannot go with --trials"),
    (["--evaluate", "paper-vehicle-tuned", "--start", "paper-vehicle-tuned"], "--evaluate cannot go with --start"),
    (["--evaluate", "--sampler", "tpe", "--seed", "3"], "--evaluate cannot go with --sampler, --seed"),
    (["--list-space", "--trials", "5"], "--list-space cannot go with --trials"),
    (["--sampler", "tpe", "--sigma0", "0.2"], "--sigma0 is the CMA-ES initial step"),
], ids=["evaluate-list", "evaluate-trials", "evaluate-start", "evaluate-sampler", "list-trials", "tpe-sigma0"])
def test_conflicting_tune_options_exit_2_before_any_work(tmp_path: Path, args: list[str], fragment: str) -> None:
    one_line_error(run_cli("tune", "case1", *args, "--out", str(tmp_path / "t")), fragment)
    assert not (tmp_path / "t").exists()


@needs_optuna
def test_scheduler_without_dask_fails_before_any_work(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    from quav_harness.common import cluster

    monkeypatch.setattr(cluster, "dask_available", lambda: False)
    out = tmp_path / "t"
    assert cli.main(["tune", "case1", "--scheduler", "local", "--trials", "2", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "--scheduler needs Dask" in err and "pip install 'quavctl[dask]'" in err
    assert not out.exists()  # no study.db, no baseline flown


# ----------------------------------------------------------------- machine-readable output


@needs_ext
def test_margins_json_is_pure_json_on_stdout() -> None:
    r = run_cli("margins", "--json", "--preset", "paper-vehicle-tuned")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["preset"] == "paper-vehicle-tuned" and doc["rows"]


@needs_ext
@needs_optuna
def test_tune_quiet_prints_only_the_last_line(tmp_path: Path) -> None:
    r = run_cli("tune", "case1", "--trials", "1", *SHORT, "-q", "--out", str(tmp_path / "q"))
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("1 trials in ") and r.stderr == ""


# ----------------------------------------------------------------- messages with the numbers


@needs_ext
def test_m_hat0_outside_its_bounds_names_their_values(tmp_path: Path) -> None:
    p = tmp_path / "m.toml"
    p.write_text("[controller.asmc]\nm_hat_max = 3.0\nm_hat0 = 5.0\n")
    line = one_line_error(run_cli("run", str(p), "--out", str(tmp_path / "o")),
                          "controller.asmc.m_hat0 = 5 is outside the allowed range [m_hat_min, m_hat_max]")
    # the bound left out is the one relative to the vehicle, 0.05 x 2 kg
    assert line.endswith("(m_hat_min = 0.1, m_hat_max = 3 kg)"), line


@pytest.mark.parametrize("command", [["run", "case1"], ["reproduce"]])
def test_a_huge_dt_names_the_dt_range(tmp_path: Path, command: list[str]) -> None:
    line = one_line_error(run_cli(*command, "--dt", "1e3", "--out", str(tmp_path / "o")),
                          "argument --dt: 1e3 is outside the allowed range (0, 0.01]")
    assert "record_interval" not in line


@needs_ext
def test_a_1e308_trajectory_leaks_no_numpy_warning(tmp_path: Path) -> None:
    p = tmp_path / "far.toml"
    p.write_text("[trajectory.x]\noffset = 1e308\n")
    r = subprocess.run([sys.executable, "-W", "error::RuntimeWarning", "-m", "quav_harness.cli", "run", str(p),
                        "--duration", "6", "--no-figures", "--no-timeseries", "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "Warning" not in r.stderr, r.stderr
    m = json.loads((tmp_path / "o" / "scenario" / "asmc-arsmc" / "metrics.json").read_text())
    assert m["mean_abs_pos_m"]["x"] == pytest.approx(1e308, rel=1e-12)  # the mean, not an overflow


def test_mean_abs_and_rms_do_not_overflow_and_keep_the_usual_values() -> None:
    from quav_harness.flight.metrics import mean_abs, rms

    v = np.array([0.1, -0.2, 0.3])
    assert mean_abs(v) == float(np.mean(np.abs(v))) and rms(v) == float(np.sqrt(np.mean(v ** 2)))
    big = np.full(1000, -1e308)
    assert mean_abs(big) == pytest.approx(1e308, rel=1e-12) and rms(big) == pytest.approx(1e308, rel=1e-12)


@needs_ext
def test_a_short_flight_summary_gives_the_attitude_error_after_5_s(tmp_path: Path) -> None:
    r = run_cli("run", "case1", "--duration", "8", "--no-figures", "--no-timeseries", "--out", str(tmp_path / "o"))
    assert r.returncode == 0, r.stderr
    line = next(ln for ln in r.stdout.splitlines() if ln.startswith("[1/"))
    assert "max att err after 5 s = (" in line and "max att err after 5 s = (n/a" not in line
    assert "25-30 s" not in line


# ----------------------------------------------------------------- outputs: report, CSVs, figures


@needs_ext
def test_no_figures_keeps_the_report_and_no_timeseries_skips_the_csvs(tmp_path: Path) -> None:
    out = tmp_path / "r"
    rc = cli.main(["reproduce", "--case", "1", "--dt", "5e-4", "--no-figures", "--no-timeseries", "-q",
                   "--out", str(out)])
    assert rc == 0
    assert (out / "report.md").is_file()
    assert not list(out.rglob("*.png")) and not list(out.rglob("timeseries.csv"))
    assert (out / "case1" / "asmc-arsmc" / "metrics.json").is_file()


def test_the_legend_claims_no_paper_gains() -> None:
    from quav_harness.reproduce.paper_values import controller_label

    assert controller_label("asmc-arsmc") == "controller 3 (ASMC + ARSMC)"


def test_the_bode_plot_has_every_loop_with_yaw() -> None:
    pytest.importorskip("control")
    from quav_harness.studies.linear import bode_curves, design

    curves = bode_curves(design(), np.logspace(-1, 2, 7))
    assert list(curves) == ["rate_roll/pitch", "rate_yaw", "attitude_roll/pitch", "attitude_yaw", "velocity_xy",
                            "position_xy", "velocity_z", "position_z"]
    assert all(np.all(np.isfinite(h)) for h in curves.values())


def test_the_shipped_preset_names_are_the_preset_files() -> None:
    assert all(builtin_preset_path(n).is_file() for n in shipped_names("presets"))
    assert "paper-vehicle-tuned" in shipped_names("presets")
