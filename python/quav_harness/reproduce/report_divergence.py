"""The report's "Divergence" section: which runs diverged, when and why; for the as-printed variant,
the attribution to the printed forms (:mod:`quav_harness.reproduce.attribution`)."""

from __future__ import annotations

from collections.abc import Mapping

from .attribution import Attribution, FormFlight
from quav_harness.common.markdown import sig as num, table as _table
from quav_harness.flight.series import Run


def _divergence(variant: str, runs: Mapping[int, Mapping[str, Run]], attribution: bool | None,
                dt: float) -> list[str]:
    lines = ["## Divergence", ""]
    diverged = [(case, c, r) for case, rs in runs.items() for c, r in rs.items() if r.diverged]
    if not diverged:
        lines.append("No run diverged: every flight stayed within the divergence limits for its whole duration.")
    else:
        rows = []
        for case, c, r in diverged:
            t_div = r.divergence_time
            rows.append([str(case), f"`{c}`", f"diverged at t = {num(t_div)} s" if t_div is not None else "diverged",
                         str(r.metrics.get("divergence_reason") or "n/a")])
        lines += [f"{len(diverged)} run(s) diverged; each is plotted up to the divergence and its metrics cover "
                  "only the recorded part.", "", *_table(["Case", "Controller", "When", "Reason"], rows)]
    lines.append("")
    do_attr = (variant == "as-printed") if attribution is None else attribution
    if not do_attr:
        return lines
    try:
        from .attribution import attribute_printed_forms

        att = attribute_printed_forms(dt=dt, duration=3.0)
    except Exception as exc:  # noqa: BLE001 - the report is still useful without it
        lines += [f"Printed-form attribution flights were not run: {type(exc).__name__}: {exc}", ""]
        return lines
    lines += _attribution_section(att)
    return lines


def _attribution_section(att: Attribution) -> list[str]:
    dur = num(att.duration)

    def row(label: str, f: FormFlight) -> list[str]:
        return [label, "yes" if f.diverged else "no", num(f.divergence_time) if f.diverged else "-",
                f.reason or "-", num(f.max_tilt_deg, 3), num(f.max_pos_err_m, 3)]

    head = ["Printed forms on", "Diverges", "At t [s]", "Reason", "max tilt [deg]", "max position error [m]"]
    rows = [row(f"`{f.switch}` alone", f) for f in att.singles]
    rows += [row("all (as printed)", att.all_on), row("none (consistent)", att.none_on)]
    loo_rows = [row(f"all but `{f.switch}`", f) for f in att.leave_one_out]
    bad = att.diverging_singles
    saved = [f for f in att.leave_one_out if not f.diverged]
    pairs = att.diverging_pairs
    summary = []
    if bad:
        summary.append("Alone, " + ", ".join(f"`{f.switch}` (at t = {num(f.divergence_time)} s)" for f in bad)
                       + f" diverge{'s' if len(bad) == 1 else ''} within {dur} s; every other printed form alone "
                       f"stays within the limits for {dur} s.")
    else:
        summary.append(f"No printed form alone diverges within {dur} s.")
    if att.all_on.diverged:
        summary.append(f"With every printed form on the flight diverges at t = {num(att.all_on.divergence_time)} s.")
    if saved:
        summary.append("Switching off " + " or ".join(f"`{f.switch}`" for f in saved)
                       + " alone is enough to keep the as-printed controller within the limits.")
    else:
        summary.append("Switching off any single printed form is not enough: every 'all but one' flight still "
                       "diverges, so more than one printed form diverges on its own or in combination.")
    if pairs:
        summary.append("Among the forms that are harmless alone, these pairs diverge together: "
                       + ", ".join(f"`{f.switch}` (at t = {num(f.divergence_time)} s, {f.reason})" for f in pairs)
                       + ".")
    elif att.pairs:
        summary.append(f"No pair of the forms that are harmless alone diverges within {dur} s "
                       f"({len(att.pairs)} pairs flown).")
    for f in att.fixes:
        off = " and ".join(f"`{n}`" for n in f.switch.split(" + "))
        summary.append(f"Every printed form except {off}: " + (
            f"still diverges at t = {num(f.divergence_time)} s ({f.reason})." if f.diverged else
            f"stays within the limits for {dur} s (max tilt {num(f.max_tilt_deg, 3)} deg, max position error "
            f"{num(f.max_pos_err_m, 3)} m)."))
    if any(not f.diverged for f in att.fixes):
        causes = [f"`{f.switch}`" for f in bad] + [f"the pair `{f.switch}`" for f in pairs]
        summary.append(f"The as-printed divergence within {dur} s therefore comes from " + " and from ".join(causes)
                       + f"; the remaining printed forms, even all together, stay within the limits for {dur} s "
                       "(they change the tracking, see the max tilt and position error columns).")
    return [
        "### Which printed forms cause it",
        "",
        f"Case 1, controller 3, {dur} s flights at dt = {num(att.dt)} s, with the consistent controller and only the "
        "listed printed forms switched on (`docs/paper-errata.md` describes each switch).",
        "",
        " ".join(summary),
        "",
        *_table(head, rows),
        "",
        "Every printed form but one:",
        "",
        *_table(head, loo_rows),
        "",
    ]
