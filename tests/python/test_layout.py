"""The harness layout of docs/architecture.md: imports point down, never up or sideways."""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[2] / "python" / "quav_harness"

#: folder -> layer; a module may import its own folder or a lower layer only.
LAYER = {"common": 0, "scenario": 1, "reproduce": 2, "bounds": 3, "studies": 3, "tune": 4, "design": 5,
         "cli": 6, "__init__": 6, "__main__": 7}


def _folder(path: Path) -> str:
    rel = path.relative_to(PKG)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def _imported_folders(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), str(path))
    rel = path.relative_to(PKG)
    here = ["quav_harness", *rel.parts[:-1]]
    out: set[str] = set()
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[: len(here) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            names = [mod] if mod != "quav_harness" else [f"quav_harness.{a.name}" for a in node.names]
        for n in names:
            parts = n.split(".")
            if parts[0] == "quav_harness" and len(parts) > 1:
                out.add(parts[1])
    return out


def test_every_module_sits_in_a_known_folder() -> None:
    for path in PKG.rglob("*.py"):
        assert _folder(path) in LAYER, f"{path.relative_to(PKG)}: not in a folder of docs/architecture.md"


def test_imports_point_down() -> None:
    bad = []
    for path in sorted(PKG.rglob("*.py")):
        me = _folder(path)
        for dep in _imported_folders(path):
            if dep != me and not LAYER[dep] < LAYER[me]:
                bad.append(f"{path.relative_to(PKG)} imports quav_harness.{dep}")
    assert bad == []


#: tune/ in layers of its own: a module imports only the ones before it (the command line on
#: top, the flights at the bottom), so the study never reaches back into the CLI.
TUNE_ORDER = ("space", "objective", "flights", "trials", "outputs", "study", "command")


def test_tune_modules_import_down_their_folder() -> None:
    bad = []
    for i, name in enumerate(TUNE_ORDER):
        tree = ast.parse((PKG / "tune" / f"{name}.py").read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("quav_harness.tune."):
                dep = (node.module or "").split(".")[2]
                if dep not in TUNE_ORDER[:i]:
                    bad.append(f"tune/{name}.py imports tune.{dep}")
    assert bad == []
    assert sorted(p.stem for p in (PKG / "tune").glob("*.py") if p.stem != "__init__") == sorted(TUNE_ORDER)


def test_no_harness_module_holds_more_than_about_600_lines_but_the_listed_ones() -> None:
    # the lead splits these with issue 22 (scenario/schema.py, studies/robustness.py) or they are
    # still to split (reproduce/report.py); every other module stays one job in <= ~600 lines
    waived = {"scenario/schema.py", "studies/robustness.py", "reproduce/report.py"}
    long = {p.relative_to(PKG).as_posix(): len(p.read_text().splitlines()) for p in PKG.rglob("*.py")}
    assert {k: n for k, n in long.items() if n > 620 and k not in waived} == {}
