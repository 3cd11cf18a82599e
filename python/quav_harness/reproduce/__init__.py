"""Reproducing the paper's Section IV: fly, measure, explain, plot, report.

- :mod:`~quav_harness.reproduce.paper_values`: the paper's stated numbers (nothing else is typed in);
- :mod:`~quav_harness.reproduce.explanations`: why our numbers differ, from the recorded columns;
- :mod:`~quav_harness.reproduce.attribution`: which printed form moves which number;
- :mod:`~quav_harness.reproduce.figures`: Figs. 2-10;
- :mod:`~quav_harness.reproduce.report`: ``report.md``.

Flies through :mod:`quav_harness.flight`; imports it, :mod:`quav_harness.scenario` and
:mod:`quav_harness.common`, nothing above.
"""
