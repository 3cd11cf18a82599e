"""Studies beyond the paper's cases: Monte Carlo robustness under faults, the hour-long flight.

- :mod:`~quav_harness.studies.robustness`: ``quav-harness robustness`` (docs/robustness.md);
- :mod:`~quav_harness.studies.longflight`: ``quav-harness longflight`` (adaptation drift);
- :mod:`~quav_harness.studies.rigid_body`: the shipped gains over motor lag, control rate and case on
  the rigid-body plant (``python -m quav_harness.studies.rigid_body``, docs/rigid-body.md);
- :mod:`~quav_harness.studies.rotorpy`: the same on RotorPy (``python -m quav_harness.studies.rotorpy``);
- :mod:`~quav_harness.studies.linear`: ``quav-harness linear``, the PID baseline designed and analysed
  on eq. (4) linearized at hover with python-control (docs/controllers.md).

Imports :mod:`quav_harness.scenario` and :mod:`quav_harness.common`, nothing above.
"""
