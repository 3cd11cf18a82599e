#!/usr/bin/env bash
# The C++ component tests under AddressSanitizer + UndefinedBehaviorSanitizer, then the
# libFuzzer target of the cascade for FUZZ_SECONDS (default 30) when clang is present.
#   bash scripts/sanitize.sh [all | build | run | fuzz]     (default all; scripts/test.sh
#   calls build, run and fuzz one by one to time them)
# Which tests run sanitized (ctest -L components|no_alloc in build-asan; built with clang++
# when installed, -O1 with line tables: it compiles the Eigen-heavy unity batches under
# ASan/UBSan in well under half g++'s time, and a second compiler checks the tests too):
#   - quavctl_tests_components: every test of the controller components (math, validation,
#     plant, TD, ASMC, desired attitude, ARSMC/SMC/BSMC, cascade, frames, mixer, rigid
#     body, actuator limits, bounded adaptation, autopilot interface, axis run, control
#     and split rate, PID baseline), their short closed loops included;
#   - test_no_alloc: the controllers' hot loop with the counting operator new/delete.
# Not sanitized (they run once, unsanitized, in scripts/test.sh's ctest): quavctl_tests_sim
# (the simulator's long flights, the batch pool's repeated flights and the golden
# replays, which step the same component code as above for minutes), test_flight_build
# (the golden replay without the printed forms), and the tests that are not C++
# executables of ours (compile checks, the installed example, fast-math and stack scripts).
# The fuzzer (fuzz/fuzz_cascade.cpp, clang, -fsanitize=fuzzer,address,undefined) drives
# CascadeParams validation and the cascade's step with arbitrary inputs.
# Called by scripts/test.sh; expects scripts/setup.sh to have run.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
jobs="$(nproc 2>/dev/null || echo 2)"
what="${1:-all}"
san="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
sanitized_targets=(quavctl_tests_components test_no_alloc)  # the target quavctl_sanitized_tests
sanitized_labels='^(components|no_alloc)$'

build() {
  local cxx=()
  if command -v clang++ >/dev/null 2>&1; then
    cxx=(-DCMAKE_CXX_COMPILER=clang++ -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG")
  fi
  # a build-asan configured with another compiler is configured afresh
  if [ -f build-asan/CMakeCache.txt ] && ! grep -q "^CMAKE_CXX_COMPILER:[A-Z]*=.*${cxx:+clang}" build-asan/CMakeCache.txt; then
    rm -rf build-asan
  fi
  echo "== C++ component tests under ASan + UBSan: build (${sanitized_targets[*]}, ${cxx:+clang++ }-O1) =="
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQUAVCTL_BUILD_BENCHMARKS=OFF \
    ${cxx[@]+"${cxx[@]}"} -DQUAVCTL_TEST_OPT=-O1 -DCMAKE_CXX_FLAGS="$san" -DCMAKE_EXE_LINKER_FLAGS="$san" >/dev/null
  cmake --build build-asan -j"$jobs" --target quavctl_sanitized_tests
}

run() {
  echo "== C++ component tests under ASan + UBSan: run (ctest -L '$sanitized_labels') =="
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan --output-on-failure -j"$jobs" -L "$sanitized_labels"
}

fuzz() {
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
}

case "$what" in
  all) build; run; fuzz ;;
  build|run|fuzz) "$what" ;;
  *) echo "usage: sanitize.sh [all|build|run|fuzz]" >&2; exit 2 ;;
esac
