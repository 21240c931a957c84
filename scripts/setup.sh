#!/usr/bin/env bash
# First command of the README: installs what is missing (Debian packages), builds forceline
# (Release, build/release) and runs the main job on the quick default example: an ensemble
# of 4 small 2-D silos with bumpy walls, its analysis, and the figures.
set -euo pipefail
cd "$(dirname "$0")/.."
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
packages=(cmake g++ make git libhdf5-dev hdf5-tools libeigen3-dev nlohmann-json3-dev doctest-dev
          libbenchmark-dev lammps openmpi-bin python3 python3-matplotlib python3-h5py)
missing=()
for p in "${packages[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}"
  $SUDO apt-get update
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
fi
cmake --preset release
cmake --build --preset release
fl=build/release/apps/forceline
out=out/tiny_2d_silo
$fl run examples/00_tiny_2d_silo.json --out "$out" --realisations 4 --threads 2
$fl analyse "$out"
# Debian's python3 has h5py and matplotlib (a pyenv python3 earlier on PATH may not)
py=/usr/bin/python3
[ -x "$py" ] || py=python3
"$py" scripts/plot_analysis.py "$out/analysis.h5" "$out/figures"
echo
echo "done: states in $out/realisation_*/state.h5, analysis in $out/analysis.h5, figures in $out/figures/"
