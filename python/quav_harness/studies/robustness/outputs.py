"""The study's files: flights.csv, summary.csv, summary.md, study.json, robustness.png and
``scenarios/sample-NNNN.toml``."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path

from quav_harness.common.csv_rows import write_csv
from quav_harness.common.jsonio import write_json
from quav_harness.scenario.files import builtin_preset_path, load_partial
from quav_harness.scenario.writer import scenario_toml
from .draws import RANGES
from .figure import plot_study
from .outcome import FlightRecord
from .scenarios import sample_scenario
from .settings import VEHICLE_PRESET, StudySettings
from .summary import summarize, summary_markdown


def write_outputs(records: Sequence[FlightRecord], settings: StudySettings, out_dir: Path, wall_s: float,
                  figures: bool = True, command: str = "", interrupted: bool = False) -> dict[str, Path]:
    """flights.csv, summary.csv, summary.md, study.json and (figures) robustness.png in out_dir.

    ``interrupted``: the study was stopped (Ctrl-C) and ``records`` are the flights finished
    by then; summary.md and study.json say so.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    rows = [r.row() for r in records]
    paths["flights"] = out_dir / "flights.csv"
    write_csv(paths["flights"], rows, ["sample"])
    summ = summarize(records, settings.controllers)
    paths["summary_csv"] = out_dir / "summary.csv"
    write_csv(paths["summary_csv"], summ, ["controller"])
    md = summary_markdown(summ, records, settings)
    planned = settings.samples * len(settings.controllers)
    if interrupted:
        md = (f"**Interrupted** (Ctrl-C) after {len(records)} of {planned} flights: the tables below cover "
              "the finished flights only.\n\n" + md)
    p = out_dir / "summary.md"
    p.write_text(md, encoding="utf-8")
    paths["summary_md"] = p
    doc = {
        "command": command, "settings": asdict(settings), "ranges": RANGES,
        "vehicle_preset": f"{VEHICLE_PRESET}.toml", "vehicle": load_partial(builtin_preset_path(VEHICLE_PRESET)),
        "wall_time_s": wall_s, "cpu_count": os.cpu_count(), "summary": summ,
        "interrupted": interrupted, "flights_done": len(records), "flights_planned": planned,
    }
    p = out_dir / "study.json"
    write_json(p, doc)
    paths["json"] = p
    paths["scenarios"] = write_sample_scenarios(records, settings, out_dir / "scenarios", command)
    if figures and records:
        paths["figure"] = plot_study(records, settings, out_dir / "robustness.png")
    return paths


def write_sample_scenarios(records: Sequence[FlightRecord], settings: StudySettings, folder: Path,
                           command: str = "") -> Path:
    """``folder/sample-NNNN.toml`` for every sample in ``records`` (:func:`~quav_harness.studies.robustness.scenarios.sample_scenario`)."""
    folder.mkdir(parents=True, exist_ok=True)
    by_sample: dict[int, list[FlightRecord]] = {}
    for r in records:
        by_sample.setdefault(r.sample.index, []).append(r)
    for recs in by_sample.values():
        sample = recs[0].sample
        outcomes = ", ".join(f"{r.controller} {r.outcome}" for r in recs)
        header = [f"Sample {sample.index} of the robustness study ({command or 'quav-harness robustness'}):",
                  f"{outcomes}. Fly it again:",
                  f"    quav-harness run {folder.name}/sample-{sample.index:04d}.toml"]
        text = scenario_toml(sample_scenario(sample, settings), header)
        (folder / f"sample-{sample.index:04d}.toml").write_text(text, encoding="utf-8")
    return folder
