"""Tests of quav_harness.bounds.command with Table 2's parameters: every check of issue 4.

Checks 1-4 (reduced dynamics) always run. Checks 5-6 go through the compiled extension
``quavctl`` (the C++ ARSMC and plant) and are skipped when it is not importable.
"""

from __future__ import annotations

import inspect
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from quav_harness.bounds import command as B
from quav_harness.bounds.ode import hitting_time, tail_time, threshold_for

T2 = B.TABLE2


# ---------------------------------------------------------------------------------------
# closed forms


def test_closed_forms_known_values() -> None:
    # alpha = 1.4: 1/(1 - 1/alpha) = 3.5
    assert B.t_ntsm_corrected(1.0, 1.0, 1.4) == pytest.approx(3.5, rel=1e-15)
    assert B.t_ntsm_printed(1.0, 1.4) == pytest.approx(3.5, rel=1e-15)
    assert B.t_ntsm_printed(0.5, 1.4) == pytest.approx(0.5 ** (-1 / 1.4) * 3.5, rel=1e-15)
    assert B.t_integral_surface(-0.25, 0.5, 0.5) == pytest.approx(0.5 / 0.25, rel=1e-15)
    assert B.t_lyapunov_bound(4.0, 2.0) == pytest.approx(2.0, rel=1e-15)
    assert B.t_reaching(1.0, 0.5, 0.5, 0.8) == pytest.approx(math.log(2.0) / 0.1, rel=1e-14)
    assert B.t_ntsm_corrected(0.0, 0.5, 1.4) == 0.0


def test_closed_forms_take_and_return_numpy_arrays() -> None:
    e0 = np.array([0.1, -0.2, 0.3])
    out = B.t_ntsm_corrected(e0, 0.5, 1.4)
    assert isinstance(out, np.ndarray) and out.dtype == np.float64 and out.shape == (3,)
    assert out[1] == pytest.approx(float(B.t_ntsm_corrected(0.2, 0.5, 1.4)))
    assert isinstance(B.t_ntsm_corrected(0.1, 0.5, 1.4), float)
    grid = B.t_integral_surface(np.array([[0.1], [0.2]]), np.array([0.5, 1.0]), 0.5)
    assert isinstance(grid, np.ndarray) and grid.shape == (2, 2)


def test_alpha_close_to_one_keeps_precision() -> None:
    a = 1.0 + 2.0**-40
    # (alpha - 1)/alpha rather than 1 - 1/alpha: 1/q is exact here
    assert B.t_ntsm_printed(1.0, a) == pytest.approx(a / (a - 1.0), rel=1e-15)


def test_coincidence_point_of_printed_eq10() -> None:
    for ax in ("phi", "psi"):
        lam, alpha = T2[ax]["lam"], T2[ax]["alpha"]
        e_star = B.ntsm_coincidence_e0(lam, alpha)
        assert e_star == pytest.approx(lam ** (-2 / (alpha - 1)))
        assert B.t_ntsm_corrected(e_star, lam, alpha) == pytest.approx(B.t_ntsm_printed(lam, alpha), rel=1e-14)
    assert B.ntsm_coincidence_e0(1.0, 1.3) == 1.0
    assert B.ntsm_coincidence_e0(0.5, 1.4) == pytest.approx(32.0)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: B.t_ntsm_corrected(0.1, 0.5, 2.5), "alpha = 2.5 is outside the allowed range (1, 2)"),
        (lambda: B.t_ntsm_corrected(0.1, 0.5, 1.0), "alpha = 1.0 is outside the allowed range (1, 2)"),
        (lambda: B.t_ntsm_corrected(0.1, 0.0, 1.4), "lam = 0.0 is outside the allowed range (0, inf)"),
        (lambda: B.t_ntsm_corrected(math.inf, 0.5, 1.4), "e0 = inf is outside the allowed range (-inf, inf)"),
        (lambda: B.t_ntsm_printed(-1.0, 1.4), "lam = -1.0 is outside the allowed range (0, inf)"),
        (lambda: B.t_integral_surface(0.1, 0.5, 1.0), "beta = 1.0 is outside the allowed range (0, 1)"),
        (lambda: B.t_integral_surface(0.1, -0.5, 0.5), "omega = -0.5 is outside the allowed range (0, inf)"),
        (lambda: B.t_integral_surface(math.nan, 0.5, 0.5), "eps0 = nan is outside the allowed range (-inf, inf)"),
        (lambda: B.t_lyapunov_bound(-1.0, 1.0), "V0 = -1.0 is outside the allowed range [0, inf)"),
        (lambda: B.t_lyapunov_bound(1.0, 0.0), "k = 0.0 is outside the allowed range (0, inf)"),
        (lambda: B.t_reaching(0.1, 0.0, 0.5, 0.8), "k1 = 0.0 is outside the allowed range (0, inf)"),
        (lambda: B.t_reaching(0.1, 0.5, math.nan, 0.8), "k2 = nan is outside the allowed range (0, inf)"),
        (lambda: B.t_reaching(0.1, 0.5, 0.5, 0.0), "nu = 0.0 is outside the allowed range (0, 1)"),
        (lambda: B.measure_ntsm_time(0.1, 0.5, 2.5), "alpha = 2.5 is outside the allowed range (1, 2)"),
        (lambda: B.measure_integral_time(0.1, 0.5, 1.5), "beta = 1.5 is outside the allowed range (0, 1)"),
        (lambda: B.measure_reaching_time(0.1, 0.5, 0.5, 1.0), "nu = 1.0 is outside the allowed range (0, 1)"),
        (lambda: B.measure_lyapunov_time(1.0, -2.0), "k = -2.0 is outside the allowed range (0, inf)"),
        (
            lambda: B.measure_lyapunov_time(1.0, 1.0, "linear", 0.0),
            "c = 0.0 is outside the allowed range (0, inf) for case 'linear'",
        ),
        (lambda: B.t_ntsm_corrected("x", 0.5, 1.4), "e0 = 'x' is not a real number"),
    ],
)
def test_invalid_parameters_raise_value_error_naming_them(call: Any, message: str) -> None:
    with pytest.raises(ValueError) as info:
        call()
    assert str(info.value) == message


