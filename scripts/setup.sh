#!/usr/bin/env bash
# Installs what quavctl needs on a Debian machine, then the Python package into .venv with
# the pinned versions of constraints.txt (pip -c, and --build-constraint for the isolated
# build of the extension; scripts/update_pins.sh upgrades them), and prints the key versions.
# Run by scripts/test.sh and scripts/reproduce.sh; safe to run again (installs only what is missing).
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

# --- system packages (Debian) ---
# ccache: the C++ builds compile through it when present (CMAKE_CXX_COMPILER_LAUNCHER)
# doxygen: the C++ API of the reference site (scripts/docs.sh; Doxygen XML read by breathe)
debs=(g++ cmake make libeigen3-dev libgtest-dev libbenchmark-dev python3-dev python3-venv clang libclang-rt-dev ccache doxygen)
missing=()
if command -v dpkg-query >/dev/null 2>&1; then
  for p in "${debs[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
fi
# A toolchain already on PATH (a pyenv Python, a pip-installed cmake) is fine too.
filtered=()
for p in ${missing[@]+"${missing[@]}"}; do
  case "$p" in
    g++) command -v g++ >/dev/null 2>&1 || filtered+=("$p") ;;
    cmake) command -v cmake >/dev/null 2>&1 || filtered+=("$p") ;;
    make) command -v make >/dev/null 2>&1 || filtered+=("$p") ;;
    ccache) command -v ccache >/dev/null 2>&1 || filtered+=("$p") ;;
    doxygen) command -v doxygen >/dev/null 2>&1 || filtered+=("$p") ;;
    python3-dev|python3-venv)
      python3 -c 'import venv, sysconfig, os, sys; sys.exit(0 if os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h")) else 1)' \
        >/dev/null 2>&1 || filtered+=("$p") ;;
    *) filtered+=("$p") ;;
  esac
done
if [ ${#filtered[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${filtered[*]}"
  if [ "$(id -u)" -eq 0 ]; then
    apt-get update -q >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${filtered[@]}" >/dev/null
  elif command -v sudo >/dev/null 2>&1; then
    sudo apt-get update -q >/dev/null
    sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${filtered[@]}" >/dev/null
  else
    echo "setup: not root and no sudo; missing: ${filtered[*]} (the Python package still builds: Eigen comes from cmeel-eigen)" >&2
  fi
fi

# --- Python package into .venv ---
venv="$repo/.venv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
pins="$repo/constraints.txt"
"$venv/bin/python" -m pip install -q -c "$pins" --upgrade pip >/dev/null 2>&1 || true
echo "setup: building and installing quavctl into .venv (pinned: constraints.txt)"
# rotorpy: the third-party plant of `quav-harness run --plant rotorpy`; dask: --scheduler; so their tests run in CI;
# docs: Sphinx, breathe, myst-parser, furo for the reference site (scripts/docs.sh, a CI stage)
# The isolated build environment of the extension gets the pins too: --build-constraint
# (pip >= 25.3, the pinned pip), else PIP_CONSTRAINT (which older pips pass to it).
pin_args=(-c "$pins")
if "$venv/bin/python" -m pip install --help 2>/dev/null | grep -q -- --build-constraint; then
  pin_args+=(--build-constraint "$pins")
else
  export PIP_CONSTRAINT="$pins"
fi
"$venv/bin/python" -m pip install -q "${pin_args[@]}" "$repo[test,rotorpy,dask,docs]"
"$venv/bin/python" - "$pins" <<'EOF'
import sys
from importlib.metadata import PackageNotFoundError, version
pins = {}
for line in open(sys.argv[1]):
    line = line.split("#")[0].strip()
    if "==" in line:
        name, v = line.split("==")
        pins[name.strip().lower().replace("_", "-")] = v.strip()
def installed(name: str) -> str:
    try:
        return version(name)
    except PackageNotFoundError:
        return "not installed"
row = [f"{n} {installed(n)}" for n in ("pip", "mypy", "numpy", "optuna", "pytest", "pytest-xdist", "scipy", "dask")]
row.append(f"pybind11 {pins.get('pybind11', '?')} / scikit-build-core {pins.get('scikit-build-core', '?')} (build, pinned)")
print("setup: versions in force: " + ", ".join(row))
EOF
