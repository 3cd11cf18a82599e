"""Linearised margins of the attitude loops with measurement delay and rotor lag.

``quav-harness margins`` (docs/robustness.md, "Mechanism"). Per axis, the plant of eq. (6)
without drag and disturbance, with the rotor lag (thrust follows a first-order lag of the
rotor-speed time constant tau_m, linearised at hover) and a measurement delay tau_d::

    P(s) = exp(-s tau_d) / ((tau_m s + 1) J s^2)

and the attitude law as a linear controller ``U = -C(s) e``.

- SMC (attitude_smc.hpp): ``C = J ((c + k) s + k c)``.
- BSMC (attitude_bsmc.hpp): ``C = J ((c1 + c2) s + 1 + c1 c2)``.
- ARSMC (eqs. 9-21): the powers sig^p(x) have no slope at 0 that a linearisation could take
  (infinite for p < 1, zero for p > 1), so each is replaced by its *secant* gain at an
  operating amplitude: |e_dot| = ``edot`` (by default the study's rate-noise standard
  deviation at level 1, 0.1 rad/s), eps and s at the amplitude lambda edot^alpha that the
  rate part of (9) gives. With G = max(edot, delta)^(1 - alpha), b_beta = eps0^(beta - 1),
  b_nu = s0^(nu - 1) (or s_layer^(nu - 1) inside a boundary layer)::

      eps = e + (lambda / G) e_dot,  sigma_dot = b_beta eps,  s = eps + omega sigma
      U / J = -(G / (lambda alpha)) (e_dot + omega b_beta eps + (k1 + k2 b_nu) s)

  The adaptive term J b_hat sign(s) of (19) is a relay, not a linear gain, and is left out:
  these are the margins of the loop it switches around.

The high-frequency part of the ARSMC's C is J (k1 + k2 b_nu) / alpha s: a rate loop with
crossover near (k1 + k2 b_nu) / alpha, whatever G, so the delay margin of the tuned preset's
roll axis is set by k1 / alpha alone.

The delay enters the margins through ``control.pade`` (order ``pade_order``); the *delay
margin* is the extra delay the loop takes at its gain crossover (phase margin / crossover).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

from quav_harness.common.markdown import fixed, table
from quav_harness.common.cli_args import EXIT_OK, EXIT_USAGE, add_quiet, exit_codes, number
from quav_harness.scenario import apply_preset, builtin_scenario
from quav_harness.scenario.files import resolve_preset
from quav_harness.scenario.schema import ArsmcAxisSection, Scenario, ScenarioError

__all__ = ["AxisMargins", "arsmc_controller", "smc_controller", "bsmc_controller", "loop_margins", "margins_of",
           "setup_parser", "run"]

AXES: tuple[str, ...] = ("phi", "theta", "psi")
LAWS: tuple[str, ...] = ("asmc-arsmc", "asmc-smc", "asmc-bsmc")


def _control() -> Any:
    import control

    return control


@dataclass(frozen=True)
class AxisMargins:
    """Margins of one axis's loop L = C P (angles in deg, frequencies in rad/s, times in s)."""

    law: str
    axis: str
    crossover_rad_s: float   #: gain crossover of L (|L| = 1), the delay included
    phase_margin_deg: float  #: inf where |L| never crosses 1
    gain_margin: float       #: factor (inf: phase never crosses -180 deg)
    delay_margin_s: float    #: extra delay at which the loop loses stability (<= 0: unstable)


def arsmc_controller(a: ArsmcAxisSection, inertia: float, edot: float, e_dot_floor: float) -> Any:
    """The secant-gain linear ARSMC of the module doc, as a python-control transfer function."""
    ct = _control()
    s = ct.tf("s")
    g = max(edot, e_dot_floor) ** (1.0 - a.alpha)
    eps0 = a.lam * edot ** a.alpha
    b_beta = eps0 ** (a.beta - 1.0)
    s0 = eps0
    b_nu = (a.s_layer if 0.0 < s0 < a.s_layer else s0) ** (a.nu - 1.0)
    k = a.k1 + a.k2 * b_nu
    eps = 1 + (a.lam / g) * s
    return inertia * (g / (a.lam * a.alpha)) * (s + eps * (a.omega * b_beta + k * (1 + a.omega * b_beta / s)))


def smc_controller(c: float, k: float, inertia: float) -> Any:
    """Controller 1's linear SMC law of the module doc (gains c, k), as a python-control transfer function."""
    ct = _control()
    s = ct.tf("s")
    return inertia * ((c + k) * s + k * c)


def bsmc_controller(c1: float, c2: float, inertia: float) -> Any:
    """Controller 2's linear BSMC law of the module doc (gains c1, c2), as a python-control transfer function."""
    ct = _control()
    s = ct.tf("s")
    return inertia * ((c1 + c2) * s + 1.0 + c1 * c2)


