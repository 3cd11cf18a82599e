"""quav_harness.reproduce.report: paper values beside ours, explanations backed by the run's own data.

The explanation numbers are recomputed here straight from the CSV with numpy (not with
quav_harness.reproduce.explanations) and must appear in the report, formatted as the report
formats every number (4 significant digits).
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import pytest

from quav_harness.reproduce import paper_values as pv
from quav_harness.reproduce.report import write_report
from synthetic_runs import write_run

CASE3 = ["asmc-smc", "asmc-bsmc", "asmc-arsmc"]


def g4(v: float) -> str:
    return f"{v:.4g}"


def _csv(path: Path) -> dict[str, np.ndarray]:
    with path.open() as f:
        names = f.readline().lstrip("#").strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    return {n: data[:, i] for i, n in enumerate(names)}


@pytest.fixture(scope="module")
def synthetic_out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("rep")
    write_run(out / "case1", 1, "asmc-arsmc", dt=0.01)
    write_run(out / "case2", 2, "asmc-arsmc", dt=0.01)
    for c in CASE3:
        write_run(out / "case3", 3, c, dt=0.01, diverge_at=12.0 if c == "asmc-bsmc" else None)
    return out


@pytest.fixture(scope="module")
def report_text(synthetic_out: Path) -> str:
    path = write_report(synthetic_out, [1, 2, 3], "consistent")
    assert path == synthetic_out / "report.md"
    return path.read_text()


def _metrics(out: Path, case: int, ctl: str) -> dict:
    return json.loads((out / f"case{case}" / ctl / "metrics.json").read_text())


def test_header_names_the_variant(report_text: str) -> None:
    assert report_text.startswith("# Reproduction report: variant `consistent`")
    for section in ("## Setup", "## Paper versus ours", "## Why the numbers differ", "## Divergence", "## Figures"):
        assert section in report_text


def test_every_paper_number_is_in_the_report(report_text: str) -> None:
    for v in (pv.CASE1_MAX_POS_ERR_M, pv.CASE1_MAX_ATT_ERR_DEG, pv.CASE1_MASS_ERR_BOUND_KG, pv.CASE2_MAX_Z_ERR_M):
        assert f"| {v:g} |" in report_text or f"| < {v:g} |" in report_text
    for c in CASE3:
        row = pv.TABLE3[c]
        for s in (f"{row.x_bar:.4f}", f"{row.y_bar:.4f}", f"{row.z_bar:.3f}"):
            assert f"| {s} |" in report_text, s
        r4 = pv.TABLE4[c]
        for s in (f"{r4.t_psi:.2f}", f"{r4.theta_max:.4f}", f"{r4.theta_min:.4f}", f"{r4.phi_max:.4f}",
                  f"{r4.phi_min:.4f}"):
            assert f"| {s} |" in report_text, s


def test_our_values_stand_beside_the_paper(report_text: str, synthetic_out: Path) -> None:
    m1 = _metrics(synthetic_out, 1, "asmc-arsmc")
    pos = m1["max_abs_pos_err_after_5s_m"]
    assert f"| 0.02 | {g4(max(pos.values()))} (x {g4(pos['x'])}, y {g4(pos['y'])}, z {g4(pos['z'])})" in report_text
    assert f"| < 0.08 | {g4(m1['max_abs_mass_err_after_5s_kg'])} |" in report_text
    m2 = _metrics(synthetic_out, 2, "asmc-arsmc")
    assert f"max z error over 10-13 s [m] | 0.14 | {g4(m2['max_abs_z_err_m']['10-13'])} |" in report_text
    for c in CASE3:
        m3 = _metrics(synthetic_out, 3, c)
        row = pv.TABLE3[c]
        assert (f"| x_bar [m] | {row.x_bar:.4f} | {g4(m3['mean_abs_pos_m']['x'])} | "
                f"{g4(m3['mean_abs_pos_err_m']['x'])} |") in report_text
        r4 = pv.TABLE4[c]
        assert f"| theta_min [rad] | {r4.theta_min:.4f} | {g4(m3['theta_min_rad'])} |" in report_text


def test_divergence_is_reported(report_text: str, synthetic_out: Path) -> None:
    m = _metrics(synthetic_out, 3, "asmc-bsmc")
    section = report_text.split("## Divergence", 1)[1].split("## Figures", 1)[0]
    assert f"diverged at t = {g4(m['divergence_time_s'])} s" in section
    assert "`asmc-bsmc`" in section and m["divergence_reason"] in section


def test_table3_explanation_uses_the_reference_columns(report_text: str, synthetic_out: Path) -> None:
    ts = _csv(synthetic_out / "case3" / "asmc-arsmc" / "timeseries.csv")
    means = [float(np.mean(np.abs(ts[f"{a}_d"]))) for a in "xyz"]
    # the NOTES values of eq. (54) over 0-30 s, recomputed from the CSV
    np.testing.assert_allclose(means, pv.TRAJ54_MEAN_ABS_0_30, atol=6e-4)
    sec = report_text.split("### Table 3\n", 1)[1].split("###", 1)[0]
    assert f"mean |x_d|, |y_d|, |z_d| = {g4(means[0])}, {g4(means[1])}, {g4(means[2])} m" in sec
    errs = [float(np.mean(np.abs(ts[a] - ts[f"{a}_d"]))) for a in "xyz"]
    assert f"mean absolute errors are {g4(errs[0])}, {g4(errs[1])}, {g4(errs[2])} m" in sec


def test_z_floor_explanation_matches_the_csv(report_text: str, synthetic_out: Path) -> None:
    ts = _csv(synthetic_out / "case1" / "asmc-arsmc" / "timeseries.csv")
    t, m = ts["t"], ts["m"]
    on = (t >= 5.0 + 0.011) & (t <= 25.0 - 0.011)
    mdot = float(np.polyfit(t[on], m[on], 1)[0])
    assert mdot == pytest.approx(-0.05, rel=1e-6)
    floor = abs(mdot) / (0.25 * 9.8 * 0.1)
    w = (t >= 15.0 - 1e-9) & (t <= 25.0 + 1e-9)
    ez = ts["z"] - ts["z_d"]
    sec = report_text.split("### z error floor", 1)[1].split("\n### ", 1)[0]
    assert f"= {g4(floor)} m**" in sec and g4(floor) == "0.2041"
    assert f"| {g4(float(np.mean(ez[w])))} |" in sec  # measured mean e_z over 15-25 s
    assert f"| {g4(float(np.mean(ts['s_z'][w])))} |" in sec  # measured mean s_z


def test_drop_explanation_matches_the_csv(report_text: str, synthetic_out: Path) -> None:
    ts = _csv(synthetic_out / "case2" / "asmc-arsmc" / "timeseries.csv")
    t = ts["t"]
    ez = ts["z"] - ts["z_d"]
    sec = report_text.split("### Mass drops", 1)[1].split("\n### ", 1)[0]
    assert g4(0.5 / (0.25 * 9.8)) in sec
    for td in (10.0, 20.0):
        before = (t >= td - 1.0) & (t < td)
        w = (t >= td - 1e-9) & (t <= td + 3.0 + 1e-9)
        dev = ez[w] - np.mean(ez[before])
        rise = float(dev[np.argmax(np.abs(dev))])
        assert f"| {g4(rise)} |" in sec
        assert f"| {g4(float(np.max(np.abs(ez[w]))))} |" in sec


def test_yaw_explanation_matches_eq16_and_the_csv(report_text: str, synthetic_out: Path) -> None:
    ts = _csv(synthetic_out / "case3" / "asmc-arsmc" / "timeseries.csv")
    eps0 = float(ts["psi"][0] - ts["psi_ref"][0])  # synthetic eps_psi column is 0
    t_eps = abs(eps0) ** 0.9 / (0.1 * 0.9)
    assert t_eps == pytest.approx(abs(-math.pi / 6) ** 0.9 / 0.09)
    psi, t = ts["psi"], ts["t"]
    frac = psi / (math.pi / 6)
    rt = float(t[np.argmax(frac >= 0.9)] - t[np.argmax(frac >= 0.1)])
    sec = report_text.split("### Yaw rise time", 1)[1].split("\n### ", 1)[0]
    assert f"= {g4(t_eps)} s**" in sec
    assert f"**{g4(rt)} s**" in sec
    assert "0.17" in sec


def test_xy_time_constant_is_200_s(report_text: str, synthetic_out: Path) -> None:
    ts = _csv(synthetic_out / "case1" / "asmc-arsmc" / "timeseries.csv")
    t = ts["t"]
    w = t >= 5.0 - 1e-9
    ex = (ts["x"] - ts["x_d"])[w]
    tw = t[w]
    pull = 0.005 * np.concatenate([[0.0], np.cumsum(0.5 * (ex[1:] + ex[:-1]) * np.diff(tw))])
    sec = report_text.split("### x and y time constant", 1)[1].split("\n### ", 1)[0]
    assert "**1/r = 200 s**" in sec
    assert f"| x | 0.005 | 200 | {100 * (1 - math.exp(-0.005 * 25)):.3g} % | {g4(float(np.max(np.abs(ex))))} | " \
           f"{g4(float(np.max(np.abs(pull))))} |" in sec


def test_attitude_explanation_vs_003_deg(report_text: str, synthetic_out: Path) -> None:
    ts = _csv(synthetic_out / "case1" / "asmc-arsmc" / "timeseries.csv")
    w = ts["t"] >= 5.0 - 1e-9
    e_phi = float(np.max(np.abs(ts["phi"][w] - ts["phi_cmd"][w]))) * 180 / math.pi
    sec = report_text.split("### Attitude error", 1)[1].split("\n### ", 1)[0]
    assert f"| phi | {g4(e_phi)} |" in sec
    assert "0.03 deg" in sec


def test_figures_are_linked_relative(tmp_path: Path) -> None:
    from quav_harness.reproduce.figures import plot_case

    write_run(tmp_path / "case1", 1, "asmc-arsmc", dt=0.05)
    plot_case(tmp_path / "case1", 1, ["asmc-arsmc"])
    text = write_report(tmp_path, [1], "consistent").read_text()
    assert "](case1/fig_pos_err.png)" in text
    assert "](case1/fig_trajectory3d.png)" in text
    assert "paper Fig. 5" in text


def test_as_printed_header_and_no_divergence_sentence(tmp_path: Path) -> None:
    write_run(tmp_path / "case1", 1, "asmc-arsmc", dt=0.05, variant="as-printed")
    text = write_report(tmp_path, [1], "as-printed", attribution=False).read_text()
    assert text.startswith("# Reproduction report: variant `as-printed`")
    assert "every control law exactly as the paper prints it" in text
    assert "No run diverged" in text


def test_deterministic_and_fast(synthetic_out: Path, report_text: str) -> None:
    t0 = time.perf_counter()
    again = write_report(synthetic_out, [1, 2, 3], "consistent").read_text()
    assert time.perf_counter() - t0 < 5.0
    assert again == report_text


def test_markdown_tables_are_well_formed(report_text: str) -> None:
    for block in report_text.split("\n\n"):
        rows = [ln for ln in block.splitlines() if ln.startswith("|")]
        if not rows:
            continue
        widths = {len(ln.replace("\\|", "").split("|")) for ln in rows}
        assert len(widths) == 1, block


# --- with the real simulator ----------------------------------------------------------------


@pytest.fixture(scope="module")
def real_case1(tmp_path_factory: pytest.TempPathFactory) -> Path:
    pytest.importorskip("quavctl")
    from quav_harness.flight.runner import Flight, run_flight
    from quav_harness.scenario.files import builtin_scenario

    out = tmp_path_factory.mktemp("real")
    sc = builtin_scenario(1)
    run_flight(Flight(sc, "asmc-arsmc", out / "case1" / "asmc-arsmc", "case1/asmc-arsmc", 1))
    return out


def test_real_case1_report(real_case1: Path) -> None:
    text = write_report(real_case1, [1], "consistent").read_text()
    ts = _csv(real_case1 / "case1" / "asmc-arsmc" / "timeseries.csv")
    t = ts["t"]
    w = (t >= 15.0 - 1e-9) & (t <= 25.0 + 1e-9)
    ez_mean = float(np.mean(ts["ez"][w]))
    sec = text.split("### z error floor", 1)[1].split("\n### ", 1)[0]
    assert "0.2041 m**" in sec
    assert f"| {g4(ez_mean)} |" in sec
    # the floor mechanism holds in the real flight: the mean s_z matches the prediction within 20 %
    sz = float(np.mean(ts["s_z"][w]))
    assert sz == pytest.approx(0.05 * 9.8 / (0.25 * 9.8**2 + 0.5), rel=0.2)
    m = json.loads((real_case1 / "case1" / "asmc-arsmc" / "metrics.json").read_text())
    assert f"{g4(m['max_abs_mass_err_after_5s_kg'])}" in text


@pytest.mark.slow
def test_real_attribution_flights(real_case1: Path) -> None:
    from quav_harness.scenario.schema import PRINTED_FORM_NAMES

    t0 = time.perf_counter()
    text = write_report(real_case1, [1], "as-printed", attribution=True).read_text()
    assert time.perf_counter() - t0 < 30.0
    sec = text.split("### Which printed forms cause it", 1)[1]
    for name in PRINTED_FORM_NAMES:
        assert f"| `{name}` alone |" in sec
    assert "all (as printed)" in sec and "all but `td_eps_cubed`" in sec


def test_diverged_runs_are_not_explained_from_missing_windows(tmp_path: Path) -> None:
    write_run(tmp_path / "case1", 1, "asmc-arsmc", dt=0.01, diverge_at=0.6, variant="as-printed")
    write_run(tmp_path / "case2", 2, "asmc-arsmc", dt=0.01, diverge_at=0.5, variant="as-printed")
    text = write_report(tmp_path, [1, 2], "as-printed", attribution=False).read_text()
    floor = text.split("### z error floor", 1)[1].split("\n### ", 1)[0]
    assert "Not evaluated" in floor and "at t = 0.6 s" in floor
    assert "Not evaluated" in text.split("### Mass drops", 1)[1].split("\n### ", 1)[0]
    assert "`asmc-arsmc` diverged at t = 0.6 s: its numbers cover only the recorded part" in text
    div = text.split("## Divergence", 1)[1]
    assert "diverged at t = 0.6 s" in div and "diverged at t = 0.5 s" in div


def test_section_headings_are_unique(report_text: str) -> None:
    heads = [ln for ln in report_text.splitlines() if ln.startswith("#")]
    per_level = [h for h in heads if not h.startswith("### Case")]
    assert len(per_level) == len(set(per_level)), per_level


def test_case3_attitude_comparison_names_the_best_controller(report_text: str, synthetic_out: Path) -> None:
    best = min(CASE3, key=lambda c: max(_metrics(synthetic_out, 3, c)["max_abs_att_err_after_5s_deg"][a]
                                        for a in ("phi", "theta")))
    val = max(_metrics(synthetic_out, 3, best)["max_abs_att_err_after_5s_deg"][a] for a in ("phi", "theta"))
    sec = report_text.split("### Case 3 attitude comparison", 1)[1].split("\n### ", 1)[0]
    if best == "asmc-arsmc":
        assert "As the paper claims" in sec
    else:
        assert f"{pv.controller_label(best)}'s ({g4(val)} deg)" in sec


def test_chattering_roughness_matches_the_csv(report_text: str, synthetic_out: Path) -> None:
    ts = _csv(synthetic_out / "case1" / "asmc-arsmc" / "timeseries.csv")
    w = ts["t"] >= 10.0 - 1e-9
    rough = []
    for u in ("U2", "U3", "U4"):
        x = ts[u][w]
        rough.append(float(np.sqrt(np.mean(np.diff(x) ** 2)) / np.std(x)))
    sec = report_text.split("### Chattering", 1)[1].split("\n### ", 1)[0]
    row = f"| 1 | {pv.controller_label('asmc-arsmc')} | " + " | ".join(f"{v:.3g}" for v in rough) + " |"
    assert row in sec
    assert "No actuator, tilt, adaptation or U_z limit was active" in sec
