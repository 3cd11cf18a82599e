"""Why our numbers differ from the paper's: each explanation as a prediction from the gains
next to a measurement from the flight's own recorded columns.

Every function takes a :class:`~quav_harness.flight.series.Timeseries` (and the gains that
flew, :class:`Gains`) and returns a small frozen dataclass of plain floats, so the
report prints numbers computed here and never hard-coded prose numbers.

Mechanisms (NOTES.md; equation numbers are the paper's):

* **z error under a mass ramp.** The mass law m_hat' = -beta_z2 s_z Ubar_a with
  Ubar_a ~ g can only follow m' if s_z ~ |m'| / (beta_z2 g); on s_z = e_z' + r_z e_z
  the z error then settles, with the time constant 1/r_z, at
  |m'| / (beta_z2 g r_z). Counting the disturbance estimate too (Delta_hat_z' =
  beta_z1 s_z moves the same thrust, regressor (g, -1)) refines s_z to
  |m'| g / (beta_z2 g^2 + beta_z1).
* **z error after a drop.** The estimate must move by |Delta m| = beta_z2 g int s_z dt,
  so int s_z dt = |Delta m| / (beta_z2 g), and because the adaptation loop
  m s'' + m c1 s' + (beta_z2 g^2 + beta_z1) s = 0 settles in 8 / c1 ~ 1.3 s << 1/r_z,
  e_z rises by about that much before decaying with 1/r_z.
* **Yaw rise.** With (13), s(0) = 0 and ideal sliding gives eps' = -omega sig^beta(eps),
  reaching zero at eq. (16) t_eps = |eps0|^(1-beta) / (omega (1-beta)); e_psi follows
  eps through the NTSM surface, so the yaw cannot settle before that.
* **x/y errors.** e' = -r e + s: with r_x = r_y = 0.005 1/s the surface pulls an x
  error back with a 200 s time constant; over a 30 s flight e_x is essentially the
  running integral of s_x.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quav_harness.flight.metrics import MASS_STEP_KG, mass_events, step_response
from quav_harness.flight.series import FloatArray, Timeseries

RAD2DEG = 180.0 / math.pi


@dataclass(frozen=True)
class Gains:
    """The gains the explanations need, with where they were read from."""

    g: float
    c1: float
    r_x: float
    r_y: float
    r_z: float
    beta_z1: float
    beta_z2: float
    lambda_psi: float
    alpha_psi: float
    beta_psi: float
    omega_psi: float
    source: str = ""
    eta0: tuple[float, float, float] = (0.5, 0.5, 0.1)  # ARSMC b0 adaptation rate per axis (phi, theta, psi)
    k1: tuple[float, float, float] = (0.5, 0.5, 0.5)    # ARSMC linear reaching gain per axis
    k2: tuple[float, float, float] = (0.5, 0.5, 0.5)    # ARSMC power reaching gain per axis


def _col(ts: Timeseries, name: str) -> FloatArray:
    return ts[name]


def _err(ts: Timeseries, axis: str) -> FloatArray:
    got = ts.get(f"e{axis}")
    return got if got is not None else ts[axis] - ts[f"{axis}_d"]


def _surface(ts: Timeseries, axis: str, r: float) -> FloatArray:
    got = ts.get(f"s_{axis}")
    if got is not None:
        return got
    return (ts[f"v{axis}"] - ts[f"v{axis}_d"]) + r * _err(ts, axis)


def _mean(a: FloatArray) -> float:
    return float(np.mean(a)) if a.size else math.nan


def _max_abs(a: FloatArray) -> float:
    return float(np.max(np.abs(a))) if a.size else math.nan


def _trapz(y: FloatArray, t: FloatArray) -> float:
    if y.size < 2:
        return 0.0
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def _cumtrapz(y: FloatArray, t: FloatArray) -> FloatArray:
    out = np.zeros_like(y)
    if y.size > 1:
        out[1:] = np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))
    return out


# --------------------------------------------------------------------------------------
# Table 3: mean |x|, |y|, |z| versus mean errors
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Table3Measure:
    t0: float
    t1: float
    mean_abs_ref: tuple[float, float, float]  # mean |x_d|, |y_d|, |z_d|
    mean_abs_pos: tuple[float, float, float]  # mean |x|, |y|, |z|
    mean_abs_err: tuple[float, float, float]  # mean |e_x|, |e_y|, |e_z|


def table3_measure(ts: Timeseries) -> Table3Measure:
    """Means over every recorded sample (a uniform 1 ms grid), the metrics' convention."""
    ref = tuple(_mean(np.abs(ts[f"{a}_d"])) for a in "xyz")
    pos = tuple(_mean(np.abs(ts[a])) for a in "xyz")
    err = tuple(_mean(np.abs(_err(ts, a))) for a in "xyz")
    return Table3Measure(float(ts.t[0]), float(ts.t[-1]), ref, pos, err)  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------
