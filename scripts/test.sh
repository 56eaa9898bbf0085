#!/usr/bin/env bash
# Set up, build and run every test (ctest; the rendering tests run for real on Mesa EGL).
#   scripts/test.sh [extra ctest arguments, e.g. -L unit]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
export EGL_PLATFORM="${EGL_PLATFORM:-surfaceless}"
cd build && ctest --output-on-failure "$@"
