#!/usr/bin/env bash
# The main job: set up, build (Release) and run the 58-view kitchen experiment (render -> perceive ->
# fuse -> score) on its default config; results in results/kitchen58/.
#   scripts/main.sh [extra arguments for `primscene run`, e.g. --set perception.segmenter=segment.lccp]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
export EGL_PLATFORM="${EGL_PLATFORM:-surfaceless}"
build/bin/primscene run experiments/configs/kitchen58.yaml --out results/kitchen58 "$@"
