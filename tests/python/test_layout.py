"""The harness layout of docs/architecture.md: imports point down, never up or sideways."""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[2] / "python" / "quav_harness"

#: folder -> layer; a module may import its own folder or a lower layer only.
LAYER = {"common": 0, "scenario": 1, "flight": 2, "reproduce": 3, "bounds": 3, "studies": 3, "tune": 4, "design": 5,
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


#: Folders split into rooms with one job each (issue 26): a module listed here imports only the
#: listed modules before it (the other modules of its folder are not ordered by this rule).
ROOMS: dict[str, tuple[str, ...]] = {
    # the schema at the bottom, a scenario's way up from there: checked, read from files, overlaid,
    # the C++ messages in its key paths, flown (SimConfig), the vehicle files, the vehicle's
    # realistic limits and the writer on top
    "scenario": ("schema", "validate", "files", "overlay", "relabel", "disturbances", "vehicle", "sim_config",
                 "vehicle_file", "vehicle_limits", "writer"),
    # report.md: the verdicts and the inputs, then one module per section, the assembly on top
    "reproduce": ("report_format", "report_inputs", "report_setup", "report_tables", "report_why",
                  "report_divergence", "report"),
    # the robustness study: settings, draws, a draw as a scenario, a flight's outcome, the flights
    # (orchestration), the tables, the figure, the files, the command line on top
    "studies/robustness": ("settings", "draws", "scenarios", "outcome", "flights", "summary", "figure", "outputs",
                           "command"),
}


def _imported_modules(path: Path) -> set[str]:
    """The dotted names of the quav_harness modules ``path`` imports (relative imports resolved)."""
    tree = ast.parse(path.read_text(), str(path))
    here = ["quav_harness", *path.relative_to(PKG).parts[:-1]]
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = ".".join(here[: len(here) - node.level + 1] + ([node.module] if node.module else [])) \
                if node.level else (node.module or "")
            out.add(base)
            out |= {f"{base}.{a.name}" for a in node.names}  # `from . import x` names module x
    return out


def test_the_rooms_import_down_their_folder() -> None:
    bad = []
    for folder, order in ROOMS.items():
        pkg = "quav_harness." + folder.replace("/", ".")
        for i, name in enumerate(order):
            path = PKG / folder / f"{name}.py"
            assert path.is_file(), f"{folder}/{name}.py is listed in ROOMS but missing"
            for dep in _imported_modules(path):
                head, _, stem = dep.rpartition(".")
                if head == pkg and stem in order and stem not in order[:i]:
                    bad.append(f"{folder}/{name}.py imports {folder}/{stem}")
    assert bad == []
    rob = sorted(p.stem for p in (PKG / "studies" / "robustness").glob("*.py") if p.stem != "__init__")
    assert rob == sorted(ROOMS["studies/robustness"])


def test_no_harness_module_holds_more_than_about_600_lines() -> None:
    # issue 26 split the last three (scenario/schema.py, studies/robustness.py, reproduce/report.py):
    # every module stays one job in <= ~600 lines
    long = {p.relative_to(PKG).as_posix(): len(p.read_text().splitlines()) for p in PKG.rglob("*.py")}
    assert {k: n for k, n in long.items() if n > 620} == {}


def _string_constants(path: Path) -> list[tuple[int, str]]:
    """Every string literal of ``path`` (the literal parts of f-strings included), with its line."""
    tree = ast.parse(path.read_text(), str(path))
    return [(n.lineno, n.value) for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)]


def test_every_markdown_table_is_the_reporting_modules() -> None:
    # issue 26: one reporting layer; a table's alignment row is written by common/markdown.py only
    # (a study passes its header and rows to common.markdown.table)
    home = PKG / "common" / "markdown.py"
    bad = [f"{p.relative_to(PKG)}:{line}" for p in sorted(PKG.rglob("*.py")) if p != home
           for line, text in _string_constants(p) if "|---" in text or "---|" in text or ":---" in text]
    assert bad == []
