#!/usr/bin/env bash
# Bounded stack (issue 11, item 4): compiles tests/stack/stack_entries.cpp with
# -fstack-usage -fcallgraph-info=su (the .su frames plus the call graph) and checks the
# peak of each entry point with scripts/stack_peak.py:
#   CascadeController::set_params and CascadeParams::validate <= 1024 B (float and double),
#   CascadeController::step, step_lean, output() and update() in float <= 512 B;
#   the default constructor (ArsmcCascadeController, float and double) <= 512 B.
# The peaks include the report the entry receives and exclude libm (calls out of the unit;
# scripts/embedded.sh paints the real stack on the MCU). Built with the host g++ (-O2, as
# the tests) and, when installed, arm-none-eabi-g++ for a Cortex-M4F (-O2, hard float),
# the flight target. Run by ctest (stack_bounds), so by scripts/test.sh and .ci/run.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$repo/build/stack}"
mkdir -p "$out"
eigen="$(pkg-config --cflags eigen3 2>/dev/null || echo -I/usr/include/eigen3)"
limits=(--limit quav_stack_set_params_f=1024 --limit quav_stack_set_params_d=1024
        --limit quav_stack_validate_f=1024 --limit quav_stack_validate_d=1024
        --limit quav_stack_step_f=512 --limit quav_stack_output_f=512 --limit quav_stack_update_f=512
        --limit quav_stack_step_lean_f=512 --limit quav_stack_construct_f=512 --limit quav_stack_construct_d=512)
flags=(-std=c++17 -O2 -fno-exceptions -fno-rtti -Wall -Wextra -Werror -fstack-usage -fcallgraph-info=su
       -I"$repo/include" $eigen)
status=0
targets=("host:${CXX:-g++}:")
if command -v arm-none-eabi-g++ >/dev/null 2>&1; then
  targets+=("cortex-m4f:arm-none-eabi-g++:-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -DEIGEN_DONT_VECTORIZE")
else
  echo "stack: arm-none-eabi-g++ not installed; host check only"
fi
for t in "${targets[@]}"; do
  tag="${t%%:*}" rest="${t#*:}"
  cxx="${rest%%:*}" extra="${rest#*:}"
  dir="$out/$tag"
  mkdir -p "$dir"
  rm -f "$dir"/*.ci "$dir"/*.su
  # shellcheck disable=SC2086
  (cd "$dir" && "$cxx" "${flags[@]}" $extra -c "$repo/tests/stack/stack_entries.cpp" -o stack_entries.o)
  python3 "$repo/scripts/stack_peak.py" "$dir"/*.ci --tag "$tag" "${limits[@]}" || status=1
done
exit $status
