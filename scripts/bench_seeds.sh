#!/usr/bin/env bash
# How much of a difference in matched surfaces is noise: runs `primscene bench perception` over N
# seeds (the config's `seed` drives the sensor noise of the rendered frames and every RANSAC
# sample, so each seed is a new draw of the same 58 views) and prints each backend's matched
# surfaces per seed with their mean and range. With a second configuration B (another binary,
# --set overrides, or both), it also prints the paired difference B - A per seed, its mean and
# standard deviation, and in how many seeds B is ahead: one seed's difference of a few surfaces
# is within the seed-to-seed spread (the fortieth session's step rule: +9 on seed 1, -2 and +2 on
# seeds 2 and 3). A and B of one seed run side by side, one per core; the figures are counts, not
# times, so sharing the machine changes nothing.
# `--run CONFIG` instead runs the experiment (`primscene run CONFIG`) per seed and compares its
# final InlierIndex, OverlappingIndex and fused primitives the same way.
# Seeds are 1..N (seed 1 is kitchen58.yaml's own); `--first-seed K` starts at K instead.
# Usage: scripts/bench_seeds.sh [N (default 5)] [--first-seed K] [--bin-a PATH] [--bin-b PATH]
#          [--set-b KEY=VALUE]... [--run CONFIG] [-- bench perception options]
# Example: scripts/bench_seeds.sh 5 --set-b perception.fit.gravity_prior.enabled=true -- --backend segment.organized
set -euo pipefail
cd "$(dirname "$0")/.."

usage() {
  echo "usage: scripts/bench_seeds.sh [N] [--first-seed K] [--bin-a PATH] [--bin-b PATH] [--set-b KEY=VALUE]... [--run CONFIG] [-- bench perception options]" >&2
  exit 2
}
seeds=5
first=1
bin_a=build/bin/primscene
bin_b=""
sets_b=()
run_config=""
if [ $# -gt 0 ] && [[ "$1" =~ ^[0-9]+$ ]]; then
  seeds=$1
  shift
fi
while [ $# -gt 0 ]; do
  case "$1" in
    --first-seed) [ $# -ge 2 ] || usage; first=$2; shift 2 ;;
    --bin-a) [ $# -ge 2 ] || usage; bin_a=$2; shift 2 ;;
    --bin-b) [ $# -ge 2 ] || usage; bin_b=$2; shift 2 ;;
    --set-b) [ $# -ge 2 ] || usage; sets_b+=(--set "$2"); shift 2 ;;
    --run) [ $# -ge 2 ] || usage; run_config=$2; shift 2 ;;
    --) shift; break ;;
    *) echo "bench_seeds: unknown argument '$1'" >&2; usage ;;
  esac
