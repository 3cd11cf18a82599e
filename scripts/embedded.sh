#!/usr/bin/env bash
# quavctl onboard: builds the mission firmware (embedded/) for a Cortex-M7 (QEMU mps2-an500)
# and a Cortex-M4F (mps2-an386), in float and double, runs each under qemu-system-arm with
# -icount shift=0 (deterministic instruction counts), checks every run against the host
# build of the same source, checks the call graph of step() for software double, and
# prints the measured table (docs/embedded.md explains it).
# Fails on: a result that differs from the host's, an MCU fault (exit 3) or a QEMU timeout,
# a software double routine reachable from step() in a float build on the M4F, heap/I-O/C++
# runtime reachable from the library. The speed and stack targets are printed, not enforced.
# Installs what is missing on Debian (apt-get, as root or with sudo). Run by scripts/test.sh.
# Math policy (include/quavctl/fast_pow.hpp): both, one after the other: the exact policy (the
# default build) and the fast one (QUAVCTL_MATH_FAST), each MCU run checked against the host
# run of the same policy; the instruction targets are the fast policy's.
# Environment: QUAV_EMBEDDED_BUILD (build dir, default build-embedded; one subdirectory per
# policy), QUAV_MATH_POLICY (exact or fast: that policy only).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"

if [ -z "${QUAV_MATH_POLICY:-}" ]; then
  status=0
  for policy in exact fast; do
    echo "=== embedded: math policy $policy ==="
    QUAV_MATH_POLICY=$policy bash "${BASH_SOURCE[0]}" "$@" || status=1
  done
  exit "$status"
fi
math_policy="$QUAV_MATH_POLICY"
case "$math_policy" in
  exact) policy_def=() ; fw_policy=OFF ;;
  fast) policy_def=(-DQUAVCTL_MATH_FAST) ; fw_policy=ON ;;
  *) echo "embedded: QUAV_MATH_POLICY must be exact or fast, not '$math_policy'" >&2; exit 1 ;;
esac

# --- Debian packages ---
debs=(gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-dev qemu-system-arm
      g++ cmake make libeigen3-dev python3)
missing=()
for p in "${debs[@]}"; do
  case "$p" in
    g++|cmake|make|python3) command -v "$p" >/dev/null 2>&1 && continue ;;
  esac
  if command -v dpkg-query >/dev/null 2>&1; then
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  fi
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "embedded: installing Debian packages: ${missing[*]}"
  if [ "$(id -u)" -eq 0 ]; then
    apt-get update -q >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${missing[@]}" >/dev/null
  elif command -v sudo >/dev/null 2>&1; then
    sudo apt-get update -q >/dev/null
    sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${missing[@]}" >/dev/null
  else
    echo "embedded: not root and no sudo; install: ${missing[*]}" >&2
    exit 1
  fi
fi

