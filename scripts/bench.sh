#!/usr/bin/env bash
# Builds Release and runs the full forceline-vs-LAMMPS harness (issue 7). Writes the JSON
# that docs/PERFORMANCE.md's table is taken from (default bench/results.json) and prints
# the table. Settled states are cached in BUILD/bench-cache (made on the first run: a few
# minutes). Pass extra dem_bench options after the script's, e.g. `--repeat 5`.
#   scripts/bench.sh [--native] [dem_bench options...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${FORCELINE_BENCH_BUILD:-$root/build/bench-release}"
native=OFF
if [[ "${1:-}" == "--native" ]]; then native=ON; build="${build}-native"; shift; fi
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DFORCELINE_NATIVE="$native" >/dev/null
cmake --build "$build" --target dem_bench kernels_bench -j "$(nproc)"
out="${FORCELINE_BENCH_OUT:-$root/bench/results.json}"
echo "load: $(uptime)"
cd "$build"
./bench/dem_bench --cache "$build/bench-cache" --out "$out" "$@"
./bench/kernels_bench --state "$build/bench-cache/bed_L16x24_s1.dump"
