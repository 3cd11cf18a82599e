"""Measured convergence times of the reduced dynamics behind eqs. (10), (16), (32) and (19).

Each ``measure_*`` function validates its parameters (ValueError naming the parameter and
its allowed range), writes the claim's ODE literally and hands it to
:func:`quav_harness.bounds.ode.hitting_time` with its leading exponent near 0 (for the tail).
:data:`LYAPUNOV_CASES` lists the cases of eq. (32): the equality case and strict cases
V_dot = -k V^(1/2) - extra(t, V), extra >= 0, each with an exact time found independently.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from scipy.integrate import quad
from scipy.optimize import brentq

from .formulas import check_finite, check_nonnegative, check_open_interval, check_positive
from .ode import DEFAULT_METHOD, DEFAULT_RTOL, DEFAULT_TAIL_TARGET, HittingTime, Method, hitting_time

__all__ = [
    "LYAPUNOV_CASES",
    "LyapunovCase",
    "measure_integral_time",
    "measure_lyapunov_time",
    "measure_ntsm_time",
    "measure_reaching_time",
    "powdiff",
]


def _sig(x: float, a: float) -> float:
    return math.copysign(abs(x) ** a, x) if x != 0.0 else 0.0


def powdiff(x0: float, thr: float, q: float) -> float:
    """|x0|^q - thr^q without cancellation (thr < |x0|)."""
    ax = abs(x0)
    return float(ax**q) * -math.expm1(q * math.log(thr / ax))


def measure_ntsm_time(
    e0: float, lam: float, alpha: float, *, method: Method = DEFAULT_METHOD, rtol: float = DEFAULT_RTOL
) -> HittingTime:
    """Measured time for e_dot = -sig^(1/alpha)(e/lam) (eps = 0 of eq. 9) to bring e0 to 0."""
    x0 = float(check_finite("e0", e0))
    la = float(check_positive("lam", lam))
    a = float(check_open_interval("alpha", alpha, 1.0, 2.0))
    p = 1.0 / a
    c = la**-p

    def rhs(_t: float, e: float) -> float:
        return -_sig(e / la, p)

    return hitting_time(rhs, x0, q=(a - 1.0) / a, h=lambda _x: c, method=method, rtol=rtol)


def measure_integral_time(
    eps0: float, omega: float, beta: float, *, method: Method = DEFAULT_METHOD, rtol: float = DEFAULT_RTOL
) -> HittingTime:
    """Measured time for eps_dot = -omega sig^beta(eps) (eqs. 11-13 with s = 0) to reach 0."""
    x0 = float(check_finite("eps0", eps0))
    w = float(check_positive("omega", omega))
    b = float(check_open_interval("beta", beta, 0.0, 1.0))

    def rhs(_t: float, x: float) -> float:
        return -w * _sig(x, b)

    return hitting_time(rhs, x0, q=1.0 - b, h=lambda _x: w, method=method, rtol=rtol)


def measure_reaching_time(
    s0: float, k1: float, k2: float, nu: float, *, method: Method = DEFAULT_METHOD, rtol: float = DEFAULT_RTOL
) -> HittingTime:
    """Measured time for s_dot = -k1 s - k2 sig^nu(s) to bring s0 to 0."""
    x0 = float(check_finite("s0", s0))
    a = float(check_positive("k1", k1))
    b = float(check_positive("k2", k2))
    n = float(check_open_interval("nu", nu, 0.0, 1.0))
    q = 1.0 - n

    def rhs(_t: float, s: float) -> float:
        return -a * s - b * _sig(s, n)

    return hitting_time(rhs, x0, q=q, h=lambda u: b + a * u, method=method, rtol=rtol)


@dataclass(frozen=True)
class LyapunovCase:
    """V_dot = -k V^(1/2) - extra: ``rhs(t, V, k, c)``, tail data and an exact time if known."""

    name: str
    formula: str
    q: float  #: 1 - (leading exponent of |V_dot| near 0)
    rhs: Callable[[float, float, float, float], float]
    h: Callable[[float, float, float], float]  #: |V_dot| / V^(1-q) (or a lower bound) of u = V^q; args u, k, c
    exact: Callable[[float, float, float], float] | None  #: exact hitting time (V0, k, c)
    exact_how: str
    #: tail share targeted by the threshold; smaller where the tail is only an upper bound
    tail_target: float = DEFAULT_TAIL_TARGET


def _sqrtp(v: float) -> float:
    return math.sqrt(v) if v > 0.0 else 0.0


def _exact_linear(v0: float, k: float, c: float) -> float:  # w = sqrt(V): w' = -(k + c w)/2
    return 2.0 / c * math.log1p(c * math.sqrt(v0) / k)


def _exact_quarter(v0: float, k: float, c: float) -> float:  # u = V^(1/4): dt = -4 u^2 du/(k u + c)
    u = v0**0.25
    return float(4.0 * (u * u / (2 * k) - c * u / k**2 + c**2 / k**3 * math.log1p(k * u / c)))


def _exact_constant(v0: float, k: float, c: float) -> float:  # w = sqrt(V): dt = -2 w dw/(k w + c)
    w = math.sqrt(v0)
    return 2.0 * (w / k - c / k**2 * math.log1p(k * w / c))


def _exact_quadratic(v0: float, k: float, c: float) -> float:  # w' = -(k + c w^3)/2, by quadrature
    val, _ = quad(lambda w: 2.0 / (k + c * w**3), 0.0, math.sqrt(v0), epsabs=0.0, epsrel=1e-13)
    return float(val)


def _exact_time_varying(v0: float, k: float, c: float) -> float:
    # d sqrt(V)/dt = -(k/2)(1 + c sin^2 t): sqrt(V0) = (k/2)((1 + c/2) T - c sin(2T)/4)
    target = 2.0 * math.sqrt(v0) / k

    def g(t: float) -> float:
        return (1 + c / 2) * t - c * math.sin(2 * t) / 4 - target

    return float(brentq(g, 0.0, target, xtol=1e-15, rtol=1e-15))


LYAPUNOV_CASES: dict[str, LyapunovCase] = {
    c.name: c
    for c in (
        LyapunovCase(
            "equality",
            "V_dot = -k V^(1/2)",
            0.5,
            lambda t, v, k, c: -k * _sqrtp(v),
            lambda v, k, c: k,
            lambda v0, k, c: 2.0 * math.sqrt(v0) / k,
            "2 V0^(1/2) / k",
        ),
        LyapunovCase(
            "linear",
            "V_dot = -k V^(1/2) - c V",
            0.5,
            lambda t, v, k, c: -k * _sqrtp(v) - c * v,
            lambda u, k, c: k + c * u,  # u = V^(1/2)
            _exact_linear,
            "(2/c) ln(1 + c V0^(1/2)/k)",
        ),
        LyapunovCase(
            "quarter_power",
            "V_dot = -k V^(1/2) - c V^(1/4)",
            0.75,
            lambda t, v, k, c: -k * _sqrtp(v) - c * (v**0.25 if v > 0 else 0.0),
            lambda u, k, c: c + k * u ** (1 / 3),  # u = V^(3/4)
            _exact_quarter,
            "u = V^(1/4): 4 (u0^2/(2k) - c u0/k^2 + c^2 ln(1 + k u0/c)/k^3)",
        ),
        LyapunovCase(
            "constant",
            "V_dot = -k V^(1/2) - c",
            1.0,
            lambda t, v, k, c: -k * _sqrtp(v) - c,
            lambda u, k, c: c + k * _sqrtp(u),  # u = V
            _exact_constant,
            "2 (w0/k - (c/k^2) ln(1 + k w0/c)), w0 = V0^(1/2)",
        ),
        LyapunovCase(
            "quadratic",
            "V_dot = -k V^(1/2) - c V^2",
            0.5,
            lambda t, v, k, c: -k * _sqrtp(v) - c * v * v,
            lambda u, k, c: k + c * u**3,  # u = V^(1/2)
            _exact_quadratic,
            "quadrature of 2 dw/(k + c w^3) over [0, V0^(1/2)]",
        ),
        LyapunovCase(
            "time_varying",
            "V_dot = -k (1 + c sin^2 t) V^(1/2)",
            0.5,
            lambda t, v, k, c: -k * (1 + c * math.sin(t) ** 2) * _sqrtp(v),
            lambda v, k, c: k,
            _exact_time_varying,
            "root of (1 + c/2) T - c sin(2T)/4 = 2 V0^(1/2)/k (tail: upper bound)",
            # the tail uses the lower bound k of the rate: it overestimates by up to (1 + c),
            # so it is kept at 1e-12 of the total instead of 1e-9
            1e-12,
        ),
    )
}


def measure_lyapunov_time(
    v0: float,
    k: float,
    case: str = "equality",
    c: float = 1.0,
    *,
    method: Method = DEFAULT_METHOD,
    rtol: float = DEFAULT_RTOL,
) -> HittingTime:
    """Measured time for V of the named case of :data:`LYAPUNOV_CASES` to reach 0 from V0."""
    x0 = float(check_nonnegative("V0", v0))
    kk = float(check_positive("k", k))
    cc = float(check_nonnegative("c", c))
    if case not in LYAPUNOV_CASES:
        raise ValueError(f"case = {case!r} is not one of {tuple(LYAPUNOV_CASES)}")
    lc = LYAPUNOV_CASES[case]
    if case != "equality" and case != "time_varying" and cc == 0.0:
        raise ValueError(f"c = {cc!r} is outside the allowed range (0, inf) for case {case!r}")

    def rhs(t: float, v: float) -> float:
        return lc.rhs(t, v, kk, cc)

    return hitting_time(
        rhs, x0, q=lc.q, h=lambda u: lc.h(u, kk, cc), method=method, rtol=rtol, tail_target=lc.tail_target
    )
