"""Reproducing the paper's Section IV: fly, measure, explain, plot, report.

- :mod:`~quav_harness.reproduce.runner`: plan and fly scenarios in parallel, write the outputs;
- :mod:`~quav_harness.reproduce.series`: a flight's recording (columns) and its metrics;
- :mod:`~quav_harness.reproduce.metrics`: the flight metrics and step-response measures;
- :mod:`~quav_harness.reproduce.flight_summary`: a recording as the C++ flight summary (the tuner's
  objective and the robustness outcome are computed on it);
- :mod:`~quav_harness.reproduce.paper_values`: the paper's stated numbers (nothing else is typed in);
- :mod:`~quav_harness.reproduce.explanations`: why our numbers differ, from the recorded columns;
- :mod:`~quav_harness.reproduce.attribution`: which printed form moves which number;
- :mod:`~quav_harness.reproduce.figures`: Figs. 2-10;
- :mod:`~quav_harness.reproduce.report`: ``report.md``.

Imports :mod:`quav_harness.scenario` and :mod:`quav_harness.common`, nothing above.
"""