build="${QUAV_EMBEDDED_BUILD:-$repo/build-embedded}/$math_policy"
out="$build/results"
mkdir -p "$out"
rm -f "$out"/*
jobs="$(nproc 2>/dev/null || echo 2)"
launcher=()
command -v ccache >/dev/null 2>&1 && launcher=(ccache)

# --- firmware: one configure, four images ---
echo "== embedded: building the firmware (arm-none-eabi-gcc $(arm-none-eabi-gcc -dumpversion)) =="
cmake -S embedded -B "$build" -DCMAKE_TOOLCHAIN_FILE="$repo/embedded/cmake/arm-none-eabi.cmake" -DQUAV_FW_MATH_FAST=$fw_policy \
  ${launcher[@]+-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache} >/dev/null
cmake --build "$build" -j"$jobs" >/dev/null

# --- host: the same mission source with the host's g++ ---
eigen_inc="$(pkg-config --cflags-only-I eigen3 2>/dev/null || echo -I/usr/include/eigen3)"
# long double: the reference that measures how far double rounding moves the flight
# (embedded/check.py derives the double tolerance from it, as float's from double).
# The three host builds run side by side (one per core), as do the QEMU runs below.
host_pids=()
for scalar in float double "long double"; do
  tag="${scalar// /_}"
  # shellcheck disable=SC2086
  ( ${launcher[@]+"${launcher[@]}"} g++ -std=c++17 -O2 -fno-exceptions -fno-rtti -Wall -Wextra -Werror \
      -I include $eigen_inc "-DQUAV_SCALAR=$scalar" ${policy_def[@]+"${policy_def[@]}"} \
      embedded/src/mission.cpp embedded/src/controller_api.cpp embedded/src/platform_host.cpp \
      -o "$build/host_$tag" \
    && "$build/host_$tag" > "$out/host_$tag.out" ) &
  host_pids+=($!)
  if [ ${#host_pids[@]} -ge "$jobs" ]; then wait "${host_pids[0]}"; host_pids=("${host_pids[@]:1}"); fi
done
for p in ${host_pids[@]+"${host_pids[@]}"}; do wait "$p"; done

# --- runs under QEMU ---
qemu_run() {  # machine elf output [extra semihosting args]
  local machine="$1" elf="$2" dest="$3" extra="${4:-}" rc=0
  timeout 120 qemu-system-arm -M "$machine" -display none -monitor none -serial none \
    -semihosting-config "enable=on,target=native,arg=$(basename "$elf")$extra" \
    -icount shift=0 -kernel "$elf" > "$dest" 2>&1 || rc=$?
  echo "$rc"
}
start=$(date +%s)
runs=(m7_float:mps2-an500 m7_double:mps2-an500 m4f_float:mps2-an386 m4f_double:mps2-an386)
# Each QEMU is one thread and -icount shift=0 makes its result independent of the load, so
# the four runs go $jobs at a time; the lines below are printed in order afterwards.
qemu_job() {  # name machine
  local t0
  t0=$(date +%s.%N)
  qemu_run "$2" "$build/mission_$1.elf" "$out/$1.out" > "$out/$1.rc"
  awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { print b - a }' > "$out/$1.wall"
}
qemu_pids=()
for run in "${runs[@]}"; do
  qemu_job "${run%%:*}" "${run#*:}" &
  qemu_pids+=($!)
  if [ ${#qemu_pids[@]} -ge "$jobs" ]; then wait "${qemu_pids[0]}"; qemu_pids=("${qemu_pids[@]:1}"); fi
done
for p in ${qemu_pids[@]+"${qemu_pids[@]}"}; do wait "$p"; done
for run in "${runs[@]}"; do
  name="${run%%:*}" machine="${run#*:}"
  elf="$build/mission_$name.elf"
  printf 'embedded: %-10s on %s: exit %s, %.1f s\n' "$name" "$machine" "$(cat "$out/$name.rc")" "$(cat "$out/$name.wall")"
  arm-none-eabi-size "$elf" | awk 'NR == 2 {print $1, $2, $3}' > "$out/$name.size"
  # Soft double reachable from step() is an error in float builds; on the M7 libm's
  # large-argument reduction in sinf/cosf converts int64 to double in software (reported).
  policy=""
  [ "$name" = m4f_float ] && policy="=forbid-soft-double"
  python3 embedded/analyze_elf.py "$elf" "$build/mission_$name.map" --root "quav_ctl_step$policy" \
    --root "quav_ctl_step_full$policy" --root quav_ctl_set_params --root quav_plant_rk4 > "$out/$name.static" || true
done
echo "embedded: four QEMU runs in $(( $(date +%s) - start )) s ($jobs at a time)"

# --- a fault must end the run nonzero ---
rc=$(qemu_run mps2-an386 "$build/mission_m4f_float.elf" "$out/fault_test.log" ",arg=fault")
if [ "$rc" != 3 ] || ! grep -q "^FAULT:" "$out/fault_test.log"; then
  echo "embedded: the provoked fault did not end the run with status 3 (got $rc)" >&2
  cat "$out/fault_test.log" >&2
  exit 1
fi
echo "embedded: a provoked bus fault ends the run with status 3: $(grep '^FAULT:' "$out/fault_test.log")"

# --- compare with the host, print the table ---
python3 embedded/check.py "$out" "$math_policy"
