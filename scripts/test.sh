#!/usr/bin/env bash
# Runs every test of quavctl: the C++ tests (ctest), the C++ component tests under
# ASan/UBSan and the fuzzer (scripts/sanitize.sh), the firmware on emulated Cortex-M
# (scripts/embedded.sh), mypy, the reference site (scripts/docs.sh) and the Python tests (pytest, 2 workers), installing what is
# missing first (scripts/setup.sh, scripts/embedded.sh). Prints the wall time of each
# stage and the total at the end, also when a stage fails.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"

# --- stage timing: `stage NAME` starts one (ending the previous); the table is printed on exit ---
# wall: the stage's wall clock; CPU: user + system time of its processes (from `times`), which
# the load of other work on the machine does not inflate as much: CPU / cores is about what
# a stage that keeps every core busy takes on a quiet machine.
stage_names=() stage_secs=() stage_cpu=() current="" t_stage=0 c_stage=0 t_total=$(date +%s)
times_file="$(mktemp)"
cpu_now() {  # sets cpu: user + system seconds of this shell's finished children (`times`, run
             # in this shell: in a $(...) subshell it would count the subshell's children only)
  times > "$times_file"
  cpu=$(awk 'NR == 2 { t = 0; for (i = 1; i <= 2; i++) { split($i, a, /[ms]/); t += a[1] * 60 + a[2] } printf "%d", t }' "$times_file")
}
end_stage() {
  if [ -n "$current" ]; then
    stage_names+=("$current${1:+ ($1)}")
    stage_secs+=($(( $(date +%s) - t_stage )))
    cpu_now
    stage_cpu+=($(( cpu - c_stage )))
    current=""
  fi
}
stage() {
  end_stage
  cpu_now
  current="$1" t_stage=$(date +%s) c_stage=$cpu
  echo "== $1 =="
}
fmt() { printf '%d min %02d s' $(( $1 / 60 )) $(( $1 % 60 )); }
report() {
  local rc=$?
  [ $rc -ne 0 ] && end_stage "FAILED, exit $rc"
  end_stage
  echo
  echo "== CI stage times ($(nproc 2>/dev/null || echo '?') cores, load average at the end $(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null)) =="
  printf '| %-24s | %12s | %12s |\n' stage "wall time" "CPU time"
  printf '| %-24s | %12s | %12s |\n' "------------------------" "-----------:" "-----------:"
  local i total_cpu=0
  for i in "${!stage_names[@]}"; do
    printf '| %-24s | %12s | %12s |\n' "${stage_names[$i]}" "$(fmt "${stage_secs[$i]}")" "$(fmt "${stage_cpu[$i]}")"
    total_cpu=$(( total_cpu + stage_cpu[i] ))
  done
  printf '| %-24s | %12s | %12s |\n' "total" "$(fmt $(( $(date +%s) - t_total )))" "$(fmt "$total_cpu")"
  rm -f "$times_file"
  exit $rc
}
trap report EXIT

jobs="$(nproc 2>/dev/null || echo 2)"

stage setup
bash scripts/setup.sh

stage "C++ build"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$jobs"

stage ctest
ctest --test-dir build --output-on-failure -j"$jobs"

stage "sanitizers build"
bash scripts/sanitize.sh build
stage "sanitizers run"
bash scripts/sanitize.sh run
stage fuzz
bash scripts/sanitize.sh fuzz

stage embedded
echo "== Embedded: Cortex-M7 and Cortex-M4F under QEMU =="
bash scripts/embedded.sh

stage mypy
echo "== Python types: mypy --strict on python/ ([tool.mypy] in pyproject.toml) =="
.venv/bin/python -m mypy

stage docs
echo "== Docs: the reference site (Sphinx + autodoc + Doxygen/breathe, warnings as errors, repository links) =="
bash scripts/docs.sh

stage pytest
# -n auto: one worker per core (pytest-xdist); --dist loadfile: the tests of a file stay on
# one worker, so a module- or session-scoped fixture (a flight shared by a file's tests) is
# flown once, not once per worker; --durations shows where the time goes
.venv/bin/python -m pytest tests/python -q -n auto --dist loadfile --durations=15
end_stage
