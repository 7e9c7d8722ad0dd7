#!/usr/bin/env bash
# The fast tests and the input fuzzer under AddressSanitizer and UndefinedBehaviorSanitizer
# (with float-cast-overflow), in a build of their own (build-asan/). Called by .ci/run;
# by hand: bash .ci/sanitize.sh [FUZZ_SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
fuzz_seconds=${1:-60}
flags="-fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=undefined,float-cast-overflow -fno-omit-frame-pointer"
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGRANLAB_BUILD_BENCHMARKS=OFF \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" > /dev/null
cmake --build build-asan -j2
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1
# the fast cases: inputs, outputs, scenes, contact laws, energy books, clumps, the
# calibration's parts (the DEM-heavy lab, band and hidden-effect cases run in the
# normal build only)
build-asan/tests/granlab_tests "[safety],[input],[scene],[contact],[contacts],[linear],[energy],[clumps],[rotation],[calibrate]~[hidden]"
python3 tests/fuzz/fuzz_config.py build-asan/granlab "$fuzz_seconds" 1
