#!/usr/bin/env bash
# Build every target with AddressSanitizer and UndefinedBehaviorSanitizer (gcc) in build-asan/ and
# run the tests there: out-of-bounds reads and writes, use after free, signed overflow, misaligned
# or null accesses, invalid shifts and float-to-int overflow end the test that does them, with the
# stack of the first error. Slower than scripts/test.sh (about twice the build, 2-3x the run): a
# check to run after a change to the hot loops or the readers, not CI's command.
#   scripts/sanitize.sh                 all tests but those labelled `open`
#   scripts/sanitize.sh -R Extraction   any ctest selection
#   scripts/sanitize.sh --thread [CONFIG]
#       ThreadSanitizer instead, in build-tsan/: the primscene binary alone, then `primscene run`
#       on CONFIG (default the main job, experiments/configs/kitchen58.yaml; a 3-minute build and
#       a 9-minute run here), whose threads are the ones this project starts: rendering beside
#       perception (experiment.pipeline), the scoring pool and the plotter. Exit code 66 on any
#       report; scripts/tsan.supp names the libraries whose own threads it does not follow.
# In the AddressSanitizer build two checks are off, both for libraries not built here:
# - leaks: every process that loads PCL and Mesa's EGL driver ends with 240 bytes that PCL's
#   octree library and a module already unloaded at exit (so no suppression can name it) keep;
# - malloc / delete pairing: a shared_ptr that PCL's SupervoxelClustering makes with malloc is
#   released by the instantiation in this build (bench supervoxels, the supervoxel tests).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
export EGL_PLATFORM="${EGL_PLATFORM:-surfaceless}"
# build_with DIR OPTIMISATION FLAGS [cmake --build options]: configures DIR with FLAGS for the
# compiler and the linker (line tables only, for the reports' file:line) and builds it.
build_with() {
  local dir=$1 opt=$2 flags=$3
  shift 3
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$opt -g1 -DNDEBUG" \
    -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" -DCMAKE_SHARED_LINKER_FLAGS="$flags" >/dev/null
  cmake --build "$dir" -j"$(nproc)" "$@"
}
if [ "${1:-}" = "--thread" ]; then
  config="${2:-experiments/configs/kitchen58.yaml}"
  build_with build-tsan -O1 "-fsanitize=thread -fno-omit-frame-pointer" --target primscene
  export TSAN_OPTIONS="${TSAN_OPTIONS:-suppressions=$PWD/scripts/tsan.supp halt_on_error=0 exitcode=66}"
  exec build-tsan/bin/primscene run "$config" --out build-tsan/run
fi
# Eigen allocates its aligned blocks with a handmade over-allocation under AddressSanitizer, where
# PCL's library (built without it) frees them with free(): "attempting free on address which was
# not malloc()-ed" in SupervoxelClustering. glibc's and ASan's malloc align to 16 bytes, Eigen's
# default here, so Eigen is told to use malloc as PCL's build does.
build_with build-asan -O2 "-fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all \
-fno-omit-frame-pointer -DEIGEN_MALLOC_ALREADY_ALIGNED=1"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=0:alloc_dealloc_mismatch=0:strict_string_checks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
cd build-asan
if [ $# -eq 0 ]; then
  ctest --output-on-failure -LE open
else
  ctest --output-on-failure "$@"
fi
