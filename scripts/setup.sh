#!/usr/bin/env bash
# Installs what quavctl needs on a Debian machine, then the Python package into .venv.
# Sourced by scripts/test.sh and scripts/reproduce.sh; safe to run again (installs only what is missing).
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

# --- system packages (Debian) ---
debs=(g++ cmake make libeigen3-dev libgtest-dev libbenchmark-dev python3-dev python3-venv clang libclang-rt-dev)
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
"$venv/bin/python" -m pip install -q --upgrade pip >/dev/null 2>&1 || true
echo "setup: building and installing quavctl into .venv"
# rotorpy: the third-party plant of `quav-harness run --plant rotorpy`; dask: --scheduler; so their tests run in CI
"$venv/bin/python" -m pip install -q "$repo[test,rotorpy,dask]"
