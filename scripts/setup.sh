#!/usr/bin/env bash
# Installs every Debian 12 package that vbnoise's build, tests and benchmarks need.
# Idempotent: safe to run again. Needs root (or sudo) on Debian 12.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libnanoflann-dev libtbb-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libfmt-dev nlohmann-json3-dev libpng-dev
  clang-format liblzf-dev
  clang libclang-rt-14-dev  # the fuzz harnesses (scripts/fuzz.sh): clang 14 and its libFuzzer
  pybind11-dev python3-dev python3-numpy python3-pytest  # the Python module and its tests
  python3-matplotlib  # scripts/validate.py
  libopenmpi-dev openmpi-bin  # vbnoise-mpi and its test (skipped without them)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed"
  exit 0
fi

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "setup: installing ${missing[*]}"
$SUDO apt-get update -q
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
