#!/usr/bin/env python3
"""The inertia estimates of the two vehicle files that have no measured inertia (docs/vehicles.md).

    python scripts/vehicle_inertia.py

``quad-h-800g`` and ``hexa-sprayer-25kg`` are estimated from their mass breakdown: every part a
point mass, a thin rod or a solid box at its position (body axes x forward, y left, z up, from
the rotor plane's centre), the centre of mass found from them, and the tensor about it by the
parallel-axis theorem. Prints each part, the centre of mass and the principal moments, for the
sprayer with its tank full and empty. No quavctl needed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Part:
    name: str
    mass: float                         # [kg]
    at: tuple[float, float, float]      # [m] its centre
    box: tuple[float, float, float] = (0.0, 0.0, 0.0)   # [m] solid box edges along x, y, z (0: point or rod)

    def own(self) -> np.ndarray:
        a, b, c = self.box
        return self.mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])


def rod(name: str, mass: float, r0: float, r1: float, angle_deg: float, z: float, n: int = 20) -> list[Part]:
    """A thin radial rod from r0 to r1 at the angle (from the nose toward the left), as n point masses."""
    out = []
    for i in range(n):
        r = r0 + (r1 - r0) * (i + 0.5) / n
        a = math.radians(angle_deg)
        out.append(Part(f"{name}[{i}]", mass / n, (r * math.cos(a), r * math.sin(a), z)))
    return out


def line_x(name: str, mass: float, x0: float, x1: float, y: float, z: float, n: int = 20) -> list[Part]:
    return [Part(f"{name}[{i}]", mass / n, (x0 + (x1 - x0) * (i + 0.5) / n, y, z)) for i in range(n)]


def tensor(parts: list[Part]) -> tuple[float, np.ndarray, np.ndarray]:
    m = float(sum(p.mass for p in parts))
    c = np.sum([p.mass * np.asarray(p.at, dtype=float) for p in parts], axis=0) / m
    j = np.zeros((3, 3))
    for p in parts:
        d = np.asarray(p.at) - c
        j += p.own() + p.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return m, c, j


def report(title: str, parts: list[Part]) -> None:
    m, c, j = tensor(parts)
    print(f"{title}: mass {m:.3f} kg, CoM ({c[0]:+.4f}, {c[1]:+.4f}, {c[2]:+.4f}) m from the rotor plane's centre")
    print(f"  J = diag({j[0, 0]:.4g}, {j[1, 1]:.4g}, {j[2, 2]:.4g}) kg m^2; products J_xy, J_xz, J_yz = "
          f"{j[0, 1]:.2g}, {j[0, 2]:.2g}, {j[1, 2]:.2g}")


def quad_h() -> list[Part]:
    lx, ly = 0.22, 0.30
    parts = [Part(f"motor+prop {i}", 0.065, (sx * lx / 2, sy * ly / 2, 0.02))
             for i, (sx, sy) in enumerate(((1, -1), (-1, 1), (1, 1), (-1, -1)))]
    parts += line_x("side rail L", 0.025, -0.13, 0.13, ly / 2, 0.0) + line_x("side rail R", 0.025, -0.13, 0.13, -ly / 2, 0.0)
    parts += [Part("centre plates, FC, 4-in-1 ESC, receiver, GPS, wiring", 0.19, (0.0, 0.0, 0.0), (0.14, 0.10, 0.03)),
              Part("battery 4S 2200 mAh", 0.24, (-0.0225, 0.0, 0.03), (0.105, 0.035, 0.035)),
              Part("camera", 0.06, (0.09, 0.0, -0.02), (0.04, 0.04, 0.04))]
    return parts


ANGLES = (90.0, -90.0, -30.0, 150.0, 30.0, -150.0)  # hexa_x, from the nose toward the right


def sprayer(full: bool) -> list[Part]:
    arm = 0.9
    parts: list[Part] = []
    for i, a in enumerate(ANGLES):
        r = math.radians(-a)  # toward the left for the FLU y
        parts.append(Part(f"motor+prop+ESC {i + 1}", 1.1, (arm * math.cos(r), arm * math.sin(r), 0.0)))
        parts += rod(f"arm {i + 1}", 0.35, 0.12, arm, -a, 0.0)
    parts += [Part("hub, flight controller, pump, wiring", 1.0, (0.0, 0.0, -0.05), (0.30, 0.30, 0.12)),
              Part("battery 12S 16 Ah", 4.5, (0.0, 0.0, 0.06), (0.20, 0.15, 0.13))]
    parts += line_x("landing skid L", 0.25, -0.3, 0.3, 0.3, -0.55) + line_x("landing skid R", 0.25, -0.3, 0.3, -0.3, -0.55)
    parts.append(Part("tank shell", 0.3, (0.0, 0.0, -0.20), (0.26, 0.26, 0.16)))
    if full:
        parts.append(Part("liquid (10 L)", 10.0, (0.0, 0.0, -0.20), (0.26, 0.26, 0.16)))
    return parts


def main() -> int:
    report("quad-h-800g", quad_h())
    report("hexa-sprayer-25kg, tank full", sprayer(True))
    report("hexa-sprayer-25kg, tank empty", sprayer(False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
