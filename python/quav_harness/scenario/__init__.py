"""Scenarios: the TOML schema, loading and validation, presets, disturbances, ``quavctl.SimConfig``.

- :mod:`~quav_harness.scenario.schema`: the dataclasses of a scenario file and :class:`ScenarioError`;
- :mod:`~quav_harness.scenario.validate`: a TOML table -> a checked scenario, one-line errors naming the field;
- :mod:`~quav_harness.scenario.files`: scenario and preset files, the shipped ones by name;
- :mod:`~quav_harness.scenario.overlay`: partial scenarios (presets) laid over a scenario;
- :mod:`~quav_harness.scenario.relabel`: the C++ validation's messages in the scenario's key paths;
- :mod:`~quav_harness.scenario.sim_config`: a scenario -> ``quavctl.SimConfig``;
- :mod:`~quav_harness.scenario.disturbances`: the disturbance presets and the seeded random one;
- ``cases/``: the shipped scenario files (the paper's cases 1-3, the hold-outs);
- ``presets/``: the shipped presets (partial scenarios, e.g. the tuned gains).

Imports only :mod:`quav_harness.common` (and ``quavctl`` when a scenario is flown).
"""

from __future__ import annotations

from quav_harness.scenario.files import (
    builtin_preset_path,
    builtin_scenario,
    builtin_scenario_path,
    load_partial,
    load_scenario,
    loads_scenario,
)
from quav_harness.scenario.overlay import apply_preset
from quav_harness.scenario.schema import (
    CONTROLLERS,
    DISTURBANCE_KINDS,
    PRINTED_FORM_NAMES,
    VARIANTS,
    Scenario,
    ScenarioError,
    scenario_to_dict,
)
from quav_harness.scenario.sim_config import to_sim_config

__all__ = [
    "CONTROLLERS",
    "DISTURBANCE_KINDS",
    "PRINTED_FORM_NAMES",
    "VARIANTS",
    "Scenario",
    "ScenarioError",
    "apply_preset",
    "builtin_preset_path",
    "builtin_scenario",
    "builtin_scenario_path",
    "load_partial",
    "load_scenario",
    "loads_scenario",
    "scenario_to_dict",
    "to_sim_config",
]
