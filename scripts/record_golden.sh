#!/usr/bin/env bash
# Re-records tests/data/golden_*.bin (tests/cpp/golden_replay.hpp) from the headers of a
# given commit, so the golden data describe that commit's (unoptimised) step, not the
# working tree's:
#   bash scripts/record_golden.sh <commit> [out_dir = tests/data] [patch ...]
# The commit's include/ is exported with `git archive` into a scratch directory and
# tests/cpp/record_golden.cpp (of the working tree) is compiled against it with the test
# options (-O2, no -ffast-math, no -march). Where that commit's AsmcOutput calls the
# virtual input `virtual_input` (its name between two renames; `ubar` before and after), the
# recorder's copy of golden_replay.hpp is adapted to that name. Each patch (tests/data/golden_patches/) is
# applied to the exported headers with `patch -p1` before the build: an intended change of
# results (a fix), written against that commit's unoptimised headers.
# Run by hand only when a change of results is intended and understood; say so in the commit.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
commit="${1:?usage: record_golden.sh <commit> [out_dir] [patch ...]}"
out="${2:-$repo/tests/data}"
shift $(( $# >= 2 ? 2 : $# ))
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
git -C "$repo" archive "$commit" include | tar -x -C "$scratch"
for p in "$@"; do
  echo "applying $p"
  patch -s -p1 -d "$scratch" < "$p"
done
cp "$repo/tests/cpp/record_golden.cpp" "$scratch/"
if grep -q "Vec3 virtual_input" "$scratch/include/quavctl/position_asmc.hpp"; then
  sed 's/o\.position\.ubar/o.position.virtual_input/' "$repo/tests/cpp/golden_replay.hpp" >"$scratch/golden_replay.hpp"
else
  cp "$repo/tests/cpp/golden_replay.hpp" "$scratch/"
fi
eigen="$(pkg-config --cflags eigen3 2>/dev/null || echo -I/usr/include/eigen3)"
"${CXX:-g++}" -std=c++17 -O2 -Wall -Wextra -Wpedantic -Werror -I"$scratch/include" $eigen \
  "$scratch/record_golden.cpp" -o "$scratch/record_golden"
mkdir -p "$out"
echo "recording from $(git -C "$repo" rev-parse --short "$commit")'s headers${*:+ with $*} into $out"
"$scratch/record_golden" "$out"
