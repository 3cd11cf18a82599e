"""Numerical verification of the finite-time convergence claims of section III.A (eqs. 10, 16, 32, 19).

``quav-harness bounds [--json] [--out DIR] [--jobs N] [--quiet]`` runs :func:`run_all_checks` and prints one row per check:
the parameters, the predicted time, the measured time, their relative difference
``rel_err = (measured - predicted) / predicted`` and whether the row behaved as expected.

Checks (docs/bounds.md states each claim, the tolerance and why):

1. eq. (10), the NTSM phase, e_dot = -sig^(1/alpha)(e/lam): the corrected time (NOTES.md)
   must match; the printed one is reported beside it and does not match except where
   |e0| = lam^(-2/(alpha-1)) (e.g. lam = 1, |e0| = 1) or, read as the surface
   e + lam^-1 sig^alpha(e_dot), at |e0| = 1.
2. eq. (16), eps_dot = -omega sig^beta(eps).
3. eq. (32), V_dot <= -k V^(1/2): the equality case is exact, strict cases arrive earlier.
4. the reaching law of eq. (19) without disturbance, s_dot = -k1 s - k2 sig^nu(s).
5. the bound C++ ARSMC (``quavctl.AttitudeArsmc``) on eq. (6) without disturbance.
6. the same with a disturbance: the adaptive gains b_hat of (20).
7. eq. (32) along each run of 6: V of (23) from the recorded signals, V_dot <= 0 up to the
   reaching time and the effective k(t) of (31) (:mod:`quav_harness.bounds.closed_loop_lyapunov`;
   each run's row follows its row of 6).

Checks 1-4 integrate the reduced dynamics with ``solve_ivp`` (see :mod:`quav_harness.bounds.ode`), checks
5-7 run the extension's own closed loop, ``quavctl.run_attitude_axis`` (see :mod:`quav_harness.bounds.closed_loop`).
"""

from __future__ import annotations

import argparse
import functools
import math
import sys
from collections.abc import Callable
from typing import Any, overload

import numpy as np

from quav_harness.common.cli_args import add_jobs, add_out, add_quiet, exit_codes, resolve_jobs

from .closed_loop import AXES, quavctl_available
from .closed_loop_checks import (
    ADAPT_HOLD_TOL,
    CL_EPS_TOL,
    CL_TIME_TOL_STEPS,
    QUASI_STATIC_TOL,
    check_adaptive,
    check_closed_loop,
    closed_loop_e_tol,
    not_importable_rows,
    quasi_static_duration,
    simulate_adaptive,
)
from .closed_loop_lyapunov import LYAP_ROUNDOFF_TOL, check_lyapunov_closed_loop
from .formulas import (
    FloatArray,
    ntsm_coincidence_e0,
    t_integral_surface,
    t_lyapunov_bound,
    t_ntsm_corrected,
    t_ntsm_printed,
    t_reaching,
)
from .ode import HittingTime
from .reduced import (
    LYAPUNOV_CASES,
    LyapunovCase,
    measure_integral_time,
    measure_lyapunov_time,
    measure_ntsm_time,
    measure_reaching_time,
    powdiff,
)
from .result import CheckResult, format_table, rel_diff, to_json

__all__ = [
    "ADAPT_HOLD_TOL",
    "CL_EPS_TOL",
    "CL_TIME_TOL_STEPS",
    "LYAPUNOV_CASES",
    "LYAP_ROUNDOFF_TOL",
    "PRINTED_MISMATCH_MIN",
    "QUASI_STATIC_TOL",
    "REDUCED_REL_TOL",
    "STRICT_MARGIN",
    "TABLE2",
    "CheckResult",
    "HittingTime",
    "LyapunovCase",
    "adaptive_rows",
    "check_adaptive",
    "check_closed_loop",
    "check_integral_surface",
    "check_lyapunov",
    "check_lyapunov_closed_loop",
    "check_ntsm",
    "check_reaching",
    "check_calls",
    "closed_loop_e_tol",
    "format_table",
    "measure_integral_time",
    "measure_lyapunov_time",
    "measure_ntsm_time",
    "measure_reaching_time",
    "ntsm_coincidence_e0",
    "quasi_static_duration",
    "run",
    "run_all_checks",
    "setup_parser",
    "t_integral_surface",
    "t_lyapunov_bound",
    "t_ntsm_corrected",
    "t_ntsm_printed",
    "t_reaching",
    "to_json",
]