# Mass events of the recorded true mass
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class MassRamp:
    t0: float
    t1: float
    m_dot: float  # [kg/s], least-squares slope of m over the ramp


@dataclass(frozen=True)
class MassStep:
    t: float
    m_before: float
    m_after: float

    @property
    def dm(self) -> float:
        return self.m_after - self.m_before


STEP_KG = MASS_STEP_KG  # a change of the recorded mass larger than this between two samples is a step


def mass_steps(ts: Timeseries) -> list[MassStep]:
    m, t = ts["m"], ts.t
    steps, _ = mass_events(t, m)
    return [MassStep(float(t[i + 1]), float(m[i]), float(m[i + 1])) for i in steps]


def mass_ramps(ts: Timeseries, min_len_s: float = 0.5) -> list[MassRamp]:
    """Spans where the recorded mass changes steadily (no steps), with their fitted slope."""
    m, t = ts["m"], ts.t
    if m.size < 3:
        return []
    _, spans = mass_events(t, m)
    return [MassRamp(float(t[a]), float(t[b]), float(np.polyfit(t[a:b + 1], m[a:b + 1], 1)[0]))
            for a, b in spans if t[b] - t[a] >= min_len_s]


# --------------------------------------------------------------------------------------
# z error floor under a mass ramp (case 1)
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ZRampFloor:
    ramp: MassRamp
    window: tuple[float, float]
    s_z_pred: float          # |m'| / (beta_z2 g)            [m/s]
    floor_pred: float        # |m'| / (beta_z2 g r_z)        [m]
    s_z_pred_refined: float  # |m'| g / (beta_z2 g^2 + beta_z1)
    floor_pred_refined: float
    e_z_end_pred: float      # refined floor * (1 - exp(-r_z (t1 - t0))): e_z at the end of the ramp
    s_z_mean: float          # measured mean s_z over the window
    floor_from_s_z: float    # measured mean s_z / r_z: the level e_z is heading for
    e_z_mean: float          # measured mean e_z over the window
    e_z_end: float           # measured mean e_z over the last second of the ramp
    max_abs_e_z_ramp: float  # measured max |e_z| over the ramp


def z_ramp_floor(ts: Timeseries, gains: Gains, window: tuple[float, float] = (15.0, 25.0)) -> ZRampFloor | None:
    ramps = mass_ramps(ts)
    if not ramps:
        return None
    ramp = max(ramps, key=lambda r: r.t1 - r.t0)
    g, bz1, bz2, rz = gains.g, gains.beta_z1, gains.beta_z2, gains.r_z
    mdot = abs(ramp.m_dot)
    s_pred = mdot / (bz2 * g)
    s_ref = mdot * g / (bz2 * g * g + bz1)
    ez = _err(ts, "z")
    sz = _surface(ts, "z", rz)
    w = ts.window(*window)
    end = ts.window(ramp.t1 - 1.0, ramp.t1)
    on = ts.window(ramp.t0, ramp.t1)
    s_mean = _mean(sz[w])
    return ZRampFloor(
        ramp=ramp,
        window=window,
        s_z_pred=s_pred,
        floor_pred=s_pred / rz,
        s_z_pred_refined=s_ref,
        floor_pred_refined=s_ref / rz,
        e_z_end_pred=s_ref / rz * (1.0 - math.exp(-rz * (ramp.t1 - ramp.t0))),
        s_z_mean=s_mean,
        floor_from_s_z=s_mean / rz,
        e_z_mean=_mean(ez[w]),
        e_z_end=_mean(ez[end]),
        max_abs_e_z_ramp=_max_abs(ez[on]),
    )


