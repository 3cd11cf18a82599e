"""Flying a scenario and measuring the flight: what every command shares, below the paper's
reproduction and the studies.

- :mod:`~quav_harness.flight.runner`: plan and fly scenarios in parallel, write the outputs;
- :mod:`~quav_harness.flight.series`: a flight's recording (columns) and its metrics;
- :mod:`~quav_harness.flight.metrics`: the flight metrics and step-response measures;
- :mod:`~quav_harness.flight.flight_summary`: a recording as the C++ flight summary (the tuner's
  objective and the robustness outcome are computed on it);
- :mod:`~quav_harness.flight.rotorpy_plant`: RotorPy's multirotor as the plant (the optional extra).

Imports :mod:`quav_harness.scenario` and :mod:`quav_harness.common`, nothing above.
"""
