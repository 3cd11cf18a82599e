"""The report's "Why the numbers differ": each paragraph a prediction from the gains that flew beside
the measurement on the run's own recorded columns (:mod:`quav_harness.reproduce.explanations`)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from . import paper_values as pv
from .explanations import (
    AttitudeSplit,
    Gains,
    angle_extremes,
    attitude_split,
    chatter,
    distance_start_to_end,
    mass_estimate,
    mass_recoveries,
    surface_pull,
    table3_measure,
    yaw_rise,
    z_drops,
    z_ramp_floor,
)
from quav_harness.common.markdown import fixed, sig as num, table as _table

from .report_format import _fnum, _max_of
from quav_harness.flight.series import Run, nested_get


def _explain_table3(runs: Mapping[str, Run]) -> list[str]:
    lines = ["### Table 3", ""]
    rows = []
    ref_any = None
    for c in pv.CONTROLLERS:
        r = runs.get(c)
        if r is None:
            continue
        t3 = table3_measure(r.series)
        ref_any = ref_any or t3
        p = pv.TABLE3[c]
        rows.append([pv.controller_label(c), "paper Table 3", fixed(p.x_bar, 4), fixed(p.y_bar, 4), fixed(p.z_bar, 3)])
        rows.append(["", "reference (54): mean |x_d|, |y_d|, |z_d|", *(num(v) for v in t3.mean_abs_ref)])
        rows.append(["", "ours: mean |x|, |y|, |z|", *(num(v) for v in t3.mean_abs_pos)])
        rows.append(["", "ours: mean |e_x|, |e_y|, |e_z|", *(num(v) for v in t3.mean_abs_err)])
    if ref_any is None:
        return []
    p3 = pv.TABLE3["asmc-arsmc"]
    r3 = runs.get("asmc-arsmc")
    t3 = table3_measure(r3.series) if r3 is not None else ref_any
    dev_ref = max(abs(a - b) for a, b in zip(t3.mean_abs_ref, p3.as_tuple(), strict=True))
    ratio_z = p3.z_bar / t3.mean_abs_err[2] if t3.mean_abs_err[2] > 0 else math.inf
    lines += [
        "Table 3 is titled \"mean absolute errors\", but its numbers are the mean |x|, |y|, |z| of the "
        f"trajectory itself. Over the recorded {num(t3.t0, 3)}-{num(t3.t1, 3)} s, the reference of eq. (54), "
        f"read from the CSV's x_d, y_d, z_d, has mean |x_d|, |y_d|, |z_d| = {num(t3.mean_abs_ref[0])}, "
        f"{num(t3.mean_abs_ref[1])}, {num(t3.mean_abs_ref[2])} m: within {num(dev_ref, 2)} m of the paper's "
        f"controller-3 row ({fixed(p3.x_bar, 4)}, {fixed(p3.y_bar, 4)}, {fixed(p3.z_bar, 3)}). "
        f"Our controller 3 flies mean |x|, |y|, |z| = {num(t3.mean_abs_pos[0])}, {num(t3.mean_abs_pos[1])}, "
        f"{num(t3.mean_abs_pos[2])} m, while its mean absolute errors are {num(t3.mean_abs_err[0])}, "
        f"{num(t3.mean_abs_err[1])}, {num(t3.mean_abs_err[2])} m (the paper's z_bar is {num(ratio_z, 3)} times "
        "our mean |e_z|). A mean z *error* of 7.5 m would mean the vehicle never left the ground while the "
        "reference climbed 15 m. We therefore compare the paper's column with our mean |position|.",
        "",
        *_table(["Controller", "Quantity", "x [m]", "y [m]", "z [m]"], rows),
        "",
    ]
    return lines


def _explain_z_floor(run: Run, gains: Gains) -> list[str]:
    zf = z_ramp_floor(run.series, gains)
    if zf is None:
        return []
    g, bz2, rz = gains.g, gains.beta_z2, gains.r_z
    need = abs(zf.ramp.m_dot) / (g * pv.CASE1_MAX_POS_ERR_M)
    w0, w1 = zf.window
    return [
        "### z error floor",
        "",
        f"Case 1's recorded mass falls at m' = {num(zf.ramp.m_dot)} kg/s over {num(zf.ramp.t0, 3)}-"
        f"{num(zf.ramp.t1, 3)} s (least-squares slope of the CSV's m). The mass law (38), "
        "m_hat' = -beta_z2 s_z Ubar_a with Ubar_a ~ g, makes m_hat follow only if "
        f"s_z ~ |m'| / (beta_z2 g) = {num(zf.s_z_pred)} m/s; on the surface s_z = e_z' + r_z e_z this drives "
        f"e_z towards **|m'| / (beta_z2 g r_z) = {num(abs(zf.ramp.m_dot))} / ({num(bz2)} * {num(g)} * {num(rz)}) = "
        f"{num(zf.floor_pred)} m**. The disturbance estimate (Delta_hat_z' = beta_z1 s_z) moves the same thrust, "
        f"which refines this to s_z = |m'| g / (beta_z2 g^2 + beta_z1) = {num(zf.s_z_pred_refined)} m/s and a floor "
        f"of {num(zf.floor_pred_refined)} m, approached with the time constant 1/r_z = {num(1 / rz)} s: by the end "
        f"of the ramp e_z should be ~{num(zf.e_z_end_pred)} m.",
        "",
        *_table(["Quantity", "Predicted", "Measured"], [
            [f"s_z, mean over {num(w0)}-{num(w1)} s [m/s]", f"{num(zf.s_z_pred)} (refined {num(zf.s_z_pred_refined)})",
             num(zf.s_z_mean)],
            ["level e_z is driven to, s_z / r_z [m]", f"{num(zf.floor_pred)} (refined {num(zf.floor_pred_refined)})",
             num(zf.floor_from_s_z)],
            [f"e_z, mean over {num(w0)}-{num(w1)} s [m]", "rising towards the floor", num(zf.e_z_mean)],
            ["e_z, last second of the ramp [m]", num(zf.e_z_end_pred), num(zf.e_z_end)],
            ["max abs e_z on the ramp [m]", f"paper: {num(pv.CASE1_MAX_POS_ERR_M)}", num(zf.max_abs_e_z_ramp)],
        ]),
        "",
        f"The paper's 0.02 m is out of reach with Table 2's gains whatever the disturbance: it needs "
        f"r_z beta_z2 >= |m'| / (g * 0.02 m) = {num(need, 3)}, against {num(rz * bz2, 3)} here.",
        "",
    ]


def _explain_drops(run: Run, gains: Gains) -> list[str]:
    drops = z_drops(run.series, gains)
    if not drops:
        return []
    rec = {round(r.step.t, 6): r for r in mass_recoveries(run.series)}
    rows = []
    for d in drops:
        r = rec.get(round(d.step.t, 6))
        rows.append([
            f"{num(d.step.t, 4)} s: {num(d.step.m_before, 3)} -> {num(d.step.m_after, 3)} kg",
            f"{num(d.rise_pred)} (refined {num(d.rise_pred_refined)})",
            num(d.int_s_z),
            num(d.e_z_before),
            f"{num(d.e_z_peak)} at {num(d.t_peak, 4)} s",
            num(d.rise),
            num(d.max_abs_e_z),
            num(d.dm_hat),
            num(d.ubar_weighted),
            "n/a" if r is None else f"{num(r.max_abs_err, 3)} kg; within {num(100 * r.frac, 2)} % of the drop after "
            + ("n/a" if r.recovery_time is None else f"{num(r.recovery_time, 3)} s"),
        ])
    d0 = drops[0]
    worst = max(drops, key=lambda d: d.int_s_z)
    why = ""
    if math.isfinite(worst.ubar_weighted) and worst.int_s_z > 1.1 * worst.rise_pred:
        law = abs(worst.dm_hat) / (gains.beta_z2 * worst.ubar_weighted)
        zetas = ", ".join(f"{num(d.zeta_pred, 2)} after the {num(d.step.t, 4)} s drop ({num(d.step.m_after, 3)} kg)"
                          for d in drops)
        why = ("The small-signal prediction takes Ubar_a = g and an m_hat that moves by exactly |Delta m|. After the "
               f"{num(worst.step.t, 4)} s drop neither holds. m_hat started {num(worst.m_hat_err_before, 3)} kg from m "
               f"and ended the window {num(worst.m_hat_err_after, 3)} kg from it, so it moved {num(worst.dm_hat)} kg "
               f"for a {num(worst.step.dm, 3)} kg drop. And Ubar_a = g + zdd_d - r_z e_z' - c1 s_z falls below g while "
               f"s_z is large (s_z-weighted mean {num(worst.ubar_weighted)} m/s^2): the lighter the vehicle, the less "
               "damped the adaptation loop m s'' + m c1 s' + (beta_z2 g^2 + beta_z1) s = 0, with damping ratio "
               f"c1 sqrt(m) / (2 sqrt(beta_z2 g^2 + beta_z1)) = {zetas}, and the higher s_z peaks. With these "
               f"measured values the mass law gives int s_z dt = |Delta m_hat| / (beta_z2 Ubar_a) = {num(law)} m, as "
               f"measured ({num(worst.int_s_z)} m).")
    return [
        "### Mass drops",
        "",
        f"A drop of |Delta m| must move m_hat by the same amount: |Delta m| = beta_z2 g int s_z dt, so "
        f"int s_z dt = |Delta m| / (beta_z2 g) = {num(d0.rise_pred)} m for {num(abs(d0.step.dm), 3)} kg. The "
        "adaptation loop m s'' + m c1 s' + (beta_z2 g^2 + beta_z1) s = 0 settles in about 8 / c1 = "
        f"{num(d0.settle_pred, 3)} s, much faster than 1/r_z = {num(1 / gains.r_z)} s, so e_z rises by about that much before decaying: a 0.5 kg drop adds about "
        f"{num(d0.rise_pred)} m of z error (refined with beta_z1: {num(d0.rise_pred_refined)} m). The paper "
        f"reports {num(pv.CASE2_MAX_Z_ERR_M)} m. Measured over the 3 s after each drop:",
        "",
        *_table(["Drop", "Predicted rise [m]", "int s_z dt [m]", "e_z before [m]", "e_z peak [m]",
                 "Measured rise [m]", "max abs e_z [m]", "m_hat change [kg]", "s_z-weighted Ubar_a [m/s^2]",
                 "mass-estimate error"], rows),
        "",
        *([why.strip(), ""] if why else []),
    ]


def _explain_yaw(runs: Mapping[str, Run], gains: Gains, case: int) -> list[str]:
    r3 = runs.get("asmc-arsmc")
    if r3 is None:
        return []
    paper_t = pv.TABLE4["asmc-arsmc"].t_psi
    y = yaw_rise(r3.series, gains, paper_t)
    rows = []
    for c in pv.CONTROLLERS:
        r = runs.get(c)
        if r is None:
            continue
        yc = yaw_rise(r.series, gains, paper_t)
        rows.append([pv.controller_label(c), fixed(pv.TABLE4[c].t_psi, 2), num(yc.rise_time), num(yc.t_90),
                     num(_fnum(r.metrics.get("psi_rise_time_s")))])
    return [
        "### Yaw rise time",
        "",
        ("" if case == 3 else f"Table 4 is for case 3, which was not run; case {case} has the same psi_d and psi "
         "gains. ") +
        f"In case {case}, psi_d = pi/6 and the vehicle starts at psi = {num(r3.series['psi'][0], 3)}, so "
        f"eps_psi(0) = {num(y.eps0)} rad (the CSV's eps_psi at t = 0). Eq. (13) makes s_psi(0) = 0; on the ideal "
        "sliding surface eps' = -omega sig^beta(eps), which reaches zero at eq. (16) "
        f"**t_eps = |eps0|^(1-beta) / (omega (1-beta)) = {num(y.t_eps_pred)} s** with beta_psi = "
        f"{num(gains.beta_psi)}, omega_psi = {num(gains.omega_psi)}; e_psi follows eps through the NTSM surface "
        f"(corrected eq. (10) from e0 = eps0: {num(y.t_e_pred)} s), so the yaw cannot settle faster. Measured "
        f"10-90 % rise time of controller 3: **{num(y.rise_time)} s** (psi reaches 90 % of the step at "
        f"{num(y.t_90)} s; yaw error at 5 s: {num(y.psi_err_at_5s_deg, 3)} deg). The paper's {fixed(paper_t, 2)} s "
        f"would need omega_psi ~ {num(y.omega_for_paper, 3)} by eq. (16) (with beta_psi = {num(gains.beta_psi)}), "
        f"{num(y.omega_for_paper / gains.omega_psi, 3)} times Table 2's value: Table 4's t_psi is inconsistent "
        "with (13) and (16) under Table 2's psi gains. Controllers 1 and 2 use the project's own SMC/BSMC gains "
        "(the paper gives none), so their rise times are not comparable with the paper's.",
        "",
        *_table(["Controller", "Paper t_psi [s]", "Ours, 10-90 % from the CSV [s]", "Ours, 90 % reached at [s]",
                 "metrics.json psi_rise_time_s [s]"], rows),
        "",
    ]


def _explain_xy(run: Run, gains: Gains) -> list[str]:
    rows = []
    pulls = [surface_pull(run.series, a, r) for a, r in (("x", gains.r_x), ("y", gains.r_y), ("z", gains.r_z))]
    for p in pulls:
        if p is None:
            continue
        rows.append([p.axis, num(p.r), num(p.tau), f"{num(100 * p.pull_fraction_pred, 3)} %", num(p.max_abs_err),
                     num(p.max_abs_pull), num(p.max_abs_int_s)])
    if not rows:
        return []
    px = pulls[0]
    assert px is not None
    return [
        "### x and y time constant",
        "",
        f"On the surfaces (36), e' = -r e + s. With r_x = r_y = {num(gains.r_x)} 1/s the surface pulls an x or y "
        f"error back with the time constant **1/r = {num(px.tau)} s**: over {num(px.t0, 3)}-{num(px.t1, 3)} s it can "
        f"remove at most 1 - exp(-r T) = {num(100 * px.pull_fraction_pred, 3)} % of an error, so e_x is essentially "
        "the running integral of s_x (the velocity-level residual that disturbances and adaptation leave). "
        "Measured from the CSV, e(t) - e(t0) = int s dt - r int e dt splits into the two columns on the right: "
        f"the surface term moved e_x by at most {num(px.max_abs_pull)} m, while int s_x dt reached "
        f"{num(px.max_abs_int_s)} m and |e_x| {num(px.max_abs_err)} m (z, with r_z = {num(gains.r_z)}, for contrast).",
        "",
        *_table(["Axis", "r [1/s]", "1/r [s]", "removable share after t0", "max abs e [m]",
                 "max abs r int e dt [m]", "max abs int s dt [m]"], rows),
        "",
    ]


def _explain_attitude(run: Run, case: int, gains: Gains) -> list[str]:
    splits: list[AttitudeSplit] = [s for s in (attitude_split(run.series, a) for a in ("phi", "theta", "psi"))
                                   if s is not None]
    if not splits:
        return []
    rows = [[s.axis, num(s.max_err_cmd_deg), num(s.max_err_ref_deg), num(s.max_td_lag_deg),
             num(s.max_cmd_rate_deg_s), num(s.max_dist, 3)] for s in splits]
    late = run.metrics.get("max_abs_att_err_25_30s_deg") or {}
    y = yaw_rise(run.series, gains, pv.TABLE4["asmc-arsmc"].t_psi)
    by = {s.axis: s for s in splits}
    pt = [by[a] for a in ("phi", "theta") if a in by]
    worst = max(pt, key=lambda s: s.max_err_cmd_deg) if pt else None
    text = [f"The paper claims 0.03 deg once the vehicle tracks (case {case}). Measured after 5 s:"]
    if worst is not None:
        ax_i = ("phi", "theta", "psi").index(worst.axis)
        flight_s = float(run.series.t[-1] - run.series.t[0])
        share = "the attitude law's own error" if worst.max_err_ref_deg >= worst.max_td_lag_deg else "the TD's lag"
        text.append(
            f"the largest roll/pitch error against the commanded angle is {num(worst.max_err_cmd_deg)} deg "
            f"({worst.axis}), {num(worst.max_err_cmd_deg / pv.CASE1_MAX_ATT_ERR_DEG, 3)} times the claim. It splits "
            f"into the attitude law's error against the TD output it tracks ({num(worst.max_err_ref_deg)} deg) and the "
            f"TD's lag behind the command ({num(worst.max_td_lag_deg)} deg); the larger part is {share}. "
            f"The commanded {worst.axis} moves at up to {num(worst.max_cmd_rate_deg_s, 3)} deg/s and the "
            f"{worst.axis} disturbance reaches {num(worst.max_dist, 3)} rad/s^2. The proof (25)-(27) rests on Lemma 1, "
            "b_hat >= b: the adaptive bound b0_hat + b1_hat |e| + b2_hat |e_dot| of (19) must dominate |Delta|. "
            f"Measured, it reaches only {num(worst.bound_max, 3)} rad/s^2 ({worst.axis}; "
            f"{num(worst.bound_end, 3)} at the end): b0_hat grows at {num(worst.b0_rate, 3)} rad/s^3 on average, "
            f"as eq. (20) b0_hat' = eta0 |s| predicts with eta0 = {num(gains.eta0[ax_i])} and the measured mean "
            f"|s_{worst.axis}| = {num(worst.mean_abs_s, 3)} ({num(gains.eta0[ax_i] * worst.mean_abs_s, 3)} rad/s^3). "
            f"Reaching the disturbance's {num(worst.max_dist, 3)} rad/s^2 would take "
            f"~{num(worst.max_dist / worst.b0_rate, 3)} s at that rate"
            + (f", beyond the {num(flight_s, 3)} s flight" if worst.max_dist / worst.b0_rate > flight_s else "")
            + ". Until then the disturbance is opposed only by the reaching terms k1 s + k2 sig^nu(s) "
            f"(k1 = {num(gains.k1[ax_i])}, k2 = {num(gains.k2[ax_i])}), which leave the "
            f"{num(worst.max_err_ref_deg)} deg measured against the TD output."
            if math.isfinite(worst.b0_rate) and worst.b0_rate > 0 else
            f"{worst.axis} disturbance reaches {num(worst.max_dist, 3)} rad/s^2.")
    if "psi" in by:
        text.append(
            f"The yaw error after 5 s is {num(by['psi'].max_err_cmd_deg)} deg; eq. (16) gives t_eps = "
            f"{num(y.t_eps_pred)} s" + (" > 5 s: the yaw is still converging (see [Yaw rise time](#yaw-rise-time))"
                                        if y.t_eps_pred > 5.0 else "")
            + f". Over 25-30 s the errors are phi {num(late.get('phi'))}, theta {num(late.get('theta'))}, "
            f"psi {num(late.get('psi'))} deg (metrics.json).")
    return ["### Attitude error", "", " ".join(text), "",
            *_table(["Axis", "max abs (angle - command) [deg]", "max abs (angle - TD output) [deg]",
                     "max abs (TD output - command) [deg]", "max abs command rate [deg/s]",
                     "max abs disturbance [rad/s^2]"], rows), ""]


def _explain_case3_attitude(runs: Mapping[str, Run], scen: Mapping[str, Any] | None) -> list[str]:
    if len(runs) < 2:
        return []
    rows = []
    best: tuple[float, str] | None = None
    for c in pv.CONTROLLERS:
        r = runs.get(c)
        if r is None:
            continue
        a5 = r.metrics.get("max_abs_att_err_after_5s_deg") or {}
        a25 = r.metrics.get("max_abs_att_err_25_30s_deg") or {}
        pt = _max_of(a5, ("phi", "theta"))
        if pt is not None and (best is None or pt < best[0]):
            best = (pt, c)
        sp = attitude_split(r.series, "phi")
        if c == "asmc-arsmc":
            rej = f"adaptive bound of (19), measured max {num(sp.bound_max, 3) if sp else 'n/a'}"
        else:
            eta = nested_get(scen, "controller", "smc" if c == "asmc-smc" else "bsmc", "eta") if scen else None
            rej = f"fixed switching gain eta = {num(eta[0]) if isinstance(eta, list) and eta else 'n/a'}"
        rows.append([pv.controller_label(c), num(a5.get("phi")), num(a5.get("theta")), num(a25.get("phi")),
                     num(a25.get("theta")), f"{rej}; max abs Delta_phi {num(sp.max_dist, 3) if sp else 'n/a'}"])
    if best is None:
        return []
    verdict = ("As the paper claims, controller 3 has the smallest roll/pitch errors." if best[1] == "asmc-arsmc" else
               f"Contrary to the paper's claim that controller 3 tracks the angles best, the smallest roll/pitch error "
               f"after 5 s is {pv.controller_label(best[1])}'s ({num(best[0])} deg).")
    return [
        "### Case 3 attitude comparison",
        "",
        f"{verdict} Our comparison controllers reject the disturbance with a fixed switching gain larger than "
        "|Delta| (the project's choice: the paper gives their laws and gains nowhere), whereas the ARSMC's adaptive "
        "bound starts at zero and stays below |Delta| for the whole flight (see [Attitude error](#attitude-error)); "
        "the price of the fixed gain is a torque that chatters at the control rate (see [Chattering](#chattering)).",
        "",
        *_table(["Controller", "max abs phi err after 5 s [deg]", "max abs theta err after 5 s [deg]",
                 "max abs phi err 25-30 s [deg]", "max abs theta err 25-30 s [deg]",
                 "disturbance rejection [rad/s^2]"], rows),
        "",
    ]


def _explain_chatter(runs: Sequence[tuple[int, Run]]) -> list[str]:
    rows = []
    notes = []
    for case, r in runs:
        ch = chatter(r.series)
        if ch is None:
            continue
        flags = ", ".join(f"{k} {num(100 * v, 3)} %" for k, v in ch.flag_share.items()) or "none"
        rows.append([str(case), pv.controller_label(r.controller), *(num(v, 3) for v in ch.roughness),
                     *(num(v, 3) for v in ch.rms), flags])
        limits = [k for k in ch.flag_share if k.endswith("limited") or k in ("adaptive estimate clamped",
                                                                                "motor saturated", "U_z guard")]
        if limits:
            notes.append(f"case {case} `{r.controller}`: " + ", ".join(limits))
    if not rows:
        return []
    rough_list = []
    for case, r in runs:
        ch = chatter(r.series)
        if ch is None:
            continue
        bad = [u for u, v in zip(("U2", "U3", "U4"), ch.roughness, strict=True) if v > 0.5]
        smooth = [u for u, v in zip(("U2", "U3", "U4"), ch.roughness, strict=True) if v < 0.2]
        part = f"case {case} {pv.controller_label(r.controller)}: "
        part += ("chatters in " + ", ".join(bad) if bad else "no chattering torque")
        part += ("; smooth " + ", ".join(smooth)) if smooth else ""
        rough_list.append(part)
    verdict = "Measured: " + "; ".join(rough_list) + " (roughness > 0.5 counts as chattering, < 0.2 as smooth)."
    lim = ("Actuator, tilt and adaptation limits were active in: " + "; ".join(notes) + "." if notes else
           "No actuator, tilt, adaptation or U_z limit was active in any of these flights, so the limits of the "
           "library do not shape these results.")
    return [
        "### Chattering",
        "",
        "The paper says the integral surface decreases the chattering. Roughness below is rms(sample-to-sample "
        "change) / standard deviation of each torque over t >= 10 s on the 1 ms recording: near 0 for a smooth "
        "torque, about 1.4 for a sign that flips every sample. " + verdict + " A discontinuous sign(s) term that "
        "switches at the control rate is what holds an SMC's angle error at hundredths of a degree in an ideal "
        "simulation; on a vehicle it would excite the motors. " + lim,
        "",
        *_table(["Case", "Controller", "U2 roughness", "U3 roughness", "U4 roughness", "U2 std [N m]",
                 "U3 std [N m]", "U4 std [N m]", "flags raised (share of samples)"], rows),
        "",
    ]


def _explain_mass(runs1: Run | None, runs2: Run | None, gains: Gains) -> list[str]:
    lines = ["### Mass estimate", ""]
    if runs1 is not None:
        me = mass_estimate(runs1.series, gains.g)
        if me is not None:
            lines.append(
                f"Case 1: max |m_hat - m| after 5 s = **{num(me.max_abs_err)} kg** at t = {num(me.t_max, 4)} s "
                f"(paper: < {num(pv.CASE1_MASS_ERR_BOUND_KG)} kg; mean m_hat - m after 5 s = {num(me.mean_err, 3)} kg). "
                "m_hat and Delta_hat_z enter the thrust only as m_hat Ubar_a - Delta_hat_z (regressor ~ (g, -1)), so "
                "they are not separately identifiable: part of the mass change and of the z disturbance "
                "(which is also a force m Delta_z) is carried by Delta_hat_z. The thrust-equivalent estimate "
                f"m_hat - Delta_hat_z / g misses m by at most {num(me.max_abs_err_equiv)} kg after 5 s. Over the "
                f"whole flight the largest error is {num(me.max_abs_err_all)} kg at t = {num(me.t_max_all, 3)} s.")
            lines.append("")
    if runs2 is not None:
        recs = mass_recoveries(runs2.series)
        if recs:
            parts = [f"at {num(r.step.t, 4)} s the error is {num(r.max_abs_err, 3)} kg (the drop itself is "
                     f"{num(abs(r.step.dm), 3)} kg: an estimate cannot jump), back within {num(100 * r.frac, 2)} % of "
                     "the drop after " + ("n/a" if r.recovery_time is None else f"{num(r.recovery_time, 3)} s")
                     for r in recs]
            lines.append("Case 2 (Fig. 11: \"a serious estimating error at the dropping time\"): " + "; ".join(parts)
                         + ".")
            lines.append("")
    return lines if len(lines) > 2 else []


def _explain_tilt(runs: Mapping[str, Run], gains: Gains) -> list[str]:
    rows = []
    first = None
    for c in pv.CONTROLLERS:
        r = runs.get(c)
        if r is None:
            continue
        p = pv.TABLE4[c]
        for axis, pmax, pmin in (("theta", p.theta_max, p.theta_min), ("phi", p.phi_max, p.phi_min)):
            ex = angle_extremes(r.series, axis, gains.g)
            first = first or ex
            rows.append([pv.controller_label(c), axis, f"{fixed(pmax, 4)} / {fixed(pmin, 4)}",
                         f"{num(ex.max)} at {num(ex.t_max, 3)} s / {num(ex.min)} at {num(ex.t_min, 3)} s",
                         f"{num(ex.cmd_max)} / {num(ex.cmd_min)}; max abs {num(ex.cmd_absmax)} at "
                         f"{num(ex.t_cmd_absmax, 3)} s", num(ex.max_first_2s), num(ex.max_after_2s)])
            if c == "asmc-arsmc" and axis == "theta":
                first = ex
    if first is None:
        return []
    any_run = next(iter(runs.values())).series
    ours_max = max(max(abs(angle_extremes(r.series, a, gains.g).max), abs(angle_extremes(r.series, a, gains.g).min))
                   for r in runs.values() for a in ("theta", "phi"))
    paper_abs = [abs(v) for row in pv.TABLE4.values() for v in (row.theta_max, row.theta_min, row.phi_max, row.phi_min)]
    paper_lo, paper_hi = min(paper_abs), max(paper_abs)
    v0 = (float(any_run["vx_d"][0]), float(any_run["vy_d"][0]), float(any_run["vz_d"][0]))
    return [
        "### Table 4 tilt extremes",
        "",
        f"The reference (54) itself needs at most atan(max |a_d,xy| / g) = {num(first.ref_tilt, 3)} rad of tilt. "
        f"The vehicle starts at rest while (54) moves at ({num(v0[0], 3)}, {num(v0[1], 3)}, {num(v0[2], 3)}) m/s: "
        f"at the start the position loop commands up to {num(first.cmd_absmax, 3)} rad of pitch (controller 3, "
        f"t = {num(first.t_cmd_absmax, 3)} s), but the command falls back within a second and the pitch reaches only "
        f"{num(first.max_first_2s, 3)} rad in the first 2 s; afterwards the disturbance and the mass events keep "
        f"|theta| below {num(first.max_after_2s, 3)} rad. Our largest |theta| or |phi| over the three controllers "
        f"is {num(ours_max, 3)} rad, where the paper reports {num(paper_lo, 3)}-{num(paper_hi, 3)} rad "
        f"({num(math.degrees(paper_lo), 2)}-{num(math.degrees(paper_hi), 2)} deg) for a reference that needs "
        f"{num(first.ref_tilt, 3)} rad; such excursions need a start far from the reference or a much rougher "
        "transient than ours. The paper gives "
        "neither its initial state nor its comparison controllers' laws and gains, so controllers 1 and 2 here "
        "are the project's SMC/BSMC, not the paper's.",
        "",
        *_table(["Controller", "Angle", "Paper max / min [rad]", "Ours max / min [rad]",
                 "Ours commanded [rad]", "Ours max abs, 0-2 s [rad]", "Ours max abs after 2 s [rad]"], rows),
        "",
    ]


def _explain_return(run: Run) -> list[str]:
    d, d_ref = distance_start_to_end(run.series)
    return [
        "### Case 1 end point",
        "",
        "The paper says the vehicle returns to its starting point over 25-30 s; trajectory (50) does not: "
        f"|p_d(t_end) - p_d(0)| = {num(d_ref, 3)} m, and our vehicle ends {num(d, 3)} m from where it started.",
        "",
    ]