def loop_margins(law: str, axis: str, controller: Any, inertia: float, delay_s: float, lag_s: float,
                 pade_order: int = 6) -> AxisMargins:
    """Margins of C P with the delay as a Pade approximant, and the delay margin."""
    ct = _control()
    s = ct.tf("s")
    plant = 1 / (inertia * s * s)
    if lag_s > 0.0:
        plant = plant / (lag_s * s + 1)
    rational = ct.minreal(controller * plant, verbose=False)
    loop = rational
    if delay_s > 0.0:
        num, den = ct.pade(delay_s, pade_order)
        loop = rational * ct.tf(num, den)
    gm, pm, _sm, _wpc, wgc, _wms = ct.stability_margins(loop)
    _gm0, pm0, _sm0, _wpc0, wgc0, _wms0 = ct.stability_margins(rational)
    # the delay margin of the rational loop, less the delay already in it
    dm = (math.radians(float(pm0)) / float(wgc0) - delay_s) if math.isfinite(float(wgc0)) and wgc0 > 0 else math.inf
    return AxisMargins(law, axis, float(wgc), float(pm), float(gm), float(dm))


def margins_of(sc: Scenario, delay_s: float, lag_s: float, edot: float = 0.1,
               laws: Sequence[str] = LAWS) -> list[AxisMargins]:
    """Every law's and axis's margins with the gains of ``sc`` (its [controller] tables)."""
    c = sc.controller
    inertia = tuple(float(v) for v in sc.vehicle.inertia)
    out = []
    for law in laws:
        for i, axis in enumerate(AXES):
            if law == "asmc-arsmc":
                ctl = arsmc_controller(getattr(c.arsmc, axis), inertia[i], edot, c.arsmc.e_dot_floor)
            elif law == "asmc-smc":
                ctl = smc_controller(c.smc.c[i], c.smc.k[i], inertia[i])
            elif law == "asmc-bsmc":
                ctl = bsmc_controller(c.bsmc.c1[i], c.bsmc.c2[i], inertia[i])
            else:
                raise ValueError(f"law {law!r}: one of {', '.join(LAWS)}")
            out.append(loop_margins(law, axis, ctl, inertia[i], delay_s, lag_s))
    return out


def markdown(rows: Sequence[AxisMargins]) -> str:
    return "\n".join(table(
        ["law", "axis", "crossover [rad/s]", "phase margin [deg]", "gain margin", "delay margin [ms]"],
        [[r.law, r.axis, fixed(r.crossover_rad_s, 1, keep_inf=True), fixed(r.phase_margin_deg, 1, keep_inf=True),
          fixed(r.gain_margin, 2, keep_inf=True), fixed(1e3 * r.delay_margin_s, 1, keep_inf=True)] for r in rows]))


def setup_parser(p: argparse.ArgumentParser) -> None:
    """``quav-harness margins``: the arguments (see :func:`run`)."""
    p.add_argument("--preset", default=None, metavar="NAME|FILE",
                   help="gains: a shipped preset by name (paper-vehicle-tuned) or a preset file "
                        "(default: Table 2, case 1's gains)")
    p.add_argument("--delay", type=number(float, 0, 0.5), default=0.0, metavar="S",
                   help="measurement delay [s] (default 0)")
    p.add_argument("--lag", type=number(float, 0, 1.0), default=0.02, metavar="S",
                   help="rotor time constant tau_m [s] (default 0.02)")
    p.add_argument("--edot", type=number(float, 0, 100, lo_closed=False), default=0.1, metavar="RAD_S",
                   help="operating |e_dot| of the ARSMC's secant gains [rad/s] (default 0.1)")
    p.add_argument("--json", action="store_true", help="print the rows as JSON on stdout")
    add_quiet(p, "one line: the least delay margin")
    p.epilog = exit_codes()


def _resolve(preset: str | None) -> Scenario:
    sc = builtin_scenario(1)
    return sc if preset is None else apply_preset(sc, resolve_preset(preset))


def run(args: argparse.Namespace) -> int:
    """``quav-harness margins``: print the table (or JSON) of every law and axis."""
    try:
        sc = _resolve(args.preset)
    except (OSError, ScenarioError) as exc:
        print(f"quav-harness margins: --preset {args.preset}: {str(exc).splitlines()[0]}", file=sys.stderr)
        return EXIT_USAGE
    rows = margins_of(sc, args.delay, args.lag, args.edot)
    if args.json:  # non-finite margins (no crossover) as null: strict JSON
        clean = [{k: (v if not isinstance(v, float) or math.isfinite(v) else None) for k, v in asdict(r).items()}
                 for r in rows]
        doc: Mapping[str, Any] = {"preset": args.preset, "delay_s": args.delay, "lag_s": args.lag,
                                  "edot_rad_s": args.edot, "rows": clean}
        print(json.dumps(doc, allow_nan=False))
    elif not args.quiet:
        print(markdown(rows))
    else:
        worst = min(rows, key=lambda r: r.delay_margin_s)
        print(f"margins: least delay margin {1e3 * worst.delay_margin_s:.1f} ms ({worst.law}, {worst.axis})")
    return EXIT_OK
