"""Synthetic recorded flights in the harness's on-disk format, for the figure and report tests.

A run directory holds ``timeseries.csv`` (numpy.savetxt, header row naming every
simulator column of the API plus the harness's error columns) and ``metrics.json``.
The signals are smooth, deterministic shapes with the right physics only where a
report explanation reads them (mass ramp, z-error plateau, yaw rise), so that the
report's measured numbers can be checked against an independent computation.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

import quavctl
from quav_harness.flight.metrics import ERROR_COLUMNS

#: the simulator's recorded columns, from the extension itself
SIM_COLUMNS: tuple[str, ...] = tuple(quavctl.column_names())
ALL_COLUMNS: tuple[str, ...] = SIM_COLUMNS + ERROR_COLUMNS


def _mass(case: int, t: np.ndarray) -> np.ndarray:
    if case == 1:
        return np.where(t < 5, 2.0, np.where(t < 25, 2.0 - 0.05 * (t - 5), 1.0))
    if case == 2:
        return np.where(t < 10, 2.0, np.where(t < 20, 1.5, 1.0))
    return np.where(t < 10, 2.0, np.where(t < 20, 1.5 - t / 40, 1.0))


def _reference(case: int, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if case == 1:
        return 0.2 * np.cos(t / 4), 0.2 * np.sin(t / 8), 0.5 + 0.4 * np.sin(t)
    if case == 2:
        return 0.5 * np.sin(math.pi * t / 4), 0.5 * np.sin(math.pi * t / 8), np.full_like(t, 0.25)
    return 0.5 * np.sin(t / 2), 0.5 * np.cos(t / 2), 0.5 * t


def synthetic_columns(case: int, controller: str, duration: float = 30.0, dt: float = 0.01,
                      diverge_at: float | None = None, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed + 17 * case + len(controller))
    t = np.round(np.arange(0.0, duration + dt / 2, dt), 10)
    if diverge_at is not None:
        t = t[t <= diverge_at + 1e-12]
    n = t.size
    cols: dict[str, np.ndarray] = {c: np.zeros(n) for c in SIM_COLUMNS}
    cols["t"] = t
    xd, yd, zd = _reference(case, t)
    cols["x_d"], cols["y_d"], cols["z_d"] = xd, yd, zd
    cols["vx_d"], cols["vy_d"], cols["vz_d"] = (np.gradient(a, t) for a in (xd, yd, zd))
    m = _mass(case, t)
    cols["m"] = m
    # z error: 0.2 m plateau while the mass ramps (case 1), a 0.2 m bump after each drop (case 2).
    ez = 0.01 * np.sin(3 * t)
    if case == 1:
        ez = ez + 0.2 * (1 - np.exp(-np.clip(t - 5, 0, None) / 2.0)) * (t >= 5) * np.exp(-np.clip(t - 25, 0, None) / 3)
    elif case == 2:
        for td in (10.0, 20.0):
            tau = np.clip(t - td, 0, None)
            ez = ez + 0.2 * (tau > 0) * (1 - np.exp(-tau / 0.5)) * np.exp(-tau / 10)
    ex = 0.03 * np.sin(0.7 * t) + 0.002 * rng.standard_normal(n)
    ey = 0.02 * np.cos(0.4 * t)
    cols["x"], cols["y"], cols["z"] = xd + ex, yd + ey, zd + ez
    cols["vx"], cols["vy"], cols["vz"] = (np.gradient(cols[a], t) for a in ("x", "y", "z"))
    cols["s_x"] = np.gradient(ex, t) + 0.005 * ex
    cols["s_y"] = np.gradient(ey, t) + 0.005 * ey
    cols["s_z"] = np.gradient(ez, t) + 0.1 * ez
    amp = {"asmc-smc": 0.8, "asmc-bsmc": 0.6, "asmc-arsmc": 0.3}.get(controller, 0.3)
    cols["theta_cmd"] = amp * np.sin(0.5 * t) * np.exp(-t / 8)
    cols["phi_cmd"] = -0.7 * amp * np.sin(0.9 * t) * np.exp(-t / 8)
    cols["phi_ref"], cols["theta_ref"] = cols["phi_cmd"], cols["theta_cmd"]
    cols["phi"] = cols["phi_cmd"] + 0.004 * np.sin(5 * t)
    cols["theta"] = cols["theta_cmd"] + 0.003 * np.cos(4 * t)
    cols["psi_d"] = np.full(n, math.pi / 6)
    cols["psi_ref"] = cols["psi_d"]
    tau_psi = {"asmc-smc": 1.5, "asmc-bsmc": 2.5, "asmc-arsmc": 3.0}.get(controller, 3.0)
    cols["psi"] = math.pi / 6 * (1 - np.exp(-t / tau_psi))
    cols["e_phi"] = cols["phi"] - cols["phi_ref"]
    cols["e_theta"] = cols["theta"] - cols["theta_ref"]
    cols["e_psi"] = cols["psi"] - cols["psi_ref"]
    cols["m_hat"] = m + 0.05 * np.sin(0.3 * t) * (t > 1)
    cols["dhat_z"] = 0.1 * np.sin(0.2 * t)
    cols["U1"] = m * 9.8 + 0.5 * np.sin(t)
    cols["U2"] = 0.01 * np.sin(2 * t)
    cols["U3"] = 0.01 * np.cos(2 * t)
    cols["U4"] = 0.02 * np.exp(-t)
    cols["Uz"] = cols["U1"]
    cols["dist_z"] = 0.3 * np.sin(t)
    if diverge_at is not None:
        # the last rows blow up, as a diverging flight does
        k = max(1, n // 20)
        cols["theta"][-k:] = np.linspace(cols["theta"][-k], 1.6, k)
    for c, (a, b) in zip(ERROR_COLUMNS, [("x", "x_d"), ("y", "y_d"), ("z", "z_d"),
                                         ("phi", "phi_cmd"), ("theta", "theta_cmd"), ("psi", "psi_d")], strict=True):
        cols[c] = cols[a] - cols[b]
    return cols


def write_timeseries(path: Path, cols: dict[str, np.ndarray], with_hash: bool = True) -> None:
    names = list(ALL_COLUMNS)
    data = np.column_stack([cols[c] for c in names])
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="# " if with_hash else "")


def synthetic_metrics(case: int, controller: str, cols: dict[str, np.ndarray], variant: str = "consistent",
                      dt: float = 1e-4, diverged: bool = False) -> dict[str, Any]:
    t = cols["t"]
    after5 = t >= 5

    def mx(c: str) -> float:
        return float(np.max(np.abs(cols[c][after5]))) if np.any(after5) else float("nan")

    return {
        "diverged": diverged,
        "divergence_time_s": float(t[-1]) if diverged else None,
        "divergence_reason": "tilt above limits.max_tilt" if diverged else "",
        "max_abs_pos_err_after_5s_m": {"x": mx("ex"), "y": mx("ey"), "z": mx("ez")},
        "max_abs_att_err_after_5s_deg": {k: math.degrees(mx(f"e_{k}_cmd")) for k in ("phi", "theta", "psi")},
        "max_abs_att_err_25_30s_deg": {k: math.degrees(float(np.max(np.abs(cols[f"e_{k}_cmd"][t >= 25]))))
                                       if np.any(t >= 25) else None for k in ("phi", "theta", "psi")},
        "max_abs_mass_err_after_5s_kg": float(np.max(np.abs((cols["m_hat"] - cols["m"])[after5]))) if np.any(after5) else None,
        "max_abs_mass_err_kg": float(np.max(np.abs(cols["m_hat"] - cols["m"]))),
        "mean_abs_pos_err_m": {k: float(np.mean(np.abs(cols[f"e{k}"]))) for k in "xyz"},
        "mean_abs_pos_m": {k: float(np.mean(np.abs(cols[k]))) for k in "xyz"},
        "psi_rise_time_s": 2.0,
        "theta_max_rad": float(np.max(cols["theta"])),
        "theta_min_rad": float(np.min(cols["theta"])),
        "phi_max_rad": float(np.max(cols["phi"])),
        "phi_min_rad": float(np.min(cols["phi"])),
        "max_abs_z_err_m": {"10-13": 0.2, "20-23": 0.2},
        "peak_abs_U1_N": float(np.max(np.abs(cols["U1"]))),
        "peak_abs_U2_Nm": float(np.max(np.abs(cols["U2"]))),
        "peak_abs_U3_Nm": float(np.max(np.abs(cols["U3"]))),
        "peak_abs_U4_Nm": float(np.max(np.abs(cols["U4"]))),
        "duration_s": 30.0,
        "disturbance": {"kind": "sines", "scale": 1.0},
        "variant": variant,
        "controller": controller,
        "case": case,
        "dt": dt,
        "wall_time_s": 0.5,
    }


def write_run(case_dir: Path, case: int, controller: str, duration: float = 30.0, dt: float = 0.01,
              diverge_at: float | None = None, variant: str = "consistent") -> dict[str, np.ndarray]:
    cols = synthetic_columns(case, controller, duration, dt, diverge_at)
    d = case_dir / controller
    write_timeseries(d / "timeseries.csv", cols)
    metrics = synthetic_metrics(case, controller, cols, variant=variant, diverged=diverge_at is not None)
    (d / "metrics.json").write_text(json.dumps(metrics, indent=2))
    return cols