def test_unknown_lyapunov_case_rejected() -> None:
    with pytest.raises(ValueError, match="case = 'cubic' is not one of"):
        B.measure_lyapunov_time(1.0, 1.0, "cubic")


# ---------------------------------------------------------------------------------------
# the hitting-time machinery


def test_tail_is_exact_for_a_pure_power_law() -> None:
    # int_0^thr dx / (c x^p) = thr^q / (q c), p = 1 - q
    for q, c, thr in [(0.5, 2.0, 1e-6), (2 / 7, 0.5**-0.714, 1e-30), (1e-3, 3.0, 1e-200), (1.0, 1.0, 0.3)]:
        assert tail_time(thr, q, lambda _x, c=c: c) == pytest.approx(thr**q / (q * c), rel=1e-13)


def test_tail_of_a_mixed_law_does_not_underflow() -> None:
    # reaching law: int_0^thr dx / (k2 x^nu + k1 x) = ln(1 + k1 thr^q / k2) / (k1 q), q = 1 - nu.
    # With q = 1/128 and thr = 1e-200, x = thr v^(1/q) underflows for v < 0.14: H takes u = x^q.
    q, k1, k2, thr = 1 / 128, 1.0, 1.0, 1e-200
    exact = math.log1p(k1 * thr**q / k2) / (k1 * q)
    assert tail_time(thr, q, lambda u: k2 + k1 * u) == pytest.approx(exact, rel=1e-12)
    # regression: hypothesis found a 6e-6 error here before H took u
    ht = B.measure_reaching_time(-1.0, 1.0, 1.0, 1 - q)
    assert ht.tail_fraction > 0.01  # the part below 1e-200 matters here
    assert ht.total_s == pytest.approx(float(B.t_reaching(-1.0, 1.0, 1.0, 1 - q)), rel=B.REDUCED_REL_TOL)


@pytest.mark.parametrize(
    ("eps0", "omega", "beta"),
    [(-1.0, 177.82794100389228, 5e-324), (1e-4, 1e3, 1e-10), (1e-4, 1e3, 0.5), (1e3, 1e-3, 0.999)],
)
def test_eq16_extremes(eps0: float, omega: float, beta: float) -> None:
    # beta -> 0 is a relay (a step can jump over 0: the signed event still brackets |x| = thr);
    # a 1e-7 s hitting time needs the time scaling (the event tolerance is absolute in time)
    ht = B.measure_integral_time(eps0, omega, beta)
    assert ht.total_s == pytest.approx(float(B.t_integral_surface(eps0, omega, beta)), rel=1e-11)


def test_threshold_keeps_the_tail_small_when_representable() -> None:
    assert threshold_for(2.0, 0.5) == pytest.approx(2.0 * 1e-18)  # tail fraction (thr/x0)^q = 1e-9
    assert threshold_for(2.0, 1e-3) == pytest.approx(2.0 * 1e-200)  # floored at 1e-200 |x0|
    ht = B.measure_ntsm_time(0.2, T2["phi"]["lam"], T2["phi"]["alpha"])
    assert ht.tail_fraction == pytest.approx(1e-9, rel=1e-6)
    assert ht.event_s / ht.total_s > 1 - 1e-8