# --------------------------------------------------------------------------------------
# z error after a mass drop (case 2)
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ZDrop:
    step: MassStep
    window: tuple[float, float]
    rise_pred: float           # |dm| / (beta_z2 g)                 [m]
    rise_pred_refined: float   # |dm| g / (beta_z2 g^2 + beta_z1)   [m]
    int_s_z: float             # measured int s_z dt over the window [m]
    e_z_before: float          # measured mean e_z over the second before the drop
    e_z_peak: float            # measured e_z of largest |e_z - e_z_before| in the window
    t_peak: float
    rise: float                # measured e_z_peak - e_z_before
    max_abs_e_z: float         # measured max |e_z| in the window (the metrics' number)
    dm_hat: float              # measured change of m_hat over the window [kg]
    m_hat_err_before: float    # measured mean m_hat - m over the second before the drop [kg]
    m_hat_err_after: float     # measured m_hat - m at the end of the window [kg]
    ubar_weighted: float       # s_z-weighted mean of Ubar_a = g + zdd_d - r_z e_z' - c1 s_z [m/s^2]
    zeta_pred: float           # damping ratio of m s'' + m c1 s' + (beta_z2 g^2 + beta_z1) s = 0 at m_after
    settle_pred: float         # 2 % settling time 4 / (zeta omega_n) = 8 / c1 [s]


def z_drops(ts: Timeseries, gains: Gains, after_s: float = 3.0) -> list[ZDrop]:
    g, bz1, bz2, rz = gains.g, gains.beta_z1, gains.beta_z2, gains.r_z
    ez = _err(ts, "z")
    sz = _surface(ts, "z", rz)
    t = ts.t
    out: list[ZDrop] = []
    for st in mass_steps(ts):
        dm = abs(st.dm)
        w = ts.window(st.t, st.t + after_s)
        before = (t >= st.t - 1.0) & (t < st.t)
        if not np.any(w):
            continue
        e_before = _mean(ez[before]) if np.any(before) else 0.0
        dev = ez[w] - e_before
        k = int(np.argmax(np.abs(dev)))
        ubar = g + ts["az_d"][w] - rz * (ts["vz"][w] - ts["vz_d"][w]) - gains.c1 * sz[w] \
            if all(c in ts for c in ("az_d", "vz", "vz_d")) else np.full(int(np.count_nonzero(w)), g)
        i_s = _trapz(sz[w], t[w])
        i_su = _trapz(sz[w] * ubar, t[w])
        mh = ts["m_hat"][w]
        out.append(ZDrop(
            step=st,
            window=(st.t, st.t + after_s),
            rise_pred=dm / (bz2 * g),
            rise_pred_refined=dm * g / (bz2 * g * g + bz1),
            int_s_z=i_s,
            e_z_before=e_before,
            e_z_peak=float(ez[w][k]),
            t_peak=float(t[w][k]),
            rise=float(dev[k]),
            max_abs_e_z=_max_abs(ez[w]),
            dm_hat=float(mh[-1] - mh[0]),
            m_hat_err_before=_mean((ts["m_hat"] - ts["m"])[before]) if np.any(before) else 0.0,
            m_hat_err_after=float(mh[-1] - ts["m"][w][-1]),
            ubar_weighted=i_su / i_s if i_s != 0 else math.nan,
            zeta_pred=gains.c1 * math.sqrt(st.m_after) / (2.0 * math.sqrt(bz2 * g * g + bz1)),
            settle_pred=8.0 / gains.c1,
        ))
    return out


@dataclass(frozen=True)
class MassRecovery:
    step: MassStep
    max_abs_err: float          # max |m_hat - m| over [t, t + after_s] [kg]
    recovery_time: float | None  # first time after the step with |m_hat - m| <= frac |dm| [s after the step]
    frac: float


def mass_recoveries(ts: Timeseries, after_s: float = 3.0, frac: float = 0.1) -> list[MassRecovery]:
    err = ts["m_hat"] - ts["m"]
    t = ts.t
    out: list[MassRecovery] = []
    for st in mass_steps(ts):
        w = ts.window(st.t, st.t + after_s)
        if not np.any(w):
            continue
        ok = np.flatnonzero(np.abs(err[w]) <= frac * abs(st.dm))
        rec = float(t[w][ok[0]] - st.t) if ok.size else None
        out.append(MassRecovery(st, _max_abs(err[w]), rec, frac))
    return out


