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


def _struct_inits() -> dict[str, ast.FunctionDef]:
    tree = ast.parse(STUB.read_text(encoding="utf-8"))
    out = {}
    for cls in (n for n in tree.body if isinstance(n, ast.ClassDef)):
        for node in cls.body:
            if isinstance(node, ast.FunctionDef) and node.name == "__init__" and node.args.kwonlyargs:
                out[cls.name] = node
    return out


def test_struct_constructors_are_keyword_only_with_the_runtime_fields():
    import quavctl

    inits = _struct_inits()
    with_fields = {n for n in dir(quavctl._core) if isinstance(getattr(quavctl._core, n), type)
                   and hasattr(getattr(quavctl._core, n), "_fields")
                   and "**kwargs" in (getattr(quavctl._core, n).__init__.__doc__ or "")}
    assert with_fields and set(inits) == with_fields
    for name, init in inits.items():
        cls = getattr(quavctl._core, name)
        assert [a.arg for a in init.args.kwonlyargs] == list(cls._fields), name
        assert not init.args.kwarg and [a.arg for a in init.args.args] == ["self"]
        # the runtime takes every one of them by keyword (its own defaults back in)
        default = cls()
        assert cls(**{f: getattr(default, f) for f in cls._fields}) == default


@pytest.mark.slow  # two mypy --strict runs over the stub (~15 s); CI also runs mypy on python/
def test_keyword_constructors_type_check(tmp_path, monkeypatch):
    api = pytest.importorskip("mypy.api")
    monkeypatch.setenv("MYPYPATH", str(REPO / "python"))  # the stub beside the sources
    good = tmp_path / "good.py"
    good.write_text("import quavctl\n"
                    "v = quavctl.VehicleParams(mass=2.0, inertia=[8e-3, 8e-3, 1.6e-2])\n"
                    "t = quavctl.TdParams(eps=0.02)\n"
                    "law: quavctl.AttitudeLaw = quavctl.AttitudeLaw.arsmc\n")
    bad = tmp_path / "bad.py"
    bad.write_text("import quavctl\nv = quavctl.VehicleParams(mas=2.0)\nw = quavctl.VehicleParams(2.0)\n")
    args = ["--strict", "--cache-dir", str(tmp_path / "cache"), "--config-file", ""]
    out, err, rc = api.run([*args, str(good)])
    assert rc == 0, out + err
    out, err, rc = api.run([*args, str(bad)])
    assert rc == 1
    assert 'Unexpected keyword argument "mas" for "VehicleParams"' in out
    assert "Too many positional arguments" in out
