"""Measured finite hitting times of scalar ODEs x_dot = f(t, x) that reach x = 0 in finite time.

The vector fields of the paper's convergence claims behave like -c sig^p(x) with p < 1 near
x = 0: not Lipschitz there, so a solver cannot be asked to "land" on zero. The measurement
is split in two, and both parts are returned:

1. ``event_s``: ``scipy.integrate.solve_ivp`` from x0 until the terminal event |x| = thr,
   with pure relative error control (atol = 1e-3 rtol thr, so the absolute tolerance never
   dominates above the threshold). Above thr the field is smooth (C-infinity for x != 0),
   so the solver's error estimates are valid there. Time is scaled by the ODE's initial
   time scale |x0 / f(0, x0)| so that the event location (absolute tolerance 4 eps in the
   solver's time) is accurate to ~1e-15 relative whatever the physical time scale.
2. ``tail_s``: the exact remaining time from thr to 0. For an autonomous scalar ODE with
   x f(x) < 0 the hitting time from thr is the integral  int_0^thr dx / |f(x)|  (separation
   of variables; forward solutions are unique because f is decreasing, so
   (x - y)(f(x) - f(y)) <= 0). Writing |f(x)| = x^p H(u) with u = x^q, q = 1 - p (p the
   leading exponent, H bounded and positive near 0), the substitution u = thr^q v gives::

       tail = thr^q / q * int_0^1 dv / H(thr^q v),

   a smooth integrand that adaptive quadrature evaluates to ~1e-14. H takes u = x^q, not x:
   for q small, x = thr v^(1/q) underflows (thr = 1e-200 |x0|, v^(1/q) tiny) while u does
   not. For a pure power law (H constant) the tail is exact and independent of the formula
   under test at x0. If H is only a lower bound of |f|/x^p (a non-autonomous field) the tail
   is an upper bound.

The threshold is chosen so that the tail is a small fraction of the total (``tail_target``,
1e-9 for a pure power law), but never below 1e-200 |x0| (double range): for p close to 1 the
finite-time convergence degenerates towards an exponential one and most of the time is
spent at tiny |x|; the returned ``tail_fraction`` says how much of the total came from part 2.
It is also kept above the resolution of the time axis: a tail of 1e-9 of the total is
resolved by double-precision time (1e-16) with ample margin.

Solver: LSODA (Adams/BDF with automatic stiffness switching). Near 0 the Jacobian grows like
|x|^(p-1), and relative errors grow along the trajectory (two solutions that reach 0 at
different times separate in relative terms, d(dx/x)/dt = c q x^(p-1) (dx/x) > 0), so the
hitting time is sensitive to every step's local error. Measured over 1500 random cases of
the ranges of the property tests, at rtol 1e-12: LSODA's worst relative error is 1.5e-11
(typically 1e-13), DOP853's 6.3e-9 (its embedded estimate under-reports the error when
|x| spans ~50 decades, e.g. beta = 0.84), at half LSODA's speed; Radau is accurate but
~20 x slower. DOP853 and Radau stay selectable (``method``) for cross-checks.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np
import numpy.typing as npt
from scipy.integrate import quad, solve_ivp

__all__ = [
    "DEFAULT_METHOD",
    "DEFAULT_RTOL",
    "DEFAULT_TAIL_TARGET",
    "HittingTime",
    "Method",
    "hitting_time",
    "tail_time",
    "threshold_for",
]

MIN_RELATIVE_THRESHOLD = 1e-200
DEFAULT_RTOL = 1e-12
DEFAULT_TAIL_TARGET = 1e-9
Method = Literal["DOP853", "Radau", "LSODA", "RK45", "BDF"]
DEFAULT_METHOD: Method = "LSODA"
_METHODS: tuple[str, ...] = get_args(Method)


@dataclass(frozen=True)
class HittingTime:
    """A measured hitting time of x = 0 and how it was obtained."""

    x0: float
    total_s: float  #: event_s + tail_s
    event_s: float  #: solve_ivp time from x0 to |x| = threshold
    tail_s: float  #: exact (or upper-bound) time from threshold to 0
    threshold: float
    nfev: int
    method: str
    rtol: float

    @property
    def tail_fraction(self) -> float:
        return self.tail_s / self.total_s if self.total_s > 0 else 0.0


def threshold_for(x0: float, q: float, tail_target: float = DEFAULT_TAIL_TARGET) -> float:
    """|x| at which the solver stops: tail about ``tail_target`` of the total for a pure power law."""
    rel = tail_target ** (1.0 / q) if q > 0 else 0.0
    return abs(x0) * max(rel, MIN_RELATIVE_THRESHOLD)


def tail_time(thr: float, q: float, h: Callable[[float], float]) -> float:
    """int_0^thr dx / (x^(1-q) H(x^q)) with ``h`` = H, through u = x^q = thr^q v (smooth)."""
    uq = float(thr**q)

    def integrand(v: float) -> float:
        return 1.0 / h(uq * v)

    val, _err = quad(integrand, 0.0, 1.0, epsabs=0.0, epsrel=1e-13, limit=200)
    return uq / q * float(val)


def hitting_time(
    rhs: Callable[[float, float], float],
    x0: float,
    *,
    q: float,
    h: Callable[[float], float],
    method: Method = DEFAULT_METHOD,
    rtol: float = DEFAULT_RTOL,
    tail_target: float = DEFAULT_TAIL_TARGET,
    t_max: float = 1e300,
) -> HittingTime:
    """Time for x_dot = rhs(t, x) to bring x from x0 to 0 (see the module docstring).

    ``q = 1 - p`` where p is the leading exponent of |f| near 0 (passed as q, not p, so that
    p close to 1 loses no precision), and ``h(u) = |f(x)| / x^p`` as a function of
    ``u = x^q`` (x >= 0) is its coefficient function, used only for the tail below the
    threshold.
    """
    if method not in _METHODS:
        raise ValueError(f"method = {method!r} is not one of {_METHODS}")
    if not (0.0 < rtol < 1e-3):
        raise ValueError(f"rtol = {rtol!r} is outside the allowed range (0, 1e-3)")
    if not (0.0 < q <= 1.0):
        raise ValueError(f"q = {q!r} is outside the allowed range (0, 1]")
    if not math.isfinite(x0):
        raise ValueError(f"x0 = {x0!r} is outside the allowed range (-inf, inf)")
    if x0 == 0.0:
        return HittingTime(0.0, 0.0, 0.0, 0.0, 0.0, 0, method, rtol)
    thr = threshold_for(x0, q, tail_target)
    sgn0 = math.copysign(1.0, x0)
    # Integrate in tau = t / t_ref, t_ref = |x0 / f(0, x0)| (the ODE's own initial time scale),
    # so that solve_ivp's absolute event-location tolerance (4 eps in time) is relative to
    # O(1) and not to, e.g., a 1e-7 s hitting time.
    f0 = abs(rhs(0.0, x0))
    t_ref = abs(x0) / f0 if f0 > 0 and math.isfinite(abs(x0) / f0) and abs(x0) / f0 > 0 else 1.0

    def fun(tau: float, y: npt.NDArray[np.float64]) -> list[float]:
        return [t_ref * rhs(t_ref * tau, float(y[0]))]

    def reach(t: float, y: npt.NDArray[np.float64]) -> float:
        # signed, so that a step that jumps over 0 (a near-relay field, p -> 0) still brackets it
        return sgn0 * float(y[0]) - thr

    def crossed(t: float, y: npt.NDArray[np.float64]) -> float:  # safety: a step that jumps over zero
        return sgn0 * float(y[0])

    reach.terminal = True  # type: ignore[attr-defined]
    reach.direction = -1  # type: ignore[attr-defined]
    crossed.terminal = True  # type: ignore[attr-defined]
    crossed.direction = -1  # type: ignore[attr-defined]
    sol = solve_ivp(
        fun,
        (0.0, t_max / t_ref),
        [x0],
        method=method,
        rtol=rtol,
        atol=1e-3 * rtol * thr,
        events=[reach, crossed],
    )
    t_events = sol.t_events if sol.t_events is not None else [np.empty(0), np.empty(0)]
    if sol.status != 1 or len(t_events[0]) == 0:
        raise RuntimeError(f"solve_ivp did not reach |x| = {thr:.3g} from x0 = {x0!r} ({method}): {sol.message}")
    if len(t_events[1]) and t_events[1][0] <= t_events[0][0]:
        raise RuntimeError(f"solve_ivp stepped over x = 0 from x0 = {x0!r} ({method})")
    t_event = t_ref * float(t_events[0][0])
    tail = tail_time(thr, q, h)
    return HittingTime(x0, t_event + tail, t_event, tail, thr, int(sol.nfev), method, rtol)
