#!/usr/bin/env bash
# Ensemble throughput: wall time of 2 realisations on 2 threads against 1 realisation on
# 1 thread (same experiment, fixed simulated time so every realisation does the same number
# of steps). Prints the ratio 2 * T1 / T2 (2.0 = perfect) and the load average, since on a
# shared machine the other users' load changes the answer.
# usage: scripts/ensemble_throughput.sh [BUILD_DIR] [REPEATS]
set -euo pipefail
build=${1:-build/release}
repeats=${2:-3}
bin=$build/apps/forceline
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# a 2-D box of 400 grains rained in five fills, run for 30 time units (75000 steps): the
# realisation is busy with contacts for most of it
cat > "$work/bench.json" <<'JSON'
{"name": "throughput_box", "geometry": "silo", "dimension": 2, "seed": 11,
 "contact": {"kn": 2e4}, "dt": 4e-4,
 "box": {"lo": [-21, -1, -1], "hi": [21, 1, 40]},
 "walls": [{"type": "plane", "name": "floor", "axis": "z", "position": 0},
           {"type": "plane", "name": "left", "axis": "x", "position": -20.5},
           {"type": "plane", "name": "right", "axis": "x", "position": 20.5}],
 "deposition": {"region": {"shape": "cuboid", "x": [-20, 20], "z": [2, 30]},
                "solid_fraction": 0.3, "diameter": [0.8, 1.2], "count": 400},
 "stop": {"max_time": 30}}
JSON
run() {  # run REALISATIONS THREADS -> "wall user+sys" seconds
  rm -rf "$work/out"
  local TIMEFORMAT='%R %U %S'
  { time "$bin" run "$work/bench.json" --out "$work/out" --realisations "$1" --threads "$2" \
      --checkpoint-wall 0 --log > /dev/null 2>&1 || [ $? -eq 3 ]; } 2> "$work/time"
  read -r wall user sys < "$work/time"
  echo "$wall $(echo "$user + $sys" | bc -l)"
}
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
for r in $(seq "$repeats"); do
  read -r w1 c1 <<< "$(run 1 1)"
  read -r w2 c2 <<< "$(run 2 2)"
  # wall ratio: the throughput gain; CPU ratio: the same for an idle machine (what each
  # realisation costs in CPU time when it shares the process with another)
  printf "repeat %d: 1 on 1 thread %.2f s wall (%.2f s CPU), 2 on 2 threads %.2f s wall (%.2f s CPU): 2*T1/T2 wall %.2f, CPU %.2f (load %s)\n" \
    "$r" "$w1" "$c1" "$w2" "$c2" "$(echo "2 * $w1 / $w2" | bc -l)" "$(echo "2 * $c1 / $c2" | bc -l)" \
    "$(cut -d' ' -f1 /proc/loadavg)"
done
