#!/usr/bin/env bash
# Copies the committed part of a `forceline pipeline` folder (summary, profiles, fits,
# comparisons and the main figures; not the HDF5 states) into docs/reproduction/NAME/.
# usage: scripts/collect_reproduction.sh PIPELINE_DIR NAME
set -euo pipefail
src=$1
dst="$(dirname "$0")/../docs/reproduction/$2"
mkdir -p "$dst/figures"
cp "$src"/summary.md "$src"/pipeline_summary.json "$src"/drift_fits.json "$src"/free_surface.csv "$dst/"
for f in "$src"/analysis_*.csv; do
  case "$f" in *analysis_total_*) ;; *) cp "$f" "$dst/" ;; esac
done
cp "$src"/closure/compare_dem.csv "$src"/closure/compare_rw.csv "$src"/closure/closure.json "$dst/"
for f in force_lines drift tractions silo_stress diffusivity force_lines_normal_total static_state flow_summary; do
  if [ -f "$src/figures/$f.png" ]; then cp "$src/figures/$f.png" "$dst/figures/"; fi
done
echo "collected $src into $dst"
