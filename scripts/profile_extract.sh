#!/usr/bin/env bash
# Instructions per frame of each perception stage (valgrind's callgrind, inclusive counts) on N
# kitchen frames spread evenly over the 58: the steady measure of the extractor's work on a
# machine whose timings of one build move by 15-35 %. Renders the kitchen once (kitchen58.yaml,
# noise on), keeps N of its frames as a TUM folder and runs `primscene extract` on them under
# callgrind (about 3 s per frame). The frames are spread because the trajectory's views differ:
# its first 8 frames ran 207.0M per frame, all 58 230.6M, every third (20) 234.0M.
# Usage: scripts/profile_extract.sh [N (default 20)] [--set KEY=VALUE ...]   (passed to extract)
# Example: scripts/profile_extract.sh 20 --set perception.segmenter=segment.lccp
set -euo pipefail
cd "$(dirname "$0")/.."

frames=20
if [ $# -gt 0 ] && [[ "$1" =~ ^[0-9]+$ ]]; then
  frames=$1
  shift
fi
if [ "$frames" -lt 1 ]; then
  echo "profile_extract: N must be at least 1" >&2
  exit 2
fi

scripts/setup.sh >/dev/null
if ! command -v valgrind >/dev/null || ! command -v callgrind_annotate >/dev/null; then
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  echo "profile_extract: installing valgrind"
  # setup.sh refreshes the package lists only when it installs something: refresh them here too.
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends valgrind >/dev/null
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
scripts/build.sh >"$work/build.log" 2>&1 || { cat "$work/build.log" >&2; exit 1; }
export EGL_PLATFORM="${EGL_PLATFORM:-surfaceless}"
build/bin/primscene render experiments/configs/kitchen58.yaml --quiet --out "$work/tum" >/dev/null
# N frames, the first of each of N equal runs of the sequence (all of them when N >= its length):
# TumSequence takes its frames from depth.txt.
total=$(grep -vc '^#' "$work/tum/depth.txt")
{
  grep '^#' "$work/tum/depth.txt" || true
  grep -v '^#' "$work/tum/depth.txt" | awk -v n="$frames" -v t="$total" 'n >= t || int((NR - 1) * n / t) != int((NR - 2) * n / t) || NR == 1'
} >"$work/depth.txt"
mv "$work/depth.txt" "$work/tum/depth.txt"
kept=$(grep -vc '^#' "$work/tum/depth.txt")

# One OpenCV thread (as the benches): a thread pool makes the colour edges' count vary from run to run.
OPENCV_FOR_THREADS_NUM=1 valgrind --tool=callgrind --callgrind-out-file="$work/callgrind.out" \
  build/bin/primscene extract "$work/tum" --out "$work/out" "$@" >"$work/extract.log" 2>&1 ||
  { rc=$?; grep -v '^==' "$work/extract.log" >&2; exit "$rc"; }  # extract's own exit status (2: setup)

echo "profile_extract: instructions per frame (callgrind, inclusive), $kept kitchen frames${*:+, extract $*}"
# The stages, as: printed name | a pattern of its function (demangled; the binary has no line info).
cat >"$work/stages" <<'STAGES'
Extract (total)|perception::Extract\(pcl::
  preprocess|perception::Preprocess\(pcl::
    normals (organized)|perception::OrganizedGradientNormals\(
    colour edges (Canny)|cv::Canny\(
  segment|perception::Segment[A-Za-z]+\(primscene::perception::PreprocessedCloud
    plane regions (organized)|PlaneRegionsOwn\(
    supervoxels (lccp)|perception::ExtractSupervoxels\(
  fit|PrimitiveFitter::Fit\(
    hypotheses scored|perception::ScoreHypothesis\(
    segmenter planes finished|FinishHintedPlane\(
    hypotheses finished|PrimitiveFitter::Impl::Finish\(
      geometric refit|GeometricRefit\(
    box and centroids|perception::FinalizeGeometry\(
  coplanar merge|MergeCoplanar\(
STAGES
callgrind_annotate --inclusive=yes "$work/callgrind.out" 2>/dev/null | awk -v n="$kept" -v list="$work/stages" '
  BEGIN {
    while ((getline line < list) > 0) {
      split(line, f, "|")
      name[++stages] = f[1]
      pat[stages] = f[2]
    }
  }
  {
    for (i = 1; i <= stages; ++i)
      if (!(i in count) && $0 ~ pat[i]) {
        c = $1
        gsub(",", "", c)
        count[i] = c
      }
  }
  END {
    # A stage whose function does not appear (of another backend, or inlined into its caller, whose
    # line then holds its instructions) is said, never dropped silently.
    for (i = 1; i <= stages; ++i) {
      if (i in count) {
        printf "%-34s %10.1f M\n", name[i], count[i] / n / 1e6
      } else {
        nm = name[i]
        sub(/^ +/, "", nm)
        missing = missing (missing == "" ? "" : ", ") nm
      }
    }
    if (missing != "") printf "not counted (no such function in this run: of another backend, or inlined): %s\n", missing
  }'
