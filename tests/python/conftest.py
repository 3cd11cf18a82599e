"""Session checks for the Python tests.

The compiled extension is required: without ``quavctl._core`` most tests would have
nothing to fly, so the run fails at once (exit status 1) instead of skipping them.
Build it with ``bash scripts/setup.sh`` (or the editable install of RULES/README).

Markers (``pytest -m "not slow"`` for development, < 60 s on 2 cores; ``.ci/run`` runs all):

- ``slow`` (declared in pyproject.toml): a test (or its fixture) flies full 30 s cases, a study or long
  closed loops.
"""

from __future__ import annotations

import pytest


def pytest_sessionstart(session: pytest.Session) -> None:
    try:
        import quavctl._core  # noqa: F401
    except ImportError as exc:
        pytest.exit(f"the compiled extension quavctl._core cannot be imported ({exc}); build it with "
                    "`bash scripts/setup.sh` (the Python tests do not run without it)", returncode=1)
