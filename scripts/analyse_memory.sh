#!/usr/bin/env bash
# Peak memory of `forceline analyse` against the ensemble size: from one finished ensemble
# folder (forceline run --out SRC), builds ensembles of 1, 2, 4, 8 ... realisations whose
# realisation_KKKKK folders are symlinks to SRC's (cycled when SRC has fewer), analyses each
# under /usr/bin/time -v and prints a Markdown table of max RSS and wall time. The states
# stream one at a time, so the peak should not grow with the ensemble.
#   usage: scripts/analyse_memory.sh SRC [SIZES...]   (default sizes 1 2 4 8)
#   env:   FORCELINE (binary; default build/release/apps/forceline), WORK (scratch folder),
#          ANALYSE_ARGS (extra options for forceline analyse, e.g. --no-flow)
set -euo pipefail
src=$(realpath "${1:?usage: analyse_memory.sh SRC [SIZES...]}")
shift
sizes=(1 2 4 8)
[[ $# -gt 0 ]] && sizes=("$@")
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${FORCELINE:-$here/build/release/apps/forceline}
work=${WORK:-$(mktemp -d /tmp/analyse_memory.XXXXXX)}
mapfile -t reals < <(find "$src" -maxdepth 1 -name 'realisation_*' -type d | sort)
[[ ${#reals[@]} -gt 0 ]] || { echo "$src: no realisation_* folders" >&2; exit 1; }
snaps=$(find "${reals[0]}" -maxdepth 1 -name 'snapshot_*.h5' | wc -l)
grains=$(/usr/bin/python3 -c "import h5py,sys; print(h5py.File(sys.argv[1])['particles/x'].shape[0])" \
  "${reals[0]}/state.h5" 2>/dev/null || echo "?")
echo "source: $src (${#reals[@]} realisations, $grains particles in the first state, $snaps snapshots each)"
echo
echo "| states | max RSS (MiB) | wall (s) |"
echo "|---|---|---|"
for n in "${sizes[@]}"; do
  dir="$work/ensemble_$n"
  rm -rf "$dir"
  mkdir -p "$dir"
  cp "$src/experiment.json" "$dir/"
  for ((k = 0; k < n; ++k)); do
    ln -s "${reals[$((k % ${#reals[@]}))]}" "$(printf '%s/realisation_%05d' "$dir" "$k")"
  done
  # shellcheck disable=SC2086
  /usr/bin/time -v "$bin" analyse "$dir" ${ANALYSE_ARGS:-} > "$dir/analyse.log" 2> "$dir/time.log"
  rss=$(awk -F: '/Maximum resident set size/ {gsub(/ /, "", $2); print $2}' "$dir/time.log")
  wall=$(awk '/Elapsed \(wall clock\)/ {print $NF}' "$dir/time.log")
  printf '| %d | %.1f | %s |\n' "$n" "$(echo "$rss / 1024" | bc -l)" "$wall"
done
