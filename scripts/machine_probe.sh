#!/usr/bin/env bash
# What a second core costs the first on this machine (docs/PERFORMANCE.md, "What is in the
# way"): a loop that only computes (8 independent multiply-add chains in registers) and
# a random pointer chase over 1, 8, 32 and 128 MB, each run alone and then as two copies at
# once. A compute loop that slows with a second copy means the two CPUs share a core (SMT);
# a chase that slows means they share the last-level cache or the memory. ~1 min.
#   scripts/machine_probe.sh [CC]
set -euo pipefail
cc=${1:-cc}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cat > "$dir/probe.c" <<'C'
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}
int main(int argc, char** argv) {
  const long mb = atol(argv[1]);
  if (mb == 0) { /* compute only: 8 independent multiply-add chains */
    double a[8] = {0, 1, 2, 3, 4, 5, 6, 7};
    const double t0 = now();
    for (long i = 0; i < 400000000L; ++i)
      for (int k = 0; k < 8; ++k) a[k] = a[k] * 0.999999 + 1e-7;
    double s = 0;
    for (int k = 0; k < 8; ++k) s += a[k];
    printf("%.3f s (%g)\n", now() - t0, s);
    return 0;
  }
  const long n = (mb << 20) / (long)sizeof(long);
  long* p = malloc(n * sizeof(long));
  for (long i = 0; i < n; ++i) p[i] = i;
  unsigned long x = 88172645463325252UL; /* Sattolo: one cycle through every slot */
  for (long i = n - 1; i > 0; --i) {
    x ^= x << 13; x ^= x >> 7; x ^= x << 17;
    const long j = (long)(x % (unsigned long)i);
    const long t = p[i]; p[i] = p[j]; p[j] = t;
  }
  const long steps = 20000000L;
  long k = 0;
  const double t0 = now();
  for (long i = 0; i < steps; ++i) k = p[k];
  printf("%.1f ns/load (%ld)\n", (now() - t0) / steps * 1e9, k);
  return 0;
}
C
"$cc" -O2 -o "$dir/probe" "$dir/probe.c"
printf '%-22s %-28s %s\n' "test" "alone" "two copies at once"
for mb in 0 1 8 32 128; do
  name=$([[ $mb == 0 ]] && echo "compute (8 chains)" || echo "pointer chase ${mb} MB")
  alone=$("$dir/probe" $mb | cut -d' ' -f1-2)
  "$dir/probe" $mb > "$dir/a" & "$dir/probe" $mb > "$dir/b"; wait
  printf '%-22s %-28s %s, %s\n' "$name" "$alone" "$(cut -d' ' -f1-2 "$dir/a")" "$(cut -d' ' -f1-2 "$dir/b")"
done
