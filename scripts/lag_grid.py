#!/usr/bin/env python3
"""Write scenario files that fly the shipped cases on the rigid-body plant over a grid of
motor time constants and control rates, for `quav-harness tune` and for checking a preset.

    python scripts/lag_grid.py OUT_DIR [--cases case1,case2,case3] [--motor-tau 0.02,0.05]
                               [--rate 250,500,1000] [--dt 5e-4] [--mass-scaled-rates]

Each file is the shipped case file with `[sim] dt` and `control_every` set for the rate
(control_every = 1 / (rate dt), which must be a whole number) and a `[plant]` section
`model = "rigid_body"` with the motor time constant; everything else (trajectory, mass
profile, disturbance, gains, limits) is the case's own, and the vehicle's actuator limits
are switched on (those of the shipped preset) where the case has none. With
--mass-scaled-rates the ASMC's adaptation rates scale with m_hat / m_hat0
(`[controller.asmc] scale_rates_by_mass = true`, as in paper-vehicle-tuned.toml: a tune
draws gains, not that switch). Prints the paths.
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from importlib import resources


# The vehicle's own ceilings (those of the shipped preset, docs/tuning.md): thrust-to-weight
# 2 at 2 kg, the torques the rotors give at hover, 1 rad of tilt. A tune on the rigid body
# must fly within them, as a vehicle does.
_ACTUATOR = """
[controller.actuator]
enabled = true
u1_min = 0.0
u1_max = 39.2
torque_max = [1.0, 1.0, 0.3]
tilt_max = 1.0
"""


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v.strip()]


def grid_file(case: str, motor_tau: float, rate_hz: float, dt: float,
              mass_scaled_rates: bool = False) -> tuple[str, str]:
    """(file name, TOML text) of one grid point."""
    every = 1.0 / (rate_hz * dt)
    if abs(every - round(every)) > 1e-9 * every or round(every) < 1:
        raise SystemExit(f"lag_grid: --rate {rate_hz:g} with --dt {dt:g} is not a whole number of plant steps")
    src = Path(str(resources.files("quav_harness.scenario").joinpath("cases", f"{case}.toml"))).read_text(encoding="utf-8")
    text, n_dt = re.subn(r"(?m)^dt = [^\n#]*", f"dt = {dt!r}", src, count=1)
    text, n_ce = re.subn(r"(?m)^control_every = [^\n#]*", f"control_every = {int(round(every))}", text, count=1)
    if n_dt != 1 or n_ce != 1 or re.search(r"(?m)^\[plant\]", text):
        raise SystemExit(f"lag_grid: {case}: expected one [sim] dt, one control_every and no [plant] section")
    name = f"{case}-tau{round(motor_tau * 1000)}ms-{round(rate_hz)}hz"
    text = re.sub(r'(?m)^name = "[^"]*"', f'name = "{name}"', text, count=1)
    text += f'\n[plant]\nmodel = "rigid_body"\nmotor_tau = {motor_tau!r}\n'
    if not re.search(r"(?m)^\[controller\.actuator\]", text):
        text += _ACTUATOR
    if mass_scaled_rates:
        text, n_asmc = re.subn(r"(?m)^(\[controller\.asmc\][^\n]*\n)", r"\1scale_rates_by_mass = true\n", text, count=1)
        if n_asmc != 1:
            raise SystemExit(f"lag_grid: {case}: expected one [controller.asmc] section")
    return name + ".toml", text


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--cases", default="case1,case2,case3", help="shipped case files (case1..3, holdout_figure8, holdout_spiral)")
    ap.add_argument("--motor-tau", default="0.02,0.05", help="motor time constants [s]")
    ap.add_argument("--rate", default="250,500,1000", help="control rates [Hz]")
    ap.add_argument("--dt", type=float, default=5e-4, help="plant step [s]")
    ap.add_argument("--mass-scaled-rates", action="store_true",
                    help="[controller.asmc] scale_rates_by_mass = true in every file")
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    for case in a.cases.split(","):
        for tau in _floats(a.motor_tau):
            for rate in _floats(a.rate):
                fname, text = grid_file(case.strip(), tau, rate, a.dt, a.mass_scaled_rates)
                path = a.out / fname
                path.write_text(text, encoding="utf-8")
                print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