@pytest.mark.parametrize("method", ["DOP853", "Radau"])
def test_other_solvers_agree_with_lsoda(method: Any) -> None:
    # Radau is slow at 1e-12; compare all at rtol 1e-10 on the phi case
    ref = B.measure_ntsm_time(0.2, 0.5, 1.4, rtol=1e-10)
    assert ref.method == "LSODA"
    other = B.measure_ntsm_time(0.2, 0.5, 1.4, method=method, rtol=1e-10)
    assert other.method == method
    assert other.total_s == pytest.approx(ref.total_s, rel=1e-7)
    assert other.total_s == pytest.approx(float(B.t_ntsm_corrected(0.2, 0.5, 1.4)), rel=1e-7)


def test_lsoda_handles_a_case_dop853_gets_wrong() -> None:
    # 56 decades of |eps| (beta = 0.84): DOP853's error estimate under-reports, LSODA does not
    args = (-16.35608031187643, 0.014978731079580811, 0.8413767682326935)
    pred = float(B.t_integral_surface(*args))
    assert B.measure_integral_time(*args).total_s == pytest.approx(pred, rel=1e-11)
    assert abs(B.measure_integral_time(*args, method="DOP853").total_s / pred - 1) > 1e-9


def test_hitting_time_input_checks() -> None:
    with pytest.raises(ValueError, match="method = 'Euler' is not one of"):
        hitting_time(lambda t, x: -x, 1.0, q=1.0, h=lambda x: 1.0, method="Euler")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"q = 0.0 is outside the allowed range \(0, 1\]"):
        hitting_time(lambda t, x: -x, 1.0, q=0.0, h=lambda x: 1.0)
    assert hitting_time(lambda t, x: -x, 0.0, q=0.5, h=lambda x: 1.0).total_s == 0.0


def test_hitting_time_that_never_comes_is_reported() -> None:
    # x_dot = -x never reaches |x| = thr within t_max: solve_ivp must say so, not invent a time
    with pytest.raises(RuntimeError, match="did not reach"):
        hitting_time(lambda t, x: -x, 1.0, q=0.5, h=lambda x: 1.0, t_max=10.0)


# ---------------------------------------------------------------------------------------
# checks 1-4 with Table 2


@pytest.fixture(scope="module")
def reduced() -> dict[str, B.CheckResult]:
    return {r.name: r for r in B.reduced_checks()}


def test_every_reduced_check_behaves_as_expected(reduced: dict[str, B.CheckResult]) -> None:
    assert len(reduced) == 22
    bad = [(n, r.rel_err, r.note) for n, r in reduced.items() if not r.passed]
    assert not bad


@pytest.mark.parametrize(
    ("name", "predicted"),
    [
        ("eq10_corrected[phi, e0=0.2]", 0.5 ** (1 / 1.4) * 0.2 ** (0.4 / 1.4) * 3.5),
        ("eq10_corrected[theta, e0=-0.2]", 0.5 ** (1 / 1.4) * 0.2 ** (0.4 / 1.4) * 3.5),
        ("eq10_corrected[psi, e0=pi/6]", 0.9 ** (1 / 1.4) * (math.pi / 6) ** (0.4 / 1.4) * 3.5),
        ("eq16[phi/theta, eps0=-0.2]", 0.2**0.5 / 0.25),
        ("eq16[psi, eps0=-pi/6]", (math.pi / 6) ** 0.9 / 0.09),
        ("eq19_reaching[Table 2, s0=1]", math.log(2.0) / 0.1),
        ("eq32_equality[V0=1,k=1]", 2.0),
    ],
)
def test_consistent_formulas_match_with_table2(reduced: dict[str, B.CheckResult], name: str, predicted: float) -> None:
    r = reduced[name]
    assert r.kind in ("consistent", "bound_equality") and r.must_pass and r.passed
    assert r.predicted_s == pytest.approx(predicted, rel=1e-14)
    assert abs(r.measured_s / predicted - 1) <= B.REDUCED_REL_TOL
    assert abs(r.details["rel_err_event_part"]) <= B.REDUCED_REL_TOL


def test_printed_eq10_does_not_match_in_general(reduced: dict[str, B.CheckResult]) -> None:
    for name, expected in [
        ("eq10_printed[phi, e0=0.2]", 1.346917214 / 5.742347492 - 1),
        ("eq10_printed[theta, e0=-0.2]", 1.346917214 / 5.742347492 - 1),
        ("eq10_printed[psi, e0=pi/6]", 2.698348346 / 3.773566138 - 1),
    ]:
        r = reduced[name]
        assert r.kind == "printed" and r.expected_mismatch and not r.must_pass and r.passed
        assert r.rel_err == pytest.approx(expected, rel=1e-8)
        assert abs(r.rel_err) > B.PRINTED_MISMATCH_MIN