# ---------------------------------------------------------------------------------------
# Tolerances of checks 1-4 (docs/bounds.md, "Tolerances"); checks 5-6: quav_harness.bounds.closed_loop_checks.
#: Reduced dynamics: relative tolerance on the total time and on the solver-integrated part.
#: LSODA at rtol 1e-12 reproduces the closed forms to <= 2e-11 in the worst of ~4500 random
#: cases (typically 1e-13); 1e-8 leaves over two decades of margin and still rejects any
#: formula error (the printed eq. (10) is off by 1e-3 or more except where it coincides).
REDUCED_REL_TOL = 1e-8
#: A printed-formula row "does not match" when |rel_err| exceeds this (1e5 x REDUCED_REL_TOL).
PRINTED_MISMATCH_MIN = 1e-3
#: Strict cases of eq. (32): "strictly earlier" means measured < bound (1 - STRICT_MARGIN).
STRICT_MARGIN = 1e-6

#: Table 2's ARSMC gains (the values quavctl.ArsmcParams() defaults to; a test checks it).
TABLE2: dict[str, dict[str, float]] = {
    "phi": dict(lam=0.5, alpha=1.4, beta=0.5, omega=0.5, k1=0.5, k2=0.5, nu=0.8, eta0=0.5, eta1=0.5, eta2=0.5),
    "theta": dict(lam=0.5, alpha=1.4, beta=0.5, omega=0.5, k1=0.5, k2=0.5, nu=0.8, eta0=0.5, eta1=0.5, eta2=0.5),
    "psi": dict(lam=0.9, alpha=1.4, beta=0.1, omega=0.1, k1=0.5, k2=0.5, nu=0.8, eta0=0.1, eta1=0.1, eta2=0.1),
}


# ---------------------------------------------------------------------------------------
# Check rows of the reduced dynamics.


def _ht_details(ht: HittingTime, predicted_event: float) -> dict[str, Any]:
    return {
        "solver": ht.method,
        "rtol": ht.rtol,
        "threshold": ht.threshold,
        "event_s": ht.event_s,
        "tail_s": ht.tail_s,
        "tail_fraction": ht.tail_fraction,
        "predicted_event_s": predicted_event,
        "rel_err_event_part": rel_diff(ht.event_s, predicted_event),
        "nfev": ht.nfev,
    }


def _consistent_row(
    name: str,
    equation: str,
    params: dict[str, Any],
    predicted: float,
    predicted_event: float,
    ht: HittingTime,
    note: str,
) -> CheckResult:
    rel = rel_diff(ht.total_s, predicted)
    rel_ev = rel_diff(ht.event_s, predicted_event)
    ok = abs(rel) <= REDUCED_REL_TOL and abs(rel_ev) <= REDUCED_REL_TOL
    return CheckResult(
        name=name,
        equation=equation,
        kind="consistent",
        params=params,
        predicted_s=predicted,
        measured_s=ht.total_s,
        rel_err=rel,
        tolerance=REDUCED_REL_TOL,
        passed=ok,
        must_pass=True,
        expected_mismatch=False,
        criterion="|rel_err| <= tol for the total and for the solver-integrated part (details)",
        note=note,
        details=_ht_details(ht, predicted_event),
    )


