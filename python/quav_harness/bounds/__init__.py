"""The bounds study: the finite-time claims of Section III.A (eqs. 10, 16, 19, 32) checked numerically.

- :mod:`~quav_harness.bounds.formulas`: the predicted times (printed and corrected);
- :mod:`~quav_harness.bounds.ode`: hitting times of the reduced ODEs (``solve_ivp``);
- :mod:`~quav_harness.bounds.reduced`: the reduced-dynamics checks;
- :mod:`~quav_harness.bounds.closed_loop`, :mod:`~quav_harness.bounds.closed_loop_checks`: the
  checks on the C++ attitude controller;
- :mod:`~quav_harness.bounds.result`: one check's row, the table and JSON;
- :mod:`~quav_harness.bounds.command`: ``quav-harness bounds``.

Imports only :mod:`quav_harness.common` (and ``quavctl``).
"""
