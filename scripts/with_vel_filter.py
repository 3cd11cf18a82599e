#!/usr/bin/env python3
"""Run a quav-harness command, or one of these scripts, with the ASMC's velocity low-pass on every flight.

    python scripts/with_vel_filter.py TAU_XY [TAU_Z] -- quav-harness robustness --vehicle V --preset P ...
    python scripts/with_vel_filter.py TAU_XY [TAU_Z] -- scripts/vehicle_designs.py --samples 20

``controller.asmc.vel_filter_tau`` (include/quavctl/position_asmc.hpp, ``AsmcParams::vel_filter_tau``) is a
C++ parameter the scenario schema does not carry yet (scenario/schema.py is being reworked elsewhere), so
this wraps ``to_sim_config`` wherever the harness imported it: every SimConfig it builds gets
``vel_filter_tau = (TAU_XY, TAU_XY, TAU_Z)`` [s] (TAU_Z defaults to 0: the vertical loop, which the
offset does not destabilise, is left as it is). Everything else is the command as given, in this process.
"""
from __future__ import annotations

import runpy
import sys
from typing import Any


def install(tau_xy: float, tau_z: float = 0.0) -> None:
    """Wrap ``to_sim_config`` in every loaded and future harness module that imported it."""
    import importlib

    import quav_harness.scenario.sim_config as scm

    original = scm.to_sim_config

    def patched(*args: Any, **kwargs: Any) -> Any:
        cfg = original(*args, **kwargs)
        cfg.controller.asmc.vel_filter_tau = [tau_xy, tau_xy, tau_z]
        return cfg

    scm.to_sim_config = patched  # type: ignore[assignment]
    for name in ("quav_harness", "quav_harness.scenario", "quav_harness.design.flights",
                 "quav_harness.design.command", "quav_harness.studies.robustness.scenarios",
                 "quav_harness.studies.robustness.flights", "quav_harness.studies.rigid_body",
                 "quav_harness.flight.runner"):
        mod = importlib.import_module(name)
        if getattr(mod, "to_sim_config", None) is original:
            setattr(mod, "to_sim_config", patched)


def main() -> int:
    argv = sys.argv[1:]
    if "--" not in argv:
        print(__doc__, file=sys.stderr)
        return 2
    cut = argv.index("--")
    taus = [float(x) for x in argv[:cut]]
    rest = argv[cut + 1:]
    install(taus[0], taus[1] if len(taus) > 1 else 0.0)
    print(f"with_vel_filter: asmc.vel_filter_tau = ({taus[0]:g}, {taus[0]:g}, "
          f"{taus[1] if len(taus) > 1 else 0.0:g}) s on every flight", file=sys.stderr)
    if rest and rest[0] == "quav-harness":
        from quav_harness.cli import main as cli_main

        sys.argv = ["quav-harness", *rest[1:]]
        return int(cli_main() or 0)
    sys.argv = rest
    runpy.run_path(rest[0], run_name="__main__")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
