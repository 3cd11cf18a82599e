#!/usr/bin/env bash
# Reproduces the paper's three cases (Section IV) into results/ (report: results/report.md),
# installing what is missing first (scripts/setup.sh). Extra arguments go to
# `quav-harness reproduce`, e.g. --variant as-printed or --out DIR.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
bash scripts/setup.sh
.venv/bin/quav-harness reproduce --case all --out results "$@"
