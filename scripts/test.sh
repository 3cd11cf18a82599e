#!/usr/bin/env bash
# Runs every test of quavctl: the C++ tests (ctest), the firmware on emulated Cortex-M
# (scripts/embedded.sh) and the Python tests (pytest), installing what is missing first
# (scripts/setup.sh, scripts/embedded.sh).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
bash scripts/setup.sh

jobs="$(nproc 2>/dev/null || echo 2)"
echo "== C++ tests =="
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$jobs"
ctest --test-dir build --output-on-failure -j"$jobs"

bash scripts/sanitize.sh

echo "== Embedded: Cortex-M7 and Cortex-M4F under QEMU =="
bash scripts/embedded.sh

echo "== Python types: mypy --strict on python/ ([tool.mypy] in pyproject.toml) =="
.venv/bin/python -m mypy

echo "== Python tests =="
.venv/bin/python -m pytest tests/python -q
