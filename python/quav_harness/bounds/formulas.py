"""Closed-form convergence times of the paper's section III.A, with parameter validation.

Notation: sig^a(x) = sign(x) |x|^a. Every function accepts scalars or numpy arrays
(broadcast together) and returns a ``float`` for scalar input, a float64 array otherwise.
Invalid parameters raise ``ValueError`` naming the parameter and its allowed range,
e.g. ``alpha = 2.5 is outside the allowed range (1, 2)``.

Formulas (equation numbers are the paper's; see /work/shared/paper/NOTES.md):

* (10) corrected: on eps = e + lam sig^alpha(e_dot) = 0, e_dot = -sig^(1/alpha)(e/lam) and
  ``t_e = lam^(1/alpha) |e0|^(1 - 1/alpha) / (1 - 1/alpha)``.
* (10) as printed: ``lam^(-1/alpha) / (1 - 1/alpha)`` (independent of e0). It equals the
  corrected time exactly when ``|e0| = lam^(-2/(alpha-1))`` (e.g. lam = 1 and |e0| = 1); it is
  the corrected formula for the surface e + lam^-1 sig^alpha(e_dot) evaluated at |e0| = 1.
* (16): eps_dot = -omega sig^beta(eps) gives ``t_eps = |eps0|^(1-beta) / (omega (1-beta))``.
* (32): V_dot <= -k V^(1/2) gives ``t_v <= 2 V(0)^(1/2) / k`` (equality for V_dot = -k V^(1/2)).
* (19) reaching law without disturbance, s_dot = -k1 s - k2 sig^nu(s):
  ``t_s = ln(1 + k1 |s0|^(1-nu) / k2) / (k1 (1 - nu))``.

``1 - 1/alpha`` is evaluated as ``(alpha - 1)/alpha`` so that alpha close to 1 keeps full
relative precision.
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

__all__ = [
    "FloatArray",
    "check_finite",
    "check_nonnegative",
    "check_open_interval",
    "check_positive",
    "ntsm_coincidence_e0",
    "t_integral_surface",
    "t_lyapunov_bound",
    "t_ntsm_corrected",
    "t_ntsm_printed",
    "t_reaching",
]


def _fmt(v: float) -> str:
    return repr(float(v))


def _as_array(name: str, value: npt.ArrayLike) -> FloatArray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:  # e.g. a string
        raise ValueError(f"{name} = {value!r} is not a real number") from exc
    return arr


def _first_bad(arr: FloatArray, bad: npt.NDArray[np.bool_]) -> float:
    return float(arr[bad].flat[0]) if arr.ndim else float(arr)


def check_open_interval(name: str, value: npt.ArrayLike, lo: float, hi: float) -> FloatArray:
    """Return ``value`` as a float64 array; raise ValueError unless every element is in (lo, hi)."""
    arr = _as_array(name, value)
    bad = ~((arr > lo) & (arr < hi))  # NaN is bad
    if np.any(bad):
        hi_txt = "inf" if math.isinf(hi) else f"{hi:g}"
        lo_txt = "-inf" if math.isinf(lo) else f"{lo:g}"
        raise ValueError(f"{name} = {_fmt(_first_bad(arr, bad))} is outside the allowed range ({lo_txt}, {hi_txt})")
    return arr


def check_positive(name: str, value: npt.ArrayLike) -> FloatArray:
    """Every element finite and > 0: the range (0, inf)."""
    return check_open_interval(name, value, 0.0, math.inf)


def check_nonnegative(name: str, value: npt.ArrayLike) -> FloatArray:
    """Every element finite and >= 0: the range [0, inf)."""
    arr = _as_array(name, value)
    bad = ~((arr >= 0.0) & np.isfinite(arr))
    if np.any(bad):
        raise ValueError(f"{name} = {_fmt(_first_bad(arr, bad))} is outside the allowed range [0, inf)")
    return arr


def check_finite(name: str, value: npt.ArrayLike) -> FloatArray:
    """Every element finite: the range (-inf, inf)."""
    return check_open_interval(name, value, -math.inf, math.inf)


@overload
def _out(x: float) -> float: ...
@overload
def _out(x: FloatArray) -> float | FloatArray: ...
def _out(x: float | FloatArray) -> float | FloatArray:
    arr = np.asarray(x, dtype=np.float64)
    return float(arr) if arr.ndim == 0 else arr


def t_ntsm_corrected(e0: npt.ArrayLike, lam: npt.ArrayLike, alpha: npt.ArrayLike) -> float | FloatArray:
    """Corrected eq. (10): time for e_dot = -sig^(1/alpha)(e/lam) to bring e from e0 to 0 [s].

    ``lam^(1/alpha) |e0|^(1 - 1/alpha) / (1 - 1/alpha)``; lam in (0, inf), alpha in (1, 2).
    """
    e = check_finite("e0", e0)
    la = check_positive("lam", lam)
    a = check_open_interval("alpha", alpha, 1.0, 2.0)
    q = (a - 1.0) / a  # 1 - 1/alpha without cancellation
    return _out(la ** (1.0 / a) * np.abs(e) ** q / q)


def t_ntsm_printed(lam: npt.ArrayLike, alpha: npt.ArrayLike) -> float | FloatArray:
    """Eq. (10) as printed: ``lam^(-1/alpha) / (1 - 1/alpha)`` [s] (no dependence on e0)."""
    la = check_positive("lam", lam)
    a = check_open_interval("alpha", alpha, 1.0, 2.0)
    return _out(la ** (-1.0 / a) * a / (a - 1.0))


def ntsm_coincidence_e0(lam: npt.ArrayLike, alpha: npt.ArrayLike) -> float | FloatArray:
    """The unique |e0| at which printed (10) equals the corrected time: ``lam^(-2/(alpha-1))``.

    Derivation: lam^(1/a) |e0|^((a-1)/a) = lam^(-1/a)  <=>  |e0|^(a-1) = lam^(-2).
    """
    la = check_positive("lam", lam)
    a = check_open_interval("alpha", alpha, 1.0, 2.0)
    with np.errstate(over="ignore"):  # lam < 1 with alpha -> 1: beyond double range (inf)
        return _out(la ** (-2.0 / (a - 1.0)))


def t_integral_surface(eps0: npt.ArrayLike, omega: npt.ArrayLike, beta: npt.ArrayLike) -> float | FloatArray:
    """Eq. (16): time for eps_dot = -omega sig^beta(eps) to reach 0 [s]; omega > 0, beta in (0, 1)."""
    e = check_finite("eps0", eps0)
    w = check_positive("omega", omega)
    b = check_open_interval("beta", beta, 0.0, 1.0)
    return _out(np.abs(e) ** (1.0 - b) / (w * (1.0 - b)))


def t_lyapunov_bound(v0: npt.ArrayLike, k: npt.ArrayLike) -> float | FloatArray:
    """Eq. (32): ``2 V(0)^(1/2) / k`` [s], the latest time V_dot <= -k V^(1/2) can reach 0."""
    v = check_nonnegative("V0", v0)
    kk = check_positive("k", k)
    return _out(2.0 * np.sqrt(v) / kk)


def t_reaching(s0: npt.ArrayLike, k1: npt.ArrayLike, k2: npt.ArrayLike, nu: npt.ArrayLike) -> float | FloatArray:
    """Reaching time of s_dot = -k1 s - k2 sig^nu(s) (eq. 19 without disturbance) [s].

    ``ln(1 + k1 |s0|^(1-nu) / k2) / (k1 (1 - nu))``: with w = |s|^(1-nu) the law becomes
    linear, w_dot = -(1-nu)(k1 w + k2).
    """
    s = check_finite("s0", s0)
    a = check_positive("k1", k1)
    b = check_positive("k2", k2)
    n = check_open_interval("nu", nu, 0.0, 1.0)
    q = 1.0 - n
    return _out(np.log1p(a * np.abs(s) ** q / b) / (a * q))
