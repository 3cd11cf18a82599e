"""One version: written once in include/quavctl/version.hpp, read by CMake, the wheel and Python."""

from __future__ import annotations

import importlib.metadata
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
HEADER = REPO / "include" / "quavctl" / "version.hpp"

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def header_version() -> str:
    text = HEADER.read_text(encoding="utf-8")
    parts = [re.search(rf"^#define QUAVCTL_VERSION_{p} (\d+)$", text, re.M) for p in ("MAJOR", "MINOR", "PATCH")]
    assert all(parts), text
    return ".".join(m.group(1) for m in parts if m)


def test_python_sees_the_header_version() -> None:
    import quav_harness
    import quavctl

    v = header_version()
    assert importlib.metadata.version("quavctl") == v  # pyproject's regex provider
    assert quavctl.__version__ == v  # the compiled QUAVCTL_VERSION_STRING
    assert quav_harness.__version__ == v  # importlib.metadata


def test_cmake_reads_the_header_version() -> None:
    cmake = shutil.which("cmake")
    if cmake is None:  # pragma: no cover - the C++ build needs it
        pytest.fail("cmake is not on PATH")
    r = subprocess.run([cmake, "-P", str(REPO / "cmake" / "quavctlVersion.cmake")], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0 and r.stderr.strip() == header_version(), r.stderr


def test_no_other_file_writes_a_version() -> None:
    pyproject = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    assert "version" not in pyproject["project"] and "version" in pyproject["project"]["dynamic"]
    meta = pyproject["tool"]["scikit-build"]["metadata"]["version"]
    assert meta["input"] == "include/quavctl/version.hpp"
    cm = (REPO / "CMakeLists.txt").read_text(encoding="utf-8")
    assert re.search(r"project\(quavctl VERSION \$\{QUAVCTL_VERSION\}", cm)
    init = (REPO / "python" / "quav_harness" / "__init__.py").read_text(encoding="utf-8")
    assert not re.search(r"__version__\s*=\s*['\"]\d+\.\d+", init)


def test_license_and_typing_markers_ship() -> None:
    pyproject = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    assert pyproject["project"]["license"] == "MIT" and pyproject["project"]["license-files"] == ["LICENSE"]
    assert (REPO / "LICENSE").read_text(encoding="utf-8").startswith("MIT License")
    for pkg in ("quavctl", "quav_harness"):
        assert (REPO / "python" / pkg / "py.typed").is_file()
        assert f"python/{pkg}" in pyproject["tool"]["scikit-build"]["wheel"]["packages"]
