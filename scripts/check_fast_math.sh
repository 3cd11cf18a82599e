#!/usr/bin/env bash
# The fault path survives -ffast-math: builds tests/fast_math/fast_math_faults.cpp with
# g++ and clang++ at -O2 -ffast-math and runs it (ctest: fast_math_faults, so .ci/run
# runs it through scripts/test.sh). A compiler that is not installed is reported and
# fails the check; set QUAVCTL_FAST_MATH_COMPILERS to choose others.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$repo/build/fast_math}"
mkdir -p "$out"
eigen="$(pkg-config --cflags eigen3 2>/dev/null || echo -I/usr/include/eigen3)"
status=0
for cxx in ${QUAVCTL_FAST_MATH_COMPILERS:-g++ clang++}; do
  if ! command -v "$cxx" >/dev/null; then
    echo "fast-math check: $cxx not found"
    status=1
    continue
  fi
  exe="$out/fast_math_faults_${cxx//+/x}"
  "$cxx" -std=c++17 -O2 -ffast-math -Wall -Wextra -Werror -I"$repo/include" $eigen \
    "$repo/tests/fast_math/fast_math_faults.cpp" -o "$exe"
  echo "== $cxx -O2 -ffast-math =="
  "$exe" || status=1
done
exit $status
