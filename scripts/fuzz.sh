#!/usr/bin/env bash
# Builds the libFuzzer targets (preset fuzz: clang, ASan + UBSan) and runs each for SECONDS
# (default 60) on a seed corpus: the examples' experiment and closure files for
# fuzz_config; a small state.h5 and checkpoint.h5 made here for fuzz_state; plus the
# regression inputs under tests/data/fuzz/. A crash stops the run with libFuzzer's report
# and leaves the input as build/fuzz/crash-*: add it to tests/data/fuzz/<target>/ (the test
# "fuzz regression inputs" replays those) and fix the reader. Usage: scripts/fuzz.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
cmake --preset fuzz > /dev/null
cmake --build build/fuzz -j"${FORCELINE_FUZZ_JOBS:-1}"
b=build/fuzz
corpus=$b/corpus
rm -rf "$corpus"
mkdir -p "$corpus/config" "$corpus/state"
cp examples/*.json examples/closure/*.json "$corpus/config/"

# a state and a checkpoint of a 12-grain silo: the run stops (SIGKILL) right after its
# third checkpoint has been renamed into place, through the crash-safety test hook
seed=$b/seed_run
rm -rf "$seed"
"$b/apps/forceline" run tests/fuzz/seed_experiment.json --out "$seed/done" --log > /dev/null 2>&1 ||
  [ $? -eq 3 ]  # stops at max_time: stored as not static, exit status 3
cp "$seed/done/realisation_00000/state.h5" "$corpus/state/state.h5"
FORCELINE_TEST_PAUSE_WRITE=renamed:checkpoint.h5:3 "$b/apps/forceline" run \
  tests/fuzz/seed_experiment.json --out "$seed/ckpt" --checkpoint-every 1 --log \
  > "$seed/ckpt.log" 2>&1 &
pid=$!
for _ in $(seq 600); do
  grep -q "test pause" "$seed/ckpt.log" 2>/dev/null && break
  sleep 0.1
done
kill -9 "$pid" 2> /dev/null || true
wait "$pid" 2> /dev/null || true
cp "$seed/ckpt/realisation_00000/checkpoint.h5" "$corpus/state/checkpoint.h5"

root=$(pwd)
# an impossible malloc (a damaged size field in a file) returns NULL, as glibc's does, and
# libhdf5 reports it; ASan's allocator would abort instead
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=1}
# leaks inside libhdf5 on malformed files are the library's (see the file)
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$root/tests/fuzz/lsan.supp:print_suppressions=0}
for target in config state; do
  echo "fuzz_$target: ${FORCELINE_FUZZ_RUNS:+runs $FORCELINE_FUZZ_RUNS from seed 1, or }$seconds s"
  args=(-timeout=20 -rss_limit_mb=2048 -print_final_stats=1)
  if [ -n "${FORCELINE_FUZZ_RUNS:-}" ]; then
    read -r runs_config runs_state <<< "$FORCELINE_FUZZ_RUNS"
    runs=$runs_config
    [ "$target" = state ] && runs=$runs_state
    args+=(-seed=1 -runs="$runs")
  else
    args+=(-max_total_time="$seconds")
  fi
  [ "$target" = config ] && args+=(-dict="$root/tests/fuzz/json.dict")
  dirs=("$root/$corpus/$target")
  [ -d "tests/data/fuzz/$target" ] && dirs+=("$root/tests/data/fuzz/$target")
  # crash-* files land in build/fuzz
  (cd "$b" && "./tests/fuzz/fuzz_$target" "${args[@]}" "${dirs[@]}")
done