# --------------------------------------------------------------------------------------
# Yaw rise time (Table 4) against eq. (16)
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class YawRise:
    eps0: float            # eps_psi(0) [rad] (from the CSV's eps_psi, else psi(0) - psi_d(0))
    t_eps_pred: float      # eq. (16) [s]
    t_e_pred: float        # corrected eq. (10): NTSM time from e0 = eps0 [s]
    omega_for_paper: float  # omega_psi that would make eq. (16) equal the paper's t_psi
    rise_time: float | None  # measured 10-90 % rise time [s]
    t_90: float | None     # measured time psi first reaches 90 % of the step [s]
    psi_err_at_5s_deg: float  # measured |psi - psi_d| at t = 5 s


def yaw_eps0(ts: Timeseries) -> float:
    """eps_psi(0): the CSV's eps_psi at t = 0 when the attitude law records it (non-zero),
    else e_psi(0) = psi(0) - psi_ref(0) (eps0 = e0 when starting at rest)."""
    eps_col = ts.get("eps_psi")
    if eps_col is not None and eps_col.size and math.isfinite(float(eps_col[0])) and float(eps_col[0]) != 0.0:
        return float(eps_col[0])
    ref = ts.get("psi_ref")
    if ref is None:
        ref = ts["psi_d"]
    return float(ts["psi"][0] - ref[0])


def yaw_rise(ts: Timeseries, gains: Gains, paper_t_psi: float) -> YawRise:
    t, psi, psi_d = ts.t, ts["psi"], ts["psi_d"]
    eps0 = yaw_eps0(ts)
    b, w = gains.beta_psi, gains.omega_psi
    lam, alpha = gains.lambda_psi, gains.alpha_psi
    t_eps = abs(eps0) ** (1.0 - b) / (w * (1.0 - b))
    t_e = lam ** (1.0 / alpha) * abs(eps0) ** (1.0 - 1.0 / alpha) / ((alpha - 1.0) / alpha)
    omega_paper = abs(eps0) ** (1.0 - b) / ((1.0 - b) * paper_t_psi)
    info = step_response(t, psi, float(psi_d[-1]))
    i5 = int(np.argmin(np.abs(t - 5.0)))
    return YawRise(
        eps0=eps0,
        t_eps_pred=t_eps,
        t_e_pred=t_e,
        omega_for_paper=omega_paper,
        rise_time=None if info is None else info.rise_time,
        t_90=None if info is None else info.t_90,
        psi_err_at_5s_deg=abs(float(psi[i5] - psi_d[i5])) * RAD2DEG,
    )


# --------------------------------------------------------------------------------------
# x/y errors: the 1/r time constant
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SurfacePull:
    axis: str
    r: float
    tau: float                # 1 / r [s]
    t0: float
    t1: float
    pull_fraction_pred: float  # 1 - exp(-r (t1 - t0)): share of an error removed over the window
    max_abs_err: float        # measured max |e| over [t0, t1]
    max_abs_pull: float       # measured max_t |r int_t0^t e dt|: how far the surface term moved e
    max_abs_int_s: float      # measured max_t |int_t0^t s dt|: how far s moved e


def surface_pull(ts: Timeseries, axis: str, r: float, t0: float = 5.0) -> SurfacePull | None:
    """e(t) - e(t0) = int s dt - r int e dt exactly (s = e' + r e); measure both parts."""
    w = ts.window(t0, math.inf)
    if np.count_nonzero(w) < 2:
        return None
    t = ts.t[w]
    e = _err(ts, axis)[w]
    s = _surface(ts, axis, r)[w]
    pull = r * _cumtrapz(e, t)
    int_s = _cumtrapz(s, t)
    t1 = float(t[-1])
    return SurfacePull(
        axis=axis,
        r=r,
        tau=1.0 / r,
        t0=float(t[0]),
        t1=t1,
        pull_fraction_pred=1.0 - math.exp(-r * (t1 - float(t[0]))),
        max_abs_err=_max_abs(e),
        max_abs_pull=_max_abs(pull),
        max_abs_int_s=_max_abs(int_s),
    )


