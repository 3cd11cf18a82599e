"""The pinned versions are the versions in force (issue 20).

constraints.txt (written by scripts/update_pins.sh, passed to pip by scripts/setup.sh) pins
every Python package CI installs. Here, in the environment the tests run in:

- every installed distribution (but quavctl itself and the venv's own setuptools/wheel) is
  pinned, at exactly the pinned version (importlib.metadata);
- the key tools are installed and pinned;
- each [build-system] requirement of pyproject.toml is pinned, to a version it allows
  (setup.sh builds the extension with --build-constraint constraints.txt).
"""

from __future__ import annotations

import re
import sys
from importlib import metadata
from pathlib import Path

import pytest

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parents[2]
KEY_TOOLS = ("mypy", "numpy", "optuna", "pytest", "pytest-xdist", "hypothesis", "scipy", "pybind11-stubgen",
             "sphinx", "breathe", "myst-parser", "furo")
# installed by `python -m venv` itself (ensurepip), not by pip from the constraints
VENV_OWN = {"setuptools", "wheel"}


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _pins() -> dict[str, str]:
    pins: dict[str, str] = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        name, sep, version = line.partition("==")
        assert sep, f"constraints.txt: {line!r} is not an exact pin (name==version)"
        assert _norm(name) not in pins, f"constraints.txt pins {name} twice"
        pins[_norm(name)] = version.strip()
    return pins


def _installed() -> dict[str, str]:
    return {_norm(d.metadata["Name"]): d.version for d in metadata.distributions()}


def test_every_installed_distribution_is_at_its_pinned_version() -> None:
    pins = _pins()
    installed = _installed()
    unpinned = sorted(n for n in installed if n not in pins and n != "quavctl" and n not in VENV_OWN)
    assert not unpinned, f"installed but not pinned in constraints.txt (run scripts/update_pins.sh): {unpinned}"
    wrong = {n: (v, pins[n]) for n, v in installed.items() if n in pins and v != pins[n]}
    assert not wrong, f"installed version != pin (installed, pinned): {wrong}"


@pytest.mark.parametrize("tool", KEY_TOOLS)
def test_key_tool_is_pinned_and_in_force(tool: str) -> None:
    pins = _pins()
    assert tool in pins, f"{tool} is not pinned"
    assert metadata.version(tool) == pins[tool]


def test_build_requirements_are_pinned_to_versions_pyproject_allows() -> None:
    pins = _pins()
    requires = tomllib.loads((ROOT / "pyproject.toml").read_text())["build-system"]["requires"]
    for spec in requires:
        req = Requirement(spec)
        name = _norm(req.name)
        assert name in pins, f"build requirement {req.name} is not pinned"
        assert req.specifier.contains(pins[name], prereleases=True), \
            f"pin {req.name}=={pins[name]} is outside pyproject's {spec!r}"


def test_runtime_requirements_keep_ranges() -> None:
    """The package's own dependencies stay compatible ranges, never exact pins."""
    deps = [Requirement(d) for d in metadata.requires("quavctl") or []]
    exact = [str(d) for d in deps if any(s.operator in ("==", "===") for s in d.specifier)]
    assert not exact, f"pyproject.toml pins runtime/extra dependencies exactly: {exact}"