def check_ntsm(e0: float, lam: float, alpha: float, label: str, *, printed: str = "mismatch") -> list[CheckResult]:
    """Check 1: corrected (10) must match; printed (10) row with the expectation ``printed``.

    ``printed``: ``"mismatch"`` (the general case), ``"coincide"`` (|e0| = lam^(-2/(alpha-1)))
    or ``"reinterpreted"`` (surface e + lam^-1 sig^alpha(e_dot) at |e0| = 1: the printed
    value is compared with the dynamics e_dot = -sig^(1/alpha)(lam e)).
    """
    a = alpha
    q = (a - 1.0) / a
    params = {"e0": e0, "lam": lam, "alpha": alpha}
    rows: list[CheckResult] = []
    printed_t = float(t_ntsm_printed(lam, alpha))
    if printed == "reinterpreted":
        lam_eff = 1.0 / lam
        ht = measure_ntsm_time(e0, lam_eff, alpha)
        rel = rel_diff(ht.total_s, printed_t)
        rows.append(
            CheckResult(
                name=f"eq10_printed_reinterpreted[{label}]",
                equation="(10) printed",
                kind="printed",
                params={**params, "surface": "e + lam^-1 sig^alpha(e_dot)"},
                predicted_s=printed_t,
                measured_s=ht.total_s,
                rel_err=rel,
                tolerance=REDUCED_REL_TOL,
                passed=abs(rel) <= REDUCED_REL_TOL,
                must_pass=False,
                expected_mismatch=False,
                criterion="expected to coincide: |rel_err| <= tol",
                note="printed (10) is the corrected formula for the surface e + lam^-1 sig^alpha(e_dot) at |e0| = 1"
                " (dynamics e_dot = -sig^(1/alpha)(lam e))",
                details=_ht_details(ht, float(lam_eff ** (1 / a)) / q * powdiff(e0, ht.threshold, q)),
            )
        )
        return rows
    ht = measure_ntsm_time(e0, lam, alpha)
    pred = float(t_ntsm_corrected(e0, lam, alpha))
    pred_ev = lam ** (1 / a) / q * powdiff(e0, ht.threshold, q)
    rows.append(
        _consistent_row(
            f"eq10_corrected[{label}]",
            "(10) corrected",
            params,
            pred,
            pred_ev,
            ht,
            "lam^(1/alpha) |e0|^(1-1/alpha) / (1-1/alpha) on eps = e + lam sig^alpha(e_dot) = 0",
        )
    )
    rel = rel_diff(ht.total_s, printed_t)
    coincide_e0 = float(ntsm_coincidence_e0(lam, alpha))
    if printed == "coincide":
        ok = abs(rel) <= REDUCED_REL_TOL
        crit = "expected to coincide: |rel_err| <= tol"
        note = f"coincidence point |e0| = lam^(-2/(alpha-1)) = {coincide_e0:.6g}"
    else:
        ok = abs(rel) > PRINTED_MISMATCH_MIN
        crit = f"expected mismatch: |rel_err| > {PRINTED_MISMATCH_MIN:g}"
        note = (
            f"printed (10) lam^(-1/alpha)/(1-1/alpha) ignores e0; it is right only at "
            f"|e0| = lam^(-2/(alpha-1)) = {coincide_e0:.6g}"
        )
    rows.append(
        CheckResult(
            name=f"eq10_printed[{label}]",
            equation="(10) printed",
            kind="printed",
            params=params,
            predicted_s=printed_t,
            measured_s=ht.total_s,
            rel_err=rel,
            tolerance=REDUCED_REL_TOL if printed == "coincide" else PRINTED_MISMATCH_MIN,
            passed=ok,
            must_pass=False,
            expected_mismatch=(printed != "coincide"),
            criterion=crit,
            note=note,
            details={"corrected_s": pred, "coincidence_abs_e0": coincide_e0},
        )
    )
    return rows


def check_integral_surface(eps0: float, omega: float, beta: float, label: str) -> CheckResult:
    """Check 2: eq. (16)."""
    ht = measure_integral_time(eps0, omega, beta)
    q = 1.0 - beta
    pred = float(t_integral_surface(eps0, omega, beta))
    pred_ev = powdiff(eps0, ht.threshold, q) / (omega * q)
    return _consistent_row(
        f"eq16[{label}]",
        "(16)",
        {"eps0": eps0, "omega": omega, "beta": beta},
        pred,
        pred_ev,
        ht,
        "|eps0|^(1-beta) / (omega (1-beta)) for eps_dot = -omega sig^beta(eps)",
    )


def check_reaching(s0: float, k1: float, k2: float, nu: float, label: str) -> CheckResult:
    """Check 4: reaching time of eq. (19) without disturbance."""
    ht = measure_reaching_time(s0, k1, k2, nu)
    q = 1.0 - nu
    pred = float(t_reaching(s0, k1, k2, nu))
    # t(s0) - t(thr) = [ln(1 + a s0^q) - ln(1 + a thr^q)] / (k1 q), a = k1/k2, without cancellation
    aa = k1 / k2
    pred_ev = math.log1p(aa * powdiff(s0, ht.threshold, q) / (1 + aa * ht.threshold**q)) / (k1 * q)
    return _consistent_row(
        f"eq19_reaching[{label}]",
        "(19) reaching law",
        {"s0": s0, "k1": k1, "k2": k2, "nu": nu},
        pred,
        pred_ev,
        ht,
        "ln(1 + k1 |s0|^(1-nu)/k2) / (k1 (1-nu)) for s_dot = -k1 s - k2 sig^nu(s)",
    )


