#!/usr/bin/env bash
# The C++ tests under AddressSanitizer + UndefinedBehaviorSanitizer, then the
# libFuzzer target of the cascade for FUZZ_SECONDS (default 30) when clang is present.
# Called by scripts/test.sh; expects scripts/setup.sh to have run.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
jobs="$(nproc 2>/dev/null || echo 2)"

echo "== C++ tests under ASan + UBSan =="
san="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQUAVCTL_BUILD_BENCHMARKS=OFF \
  -DCMAKE_CXX_FLAGS="$san" -DCMAKE_EXE_LINKER_FLAGS="$san" >/dev/null
cmake --build build-asan -j"$jobs"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j"$jobs" -E example

if command -v clang++ >/dev/null 2>&1; then
  secs="${FUZZ_SECONDS:-30}"
  echo "== libFuzzer: fuzz_cascade for ${secs} s =="
  cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQUAVCTL_BUILD_FUZZ=ON \
    -DQUAVCTL_BUILD_TESTS=OFF -DQUAVCTL_BUILD_BENCHMARKS=OFF >/dev/null
  cmake --build build-fuzz -j"$jobs" --target fuzz_cascade
  corpus="$(mktemp -d)"
  log="$corpus.log"
  if ! ./build-fuzz/fuzz/fuzz_cascade -max_total_time="$secs" -print_final_stats=1 \
       -artifact_prefix="$corpus/" "$corpus" >"$log" 2>&1; then
    tail -n 40 "$log"
    echo "fuzz_cascade: FAILED (crash input kept in $corpus)" >&2
    exit 1
  fi
  grep -E "DONE|number_of_executed_units" "$log" || true
  rm -rf "$corpus" "$log"
  echo "fuzz_cascade: clean for ${secs} s"
else
  echo "fuzz_cascade: skipped (clang++ not installed)"
fi