def test_printed_eq10_coincides_where_predicted(reduced: dict[str, B.CheckResult]) -> None:
    for name in (
        "eq10_printed[lam=1, e0=1]",
        "eq10_printed[psi, e0=lam^(-2/(alpha-1))]",
        "eq10_printed_reinterpreted[phi, e0=1]",
    ):
        r = reduced[name]
        assert r.kind == "printed" and not r.expected_mismatch and r.passed
        assert abs(r.rel_err) <= B.REDUCED_REL_TOL


def test_eq32_strict_cases_arrive_strictly_earlier(reduced: dict[str, B.CheckResult]) -> None:
    strict = [r for r in reduced.values() if r.kind == "bound_strict"]
    assert len(strict) == 5
    for r in strict:
        assert r.passed and r.measured_s < r.predicted_s * (1 - B.STRICT_MARGIN)
        assert abs(r.details["rel_err_vs_exact"]) <= B.REDUCED_REL_TOL
        assert r.details["margin_s"] > 0.1  # V0 = k = c = 1: every extra term matters


def test_reaching_law_is_faster_than_its_power_term_alone(reduced: dict[str, B.CheckResult]) -> None:
    r = reduced["eq19_reaching[Table 2, s0=1]"]
    assert r.measured_s < 1.0 / (0.5 * 0.2)  # k2-term alone: |s0|^(1-nu)/(k2 (1-nu)) = 10 s


# ---------------------------------------------------------------------------------------
# the report, the JSON and the command


def _row(passed: bool = True, must_pass: bool = True) -> B.CheckResult:
    return B.CheckResult(
        name="x",
        equation="(0)",
        kind="consistent",
        params={"a": 1.0},
        predicted_s=1.0,
        measured_s=math.nan,
        rel_err=math.nan,
        tolerance=1e-8,
        passed=passed,
        must_pass=must_pass,
        expected_mismatch=False,
        criterion="c",
        note="n",
        details={"arr": np.arange(2.0), "flag": np.bool_(True)},
    )


def test_json_is_self_explanatory_and_valid(reduced: dict[str, B.CheckResult]) -> None:
    rows = list(reduced.values()) + [_row()]
    data = json.loads(B.to_json(rows))
    assert isinstance(data, list) and len(data) == len(rows)
    for d in data:
        for key in (
            "name",
            "params",
            "predicted_s",
            "measured_s",
            "rel_err",
            "passed",
            "kind",
            "expected_mismatch",
            "must_pass",
            "tolerance",
            "criterion",
            "note",
            "details",
        ):
            assert key in d
    assert data[-1]["measured_s"] is None and data[-1]["details"] == {"arr": [0.0, 1.0], "flag": True}
    printed = [d for d in data if d["kind"] == "printed"]
    assert {d["expected_mismatch"] for d in printed} == {True, False}


def test_table_lists_every_row(reduced: dict[str, B.CheckResult]) -> None:
    text = B.format_table(list(reduced.values()))
    for name in reduced:
        assert name in text
    assert "MISMATCH (as expected)" in text and "MATCH (as expected)" in text
    assert "summary: 16/16 required checks pass; 6/6 printed-formula rows behave as expected" in text


def test_command_exit_status_output_and_files(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
                                              tmp_path: Path) -> None:
    from quav_harness import cli

    seen: list[int | None] = []

    def fake(rows: list[B.CheckResult]) -> Any:
        def run_all_checks(jobs: int | None = 1, progress: Any = None) -> list[B.CheckResult]:
            seen.append(jobs)
            return rows
        return run_all_checks

    monkeypatch.setattr(B, "run_all_checks", fake([_row(), _row(passed=False, must_pass=False)]))
    assert cli.main(["bounds", "--json", "--out", str(tmp_path)]) == 0  # an informational row does not fail
    out = capsys.readouterr().out
    assert len(json.loads(out)) == 2  # stdout is the JSON alone
    assert len(json.loads((tmp_path / "bounds" / "checks.json").read_text())) == 2
    assert "summary: 1/1 required checks pass" in (tmp_path / "bounds" / "checks.txt").read_text()
    monkeypatch.setattr(B, "run_all_checks", fake([_row(), _row(passed=False)]))
    assert cli.main(["bounds", "--out", str(tmp_path), "--jobs", "3"]) == 1
    assert "FAIL" in capsys.readouterr().out
    # --quiet: the summary line on stdout; where the files are is a status line, on stderr
    assert cli.main(["-q", "bounds", "--out", str(tmp_path)]) == 1
    cap = capsys.readouterr()
    assert cap.out.splitlines() == ["summary: 1/2 required checks pass; 0/0 printed-formula rows behave as expected"]
    assert cap.err.splitlines()[-1] == f"bounds: results in {tmp_path / 'bounds'}"
    assert seen == [None, 3, None]
    for bad in (["--bogus"], ["--jobs", "0"]):
        with pytest.raises(SystemExit) as exc:
            cli.main(["bounds", *bad])
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert len(err.splitlines()) == 1 and err.startswith("quav-harness") and bad[0] in err


