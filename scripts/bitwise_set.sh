#!/usr/bin/env bash
# The bitwise set: outputs that a change meant to keep every result's bits (docs/
# PERFORMANCE.md, "What was optimised") must reproduce byte for byte. Runs one forceline
# binary into OUTDIR; compare two such folders with `scripts/bitwise_set.sh --compare A B`.
#   scripts/bitwise_set.sh FORCELINE OUTDIR     (~20 s on 2 cores)
#   scripts/bitwise_set.sh --compare A B        (names every file that differs; exit 1 if any)
# What it holds: a 3-D Hooke bed and its Hertz twin (800 grains, 60 000 steps of
# `forceline advance`) at 1 and 2 threads and with the generic loops, and two 2-D
# realisations of the tiny bumpy silo and of the tiny funnel pile (`forceline run`, 2 threads:
# their state files, compared dataset by dataset and attribute by attribute, byte for byte, but for the
# run's wall clock and the writing build's version).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [[ "${1:-}" == "--compare" ]]; then
  a=$2 b=$3 bad=0
  for f in "$a"/*.dump; do
    [[ -e $f ]] || continue  # no dumps: a folder of states only
    cmp -s "$f" "$b/$(basename "$f")" || { echo "DIFFERENT: $(basename "$f")"; bad=1; }
  done
  # every dataset and attribute byte for byte, but the run's own clock (wall_seconds and
  # the phase timers) and the build that wrote it (code_version: two builds are compared)
  py=${FORCELINE_PYTHON:-/usr/bin/python3}; [[ -x $py ]] || py=python3
  "$py" - "$a" "$b" <<'PY' || bad=1
import pathlib, sys
import h5py, numpy as np
a, b = map(pathlib.Path, sys.argv[1:])
clock = {"wall_seconds", "phase_timers", "code_version"}
bad = False
def attrs(o):
    return {k: o.attrs[k] for k in o.attrs if k not in clock}
def equal(u, v):  # the bytes, so that NaN equals the same NaN
    u, v = np.asarray(u), np.asarray(v)
    return u.dtype == v.dtype and u.shape == v.shape and u.tobytes() == v.tobytes()
for fa in sorted(a.rglob("state.h5")):
    fb = b / fa.relative_to(a)
    with h5py.File(fa) as x, h5py.File(fb) as y:
        names, other = ["/"], ["/"]  # visit() leaves out the root group and its attributes
        x.visit(names.append)
        y.visit(other.append)
        same = names == other
        for n in names if same else []:
            ox, oy = x[n], y[n]
            ax, ay = attrs(ox), attrs(oy)
            same = same and ax.keys() == ay.keys() and all(equal(v, ay[k]) for k, v in ax.items())
            if isinstance(ox, h5py.Dataset):
                same = same and isinstance(oy, h5py.Dataset) and equal(ox[()], oy[()])
        if not same:
            print("DIFFERENT:", fa.relative_to(a))
            bad = True
sys.exit(1 if bad else 0)
PY
  n=$(find "$a" -name '*.dump' -o -name state.h5 | wc -l)
  [[ $bad == 0 ]] && echo "identical: $n files"
  exit $bad
fi
fl=$(realpath "$1") out=$2
mkdir -p "$out"
cd "$out"
sed 's/"law": "hooke", "kn": 2e5/"law": "hertz", "kn": 2e5/' "$root/examples/00_advance_bed.json" > hertz.json
grep -q '"hertz"' hertz.json
for law in hooke hertz; do
  cfg="$root/examples/00_advance_bed.json"; [[ $law == hertz ]] && cfg=hertz.json
  for t in 1 2; do
    "$fl" advance "$cfg" --steps 60000 --threads $t --out "${law}_t$t.dump" > /dev/null
  done
  FORCELINE_KERNEL=generic "$fl" advance "$cfg" --steps 60000 --threads 1 \
    --out "${law}_generic.dump" > /dev/null
done
for ex in 00_tiny_2d_silo 00_tiny_2d_funnel_pile_flow; do
  "$fl" run "$root/examples/$ex.json" --out "$ex" --realisations 2 --threads 2 --log > "$ex.log" 2>&1
done
echo "wrote $out"
