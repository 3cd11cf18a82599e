"""Metrics on synthetic recordings (no simulator needed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quav_harness.flight import metrics as M
PSI_D = math.pi / 6


def synthetic(t_end: float = 30.0, dt: float = 1e-3) -> dict[str, np.ndarray]:
    """A recording with known errors: every metric has a closed form."""
    t = np.round(np.arange(0.0, t_end + dt / 2, dt), 9)
    n = t.size
    z = np.zeros(n)
    x_d = 0.2 * np.cos(t / 4)
    y_d = 0.2 * np.sin(t / 8)
    z_d = 0.5 + 0.4 * np.sin(t)
    # position errors: a decaying transient plus a known ripple
    ex = 0.3 * np.exp(-t) + 0.01 * np.sin(2 * t)
    ey = -0.05 * np.ones(n)
    ez = np.where((t >= 10) & (t <= 13), 0.2 * np.sin(np.pi * (t - 10) / 3), 0.02)
    phi_cmd = 0.1 * np.sin(0.5 * t)
    theta_cmd = -0.1 * np.cos(0.5 * t)
    e_phi = np.deg2rad(2.0) * np.exp(-t / 2)
    tau = 2.0
    psi = PSI_D * (1 - np.exp(-t / tau))
    m = np.interp(t, [0, 5, 25, 30], [2, 2, 1, 1])
    m_hat = m + 0.05 * np.sin(t)
    cols = {
        "t": t,
        "x": x_d + ex, "y": y_d + ey, "z": z_d + ez,
        "x_d": x_d, "y_d": y_d, "z_d": z_d, "psi_d": np.full(n, PSI_D),
        "phi": phi_cmd + e_phi, "theta": theta_cmd.copy(), "psi": psi,
        "phi_cmd": phi_cmd, "theta_cmd": theta_cmd,
        "U1": 19.6 + np.sin(t), "U2": 0.01 * np.cos(3 * t), "U3": -0.02 * np.ones(n), "U4": 0.003 * t,
        "m": m, "m_hat": m_hat,
    }
    cols["vx"] = z
    return cols


def test_wrap_angle_maps_into_minus_pi_pi():
    a = np.array([0.0, math.pi, -math.pi, 3 * math.pi / 2, -3 * math.pi / 2, 7.0, 2 * math.pi])
    w = M.wrap_angle(a)
    assert np.all(w > -math.pi) and np.all(w <= math.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(a), atol=1e-12)
    assert w[1] == pytest.approx(math.pi) and w[2] == pytest.approx(math.pi)
    assert w[3] == pytest.approx(-math.pi / 2)


def test_derived_errors_are_measured_minus_desired():
    c = synthetic()
    e = M.derived_errors(c)
    assert list(e) == list(M.ERROR_COLUMNS)
    np.testing.assert_allclose(e["ex"], c["x"] - c["x_d"])
    np.testing.assert_allclose(e["ez"], c["z"] - c["z_d"])
    np.testing.assert_allclose(e["e_phi_cmd"], c["phi"] - c["phi_cmd"], atol=1e-15)
    np.testing.assert_allclose(e["e_theta_cmd"], 0.0, atol=1e-15)
    np.testing.assert_allclose(e["e_psi_cmd"], c["psi"] - PSI_D, atol=1e-15)


def test_derived_errors_missing_column_is_a_clear_error():
    c = synthetic()
    del c["phi_cmd"]
    with pytest.raises(ValueError, match="phi_cmd"):
        M.derived_errors(c)


def test_window_mask_includes_both_ends():
    t = np.array([4.999, 5.0, 5.001, 13.0, 13.001])
    np.testing.assert_array_equal(M.window_mask(t, 5.0, 13.0), [False, True, True, True, False])
    assert M.max_abs_in_window(t, -t, 5.0, 13.0) == pytest.approx(13.0)
    assert M.max_abs_in_window(t, t, 20.0, 23.0) is None


def test_psi_rise_time_of_first_order_response():
    c = synthetic()
    rt = M.psi_rise_time(c["t"], c["psi"], PSI_D)
    # y = 1 - exp(-t/tau): t90 - t10 = tau ln 9, sampled on 1 ms
    assert rt == pytest.approx(2.0 * math.log(9.0), abs=2e-3)


def test_psi_rise_time_uses_first_crossings_and_the_start_value():
    t = np.linspace(0, 10, 10001)
    # starts at 0.2 rad, rises to 0.2 + 0.5 linearly over [1, 6] s: 10 % at 1.5 s, 90 % at 5.5 s
    psi = 0.2 + 0.5 * np.clip((t - 1) / 5, 0, 1)
    assert M.psi_rise_time(t, psi, 0.7) == pytest.approx(4.0, abs=2e-3)
    # a downward step is measured the same way
    assert M.psi_rise_time(t, -psi, -0.7) == pytest.approx(4.0, abs=2e-3)


def test_psi_rise_time_none_when_never_reaching_90_percent_or_no_step():
    t = np.linspace(0, 10, 1001)
    assert M.psi_rise_time(t, 0.5 * PSI_D * np.minimum(t, 1), PSI_D) is None
    assert M.psi_rise_time(t, np.zeros_like(t), 0.0) is None


def test_step_response_of_an_underdamped_second_order_step():
    """Rise, overshoot and settling against the closed form of y = 1 - e^(-z wn t) sin(wd t + acos z) / sqrt(1 - z^2)."""
    z, wn = 0.5, 2.0
    wd = wn * math.sqrt(1 - z * z)
    t = np.linspace(0.0, 10.0, 100001)
    y = 1 - np.exp(-z * wn * t) * np.sin(wd * t + math.acos(z)) / math.sqrt(1 - z * z)
    for y0, k in ((0.0, 1.0), (0.3, -0.7)):  # from rest at 0, and a downward step from 0.3
        info = M.step_response(t, y0 + k * y, y0 + k)
        assert info is not None
        assert info.overshoot_pct == pytest.approx(100 * math.exp(-z * math.pi / math.sqrt(1 - z * z)), rel=1e-6)
        assert info.overshoot == pytest.approx(info.overshoot_pct / 100 * abs(k), rel=1e-12)
        # first crossings of 10 % and 90 %, and the last exit from the 2 % band, by bisection on the closed form
        def cross(level: float, lo: float, hi: float) -> float:
            f = lambda x: 1 - math.exp(-z * wn * x) * math.sin(wd * x + math.acos(z)) / math.sqrt(1 - z * z) - level
            for _ in range(80):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if (f(lo) < 0) == (f(mid) < 0) else (lo, mid)
            return 0.5 * (lo + hi)
        t10, t90 = cross(0.1, 0.0, 1.0), cross(0.9, 0.5, 1.5)
        assert info.rise_time == pytest.approx(t90 - t10, abs=2e-4)
        assert info.t_90 == pytest.approx(t90, abs=2e-4)
        # the envelope e^(-z wn t)/sqrt(1-z^2) passes 2 % near 4.06 s; the last band exit is the peak or trough
        # of the oscillation before it, where |y - 1| = 0.02 exactly
        outside = np.flatnonzero(np.abs(y - 1) >= 0.02)
        assert info.settling_time == pytest.approx(t[outside[-1] + 1], abs=1e-9)
        assert 3.0 < info.settling_time < 4.1
    assert M.step_response(t, 0.5 * y, 1.0) == M.StepInfo(None, 0.0, 0.0, None, None)  # never at 90 %
    assert M.step_response(t, y, 0.0) is None  # no step


def test_compute_metrics_closed_forms():
    c = synthetic()
    m = M.compute_metrics(c, duration=30.0)
    assert m["diverged"] is False and m["divergence_time_s"] is None and m["complete"] is True
    assert m["n_samples"] == 30001 and m["t_end_s"] == pytest.approx(30.0)
    t = c["t"]
    after = t >= 5
    ex = 0.3 * np.exp(-t) + 0.01 * np.sin(2 * t)
    assert m["max_abs_pos_err_after_5s_m"]["x"] == pytest.approx(np.max(np.abs(ex[after])), rel=1e-9)
    assert m["max_abs_pos_err_after_5s_m"]["y"] == pytest.approx(0.05, rel=1e-9)
    assert m["max_abs_pos_err_after_5s_m"]["z"] == pytest.approx(0.2, rel=1e-6)
    assert m["max_abs_pos_err_m"]["x"] == pytest.approx(0.3, rel=1e-9)  # at t = 0
    assert m["max_abs_att_err_after_5s_deg"]["phi"] == pytest.approx(2.0 * math.exp(-2.5), rel=1e-6)
    assert m["max_abs_att_err_after_5s_deg"]["theta"] == pytest.approx(0.0, abs=1e-12)
    psi_err_deg = np.rad2deg(PSI_D * np.exp(-t / 2.0))
    assert m["max_abs_att_err_after_5s_deg"]["psi"] == pytest.approx(psi_err_deg[after][0], rel=1e-6)
    assert m["max_abs_att_err_25_30s_deg"]["psi"] == pytest.approx(np.rad2deg(PSI_D * math.exp(-12.5)), rel=1e-6)
    assert m["max_abs_mass_err_after_5s_kg"] == pytest.approx(0.05, rel=1e-4)
    assert m["mean_abs_pos_err_m"]["y"] == pytest.approx(0.05, rel=1e-9)
    assert m["mean_abs_pos_err_m"]["x"] == pytest.approx(np.mean(np.abs(ex)), rel=1e-9)
    assert m["mean_abs_ref_pos_m"]["z"] == pytest.approx(np.mean(np.abs(c["z_d"])), rel=1e-12)
    assert m["mean_abs_pos_m"]["z"] == pytest.approx(np.mean(np.abs(c["z"])), rel=1e-12)
    assert m["max_abs_z_err_m"]["10-13"] == pytest.approx(0.2, rel=1e-6)
    assert m["max_abs_z_err_m"]["20-23"] == pytest.approx(0.02, rel=1e-9)
    assert m["psi_rise_time_s"] == pytest.approx(2.0 * math.log(9.0), abs=2e-3)
    assert m["theta_max_rad"] == pytest.approx(0.1, rel=1e-6)
    assert m["theta_min_rad"] == pytest.approx(-0.1, rel=1e-6)
    assert m["phi_max_rad"] == pytest.approx(np.max(c["phi"]))
    assert m["phi_min_rad"] == pytest.approx(np.min(c["phi"]))
    assert m["peak_abs_U1_N"] == pytest.approx(20.6, rel=1e-6)
    assert m["peak_abs_U2_Nm"] == pytest.approx(0.01, rel=1e-6)
    assert m["peak_abs_U3_Nm"] == pytest.approx(0.02)
    assert m["peak_abs_U4_Nm"] == pytest.approx(0.09)


def test_compute_metrics_of_an_early_divergence_has_nulls_after_5s():
    c = synthetic()
    keep = c["t"] <= 0.43 + 1e-12
    short = {k: v[keep] for k, v in c.items()}
    m = M.compute_metrics(short, duration=30.0, diverged=True, divergence_time=0.43)
    assert m["diverged"] is True and m["divergence_time_s"] == pytest.approx(0.43)
    assert m["complete"] is False
    assert "diverged" in m["metrics_over"]
    assert all(v is None for v in m["max_abs_pos_err_after_5s_m"].values())
    assert all(v is None for v in m["max_abs_att_err_after_5s_deg"].values())
    assert all(v is None for v in m["max_abs_att_err_25_30s_deg"].values())
    assert m["max_abs_mass_err_after_5s_kg"] is None
    assert m["max_abs_z_err_m"] == {"10-13": None, "20-23": None}
    assert m["psi_rise_time_s"] is None  # psi never got to 90 % in 0.43 s
    # whole-run metrics are over the recorded part
    assert m["max_abs_pos_err_m"]["x"] == pytest.approx(0.3, rel=1e-9)
    assert m["theta_max_rad"] == pytest.approx(np.max(short["theta"]))


def test_compute_metrics_of_a_divergence_inside_a_window_uses_the_recorded_part():
    c = synthetic()
    keep = c["t"] <= 11.5 + 1e-12
    m = M.compute_metrics({k: v[keep] for k, v in c.items()}, duration=30.0, diverged=True, divergence_time=11.5)
    expected = 0.2 * math.sin(math.pi * 1.5 / 3)
    assert m["max_abs_z_err_m"]["10-13"] == pytest.approx(expected, rel=1e-9)
    assert m["max_abs_z_err_m"]["20-23"] is None
    assert m["max_abs_pos_err_after_5s_m"]["y"] == pytest.approx(0.05)


def test_compute_metrics_drops_a_non_finite_last_row():
    c = synthetic(t_end=6.0)
    c["x"] = c["x"].copy()
    c["x"][-1] = np.nan
    m = M.compute_metrics(c, duration=30.0, diverged=True, divergence_time=6.0)
    assert m["non_finite_rows_dropped"] == 1
    assert m["n_samples"] == c["t"].size - 1
    assert math.isfinite(m["max_abs_pos_err_m"]["x"])
    assert m["t_end_s"] == pytest.approx(5.999)


def test_compute_metrics_rejects_bad_input():
    c = synthetic(t_end=1.0)
    with pytest.raises(ValueError, match="empty"):
        M.compute_metrics({k: v[:0] for k, v in c.items()}, duration=1.0)
    bad = dict(c)
    bad["U1"] = bad["U1"][:-1]
    with pytest.raises(ValueError, match="U1"):
        M.compute_metrics(bad, duration=1.0)


def test_mass_error_after_steps_judges_each_step_from_3_s_after_it() -> None:
    from quav_harness.flight.metrics import mass_error_after_steps

    t = np.arange(0.0, 30.0, 1e-3)
    m = np.where(t < 10.0, 2.0, np.where(t < 20.0, 1.5, 1.0))
    m_hat = m.copy()
    m_hat[(t >= 10.0) & (t < 12.9)] += 0.4   # inside the 3 s after the first step: not counted
    m_hat[(t >= 14.0) & (t < 14.5)] += 0.12  # counted
    m_hat[(t >= 25.0)] -= 0.05               # counted, after the second step
    assert mass_error_after_steps(t, m, m_hat) == pytest.approx(0.12)
    assert mass_error_after_steps(t, m, m_hat, after_s=5.0) == pytest.approx(0.05)
    assert mass_error_after_steps(t, np.full_like(t, 2.0), m_hat) is None  # no payload step
