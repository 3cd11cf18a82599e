#!/usr/bin/env python3
"""The mass adaptation's noise floor from its linear model (docs/vehicles.md, "m_hat under the study's noise").

    python scripts/mass_noise_linear.py [--vehicle paper-quad] [--preset paper-vehicle-robust] [--rate 500]

The vertical channel of the ASMC (position_asmc.hpp) linearised about hover, with the true mass m and
m_hat = m + dm, Delta_hat the force estimate, the measured errors e_m = e + n_p, e_dot_m = e_dot + n_v:

    m e''  = g dm - Delta_hat - m (K_v e_dot_m + K_p e_m),    K_v = c1 + r_z, K_p = c1 r_z
    dm'    = -k beta2_z g s_m,   Delta_hat' = k beta1_z s_m,  s_m = e_dot_m + r_z e_m,  k = m_hat / m_hat0

discretised exactly at the control period dt with the noise held over each period (white, the study's
standard deviations sd_p = 0.05 m, sd_v = 0.1 m/s at level 1). For beta2 scaled by 0.1..30 it prints the
time a 30 % drop's m_hat error (0.3 / 0.7 of the mass) takes to fall within 5 % and stay, and the
stationary standard deviation of dm / m under the noise (and its 3-sigma, about the worst excursion over a
constant-mass stretch of the judged flights).
Rotor lag, delay and the lateral loops are left out: this is the white-noise floor of the law itself.

At the shipped gains the adaptation is faster than the surface's pole r_z, so no quasi-static
closed form holds: the spread grows about in proportion to beta2 while the convergence time is set by
the PD loop (c1, r_z) once beta2 is not far below the preset's.
"""
from __future__ import annotations

import argparse
import math

import numpy as np
from scipy.linalg import expm, solve_discrete_lyapunov

from quav_harness.scenario.files import load_partial, resolve_preset
from quav_harness.scenario.vehicle_file import load_vehicle

STUDY_POS_SD, STUDY_VEL_SD = 0.05, 0.1


def model(m: float, g: float, c1: float, rz: float, b1: float, b2: float, k: float) -> tuple[np.ndarray, np.ndarray]:
    """x = (e, e_dot, F), F = g dm - Delta_hat the force error, w = (n_p, n_v): x' = A x + B w.

    Both estimates integrate the same measured s_m, so beta1_z dm + beta2_z g Delta_hat is constant
    (noise or not): dm = (beta2_z g F + const) / (beta2_z g^2 + beta1_z), and the noise reaches dm as
    beta2_z g / (beta2_z g^2 + beta1_z) times F's."""
    kv, kp, kb = c1 + rz, c1 * rz, k * (b2 * g * g + b1)
    A = np.array([[0.0, 1.0, 0.0],
                  [-kp, -kv, 1.0 / m],
                  [-kb * rz, -kb, 0.0]])
    B = np.array([[0.0, 0.0], [-kp, -kv], [-kb * rz, -kb]])
    return A, B


def discretise(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    n, p = A.shape[0], B.shape[1]
    M = np.zeros((n + p, n + p))
    M[:n, :n], M[:n, n:] = A, B
    E = expm(M * dt)
    return E[:n, :n], E[:n, n:]


def settle_time(Ad: np.ndarray, dt: float, m: float, g: float, share: float, tol: float = 0.05,
                t_max: float = 120.0) -> float:
    """From dm = m 0.3 / 0.7 (30 % dropped: m_hat = m / 0.7), Delta_hat = 0: the time until |dm| / m <= tol
    for good; dm = share F + const, const = dm0 (1 - share g)."""
    dm0 = m * 0.3 / 0.7
    const = dm0 * (1.0 - share * g)
    x = np.array([0.0, 0.0, g * dm0])
    last_out = 0.0
    for i in range(int(t_max / dt)):
        if abs(share * x[2] + const) / m > tol:
            last_out = (i + 1) * dt
        x = Ad @ x
    return last_out if last_out < t_max - 1.0 else math.inf


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", default="paper-quad")
    ap.add_argument("--preset", default="paper-vehicle-robust")
    ap.add_argument("--rate", type=float, default=500.0)
    ap.add_argument("--noise", type=float, default=1.0, help="the study's noise level")
    a = ap.parse_args()
    veh = load_vehicle(a.vehicle)[0]
    asmc = load_partial(resolve_preset(a.preset))["controller"]["asmc"]
    g, m0 = float(veh.gravity), float(veh.mass)
    m = 0.7 * m0  # after the drop: the worst k = m_hat / m_hat0 = 0.7 once converged
    c1, rz = float(asmc["c1"]), float(asmc["r"][2])
    b1, b2 = float(asmc["beta1"][2]), float(asmc["beta2"][2])
    k = 0.7 if asmc.get("scale_rates_by_mass", False) else 1.0
    dt = 1.0 / a.rate
    W = np.diag([(STUDY_POS_SD * a.noise) ** 2, (STUDY_VEL_SD * a.noise) ** 2])
    print(f"{a.vehicle}, {a.preset}: m = {m:g} kg (after a 30 % drop), c1 = {c1:g}, r_z = {rz:g}, "
          f"beta1_z = {b1:g}, beta2_z = {b2:g}, k = {k:g}, {a.rate:g} Hz, noise level {a.noise:g}")
    print("| beta2 scale | 30 % drop within 5 % after | sd(m_hat) / m | 3 sd |")
    print("|---|---|---|---|")
    for scale in (0.1, 0.3, 1.0, 3.0, 10.0, 30.0):
        A, B = model(m, g, c1, rz, b1, b2 * scale, k)
        Ad, Bd = discretise(A, B, dt)
        P = solve_discrete_lyapunov(Ad, Bd @ W @ Bd.T)
        share = b2 * scale * g / (b2 * scale * g * g + b1)
        sd = share * math.sqrt(P[2, 2]) / m
        ts = settle_time(Ad, dt, m, g, share)
        print(f"| {scale:g} | {ts:.2f} s | {100 * sd:.3f} % | {300 * sd:.2f} % |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
