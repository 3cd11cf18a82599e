#!/usr/bin/env bash
# Upgrades the pinned Python versions (constraints.txt) deliberately:
#   1. pip in a fresh venv, WITHOUT constraints, resolves the newest releases that
#      pyproject.toml allows for the package with the extras CI installs
#      (.[test,rotorpy,dask]) and for [build-system].requires (pip install --dry-run --report);
#   2. constraints.txt is rewritten from them (quavctl itself excluded) and the newest pip;
#   3. the whole CI (.ci/run) runs in a fresh clone of HEAD with the new constraints.txt;
#   4. only if it passes, constraints.txt is committed (with the changed pins in the message).
# A failing run leaves the new file in the work tree (uncommitted) to look at.
#   bash scripts/update_pins.sh [--no-commit] [--no-test]
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
commit=1 test=1
for a in "$@"; do
  case "$a" in
    --no-commit) commit=0 ;;
    --no-test) test=0 ;;
    *) echo "usage: update_pins.sh [--no-commit] [--no-test]" >&2; exit 2 ;;
  esac
done
py="${PYTHON:-python3}"
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
# No constraints of ours while resolving (the machine's own pip configuration still applies).
unset PIP_CONSTRAINT PIP_BUILD_CONSTRAINT

echo "== update_pins: resolving the newest allowed versions (no constraints) =="
# pip's resolver in a fresh venv, --dry-run --report: the versions a fresh unconstrained
# install would take, without building the extension (only its metadata is prepared).
"$py" -m venv "$scratch/venv"
vpy="$scratch/venv/bin/python"
"$vpy" -m pip install -q --upgrade pip
pip_version="$("$vpy" -m pip --version | awk '{print $2}')"
resolve() {  # out.txt requirement...: name==version of everything a fresh install takes
  local out="$1"; shift
  "$vpy" -m pip install -q --dry-run --ignore-installed --report "$scratch/report.json" "$@"
  "$vpy" - "$scratch/report.json" > "$out" <<'EOF'
import json, sys
rows = {(i["metadata"]["name"], i["metadata"]["version"]) for i in json.load(open(sys.argv[1]))["install"]}
for name, version in sorted(rows, key=lambda r: r[0].lower()):
    if name.lower() != "quavctl":
        print(f"{name}=={version}")
EOF
}
resolve "$scratch/run.txt" "$repo[test,rotorpy,dask,docs]"
mapfile -t build_reqs < <("$vpy" - "$repo/pyproject.toml" <<'EOF'
import sys, tomllib
with open(sys.argv[1], "rb") as f:
    print("\n".join(tomllib.load(f)["build-system"]["requires"]))
EOF
)
resolve "$scratch/build.txt" "${build_reqs[@]}"

{
  cat <<'EOF'
# The exact versions CI installs (scripts/setup.sh passes this file to pip as -c and
# --build-constraint, so the isolated build of the extension uses the pinned
# scikit-build-core / pybind11 / cmeel-eigen too). Written by scripts/update_pins.sh from a
# fresh, unconstrained resolution whose tests passed; do not edit by hand. pyproject.toml keeps
# the package's own compatible ranges; tests/python/test_pins.py checks the versions in force.
EOF
  echo "# Resolved with Python $("$py" -c 'import platform; print(platform.python_version(), platform.system(), platform.machine())')."
  echo "# --- pip itself (setup.sh upgrades the venv's pip to this) ---"
  echo "pip==$pip_version"
  echo "# --- build requirements ([build-system].requires and theirs) ---"
  # a build requirement that is also a runtime/test dependency is pinned once, below
  # (pip refuses two pins of one name only when they differ; one line per name keeps it simple)
  awk -F'==' '{print $1}' "$scratch/run.txt" | tr 'A-Z_.' 'a-z--' > "$scratch/run.names"
  while IFS= read -r line; do
    n="$(tr 'A-Z_.' 'a-z--' <<<"${line%%==*}")"
    grep -qxF "$n" "$scratch/run.names" || echo "$line"
  done < "$scratch/build.txt"
  echo "# --- runtime, test, docs and tool dependencies (.[test,rotorpy,dask,docs]) ---"
  cat "$scratch/run.txt"
} > "$scratch/constraints.txt"

if cmp -s "$scratch/constraints.txt" constraints.txt; then
  echo "update_pins: constraints.txt is already current"
  exit 0
fi
changes="$(diff <(grep -v '^#' constraints.txt 2>/dev/null || true) <(grep -v '^#' "$scratch/constraints.txt") \
  | sed -n 's/^> /  /p' || true)"
cp "$scratch/constraints.txt" constraints.txt
echo "update_pins: new or changed pins:"
echo "$changes"

if [ "$test" = 1 ]; then
  echo "== update_pins: .ci/run in a fresh clone of HEAD with the new pins =="
  git clone -q "$repo" "$scratch/clone"
  cp constraints.txt "$scratch/clone/constraints.txt"
  if ! (cd "$scratch/clone" && bash .ci/run) > "$scratch/ci.log" 2>&1; then
    tail -n 60 "$scratch/ci.log"
    cp "$scratch/ci.log" "$repo/update_pins-ci.log"
    echo "update_pins: CI FAILED with the new pins (log: update_pins-ci.log); constraints.txt left uncommitted" >&2
    exit 1
  fi
  tail -n 20 "$scratch/ci.log"
fi
if [ "$commit" = 1 ]; then
  git add constraints.txt
  git commit -q -m "pins: upgrade constraints.txt (scripts/update_pins.sh; .ci/run passed with them)" \
    -m "Changed pins:" -m "$changes"
  echo "update_pins: committed $(git rev-parse --short HEAD)"
fi
