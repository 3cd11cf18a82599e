"""quav_harness: scenario files, flights, metrics and the ``quav-harness`` command.

Reproduces Section IV of the paper with the ``quavctl`` simulator:

- :mod:`quav_harness.scenario`: TOML scenario files -> dataclasses -> ``quavctl.SimConfig``
  (:func:`load_scenario`, :func:`builtin_scenario`, :class:`ScenarioError`);
- :mod:`quav_harness.scenario.disturbances`: disturbance presets and the seeded random one;
- :mod:`quav_harness.flight.runner`: fly scenarios in parallel, write timeseries.csv / metrics.json;
- :mod:`quav_harness.flight.metrics`: the flight metrics;
- :mod:`quav_harness.cli`: ``quav-harness reproduce | run | bounds | tune | robustness | longflight | linear``.

Importing the package does not need the compiled extension; flying does.
"""

from __future__ import annotations

from importlib import metadata as _metadata

from quav_harness.scenario.files import builtin_scenario, builtin_scenario_path, load_scenario, loads_scenario
from quav_harness.scenario.schema import CONTROLLERS, Scenario, ScenarioError
from quav_harness.scenario.sim_config import to_sim_config

try:
    # the installed distribution's version, which pyproject.toml reads from include/quavctl/version.hpp
    __version__: str = _metadata.version("quavctl")
except _metadata.PackageNotFoundError:  # run from a source tree that is not installed
    __version__ = "0+unknown"

__all__ = [
    "CONTROLLERS",
    "Scenario",
    "ScenarioError",
    "builtin_scenario",
    "builtin_scenario_path",
    "load_scenario",
    "loads_scenario",
    "to_sim_config",
    "__version__",
]
