#!/usr/bin/env bash
# First command of the README: installs what is missing (Debian packages), builds forceline
# (Release, build/release) and runs the main job on the quick default example.
set -euo pipefail
cd "$(dirname "$0")/.."
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
packages=(cmake g++ make git libhdf5-dev hdf5-tools libeigen3-dev nlohmann-json3-dev doctest-dev
          libbenchmark-dev lammps python3-matplotlib python3-h5py)
missing=()
for p in "${packages[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}"
  $SUDO apt-get update
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
fi
cmake --preset release
cmake --build --preset release
mkdir -p out
cd out
../build/release/apps/forceline advance ../examples/00_advance_bed.json --out bed.dump
echo
echo "done: the settled bed is in out/bed.dump (LAMMPS dump custom; opens in OVITO)"
