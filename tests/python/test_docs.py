"""The reference site's inputs (scripts/docs.sh builds it in CI, warnings as errors).

GIVEN the package WHEN the API pages are made from it THEN every module is on the Python API
page, every public name (a module's ``__all__``) has a docstring, and the pages' links to
repository files name files that exist.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
import subprocess
import sys
from pathlib import Path

import pytest

import quav_harness

ROOT = Path(__file__).resolve().parents[2]


def _modules() -> list[str]:
    names = ["quavctl", "quavctl.batch", "quav_harness"]
    names += [m.name for m in pkgutil.walk_packages(quav_harness.__path__, "quav_harness.")]
    return names


def test_every_module_is_on_the_python_api_page() -> None:
    page = (ROOT / "docs" / "api" / "python.md").read_text(encoding="utf-8")
    listed = re.findall(r"^\.\. automodule:: (\S+)$", page, flags=re.M)
    assert sorted(listed) == sorted(_modules())


def test_every_public_name_has_a_docstring() -> None:
    pytest.importorskip("quavctl._core")
    missing = []
    for name in _modules():
        mod = importlib.import_module(name)
        if not (mod.__doc__ or "").strip():
            missing.append(f"{name} (module)")
        for attr in getattr(mod, "__all__", []):
            obj = getattr(mod, attr)
            if inspect.isclass(obj) or inspect.isroutine(obj):
                if not (inspect.getdoc(obj) or "").strip():
                    missing.append(f"{name}.{attr}")
    assert not missing, f"public names without a docstring: {missing}"


def test_the_links_to_repository_files_exist() -> None:
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "check_doc_links.py"), "docs", "README.md",
                        "CHANGELOG.md"], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "0 broken links" in r.stdout


def test_the_link_check_finds_a_broken_link(tmp_path: Path) -> None:
    page = tmp_path / "p.md"
    page.write_text("[ok](p.md) [gone](nowhere.md) [web](https://example.org) `[code](x.md)`\n")
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "check_doc_links.py"), str(page)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and r.stderr.strip() == f"broken link: {page}:1: nowhere.md"
