#!/usr/bin/env bash
# First command of the README: installs what is missing (Debian packages), builds forceline
# (Release, build/release) and runs the main job on the quick default example: `forceline
# pipeline` on 8 realisations of a 2-D funnel pile of radius R = 30 d_p (1/3 of the paper's
# R = 90), from pouring to force lines, random walks, drift fit, closure and figures.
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
out=out/2d_funnel_pile
"$fl" pipeline examples/01_2d_funnel_pile_quick.json --out "$out" --realisations 8
echo
echo "done: summary in $out/summary.md, figures in $out/figures/, states in $out/realisation_*/"
