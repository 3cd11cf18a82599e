"""The robustness figures of docs/robustness.md flown with the fast math policy (issue 25).

The firmware can be built with the fast policy (QUAVCTL_MATH_FAST: table powers,
docs/embedded.md); this flies the studies the docs quote with both policies and prints, per
study and controller, flies (diverges) and the flights that fly smoothly, exact against fast,
and how many of the study's flights changed outcome.

The fast extension is built once into build-py-fast/site (pip --target, with
``-C cmake.define.QUAVCTL_PYTHON_MATH_FAST=ON``; incremental afterwards); the exact one is the
installed ``quavctl``. Each study is ``quav-harness robustness`` with the options below, its
own seed (2024), in a child process per policy.

    .venv/bin/python scripts/fast_policy_studies.py [--studies default,tuned,robust,robust500,robust250] [--jobs 2]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
FAST_SITE = REPO / "build-py-fast" / "site"

#: the studies of docs/robustness.md: name -> quav-harness robustness options
STUDIES: dict[str, list[str]] = {
    "default": [],
    "tuned": ["--preset", "paper-vehicle-tuned", "--motor-tau-max", "0.05"],
    "robust": ["--preset", "paper-vehicle-robust", "--motor-tau-max", "0.05"],
    "robust500": ["--preset", "paper-vehicle-robust", "--motor-tau-max", "0.05", "--rate", "500"],
    "robust250": ["--preset", "paper-vehicle-robust", "--motor-tau-max", "0.05", "--rate", "250"],
}


def build_fast() -> None:
    """The extension in the fast policy, into FAST_SITE (the package's Python files beside it)."""
    cmd = [sys.executable, "-m", "pip", "install", "-q", "--no-build-isolation", "--no-deps", "--upgrade",
           "--target", str(FAST_SITE), "-C", f"build-dir={REPO / 'build-py-fast' / 'build'}",
           "-C", "cmake.define.QUAVCTL_PYTHON_MATH_FAST=ON", str(REPO)]
    print("fast_policy_studies: building the fast extension into build-py-fast/site", file=sys.stderr)
    subprocess.run(cmd, check=True)


def policy_env(policy: str) -> dict[str, str]:
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    if policy == "fast":
        env["PYTHONPATH"] = str(FAST_SITE)
    return env


def check_policy(policy: str) -> None:
    out = subprocess.run([sys.executable, "-c", "import quavctl; print(quavctl.math_policy)"], env=policy_env(policy),
                         check=True, capture_output=True, text=True).stdout.strip()
    if out != policy:
        sys.exit(f"fast_policy_studies: the {policy} interpreter imports a quavctl built in the {out} policy")


def fly(study: str, policy: str, jobs: int, out: Path) -> tuple[dict[str, dict[str, int]], dict[tuple[str, str], str]]:
    """(per controller: flies, diverges, flies_smooth), (sample, controller) -> outcome."""
    cmd = [sys.executable, "-m", "quav_harness.cli", "robustness", *STUDIES[study], "--out", str(out), "--quiet",
           "--no-figures", "--jobs", str(jobs)]
    subprocess.run(cmd, env=policy_env(policy), check=True, stdout=subprocess.DEVNULL)
    doc = json.loads((out / "robustness" / "study.json").read_text())
    summary = {row["controller"]: {k: int(row[k]) for k in ("flies", "diverges", "flies_smooth")}
               for row in doc["summary"]}
    with (out / "robustness" / "flights.csv").open(newline="") as f:
        outcomes = {(r["sample"], r["controller"]): r["outcome"] for r in csv.DictReader(f)}
    return summary, outcomes


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--studies", default=",".join(STUDIES), help="comma-separated subset of " + ", ".join(STUDIES))
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    studies = [s for s in args.studies.split(",") if s]
    unknown = [s for s in studies if s not in STUDIES]
    if unknown:
        ap.error(f"--studies: unknown {', '.join(unknown)}; allowed: {', '.join(STUDIES)}")
    build_fast()
    for policy in ("exact", "fast"):
        check_policy(policy)
    print("| study | controller | exact: flies (diverges) | fast: flies (diverges) | exact / fast: flies smoothly "
          "| flights whose outcome changed |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for study in studies:
            t0 = time.monotonic()
            res = {p: fly(study, p, args.jobs, Path(tmp) / f"{study}-{p}") for p in ("exact", "fast")}
            (ex, ex_out), (fa, fa_out) = res["exact"], res["fast"]
            for ctl in ex:
                changed = sum(1 for key, o in ex_out.items() if key[1] == ctl and fa_out.get(key) != o)
                print(f"| {study} | {ctl} | {ex[ctl]['flies']} ({ex[ctl]['diverges']}) | "
                      f"{fa[ctl]['flies']} ({fa[ctl]['diverges']}) | {ex[ctl]['flies_smooth']} / "
                      f"{fa[ctl]['flies_smooth']} | {changed} of {sum(1 for k in ex_out if k[1] == ctl)} |", flush=True)
            print(f"fast_policy_studies: {study} in {time.monotonic() - t0:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
