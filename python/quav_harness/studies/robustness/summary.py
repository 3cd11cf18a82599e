"""The study's tables: rates with Wilson intervals per controller, the paired counts, the breakdown by
drawn factor, and summary.md."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from quav_harness.common.markdown import fixed, percent, table
from quav_harness.scenario.schema import CONTROLLERS
from .draws import RANGES, Sample
from .outcome import FlightRecord
from .settings import StudySettings


#: a flight whose torques are limited in fewer than this share of its controller steps is *smooth*
SMOOTH_DUTY = 0.1


def wilson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a proportion k/n (scipy.stats.binomtest(...).proportion_ci)."""
    if n == 0:
        return (math.nan, math.nan)
    from scipy.stats import binomtest

    ci = binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    return (max(0.0, float(ci.low)), min(1.0, float(ci.high)))


def summarize(records: Sequence[FlightRecord], controllers: Sequence[str] = CONTROLLERS) -> list[dict[str, Any]]:
    """Per controller: counts and rates of each outcome, saturation, and error percentiles."""
    rows: list[dict[str, Any]] = []
    for ctl in controllers:
        rs = [r for r in records if r.controller == ctl]
        n = len(rs)
        if n == 0:
            continue
        row: dict[str, Any] = {"controller": ctl, "flights": n}
        for name in ("flies", "degraded", "diverges"):
            k = sum(1 for r in rs if r.outcome == name)
            lo, hi = wilson(k, n)
            row.update({name: k, f"{name}_rate": k / n, f"{name}_ci_lo": lo, f"{name}_ci_hi": hi})
        k = sum(1 for r in rs if r.saturates)
        lo, hi = wilson(k, n)
        row.update({"saturates": k, "saturates_rate": k / n, "saturates_ci_lo": lo, "saturates_ci_hi": hi})
        sat = [r for r in rs if r.saturates]
        row["flies_given_saturated"] = sum(1 for r in sat if r.outcome == "flies")
        row["fault_flights"] = sum(1 for r in rs if r.fault_steps > 0)
        row["nonfinite_u_flights"] = sum(1 for r in rs if r.nonfinite_u)
        errs = np.array([r.max_err_m for r in rs if r.outcome != "diverges"], dtype=float)
        duty = np.array([r.torque_sat_share for r in rs], dtype=float)
        row["median_torque_sat_share"] = float(np.median(duty))
        row["p90_torque_sat_share"] = float(np.percentile(duty, 90))
        row["flies_smooth"] = sum(1 for r in rs if r.outcome == "flies" and r.torque_sat_share < SMOOTH_DUTY)
        row["median_max_err_m"] = float(np.median(errs)) if errs.size else math.nan
        row["p90_max_err_m"] = float(np.percentile(errs, 90)) if errs.size else math.nan
        for flag_name in ("SAT_U1", "SAT_U2", "SAT_U3", "SAT_U4", "TILT_LIMIT", "MOTOR_SAT"):
            row[f"n_{flag_name}"] = sum(1 for r in rs if flag_name in r.sat_flags)
        rows.append(row)
    return rows


def paired(records: Sequence[FlightRecord], a: str, b: str) -> tuple[int, int]:
    """(samples where a flies and b does not, samples where b flies and a does not)."""
    by: dict[tuple[int, str], str] = {(r.sample.index, r.controller): r.outcome for r in records}
    idx = sorted({r.sample.index for r in records})
    ab = sum(1 for i in idx if by.get((i, a)) == "flies" and by.get((i, b), "flies") != "flies")
    ba = sum(1 for i in idx if by.get((i, b)) == "flies" and by.get((i, a), "flies") != "flies")
    return ab, ba


#: Drawn factors of the breakdown table: (label, getter, lo, hi) with three equal bins over [lo, hi].
Factor = tuple[str, Callable[[Sample], float], float, float]


def _factor(label: str, getter: Callable[[Sample], float], key: str) -> Factor:
    """One row of FACTORS: the bins span RANGES[key] (a (lo, hi) pair)."""
    lo, hi = RANGES[key]
    return (label, getter, float(lo), float(hi))


FACTORS: tuple[Factor, ...] = (
    _factor("disturbance scale", lambda s: s.disturbance_scale, "disturbance_scale"),
    _factor("initial-offset level", lambda s: s.offset_level, "offset_level"),
    _factor("noise level", lambda s: s.noise_level, "noise_level"),
    _factor("delay [periods]", lambda s: float(s.delay), "delay_periods"),
)