def check_lyapunov(v0: float, k: float, case: str = "equality", c: float = 1.0) -> CheckResult:
    """Check 3: eq. (32); the equality case must match, strict cases must arrive strictly earlier."""
    lc = LYAPUNOV_CASES[case]
    ht = measure_lyapunov_time(v0, k, case, c)
    bound = float(t_lyapunov_bound(v0, k))
    rel = rel_diff(ht.total_s, bound)
    params = {"V0": v0, "k": k, "case": lc.formula} | ({} if case == "equality" else {"c": c})
    if case == "equality":
        pred_ev = 2.0 * powdiff(v0, ht.threshold, 0.5) / k
        row = _consistent_row(
            f"eq32_equality[V0={v0:g},k={k:g}]",
            "(32)",
            params,
            bound,
            pred_ev,
            ht,
            "V_dot = -k V^(1/2) reaches 0 exactly at 2 V0^(1/2)/k",
        )
        row.kind = "bound_equality"
        return row
    assert lc.exact is not None
    exact = lc.exact(v0, k, c)
    rel_exact = rel_diff(ht.total_s, exact)
    earlier = ht.total_s < bound * (1.0 - STRICT_MARGIN)
    ok = earlier and abs(rel_exact) <= REDUCED_REL_TOL
    d = _ht_details(ht, math.nan)
    del d["predicted_event_s"], d["rel_err_event_part"]
    d |= {"exact_s": exact, "exact_how": lc.exact_how, "rel_err_vs_exact": rel_exact, "margin_s": bound - ht.total_s}
    return CheckResult(
        name=f"eq32_strict[{case}]",
        equation="(32)",
        kind="bound_strict",
        params=params,
        predicted_s=bound,
        measured_s=ht.total_s,
        rel_err=rel,
        tolerance=STRICT_MARGIN,
        passed=ok,
        must_pass=True,
        expected_mismatch=False,
        criterion=f"measured < bound (1 - {STRICT_MARGIN:g}) and |measured/exact - 1| <= {REDUCED_REL_TOL:g}",
        note=f"{lc.formula}: strictly earlier than the bound; exact {exact:.10g} s ({lc.exact_how})",
        details=d,
    )


# ---------------------------------------------------------------------------------------
# The suite, the table and the command.

#: check 5, other valid gains: (axis, target [rad], label, overrides)
OTHER_GAINS: tuple[tuple[str, float, str, dict[str, float]], ...] = (
    ("phi", 0.3, "phi fast", dict(lam=0.3, alpha=1.7, beta=0.3, omega=2.0, k1=5.0, k2=5.0, nu=0.5)),
    ("theta", -0.4, "theta alpha 1.2", dict(lam=1.5, alpha=1.2, beta=0.7, omega=1.0, k1=2.0, k2=1.0, nu=0.3)),
    ("psi", 1.0, "psi mid", dict(lam=0.6, alpha=1.5, beta=0.4, omega=0.8, k1=1.0, k2=2.0, nu=0.6)),
)


@overload
def _sine_disturbance(t: float) -> float: ...


@overload
def _sine_disturbance(t: FloatArray) -> FloatArray: ...


def _sine_disturbance(t: float | FloatArray) -> float | FloatArray:
    """0.3 + 0.2 sin(2 t) rad/s^2"""
    # numpy, so that simulate_axis samples it in one call (sample_disturbance)
    if isinstance(t, np.ndarray):
        return 0.3 + 0.2 * np.sin(2.0 * t)
    return 0.3 + 0.2 * math.sin(2.0 * t)


