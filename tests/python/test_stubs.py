"""The committed python/quavctl/_core.pyi is what scripts/gen_stubs.py makes from the built extension."""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
STUB = REPO / "python" / "quavctl" / "_core.pyi"


def _load_gen_stubs():
    spec = importlib.util.spec_from_file_location("gen_stubs", REPO / "scripts" / "gen_stubs.py")
    mod = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(mod)
    return mod


def test_stub_is_committed_and_parses():
    text = STUB.read_text(encoding="utf-8")
    tree = ast.parse(text)
    classes = {n.name for n in tree.body if isinstance(n, ast.ClassDef)}
    functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert {"CascadeController", "SimConfig", "SimResult", "ParamError", "flag"} <= classes
    assert {"simulate", "desired_attitude", "column_names"} <= functions


def test_stub_is_up_to_date():
    if importlib.util.find_spec("pybind11_stubgen") is None:
        pytest.skip("pybind11-stubgen is not importable (pip install 'quavctl[test]' brings it)")
    gen = _load_gen_stubs()
    generated = gen.generate()
    committed = STUB.read_text(encoding="utf-8")
    if generated != committed:
        pytest.fail(
            "python/quavctl/_core.pyi is stale; regenerate it with `python scripts/gen_stubs.py`:\n"
            + gen.diff(committed, generated),
            pytrace=False,
        )


def test_stub_is_shipped_with_the_package():
    import quavctl

    pkg = Path(quavctl.__file__).resolve().parent
    assert (pkg / "py.typed").is_file()
    assert (pkg / "_core.pyi").is_file()