# --------------------------------------------------------------------------------------
# Attitude error against the commanded angles: controller part and TD part
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class AttitudeSplit:
    axis: str
    t0: float
    max_err_cmd_deg: float   # max |angle - commanded| after t0
    max_err_ref_deg: float   # max |angle - TD output| after t0 (what the attitude law regulates)
    max_td_lag_deg: float    # max |TD output - commanded| after t0
    max_cmd_rate_deg_s: float  # max |d(commanded)/dt| after t0
    max_dist: float          # max |Delta| of the channel [rad/s^2]
    bound_max: float         # max of the ARSMC's adaptive bound b0_hat + b1_hat |e| + b2_hat |e_dot| [rad/s^2]
    bound_end: float         # the same at the end of the flight
    b0_rate: float           # mean growth rate of b0_hat over the flight [rad/s^3]
    mean_abs_s: float        # mean |s| of the attitude surface over the flight


def attitude_split(ts: Timeseries, axis: str, t0: float = 5.0) -> AttitudeSplit | None:
    cmd_name = "psi_d" if axis == "psi" else f"{axis}_cmd"
    if cmd_name not in ts or f"{axis}_ref" not in ts:
        return None
    w = ts.window(t0, math.inf)
    if np.count_nonzero(w) < 2:
        return None
    ang, cmd, ref = ts[axis][w], ts[cmd_name][w], ts[f"{axis}_ref"][w]
    rate = np.gradient(cmd, ts.t[w])
    dist = ts.get(f"dist_{axis}")
    names = (f"b0_{axis}", f"b1_{axis}", f"b2_{axis}", f"e_{axis}", f"edot_{axis}")
    if all(n in ts for n in names):
        bound = ts[names[0]] + ts[names[1]] * np.abs(ts[names[3]]) + ts[names[2]] * np.abs(ts[names[4]])
        b_max, b_end = _max_abs(bound), float(bound[-1])
        span = float(ts.t[-1] - ts.t[0])
        b_rate = float(ts[names[0]][-1] - ts[names[0]][0]) / span if span > 0 else math.nan
    else:
        b_max = b_end = b_rate = math.nan
    return AttitudeSplit(
        axis=axis,
        t0=t0,
        max_err_cmd_deg=_max_abs(ang - cmd) * RAD2DEG,
        max_err_ref_deg=_max_abs(ang - ref) * RAD2DEG,
        max_td_lag_deg=_max_abs(ref - cmd) * RAD2DEG,
        max_cmd_rate_deg_s=_max_abs(rate) * RAD2DEG,
        max_dist=_max_abs(dist[w]) if dist is not None else math.nan,
        bound_max=b_max,
        bound_end=b_end,
        b0_rate=b_rate,
        mean_abs_s=_mean(np.abs(ts[f"s_{axis}"])) if f"s_{axis}" in ts else math.nan,
    )


# --------------------------------------------------------------------------------------
# Mass estimate: m_hat alone and the thrust-equivalent estimate m_hat - Delta_hat_z / g
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class MassEstimate:
    t0: float
    max_abs_err: float        # max |m_hat - m| after t0 [kg]
    t_max: float
    mean_err: float           # mean (m_hat - m) after t0 [kg]
    max_abs_err_equiv: float  # max |m_hat - dhat_z/g - m| after t0 [kg]; nan without dhat_z
    max_abs_err_all: float    # max |m_hat - m| over the whole flight [kg]
    t_max_all: float


def mass_estimate(ts: Timeseries, g: float, t0: float = 5.0) -> MassEstimate | None:
    w = ts.window(t0, math.inf)
    if not np.any(w):
        return None
    err = (ts["m_hat"] - ts["m"])[w]
    k = int(np.argmax(np.abs(err)))
    dz = ts.get("dhat_z")
    equiv = _max_abs(err - dz[w] / g) if dz is not None else math.nan
    err_all = ts["m_hat"] - ts["m"]
    ka = int(np.argmax(np.abs(err_all)))
    return MassEstimate(t0, float(abs(err[k])), float(ts.t[w][k]), _mean(err), equiv,
                        float(abs(err_all[ka])), float(ts.t[ka]))


# --------------------------------------------------------------------------------------
# Table 4 angle extremes: what the reference needs versus what flew
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class AngleExtremes:
    axis: str
    max: float
    t_max: float
    min: float
    t_min: float
    cmd_max: float
    cmd_min: float
    max_after_2s: float       # max |angle| over t >= 2 s (past the start transient)
    ref_tilt: float           # atan(max horizontal |a_d| / g): the tilt the reference itself needs
    cmd_absmax: float         # max |commanded angle| [rad]
    t_cmd_absmax: float
    max_first_2s: float       # max |angle| over t <= 2 s