done
[[ "$seeds" =~ ^[0-9]+$ ]] && [ "$seeds" -ge 1 ] || { echo "bench_seeds: N must be a positive integer, not '$seeds'" >&2; exit 2; }
[[ "$first" =~ ^[0-9]+$ ]] || { echo "bench_seeds: --first-seed must be a non-negative integer, not '$first'" >&2; exit 2; }
paired=0
if [ -n "$bin_b" ] || [ ${#sets_b[@]} -gt 0 ]; then paired=1; fi
[ -n "$bin_b" ] || bin_b=$bin_a
for bin in "$bin_a" "$bin_b"; do
  [ -x "$bin" ] || { echo "bench_seeds: '$bin' is not an executable (scripts/build.sh builds build/bin/primscene)" >&2; exit 2; }
done
if [ -n "$run_config" ]; then
  [ -f "$run_config" ] || { echo "bench_seeds: --run: no such config file '$run_config'" >&2; exit 2; }
  [ $# -eq 0 ] || { echo "bench_seeds: --run takes no bench perception options (got '$*')" >&2; exit 2; }
fi
for arg in "$@"; do
  case "$arg" in
    --out | --out=*) echo "bench_seeds: the bench's --out is this script's own (each seed's figures go to a folder of its own); leave it out" >&2; exit 2 ;;
  esac
done
command -v python3 >/dev/null || { echo "bench_seeds: needs python3 (scripts/setup.sh installs it)" >&2; exit 2; }

export EGL_PLATFORM="${EGL_PLATFORM:-surfaceless}"
export OPENCV_FOR_THREADS_NUM=1  # as the benches assume: one thread each
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# One configuration's run for one seed into $work/<side>/<seed>; its output kept for a failure.
one() {
  local side=$1 bin=$2 seed=$3
  shift 3
  local out="$work/$side/$seed"
  mkdir -p "$work/$side"
  if [ -n "$run_config" ]; then
    "$bin" run "$run_config" --out "$out" --set "seed=$seed" "$@" >"$out.log" 2>&1
  else
    "$bin" bench perception --out "$out" --set "seed=$seed" "$@" >"$out.log" 2>&1
  fi
}
what="bench perception${*:+ $*}"
[ -z "$run_config" ] || what="run $run_config"
b_said=""
[ "$paired" -eq 0 ] || b_said="; B: $bin_b${sets_b[*]:+ ${sets_b[*]}}"
echo "bench_seeds: $what over seeds $first..$((first + seeds - 1)); A: $bin_a$b_said"
for ((s = first; s < first + seeds; ++s)); do
  pids=()
  one a "$bin_a" "$s" "$@" & pids+=($!)
  if [ "$paired" -eq 1 ]; then one b "$bin_b" "$s" "$@" "${sets_b[@]}" & pids+=($!); fi
  for i in "${!pids[@]}"; do
    rc=0
    wait "${pids[$i]}" || rc=$?
    if [ "$rc" -ne 0 ]; then
      side=a
      [ "$i" -eq 0 ] || side=b
      kill "${pids[@]}" 2>/dev/null || true  # the other side of this seed, if still running
      wait 2>/dev/null || true
      echo "bench_seeds: configuration ${side^^}, seed $s failed (exit $rc):" >&2
      tail -20 "$work/$side/$s.log" >&2
      exit "$rc"  # primscene's own status: 2 for a setup error (a bad key or value)
    fi
  done
  echo "  seed $s done"
done

python3 - "$work" "$first" "$seeds" "$paired" "${run_config:+run}" <<'EOF'
import csv, json, math, os, sys

work, first, seeds, paired, mode = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4] == "1", sys.argv[5]
seed_list = list(range(first, first + seeds))
sides = ["a", "b"] if paired else ["a"]


def bench_figures(folder):
    """{backend: (matched, judged)} from bench_perception.json."""
    with open(os.path.join(folder, "bench_perception.json")) as f:
        data = json.load(f)
    return {b["backend"]: (b["surfaces"]["matched"], b["surfaces"]["judged"]) for b in data["backends"]}


def run_figures(folder):
    """The run's last view: final InlierIndex, OverlappingIndex, fused primitives."""
    with open(os.path.join(folder, "metrics.csv")) as f:
        last = list(csv.DictReader(f))[-1]
    return {"InlierIndex": (float(last["inlier_index"]), None),
            "OverlappingIndex": (float(last["overlapping_index"]), None),
            "fused primitives": (int(last["primitives"]), None)}


read = run_figures if mode == "run" else bench_figures
figures = {side: {s: read(os.path.join(work, side, str(s))) for s in seed_list} for side in sides}
names = list(figures["a"][seed_list[0]].keys())


def mean_sd(values):
    m = sum(values) / len(values)
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1)) if len(values) > 1 else 0.0
    return m, sd


INDICES = ("InlierIndex", "OverlappingIndex")


def fmt(name, v, sign=False, whole=False):
    """An index to 4 places; any other figure to 1 (a mean), or to 0 when `whole` (a count)."""
    places = 4 if name in INDICES else (0 if whole else 1)
    return ("%+.*f" if sign else "%.*f") % (places, v)


def cell(name, value):
    v, judged = value
    return "%d / %d" % (v, judged) if judged is not None else fmt(name, v, whole=True)


def num(value):
    return value[0]


head = "%-26s %6s %16s" % ("figure" if mode == "run" else "backend", "seed", "A")
if paired:
    head += " %16s %10s" % ("B", "B - A")
print(head)
for name in names:
    for s in seed_list:
        a = figures["a"][s][name]
        line = "%-26s %6d %16s" % (name, s, cell(name, a))
        if paired:
            b = figures["b"][s][name]
            line += " %16s %10s" % (cell(name, b), fmt(name, num(b) - num(a), sign=True, whole=True))
        print(line)
print("over %d seeds: mean (sd) [min, max]" % seeds)
for name in names:
    parts = []
    for side in sides:
        values = [num(figures[side][s][name]) for s in seed_list]
        m, sd = mean_sd(values)
        parts.append("%s %s (%s) [%s, %s]" % (side.upper(), fmt(name, m), fmt(name, sd),
                                              fmt(name, min(values), whole=True), fmt(name, max(values), whole=True)))
    if paired:
        d = [num(figures["b"][s][name]) - num(figures["a"][s][name]) for s in seed_list]
        m, sd = mean_sd(d)
        ahead = sum(1 for x in d if x > 0)
        behind = sum(1 for x in d if x < 0)
        # The mean difference's standard error, sd / sqrt(N): a mean difference of less than about
        # two of them is within the seeds' noise.
        se = sd / math.sqrt(len(d)) if len(d) > 1 else float("nan")
        parts.append("B - A %s (sd %s, standard error %s), B ahead in %d of %d seeds, behind in %d" %
                     (fmt(name, m, sign=True), fmt(name, sd), fmt(name, se), ahead, len(d), behind))
    print("%-26s %s" % (name, "; ".join(parts)))
EOF