def test_parallel_checks_give_the_same_rows_in_the_same_order(monkeypatch: pytest.MonkeyPatch) -> None:
    import functools

    calls = [B.reduced_checks, functools.partial(B._as_rows, B.check_lyapunov, 1.0, 1.0),
             functools.partial(B._as_rows, B.check_reaching, 1.0, 0.5, 0.5, 0.8, "s0=1")]
    monkeypatch.setattr(B, "check_calls", lambda: calls)
    done: list[int] = []
    one = B.run_all_checks(jobs=1)
    two = B.run_all_checks(jobs=2, progress=lambda n, total: done.append(n))
    assert [r.to_dict() for r in two] == [r.to_dict() for r in one]
    assert len(one) == len(B.reduced_checks()) + 2 and done == [1, 2, 3]


def test_closed_loop_rows_fail_loudly_without_the_extension(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(B, "quavctl_available", lambda: (False, "ImportError: test"))
    rows = B.closed_loop_checks() + B.adaptive_checks()
    assert rows and all(r.must_pass and not r.passed and "not importable" in r.note for r in rows)


# ---------------------------------------------------------------------------------------
# checks 5-6: through the bound C++ controller


@pytest.fixture(scope="module")
def quavctl() -> Any:
    return pytest.importorskip("quavctl")


def test_table2_is_the_library_default(quavctl: Any) -> None:
    from quav_harness.bounds.closed_loop import axis_gains

    for ax in ("phi", "theta", "psi"):
        assert axis_gains(ax) == pytest.approx(T2[ax])
    assert quavctl.ArsmcParams().e_dot_floor == pytest.approx(1e-3)


def test_closed_loop_goes_through_the_compiled_controller(quavctl: Any) -> None:
    from quav_harness.bounds.closed_loop import simulate_axis

    assert not inspect.isfunction(quavctl.AttitudeArsmc.step)  # a C++ method, not Python
    assert not inspect.isfunction(quavctl.Plant.rk4_step)
    assert not inspect.isfunction(quavctl.run_attitude_axis)  # and so is the loop over them
    tr = simulate_axis("phi", 0.2, t_final=0.01)
    assert tr.controller_type.startswith("quavctl")
    assert tr.other_axes_max_abs_e == 0.0  # only the commanded axis moves
    assert tr.eps[0] == pytest.approx(-0.2) and tr.s[0] == pytest.approx(0.0, abs=1e-15)  # eq. (13)
    assert tr.sigma[0] == pytest.approx(0.2 / 0.5)


def _python_loop(quavctl: Any, axis: str, target: float, dist: np.ndarray, gains: dict[str, float],
                 dt: float = 1e-4) -> dict[str, np.ndarray]:
    """The loop simulate_axis ran in Python before the C++ one: step, record, rk4_step."""
    ai = ("phi", "theta", "psi").index(axis)
    vp, ap = quavctl.VehicleParams(), quavctl.ArsmcParams()
    axp = getattr(ap, axis)
    for k, v in gains.items():
        setattr(axp, k, v)
    setattr(ap, axis, axp)
    ctl, plant = quavctl.AttitudeArsmc(ap, vp, quavctl.PrintedForms()), quavctl.Plant(vp)
    ctl.reset()
    x, ref, zero3, d = np.zeros(12), np.zeros(3), np.zeros(3), np.zeros(6)
    ref[ai] = target
    u = np.array([vp.mass * vp.gravity, 0.0, 0.0, 0.0])
    cols: dict[str, list[Any]] = {c: [] for c in ("e", "e_dot", "eps", "s", "sigma", "torque", "floor", "b_hat")}
    bit = (quavctl.flag.EDOT_FLOOR_PHI, quavctl.flag.EDOT_FLOOR_THETA, quavctl.flag.EDOT_FLOOR_PSI)[ai]
    for k in range(len(dist)):
        out = ctl.step(x, ref, zero3, zero3, dt)
        assert not out.flags & quavctl.flag.FAULT_MASK
        for c, v in (("e", out.e), ("e_dot", out.e_dot), ("eps", out.eps), ("s", out.s), ("sigma", out.sigma),
                     ("torque", out.torque), ("b_hat", np.asarray(out.b_hat))):
            cols[c].append(v[ai])
        cols["floor"].append(1.0 if out.flags & bit else 0.0)
        u[1:4] = out.torque
        d[3 + ai] = dist[k]
        x = plant.rk4_step(x, u, vp.mass, d, dt)
    return {c: np.array(v) for c, v in cols.items()}


@pytest.mark.parametrize(
    ("axis", "target", "gains", "varying"),
    [("phi", 0.2, {"eta0": 20.0, "eta1": 20.0, "eta2": 20.0}, False),
     ("psi", math.pi / 6, {}, True),
     ("theta", -0.4, dict(lam=1.5, alpha=1.2, beta=0.7, omega=1.0, k1=2.0, k2=1.0, nu=0.3), True)],
)
def test_the_cpp_loop_is_the_python_loop(quavctl: Any, axis: str, target: float, gains: dict[str, float],
                                         varying: bool) -> None:
    from quav_harness.bounds.closed_loop import simulate_axis

    n, dt = 2000, 1e-4
    t = np.arange(n) * dt
    dist = 0.3 + 0.2 * np.sin(40.0 * t) if varying else np.full(n, -0.3)
    ref = _python_loop(quavctl, axis, target, dist, gains)
    tr = simulate_axis(axis, target, t_final=n * dt, gains=gains,
                       disturbance=(lambda tk: 0.3 + 0.2 * math.sin(40.0 * tk)) if varying else -0.3)
    assert len(tr.t) == n and tr.t[-1] == (n - 1) * dt
    np.testing.assert_array_equal(tr.disturbance, dist)
    got = {"e": tr.e, "e_dot": tr.e_dot, "eps": tr.eps, "s": tr.s, "sigma": tr.sigma, "torque": tr.torque,
           "floor": tr.floor_active, "b_hat": tr.b_hat}
    for c, want in ref.items():  # the same arithmetic: 1e-12 of each column's scale
        np.testing.assert_allclose(got[c], want, rtol=1e-12, atol=1e-12 * float(np.max(np.abs(want))), err_msg=c)
    assert 0 < tr.floor_active.sum() < n and tr.b_hat[-1, 0] > 0  # both branches of the law ran
    assert tr.other_axes_max_abs_e == 0.0


def test_disturbances_are_sampled_once_per_step(quavctl: Any) -> None:
    from quav_harness.bounds.closed_loop import sample_disturbance, simulate_axis

    calls: list[Any] = []

    def scalar_only(t: float) -> float:
        calls.append(t)
        return 0.5 if t < 0.01 else -0.5  # an array raises ("truth value ... is ambiguous")

    d = sample_disturbance(scalar_only, 300, 1e-4)
    # one try with the whole time array, then one call per step with a float k dt
    assert isinstance(calls[0], np.ndarray) and calls[1:] == list(np.arange(300) * 1e-4)
    assert all(type(c) is float for c in calls[1:]) and isinstance(d, np.ndarray)
    assert d[99] == 0.5 and d[100] == -0.5
    vec = sample_disturbance(lambda t: np.cos(t), 5, 0.1)  # vectorised: one call with every t
    np.testing.assert_array_equal(vec, np.cos(np.arange(5) * 0.1))
    assert sample_disturbance(0.25, 5, 0.1) == 0.25
    with pytest.raises(ValueError, match=r"one value per step, shape \(5,\)"):
        sample_disturbance(np.zeros(4), 5, 0.1)
    tr = simulate_axis("phi", 0.2, t_final=0.03, disturbance=scalar_only)
    np.testing.assert_array_equal(tr.disturbance, d)


def test_run_attitude_axis_names_bad_arguments_and_faults(quavctl: Any) -> None:
    from quav_harness.bounds.closed_loop import simulate_axis

    ap, vp = quavctl.ArsmcParams(), quavctl.VehicleParams()
    for kw, msg in [({"axis": 3}, r"axis = 3 is outside the allowed range \{0, 1, 2\}"),
                    ({"dt": -1.0}, r"dt = -1 is outside the allowed range \(0, inf\)"),
                    ({"steps": 0}, r"steps = 0 is outside the allowed range \[1, 100000000\]"),
                    ({"disturbance": np.zeros(7)}, r"len\(disturbance\) = 7 is outside the allowed range 1 or steps"),
                    ({"disturbance": np.array([0.0, np.nan, 0.0])}, r"disturbance\[1\] = nan is outside"),
                    ({"target": math.inf}, r"target = inf is outside the allowed range \(-inf, inf\)")]:
        args = {"axis": 0, "target": 0.2, "dt": 1e-4, "steps": 3, "disturbance": 0.0} | kw
        with pytest.raises(ValueError, match=msg):
            quavctl.run_attitude_axis(ap, vp, **args)
    # a finite disturbance that overflows the state: the next controller step is rejected
    d = np.zeros(100)
    d[3] = np.finfo(float).max
    with pytest.raises(RuntimeError, match=r"rejected step 4 \(t = 0.0004 s\), flags = 0x1 \(NON_FINITE_STATE\)"):
        simulate_axis("theta", 0.1, t_final=0.01, disturbance=d)
    with pytest.raises(ValueError, match="printed form 'eq99' is not one of"):
        simulate_axis("theta", 0.1, t_final=0.01, printed=("eq99",))
    r = quavctl.run_attitude_axis(ap, vp, 2, 0.5, 1e-4, 10, 0.0)
    assert r.rows == 10 and r.b_hat.shape == (10, 3) and r.flags_seen & quavctl.flag.EDOT_FLOOR_PSI


def test_invalid_gains_are_rejected_by_the_controller(quavctl: Any) -> None:
    from quav_harness.bounds.closed_loop import simulate_axis

    with pytest.raises(ValueError, match="alpha"):
        simulate_axis("theta", 0.1, t_final=0.01, gains={"alpha": 2.5})
    with pytest.raises(ValueError, match="gain 'gamma' is not one of"):
        simulate_axis("theta", 0.1, t_final=0.01, gains={"gamma": 1.0})


@pytest.fixture(scope="module")
def closed_loop(quavctl: Any) -> dict[str, B.CheckResult]:
    return {r.name: r for r in B.closed_loop_checks()}


@pytest.mark.slow
@pytest.mark.parametrize("axis", ["phi", "theta", "psi"])
def test_closed_loop_eq16_with_table2(closed_loop: dict[str, B.CheckResult], axis: str) -> None:
    r = closed_loop[f"eq16_closed_loop[{axis}, Table 2]"]
    assert r.passed, r.details
    assert abs(r.measured_s - r.predicted_s) <= B.CL_TIME_TOL_STEPS * 1e-4
    assert r.details["max_abs_s"] < 0.3 * B.CL_EPS_TOL  # s(0) = 0 of (13) is kept
    assert r.details["t_eps_to_zero_s"] == pytest.approx(
        float(B.t_integral_surface(r.details["eps0"], T2[axis]["omega"], T2[axis]["beta"]))
    )


@pytest.mark.slow
@pytest.mark.parametrize("axis", ["phi", "theta", "psi"])
def test_closed_loop_eq10_bound_with_table2(closed_loop: dict[str, B.CheckResult], axis: str) -> None:
    r = closed_loop[f"eq10_closed_loop[{axis}, Table 2]"]
    assert r.passed, r.details
    assert r.measured_s <= r.predicted_s
    assert abs(r.measured_s - r.details["sharp_prediction_s"]) <= B.CL_TIME_TOL_STEPS * 1e-4
    assert r.details["final_abs_e"] < 1e-6


@pytest.mark.slow
def test_closed_loop_with_other_valid_gains(closed_loop: dict[str, B.CheckResult]) -> None:
    others = [r for n, r in closed_loop.items() if "Table 2" not in n]
    assert len(others) == 6
    assert all(r.passed for r in others), [(r.name, r.details) for r in others if not r.passed]


@pytest.fixture(scope="module")
def adaptive(quavctl: Any) -> dict[str, B.CheckResult]:
    return {r.name: r for r in B.adaptive_checks()}


@pytest.mark.slow
def test_adaptive_table2_slow_phase(adaptive: dict[str, B.CheckResult]) -> None:
    r = adaptive["eq20_adaptive_slow[phi, Table 2, Delta=0.5]"]
    assert r.passed, r.details
    d = r.details
    assert d["b_hat_monotone"] and d["b_eff_final"] < d["abs_Delta_bound"]  # not yet enough gain
    assert d["final_abs_e"] < 1e-6  # ... yet e converges: the floored reaching terms carry Delta
    assert abs(r.rel_err) <= B.QUASI_STATIC_TOL
    assert d[f"predicted_hold_{B.ADAPT_HOLD_TOL:g}_s"] > 100.0


@pytest.mark.parametrize(
    "name",
    [
        "eq20_adaptive_hold[phi, eta=20, Delta=0.5]",
        "eq20_adaptive_hold[phi, eta=20, Delta=0.3+0.2sin2t]",
        "eq20_adaptive_hold[psi, eta=20, Delta=-0.3]",
    ],
)
@pytest.mark.slow
def test_adaptive_gains_grow_until_s_is_held(adaptive: dict[str, B.CheckResult], name: str) -> None:
    r = adaptive[name]
    assert r.passed, r.details
    d = r.details
    assert d["b_eff_at_hold"] >= d["abs_Delta_bound"]  # the adaptive bound covers |Delta|
    assert d["final_abs_s"] <= B.ADAPT_HOLD_TOL and r.measured_s < 2.0


# ---------------------------------------------------------------------------------------
# eq. (32) along the closed-loop runs of check 6


@pytest.mark.parametrize(
    ("name", "reached", "k_ratio_min"),
    [
        ("eq32_closed_loop[phi, Table 2, Delta=0.5]", False, 1e5),
        ("eq32_closed_loop[phi, eta=20, Delta=0.5]", True, 1e4),
        ("eq32_closed_loop[phi, eta=20, Delta=0.3+0.2sin2t]", True, 1e4),
        ("eq32_closed_loop[psi, eta=20, Delta=-0.3]", True, 1e3),
    ],
)
@pytest.mark.slow
def test_eq32_holds_along_the_adaptive_runs_up_to_the_reaching_time(
        adaptive: dict[str, B.CheckResult], name: str, reached: bool, k_ratio_min: float) -> None:
    r = adaptive[name]
    assert r.passed and r.kind == "lyapunov" and r.must_pass, r.details
    d = r.details
    assert d["reached"] is reached
    # V_dot > 0 only at t = 0 (s(0) = 0: V_dot(0) is all 2nd-order part), with the floor active
    assert d["t_max_V_dot_s"] == 0.0 and d["floor_active_at_max_V_dot"]
    assert 2e-7 < d["max_V_dot"] < 5e-7
    assert d["max_V_dot"] == pytest.approx(d["second_order_at_max_V_dot"], rel=1e-7)
    assert d["max_V_dot_minus_second_order"] <= 1e-14  # measured <= 2e-15: the tolerance is rounding
    assert d["max_V_dot_minus_second_order_after_t0"] < -1e-7  # strictly decreasing after the first step
    assert d["mu_max"] < 0.45
    # k(t) is nowhere near a constant, so (32) with the smallest k is a very loose bound
    assert d["k_at_0"] < 0 < d["k_min"] and d["k_max_over_min"] > k_ratio_min
    assert r.predicted_s > 1e3 * r.measured_s
    if reached:  # after t_r V rises again: b_hat overshoots while mu < 1 (the expected mismatch)
        assert 0.6 < r.measured_s < 0.9 and r.measured_s < d["t_V_min_s"] < d["t_s_held_s"]
        assert d["V_min"] < d["V_at_t_r"] < d["V0"] and d["V_end"] > d["V_min"]
        assert d["after_t_r_fraction_V_dot_gt_tol"] > 0.9 and d["after_t_r_max_V_dot"] > 1e-4
        assert d["V_dot_model_max_abs_err_rel"] < 1e-4  # the mu form of s_dot is what the runs do
    else:
        assert d["b_eff_at_t_r"] < 0.5 * d["abs_Delta_bound"] and r.measured_s == pytest.approx(40.0, abs=1e-3)


def test_eq32_closed_loop_fails_for_broken_laws(quavctl: Any) -> None:
    import dataclasses

    from quav_harness.bounds.closed_loop import simulate_axis
    from quav_harness.bounds.closed_loop_lyapunov import LYAP_ROUNDOFF_TOL, check_lyapunov_closed_loop

    fast = {"eta0": 20.0, "eta1": 20.0, "eta2": 20.0}
    good = simulate_axis("phi", 0.2, t_final=1.0, gains=fast, disturbance=0.5)
    ok = check_lyapunov_closed_loop(good, "good", delta_bound=0.5)
    assert ok.passed and ok.details["max_V_dot_minus_second_order"] <= LYAP_ROUNDOFF_TOL
    # the adaptive term with the printed + sign of (19) (positive feedback): a real closed loop
    plus = simulate_axis("phi", 0.2, t_final=1.0, gains=fast, disturbance=0.5, printed=("eq19_plus_sign",))
    bad = check_lyapunov_closed_loop(plus, "plus", delta_bound=0.5)
    assert not bad.passed and bad.details["max_V_dot_minus_second_order"] > 1e-2
    assert bad.details["fraction_V_dot_le_tol"] < 0.9 and bad.details["k_min"] < 0
    # the adaptive law with the wrong sign (b_hat integrating -eta |s|), on the recorded run
    flipped = check_lyapunov_closed_loop(dataclasses.replace(good, b_hat=-good.b_hat), "flip", delta_bound=0.5)
    assert not flipped.passed and flipped.details["max_V_dot_minus_second_order"] > 1e-2
    # a bound below the disturbance (|Delta| = 0.5 > b0 = 0.3): the premise of (25) is false
    low = check_lyapunov_closed_loop(good, "low", delta_bound=0.3)
    assert not low.passed and low.details["max_V_dot_minus_second_order"] > 1e-4
    with pytest.raises(ValueError, match="delta_bound > 0"):
        check_lyapunov_closed_loop(good, "zero", delta_bound=0.0)