def reduced_checks() -> list[CheckResult]:
    """Checks 1-4 (reduced dynamics, Table 2 parameters plus the coincidence rows)."""
    rows: list[CheckResult] = []
    t2 = TABLE2
    # check 1
    rows += check_ntsm(0.2, t2["phi"]["lam"], t2["phi"]["alpha"], "phi, e0=0.2")
    rows += check_ntsm(-0.2, t2["theta"]["lam"], t2["theta"]["alpha"], "theta, e0=-0.2")
    rows += check_ntsm(math.pi / 6, t2["psi"]["lam"], t2["psi"]["alpha"], "psi, e0=pi/6")
    rows += check_ntsm(1.0, 1.0, 1.4, "lam=1, e0=1", printed="coincide")
    psi_c = float(ntsm_coincidence_e0(t2["psi"]["lam"], t2["psi"]["alpha"]))
    rows += check_ntsm(psi_c, t2["psi"]["lam"], t2["psi"]["alpha"], "psi, e0=lam^(-2/(alpha-1))", printed="coincide")
    rows += check_ntsm(1.0, t2["phi"]["lam"], t2["phi"]["alpha"], "phi, e0=1", printed="reinterpreted")
    # check 2
    rows.append(check_integral_surface(-0.2, t2["phi"]["omega"], t2["phi"]["beta"], "phi/theta, eps0=-0.2"))
    rows.append(check_integral_surface(-math.pi / 6, t2["psi"]["omega"], t2["psi"]["beta"], "psi, eps0=-pi/6"))
    # check 3
    rows.append(check_lyapunov(1.0, 1.0))
    rows.append(check_lyapunov(0.02, 0.5))
    for case in ("linear", "quarter_power", "constant", "quadratic", "time_varying"):
        rows.append(check_lyapunov(1.0, 1.0, case, 1.0))
    # check 4
    g = t2["phi"]
    rows.append(check_reaching(1.0, g["k1"], g["k2"], g["nu"], "Table 2, s0=1"))
    rows.append(check_reaching(-1e-3, g["k1"], g["k2"], g["nu"], "Table 2, s0=-1e-3"))
    return rows


def _closed_loop_calls() -> list[Callable[[], list[CheckResult]]]:
    """Check 5, one call per closed loop (Table 2 for phi, theta, psi, then other valid gains)."""
    targets = {"phi": 0.2, "theta": -0.2, "psi": math.pi / 6}
    calls: list[Callable[[], list[CheckResult]]] = [
        functools.partial(check_closed_loop, axis, targets[axis], f"{axis}, Table 2") for axis in AXES]
    calls += [functools.partial(check_closed_loop, axis, target, label, over)
              for axis, target, label, over in OTHER_GAINS]
    return calls


def _adaptive_calls() -> list[Callable[[], list[CheckResult]]]:
    """Check 6 and eq. (32) along the same run, one call per run (phi: Table 2 adaptation
    rates, then faster rates eta = 20; psi)."""
    fast = dict(eta0=20.0, eta1=20.0, eta2=20.0)
    one = functools.partial
    return [
        one(adaptive_rows, "phi", 0.2, "phi, Table 2, Delta=0.5", disturbance=0.5, delta_bound=0.5,
            t_final=40.0, t_quasi=10.0),
        one(adaptive_rows, "phi", 0.2, "phi, eta=20, Delta=0.5", disturbance=0.5, delta_bound=0.5,
            t_final=10.0, gains=fast),
        one(adaptive_rows, "phi", 0.2, "phi, eta=20, Delta=0.3+0.2sin2t",
            disturbance=_sine_disturbance, delta_bound=0.5, t_final=10.0, gains=fast),
        one(adaptive_rows, "psi", math.pi / 6, "psi, eta=20, Delta=-0.3", disturbance=-0.3,
            delta_bound=0.3, t_final=15.0, gains=fast),
    ]


def adaptive_rows(axis: str, target: float, label: str, *, disturbance: float | Callable[[float], float],
                  delta_bound: float, t_final: float, gains: dict[str, float] | None = None,
                  t_quasi: float | None = None) -> list[CheckResult]:
    """One adaptive run (:func:`simulate_adaptive`), two rows: check 6 (:func:`check_adaptive`)
    and eq. (32) along it (:func:`check_lyapunov_closed_loop`)."""
    tr = simulate_adaptive(axis, target, disturbance, t_final, gains)
    row20 = check_adaptive(axis, target, label, disturbance=disturbance, delta_bound=delta_bound, t_final=t_final,
                           gains=gains, t_quasi=t_quasi, trace=tr)
    extra = {k: row20.params[k] for k in ("disturbance", "t_final_s")}
    return [row20, check_lyapunov_closed_loop(tr, label, delta_bound=delta_bound, params=extra)]


def _as_rows(check: Callable[..., CheckResult], *args: Any, **kwargs: Any) -> list[CheckResult]:
    """``[check(*args, **kwargs)]``: a check that returns one row, as a call that returns rows."""
    return [check(*args, **kwargs)]