def factor_table(records: Sequence[FlightRecord], controllers: Sequence[str]) -> list[str]:
    """Markdown rows: the flies count per controller in three bins of every drawn factor,
    then per mass-profile kind and per reference case."""
    rows: list[list[str]] = []

    def cells(pred: Callable[[Sample], bool]) -> list[str]:
        out = []
        for c in controllers:
            rs = [r for r in records if r.controller == c and pred(r.sample)]
            k = sum(1 for r in rs if r.outcome == "flies")
            out.append(f"{k}/{len(rs)}" + (f" ({100 * k / len(rs):.0f} %)" if rs else ""))
        return out

    factors = list(FACTORS)
    taus = [r.sample.motor_tau for r in records if r.sample.motor_tau is not None]
    if taus:  # the rigid-body study: the rotor lag is one more factor, binned over its drawn range
        factors.append(("rotor lag [ms]", lambda s: -1.0 if s.motor_tau is None else 1000.0 * s.motor_tau,
                        0.0, 1000.0 * max(max(taus), 1e-12)))
    for label, get, lo, hi in factors:
        edges = np.linspace(lo, hi, 4)
        for i in range(3):
            a, b = float(edges[i]), float(edges[i + 1])
            last = i == 2

            def pred(s: Sample, a: float = a, b: float = b, last: bool = last, get: Any = get) -> bool:
                v = get(s)
                return a <= v < b or (last and v == b)

            rows.append([label, f"[{a:.3g}, {b:.3g}{']' if last else ')'}", *cells(pred)])
    def is_kind(kind: str) -> Callable[[Sample], bool]:
        return lambda s: s.mass_kind == kind

    def is_case(case: int) -> Callable[[Sample], bool]:
        return lambda s: s.case == case

    rows += [["mass profile", kind, *cells(is_kind(kind))] for kind in RANGES["mass_kinds"]]
    rows += [["reference", f"case {case}", *cells(is_case(case))] for case in RANGES["case"]]
    return table(["factor", "bin", *(f"{c} flies" for c in controllers)], rows)


def summary_markdown(rows: Sequence[dict[str, Any]], records: Sequence[FlightRecord], settings: StudySettings
                     ) -> str:
    lines = [
        f"{settings.samples} samples x {len(settings.controllers)} controllers, seed {settings.seed}, "
        f"{settings.duration:g} s flights, control at {1.0 / (settings.dt * settings.control_every):g} Hz; "
        f"flies = no divergence and max ||p - p_d|| <= "
        f"{settings.threshold_m:g} m for t >= {settings.settle_s:g} s. Brackets: Wilson 95 % interval."
        + ("" if settings.motor_tau_max <= 0 else
           f" Plant: the rigid body with a rotor lag uniform in [0, {1000 * settings.motor_tau_max:g}] ms.")
        + ("" if settings.vehicle is None else f" Vehicle: `{settings.vehicle}` (masses and limits scaled to it).")
        + ("" if settings.sensor_offset_max <= 0 else
           f" Sensor point: up to {100 * settings.sensor_offset_max:g} cm from the CoM, not told to the controller."),
        "",
    ]

    def cell(r: dict[str, Any], name: str) -> str:
        return (f"{r[name]}/{r['flights']} = {percent(r[name + '_rate'])} "
                f"[{percent(r[name + '_ci_lo'])}, {percent(r[name + '_ci_hi'])}]")

    lines += table(["controller", "flies", "degraded", "diverges", "saturates", "flies when saturated",
                    "median / p90 max error after 5 s [m]"],
                   [[r["controller"], cell(r, "flies"), cell(r, "degraded"), cell(r, "diverges"), cell(r, "saturates"),
                     f"{r['flies_given_saturated']}/{r['saturates']}",
                     f"{fixed(r['median_max_err_m'], 3)} / {fixed(r['p90_max_err_m'], 3)}"] for r in rows])
    lines += ["", "Saturation flags seen (flights): " + "; ".join(
        f"{r['controller']}: " + ", ".join(f"{f} {r['n_' + f]}" for f in
                                           ("SAT_U1", "SAT_U2", "SAT_U3", "SAT_U4", "TILT_LIMIT", "MOTOR_SAT"))
        for r in rows) + "."]
    lines.append("Flights with fault steps: " + ", ".join(f"{r['controller']} {r['fault_flights']}" for r in rows)
                 + "; with a non-finite recorded U: " + ", ".join(f"{r['controller']} {r['nonfinite_u_flights']}"
                                                                  for r in rows) + ".")
    lines += ["", f"Torque-limit duty (share of the controller steps with U2, U3, U4 limited or a motor saturated; "
              f"a flight that flies with its torques on their limits is a limit cycle): flies with a duty under "
              f"{SMOOTH_DUTY:.0%} / median / p90 duty:", ""]
    lines += table(["controller", f"flies, duty < {SMOOTH_DUTY:.0%}", "median duty", "p90 duty"],
                   [[r["controller"], f"{r['flies_smooth']}/{r['flights']}", percent(r["median_torque_sat_share"]),
                     percent(r["p90_torque_sat_share"])] for r in rows])
    ctls = [r["controller"] for r in rows]
    lines += ["", "Where the flights fail (flies per bin of each drawn factor):", ""]
    lines += factor_table(records, ctls)
    lines.append("")
    if "asmc-arsmc" in ctls:
        pairs = []
        for other in ctls:
            if other != "asmc-arsmc":
                ab, ba = paired(records, "asmc-arsmc", other)
                pairs.append(f"vs {other}: ARSMC alone flies {ab}, {other} alone flies {ba}")
        if pairs:
            lines.append("Paired (same samples): " + "; ".join(pairs) + ".")
    return "\n".join(lines) + "\n"
