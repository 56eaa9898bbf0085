#!/usr/bin/env bash
# Set up, build and run every test (ctest; the rendering tests run for real on Mesa EGL).
#   scripts/test.sh                 all tests but those labelled `open`
#   scripts/test.sh -L open         the open issues' acceptance tests (expected to fail for now)
#   scripts/test.sh -L unit         any other ctest selection
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
export EGL_PLATFORM="${EGL_PLATFORM:-surfaceless}"
cd build
if [ $# -eq 0 ]; then
  # Everything except the `open` tests: targets of open issues not met yet (README, "Known gaps").
  ctest --output-on-failure -LE open
else
  ctest --output-on-failure "$@"
fi