def closed_loop_checks() -> list[CheckResult]:
    """Check 5 (Table 2 for phi, theta, psi and other valid gains)."""
    names = [f"eq{n}_closed_loop[{a}]" for a in (*AXES, *(o[2] for o in OTHER_GAINS)) for n in (16, 10)]
    ok, why = quavctl_available()
    if not ok:
        return not_importable_rows(names, why, "closed_loop")
    return [row for call in _closed_loop_calls() for row in call()]


def adaptive_checks() -> list[CheckResult]:
    """Check 6 and eq. (32) along its runs (phi: Table 2 adaptation rates, then faster rates eta = 20; psi)."""
    ok, why = quavctl_available()
    if not ok:
        return (not_importable_rows(["eq20_adaptive[phi]"], why, "adaptive")
                + not_importable_rows(["eq32_closed_loop[phi]"], why, "lyapunov"))
    return [row for call in _adaptive_calls() for row in call()]


def check_calls() -> list[Callable[[], list[CheckResult]]]:
    """The suite as independent calls, in the order of the report (checks 1-7); each returns rows."""
    if not quavctl_available()[0]:  # the closed-loop groups become their "not importable" rows
        return [reduced_checks, closed_loop_checks, adaptive_checks]
    return [reduced_checks, *_closed_loop_calls(), *_adaptive_calls()]


def _call(fn: Callable[[], list[CheckResult]]) -> list[CheckResult]:
    return fn()


def run_all_checks(jobs: int | None = 1, progress: Callable[[int, int], None] | None = None) -> list[CheckResult]:
    """Every check of the issue, in order 1-7 (a row of 7 follows its run's row of 6).

    ``jobs`` > 1 runs the calls of :func:`check_calls` in that many processes (the
    reduced dynamics are solved in Python, so threads would share one GIL; the closed loops
    run in C++ without it); ``None``: the cpu count. ``progress(n_done, n_total)`` after each call.
    """
    calls = check_calls()
    workers = resolve_jobs(jobs, len(calls))
    out: list[list[CheckResult] | None] = [None] * len(calls)
    if workers == 1:
        for i, fn in enumerate(calls):
            out[i] = fn()
            if progress is not None:
                progress(i + 1, len(calls))
    else:
        import concurrent.futures as cf

        with cf.ProcessPoolExecutor(max_workers=workers) as pool:
            # the long adaptive runs first, so the short ones fill in around them
            futs = {pool.submit(_call, calls[i]): i for i in reversed(range(len(calls)))}
            for n, fut in enumerate(cf.as_completed(futs), 1):
                out[futs[fut]] = fut.result()
                if progress is not None:
                    progress(n, len(calls))
    return [row for rows in out if rows is not None for row in rows]


def setup_parser(p: argparse.ArgumentParser) -> None:
    """``quav-harness bounds``: the arguments (see :func:`run`)."""
    p.description = ("Verify the paper's finite-time convergence claims (eqs. 10, 16, 32, 19) numerically, "
                     "including closed-loop runs of the C++ ARSMC (docs/bounds.md); prints the table and "
                     "writes DIR/bounds/{checks.txt,checks.json}.")
    p.add_argument("--json", action="store_true", help="print the JSON list of check objects instead of the table")
    add_out(p, "bounds/checks.txt (the table) and bounds/checks.json")
    add_jobs(p, "check groups")
    add_quiet(p, "the summary line")
    p.epilog = exit_codes("a required check failed")


def run(args: argparse.Namespace) -> int:
    """``quav-harness bounds``: 0 when every required check passes, 1 otherwise."""
    from quav_harness.common.jsonio import write_json
    from quav_harness.common.progress import Progress

    n_calls = len(check_calls())
    with Progress(n_calls, "group", args.quiet) as prog:
        def tick(n_done: int, n_total: int) -> None:
            prog.advance()

        rows = run_all_checks(jobs=args.jobs, progress=tick)
    table = format_table(rows)
    out_dir = args.out / "bounds"
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "checks.txt").write_text(table + "\n", encoding="utf-8")
    write_json(out_dir / "checks.json", [r.to_dict() for r in rows])
    if args.json:
        print(to_json(rows))
    elif args.quiet:
        print(table.splitlines()[-1])
    else:
        print(table)
    print(f"bounds: results in {out_dir}", file=sys.stderr, flush=True)  # stdout: the table or JSON only
    return 0 if all(r.passed for r in rows if r.must_pass) else 1
