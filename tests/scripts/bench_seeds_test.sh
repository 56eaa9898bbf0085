#!/usr/bin/env bash
# scripts/bench_seeds.sh on the kitchen's first view, seeds 1 and 2 (about 6 s): its table has a
# row per backend and seed; a B that only sets a key to its default differs from A by exactly 0 on
# every seed; each seed's row is that seed's own `bench perception --set seed=S` count, also when
# the seeds start at `--first-seed`; and bad arguments are setup errors (exit 2) naming what is
# wrong.
# Usage: bench_seeds_test.sh PRIMSCENE_BINARY
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
script="$here/../../scripts/bench_seeds.sh"
bin=${1:?usage: bench_seeds_test.sh PRIMSCENE_BINARY}
failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# B = A: a key set to its default value.
if ! "$script" 2 --bin-a "$bin" --set-b perception.fit.gravity_prior.enabled=false -- \
    --backend segment.organized --frames 1 >"$work/same.txt" 2>&1; then
  fail "paired run with B = A failed"
  cat "$work/same.txt" >&2
fi
rows=$(grep -cE '^segment\.organized +[12] +[0-9]+ / [0-9]+ +[0-9]+ / [0-9]+ +[+-]?0$' "$work/same.txt")
[ "$rows" -eq 2 ] || { fail "expected two seed rows with B - A = 0, got $rows"; cat "$work/same.txt" >&2; }
grep -qE '^segment\.organized +A [0-9.]+ \([0-9.]+\) \[[0-9]+, [0-9]+\]; B .*B - A \+0\.0 \(sd 0\.0, .*B ahead in 0 of 2 seeds, behind in 0$' \
  "$work/same.txt" || { fail "summary of B = A is not a zero difference"; cat "$work/same.txt" >&2; }

# A alone: the seed rows and their summary, no B column.
if ! "$script" 2 --bin-a "$bin" -- --backend segment.organized --frames 1 >"$work/alone.txt" 2>&1; then
  fail "unpaired run failed"
  cat "$work/alone.txt" >&2
fi
grep -qE '^segment\.organized +A [0-9.]+ \([0-9.]+\) \[[0-9]+, [0-9]+\]$' "$work/alone.txt" ||
  { fail "unpaired summary missing"; cat "$work/alone.txt" >&2; }
# Each seed's count is that seed's own bench: seed 2 run directly gives the same matched count.
direct=$(EGL_PLATFORM="${EGL_PLATFORM:-surfaceless}" OPENCV_FOR_THREADS_NUM=1 "$bin" bench perception \
  --backend segment.organized --frames 1 --set seed=2 2>/dev/null | grep -E '^segment\.organized ' | head -1 |
  sed -E 's/.*\(([0-9]+)\/([0-9]+)\).*/\1 \/ \2/')
listed=$(grep -E '^segment\.organized +2 ' "$work/alone.txt" | sed -E 's/^segment\.organized +2 +//; s/ +$//')
[ -n "$direct" ] && [ "$direct" = "$listed" ] || fail "seed 2's row '$listed' is not its bench's '$direct'"
# --first-seed 2 with N = 1: the one row is seed 2's.
if "$script" 1 --first-seed 2 --bin-a "$bin" -- --backend segment.organized --frames 1 >"$work/first.txt" 2>&1; then
  first_row=$(grep -E '^segment\.organized +[0-9]+ +[0-9]+ / ' "$work/first.txt" |
    sed -E 's/^segment\.organized +//; s/ +$//; s/ +/ /g')
  [ "$first_row" = "2 $direct" ] || fail "--first-seed 2 gave the row '$first_row', not seed 2's '$direct'"
else
  fail "--first-seed run failed"
  cat "$work/first.txt" >&2
fi

# Setup errors: exit 2, with the reason.
expect_setup_error() {
  local what=$1 pattern=$2
  shift 2
  local rc=0
  "$script" "$@" >"$work/err.txt" 2>&1 || rc=$?
  [ "$rc" -eq 2 ] || fail "$what: exit $rc, expected 2"
  grep -q "$pattern" "$work/err.txt" || { fail "$what: no message matching '$pattern'"; cat "$work/err.txt" >&2; }
}
expect_setup_error "N = 0" "N must be a positive integer" 0 --bin-a "$bin"
expect_setup_error "missing binary" "is not an executable" 1 --bin-a "$bin" --bin-b "$work/none"
expect_setup_error "missing run config" "no such config file" 1 --bin-a "$bin" --run "$work/none.yaml"
expect_setup_error "unknown argument" "unknown argument '--frob'" --frob
expect_setup_error "bench --out" "the bench's --out is this script's own" 1 --bin-a "$bin" -- --out "$work/x"
expect_setup_error "unknown key in B" "unknown key 'perception.fit.nope'" 1 --bin-a "$bin" \
  --set-b perception.fit.nope=1 -- --backend segment.organized --frames 1

if [ "$failures" -ne 0 ]; then
  echo "bench_seeds_test: $failures failure(s)" >&2
  exit 1
fi
echo "bench_seeds_test: all checks passed"
