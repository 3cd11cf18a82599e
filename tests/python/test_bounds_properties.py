"""Property-based tests of quav_harness.bounds.command: the corrected convergence-time formulas hold
across the valid parameter ranges, the printed eq. (10) holds only on its coincidence set,
and invalid parameters are rejected by name.

Budget: the whole file runs in well under two minutes on 2 cores (each solve_ivp example
takes 5-200 ms; max_examples is set per test accordingly, deadline disabled because the
alpha -> 1 cases integrate through ~200 decades of |e|).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from quav_harness.bounds import command as B
TOL = B.REDUCED_REL_TOL

ODE = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
FAST = settings(max_examples=200, deadline=None)


def log_uniform(lo_exp: float, hi_exp: float) -> st.SearchStrategy[float]:
    """10**u with u uniform in [lo_exp, hi_exp]: positive values over several decades."""
    return st.floats(lo_exp, hi_exp, allow_nan=False).map(lambda u: float(10.0**u))


def signed(lo_exp: float, hi_exp: float) -> st.SearchStrategy[float]:
    return st.tuples(st.sampled_from([-1.0, 1.0]), log_uniform(lo_exp, hi_exp)).map(lambda t: t[0] * t[1])


alphas = st.floats(1.0, 2.0, exclude_min=True, exclude_max=True, allow_nan=False)
unit_open = st.floats(0.0, 1.0, exclude_min=True, exclude_max=True, allow_nan=False)
gains = log_uniform(-3, 3)  # lambda, omega, k1, k2 in [1e-3, 1e3]
inits = signed(-4, 3)  # e0, eps0, s0 in +-[1e-4, 1e3]


def assert_measured(ht: B.HittingTime, predicted: float, predicted_event: float) -> None:
    rel = (ht.total_s - predicted) / predicted
    assert abs(rel) <= TOL, f"total {ht.total_s!r} vs {predicted!r}: rel {rel:.3e}"
    rel_ev = (ht.event_s - predicted_event) / predicted_event
    assert abs(rel_ev) <= TOL, f"solver part {ht.event_s!r} vs {predicted_event!r}: rel {rel_ev:.3e}"
    assert 0.0 < ht.tail_s < ht.total_s


@pytest.mark.slow
@ODE
@given(e0=inits, lam=gains, alpha=alphas)
def test_eq10_corrected_holds(e0: float, lam: float, alpha: float) -> None:
    ht = B.measure_ntsm_time(e0, lam, alpha)
    q = (alpha - 1.0) / alpha
    pred_ev = lam ** (1 / alpha) / q * B.powdiff(e0, ht.threshold, q)
    assert_measured(ht, float(B.t_ntsm_corrected(e0, lam, alpha)), pred_ev)


@ODE
@given(eps0=inits, omega=gains, beta=unit_open)
def test_eq16_holds(eps0: float, omega: float, beta: float) -> None:
    ht = B.measure_integral_time(eps0, omega, beta)
    pred_ev = B.powdiff(eps0, ht.threshold, 1 - beta) / (omega * (1 - beta))
    assert_measured(ht, float(B.t_integral_surface(eps0, omega, beta)), pred_ev)


@ODE
@given(s0=inits, k1=gains, k2=gains, nu=unit_open)
def test_eq19_reaching_time_holds(s0: float, k1: float, k2: float, nu: float) -> None:
    ht = B.measure_reaching_time(s0, k1, k2, nu)
    pred = float(B.t_reaching(s0, k1, k2, nu))
    rel = (ht.total_s - pred) / pred
    assert abs(rel) <= TOL, f"{ht.total_s!r} vs {pred!r}: rel {rel:.3e}"
    # the reaching law is faster than either of its terms alone
    assert ht.total_s < abs(s0) ** (1 - nu) / (k2 * (1 - nu))


@ODE
@given(v0=log_uniform(-4, 3), k=gains)
def test_eq32_equality_is_exact(v0: float, k: float) -> None:
    ht = B.measure_lyapunov_time(v0, k)
    bound = float(B.t_lyapunov_bound(v0, k))
    assert abs(ht.total_s / bound - 1) <= TOL


@ODE
@given(
    v0=log_uniform(-3, 2),
    k=log_uniform(-1, 1),
    c=log_uniform(-2, 1),
    case=st.sampled_from(["linear", "quarter_power", "constant", "quadratic", "time_varying"]),
)
def test_eq32_strict_cases_arrive_strictly_earlier(v0: float, k: float, c: float, case: str) -> None:
    ht = B.measure_lyapunov_time(v0, k, case, c)
    bound = float(B.t_lyapunov_bound(v0, k))
    exact = B.LYAPUNOV_CASES[case].exact
    assert exact is not None
    t_exact = exact(v0, k, c)
    assert abs(ht.total_s / t_exact - 1) <= TOL
    assert t_exact < bound
    # strictly earlier whenever the extra term is not negligible at this scale
    assume(bound - t_exact > 1e-5 * bound)
    assert ht.total_s < bound * (1 - 1e-6)


@FAST
@given(e0=inits, lam=gains, alpha=alphas)
def test_printed_eq10_matches_only_on_its_coincidence_set(e0: float, lam: float, alpha: float) -> None:
    corrected = float(B.t_ntsm_corrected(e0, lam, alpha))
    printed = float(B.t_ntsm_printed(lam, alpha))
    e_star = float(B.ntsm_coincidence_e0(lam, alpha))
    assume(math.isfinite(printed) and math.isfinite(corrected) and 0 < e_star < math.inf)
    # exact identity: corrected / printed = (|e0| / e*)^(1 - 1/alpha)
    ratio = (abs(e0) / e_star) ** ((alpha - 1) / alpha)
    assert corrected / printed == pytest.approx(ratio, rel=1e-9)
    # hence they coincide at |e0| = e* and nowhere else
    at_star = float(B.t_ntsm_corrected(e_star, lam, alpha))
    assert at_star == pytest.approx(printed, rel=1e-9)
    if abs(math.log(abs(e0) / e_star)) * (alpha - 1) / alpha > 1e-6:
        assert abs(corrected / printed - 1) > 5e-7


@settings(max_examples=25, deadline=None)
@given(lam=log_uniform(-1, 1), alpha=st.floats(1.05, 1.95))
def test_printed_eq10_is_the_reinterpreted_surface_at_unit_error(lam: float, alpha: float) -> None:
    # e + lam^-1 sig^alpha(e_dot) = 0 from |e0| = 1 reaches 0 exactly at the printed time
    ht = B.measure_ntsm_time(1.0, 1.0 / lam, alpha)
    assert abs(ht.total_s / float(B.t_ntsm_printed(lam, alpha)) - 1) <= TOL


# ---- invalid parameters are rejected with a ValueError naming the parameter and range

outside_alpha = st.one_of(st.floats(-10, 1.0), st.floats(2.0, 10), st.just(math.nan), st.just(math.inf))
outside_unit = st.one_of(st.floats(-10, 0.0), st.floats(1.0, 10), st.just(math.nan))
non_positive = st.one_of(st.floats(-1e6, 0.0), st.just(math.nan), st.just(math.inf))


@FAST
@given(alpha=outside_alpha)
def test_invalid_alpha_rejected(alpha: float) -> None:
    for fn in (
        lambda: B.t_ntsm_corrected(0.1, 0.5, alpha),
        lambda: B.t_ntsm_printed(0.5, alpha),
        lambda: B.measure_ntsm_time(0.1, 0.5, alpha),
    ):
        with pytest.raises(ValueError, match=r"^alpha = .* is outside the allowed range \(1, 2\)$"):
            fn()


@FAST
@given(beta=outside_unit, nu=outside_unit)
def test_invalid_beta_nu_rejected(beta: float, nu: float) -> None:
    with pytest.raises(ValueError, match=r"^beta = .* is outside the allowed range \(0, 1\)$"):
        B.t_integral_surface(0.1, 0.5, beta)
    with pytest.raises(ValueError, match=r"^beta = .* \(0, 1\)$"):
        B.measure_integral_time(0.1, 0.5, beta)
    with pytest.raises(ValueError, match=r"^nu = .* is outside the allowed range \(0, 1\)$"):
        B.t_reaching(0.1, 0.5, 0.5, nu)
    with pytest.raises(ValueError, match=r"^nu = .* \(0, 1\)$"):
        B.measure_reaching_time(0.1, 0.5, 0.5, nu)


@FAST
@given(bad=non_positive, which=st.sampled_from(["lam", "omega", "k1", "k2", "k"]))
def test_invalid_positive_gain_rejected(bad: float, which: str) -> None:
    calls = {
        "lam": lambda: B.t_ntsm_corrected(0.1, bad, 1.4),
        "omega": lambda: B.t_integral_surface(0.1, bad, 0.5),
        "k1": lambda: B.measure_reaching_time(0.1, bad, 0.5, 0.8),
        "k2": lambda: B.t_reaching(0.1, 0.5, bad, 0.8),
        "k": lambda: B.t_lyapunov_bound(1.0, bad),
    }
    with pytest.raises(ValueError, match=rf"^{which} = .* is outside the allowed range \(0, inf\)$"):
        calls[which]()


@FAST
@given(arr=st.lists(st.floats(1.001, 1.999), min_size=1, max_size=8), bad_at=st.integers(0, 7))
def test_array_inputs_validated_elementwise(arr: list[float], bad_at: int) -> None:
    a = np.array(arr)
    out = B.t_ntsm_printed(0.5, a)
    assert isinstance(out, np.ndarray) and out.shape == a.shape and np.all(out > 0)
    a[bad_at % len(a)] = 2.5
    with pytest.raises(ValueError, match=r"^alpha = 2\.5 is outside the allowed range \(1, 2\)$"):
        B.t_ntsm_printed(0.5, a)
