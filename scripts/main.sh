#!/usr/bin/env bash
# The main job: set up, build (Release) and run the 58-view kitchen sequence on its default config.
#   scripts/main.sh [extra arguments for `primscene render`]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
export EGL_PLATFORM="${EGL_PLATFORM:-surfaceless}"
build/bin/primscene render experiments/configs/kitchen58.yaml --out results/kitchen58_render "$@"
