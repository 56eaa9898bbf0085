#!/usr/bin/env bash
# Times two builds of primscene against each other on this noisy machine: runs
# `bench perception` of both at the same time, one per core, so that both see the same spell of
# the machine's speed (timings of one build run apart move by 15-35 %, and by up to 2x within an
# hour), N times (default 3), the order swapped each time, and prints each pair's totals and stage
# times with their ratio. Both runs share the memory and the cache, so the absolute times are
# higher than a lone run's; compare the ratios. The matched rates must agree unless the change
# was meant to alter results.
# Usage: scripts/bench_side_by_side.sh BIN_A BIN_B [N] [-- bench perception options]
# Example: scripts/bench_side_by_side.sh /tmp/old/bin/primscene build/bin/primscene 3 -- --backend segment.organized --repeat 3
set -euo pipefail
cd "$(dirname "$0")/.."

usage() {
  echo "usage: scripts/bench_side_by_side.sh BIN_A BIN_B [N] [-- bench perception options]" >&2
  exit 2
}
[ $# -ge 2 ] || usage
a=$1
b=$2
shift 2
runs=3
if [ $# -gt 0 ] && [ "$1" != "--" ]; then
  [[ "$1" =~ ^[0-9]+$ ]] && [ "$1" -ge 1 ] || { echo "bench_side_by_side: N must be a positive integer, not '$1'" >&2; exit 2; }
  runs=$1
  shift
fi
if [ $# -gt 0 ]; then
  [ "$1" = "--" ] || usage
  shift
fi
for bin in "$a" "$b"; do
  [ -x "$bin" ] || { echo "bench_side_by_side: '$bin' is not an executable" >&2; exit 2; }
done
[ $# -gt 0 ] || set -- --backend segment.organized --repeat 3

export EGL_PLATFORM="${EGL_PLATFORM:-surfaceless}"
export OPENCV_FOR_THREADS_NUM=1  # as the bench itself assumes: one thread each
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The first backend row of a bench's output: name, preprocess, segment, fit, total, matched.
row() { grep -E '^segment\.[a-z_]+ +[0-9]' "$1" | head -1 | awk '{print $1, $2, $3, $4, $5, $6, $7}'; }

echo "bench_side_by_side: A = $a, B = $b, bench perception $*"
printf '%-4s %-26s %10s %10s %10s %10s  %-22s %s\n' run backend preprocess segment fit total matched "B / A (total)"
for ((i = 1; i <= runs; ++i)); do
  # Swap which one starts first, so neither always has the head start.
  if ((i % 2)); then first=$a second=$b; else first=$b second=$a; fi
  "$first" bench perception "$@" >"$work/first.txt" 2>&1 &
  pid=$!
  "$second" bench perception "$@" >"$work/second.txt" 2>&1 || { cat "$work/second.txt" >&2; wait "$pid" || true; exit 1; }
  wait "$pid" || { cat "$work/first.txt" >&2; exit 1; }
  if ((i % 2)); then mv "$work/first.txt" "$work/a.txt"; mv "$work/second.txt" "$work/b.txt"
  else mv "$work/first.txt" "$work/b.txt"; mv "$work/second.txt" "$work/a.txt"; fi
  ra=$(row "$work/a.txt")
  rb=$(row "$work/b.txt")
  [ -n "$ra" ] && [ -n "$rb" ] || { echo "bench_side_by_side: no backend row in a bench's output" >&2; cat "$work/a.txt" "$work/b.txt" >&2; exit 1; }
  read -r name pa sa fa ta ma mca <<<"$ra"
  read -r _ pb sb fb tb mb mcb <<<"$rb"
  printf '%-4s %-26s %10s %10s %10s %10s  %-22s\n' "$i A" "$name" "$pa" "$sa" "$fa" "$ta" "$ma $mca"
  printf '%-4s %-26s %10s %10s %10s %10s  %-22s %s\n' "$i B" "$name" "$pb" "$sb" "$fb" "$tb" "$mb $mcb" \
    "$(awk -v x="$tb" -v y="$ta" 'BEGIN { printf "%.3f", x / y }')"
done
