#!/usr/bin/env bash
# `forceline pipeline` bitwise: the outputs a change meant to keep every result's bits must
# reproduce byte for byte. Runs one forceline binary into OUTDIR; compare two such folders
# with `scripts/pipeline_bitwise.sh --compare A B`.
#   scripts/pipeline_bitwise.sh FORCELINE OUTDIR   (~1 min on 2 cores)
#   scripts/pipeline_bitwise.sh --compare A B      (names every output that differs; exit 1 if any)
# What it holds: two realisations (2 threads, --no-figures) of the tiny funnel pile and of the
# tiny bumpy silo; the silo first with the default bin, whose fit fails (exit 1: 2 bins with
# walks), then with --bin 1 in the same folder, which runs through. OUTDIR/<example>/ and
# OUTDIR/<example>.log (stdout and stderr) per example, as /work/baseline/pipeline holds them.
# Compared: analysis.h5, analysis_total.h5, closure/closure.h5 and the realisations' HDF5
# files (states, snapshots), dataset by
# dataset and attribute by attribute, but for the run's wall clock and the writing build's
# version; analysis_*.csv, drift_fits.json, free_surface.csv and closure/* byte for byte;
# pipeline_summary.json but for the realisations' wall seconds; summary.md but for the two
# wall-time rows and the build's version; the logs but for times and the folders' names.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
examples=(00_tiny_2d_funnel_pile_flow 00_tiny_2d_silo)
py=${FORCELINE_PYTHON:-/usr/bin/python3}; [[ -x $py ]] || py=python3

if [[ "${1:-}" == "--compare" ]]; then
  a=$(realpath "$2") b=$(realpath "$3")
  "$py" - "$a" "$b" "${examples[@]}" <<'PY'
import json, pathlib, re, sys
import h5py, numpy as np
a, b = map(pathlib.Path, sys.argv[1:3])
examples = sys.argv[3:]
clock = {"wall_seconds", "phase_timers", "code_version"}
bad = []
checked = 0

def equal(u, v):  # the bytes, so that NaN equals the same NaN
    u, v = np.asarray(u), np.asarray(v)
    return u.dtype == v.dtype and u.shape == v.shape and u.tobytes() == v.tobytes()

def same_h5(fa, fb):
    with h5py.File(fa) as x, h5py.File(fb) as y:
        names, other = ["/"], ["/"]  # visit() leaves out the root group and its attributes
        x.visit(names.append)
        y.visit(other.append)
        if names != other:
            return False
        for n in names:
            ox, oy = x[n], y[n]
            ax = {k: ox.attrs[k] for k in ox.attrs if k not in clock}
            ay = {k: oy.attrs[k] for k in oy.attrs if k not in clock}
            if ax.keys() != ay.keys() or not all(equal(v, ay[k]) for k, v in ax.items()):
                return False
            if isinstance(ox, h5py.Dataset):
                if not isinstance(oy, h5py.Dataset) or not equal(ox[()], oy[()]):
                    return False
    return True

def summary_json(p):
    j = json.loads(p.read_text())
    j.pop("realisation_wall_seconds", None)
    return j

def summary_md(p):
    lines = [l for l in p.read_text().splitlines()
             if not l.startswith("| DEM wall time") and not l.startswith("| pipeline wall time")]
    return [re.sub(r"\d+\.\d+\.\d+ \([^)]*\)", "VERSION", l) for l in lines]

def log(p, ex):
    """stdout and stderr without times: progress lines dropped, but the realisations'
    outcomes kept (sorted: the two threads finish in either order)"""
    keep, ended = [], []
    for l in p.read_text().splitlines():
        l = re.sub(r"(?<=\s)/\S*/" + re.escape(ex) + r"(?=[/\s]|$)", "OUT", l)
        m = re.match(r"^\[\d\d:\d\d:\d\d\] (.*)$", l)
        if m:
            if ": static:" in m.group(1) or ": not static" in m.group(1):
                ended.append(re.sub(r", [\d.]+ s wall.*$", "", m.group(1)))
            continue
        keep.append(re.sub(r"done in [\d.]+ s", "done in - s", l))
    return keep + sorted(ended)

def compare(rel, fa, fb, how):
    global checked
    if not fb.exists():
        bad.append(f"missing in {b}: {rel}")
        return
    checked += 1
    if not how(fa, fb):
        bad.append(f"DIFFERENT: {rel}")

for ex in examples:
    da, db = a / ex, b / ex
    if not da.exists():
        bad.append(f"missing in {a}: {ex}")
        continue
    for fa in sorted(da.rglob("*")):
        rel = fa.relative_to(a)
        fb = b / rel
        name = fa.name
        if fa.is_dir():
            continue
        if name.endswith(".h5") and (name.startswith("analysis") or rel.parent.name == "closure"
                                     or rel.parent.name.startswith("realisation_")):
            compare(rel, fa, fb, same_h5)
        elif rel.parent.name == "closure" or (rel.parent == pathlib.Path(ex) and (
                (name.startswith("analysis_") and name.endswith(".csv"))
                or name in ("drift_fits.json", "free_surface.csv"))):
            compare(rel, fa, fb, lambda x, y: x.read_bytes() == y.read_bytes())
        elif rel.parent == pathlib.Path(ex) and name == "pipeline_summary.json":
            compare(rel, fa, fb, lambda x, y: summary_json(x) == summary_json(y))
        elif rel.parent == pathlib.Path(ex) and name == "summary.md":
            compare(rel, fa, fb, lambda x, y: summary_md(x) == summary_md(y))
    for name in (f"{ex}.log", f"{ex}.bin2.log"):  # the baseline may lack the failing run's
        la, lb = a / name, b / name
        if la.exists() and (lb.exists() or name == f"{ex}.log"):
            compare(name, la, lb, lambda x, y: log(x, ex) == log(y, ex))
for line in bad:
    print(line)
if not bad:
    print(f"identical: {checked} files")
sys.exit(1 if bad else 0)
PY
  exit $?
fi

[[ $# == 2 ]] || { echo "usage: $0 FORCELINE OUTDIR | --compare A B" >&2; exit 2; }
fl=$(realpath "$1")
mkdir -p "$2"
out=$(realpath "$2")
cd "$root"
run() {  # EXAMPLE LOG EXPECTED_EXIT [options]
  local ex=$1 logfile=$2 want=$3 rc=0
  shift 3
  "$fl" pipeline "examples/$ex.json" --out "$out/$ex" --realisations 2 --threads 2 \
    --no-figures "$@" > "$logfile" 2>&1 || rc=$?
  [[ $rc == "$want" ]] || { echo "$ex: exit $rc, expected $want (see $logfile)" >&2; exit 1; }
}
rm -rf "${examples[@]/#/$out/}"
run 00_tiny_2d_funnel_pile_flow "$out/00_tiny_2d_funnel_pile_flow.log" 0
run 00_tiny_2d_silo "$out/00_tiny_2d_silo.bin2.log" 1
run 00_tiny_2d_silo "$out/00_tiny_2d_silo.log" 0 --bin 1
echo "wrote $out"