def angle_extremes(ts: Timeseries, axis: str, g: float) -> AngleExtremes:
    a = ts[axis]
    cmd = ts[f"{axis}_cmd"]
    t = ts.t
    imax, imin = int(np.argmax(a)), int(np.argmin(a))
    kc = int(np.argmax(np.abs(cmd)))
    late = ts.window(2.0, math.inf)
    acc = 0.0
    if "ax_d" in ts and "ay_d" in ts:
        acc = _max_abs(np.hypot(ts["ax_d"], ts["ay_d"]))
    return AngleExtremes(
        axis=axis,
        max=float(a[imax]), t_max=float(t[imax]),
        min=float(a[imin]), t_min=float(t[imin]),
        cmd_max=float(np.max(cmd)), cmd_min=float(np.min(cmd)),
        max_after_2s=_max_abs(a[late]),
        ref_tilt=math.atan(acc / g),
        cmd_absmax=float(np.abs(cmd[kc])),
        t_cmd_absmax=float(t[kc]),
        max_first_2s=_max_abs(a[ts.window(0.0, 2.0)]),
    )


# --------------------------------------------------------------------------------------
# Case 1: does the vehicle "return to the starting point"?
# --------------------------------------------------------------------------------------


def distance_start_to_end(ts: Timeseries) -> tuple[float, float]:
    """|p(t_end) - p(0)| of the vehicle and |p_d(t_end) - p_d(0)| of the reference [m]."""
    p = np.array([ts[a] for a in "xyz"])
    pd = np.array([ts[f"{a}_d"] for a in "xyz"])
    return float(np.linalg.norm(p[:, -1] - p[:, 0])), float(np.linalg.norm(pd[:, -1] - pd[:, 0]))


# --------------------------------------------------------------------------------------
# Chattering of the attitude torques, and which diagnostic flags were raised
# --------------------------------------------------------------------------------------

#: Bits of the recorded ``flags`` column (include/quavctl/flags.hpp).
#: What the report calls each ``quavctl.flag`` (in the order it lists them).
FLAG_TEXT: dict[str, str] = {
    "NON_FINITE_STATE": "non-finite state", "NON_FINITE_REFERENCE": "non-finite reference", "BAD_DT": "bad dt",
    "UZ_GUARD": "U_z guard", "EDOT_FLOOR_PHI": "e_dot floor phi", "EDOT_FLOOR_THETA": "e_dot floor theta",
    "EDOT_FLOOR_PSI": "e_dot floor psi", "NON_FINITE_OUTPUT": "non-finite output", "SAT_U1": "U1 limited",
    "SAT_U2": "U2 limited", "SAT_U3": "U3 limited", "SAT_U4": "U4 limited", "TILT_LIMIT": "tilt command limited",
    "ADAPT_CLAMP": "adaptive estimate clamped", "MOTOR_SAT": "motor saturated",
}


@dataclass(frozen=True)
class Chatter:
    t0: float
    roughness: tuple[float, float, float]  # rms(sample-to-sample change) / std, for U2, U3, U4 after t0
    rms: tuple[float, float, float]        # std of U2, U3, U4 after t0 [N m]
    flag_share: dict[str, float]           # share of recorded samples (whole flight) with each raised flag


def chatter(ts: Timeseries, t0: float = 10.0) -> Chatter | None:
    """Roughness ~ 0 for a smooth torque, ~ 1.4 for a sign that flips every sample."""
    w = ts.window(t0, math.inf)
    if np.count_nonzero(w) < 3:
        return None
    rough, rms = [], []
    for u in ("U2", "U3", "U4"):
        x = ts[u][w]
        sd = float(np.std(x))
        rough.append(float(np.sqrt(np.mean(np.diff(x) ** 2))) / sd if sd > 0 else 0.0)
        rms.append(sd)
    shares: dict[str, float] = {}
    fl = ts.get("flags")
    if fl is not None and fl.size:
        import quavctl

        bits = fl.astype(np.int64)
        for flag_name, name in FLAG_TEXT.items():
            share = float(np.mean((bits & int(getattr(quavctl.flag, flag_name))) != 0))
            if share > 0:
                shares[name] = share
    return Chatter(t0, (rough[0], rough[1], rough[2]), (rms[0], rms[1], rms[2]), shares)
