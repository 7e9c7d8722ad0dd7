#!/usr/bin/env bash
# The fast tests and the input fuzzer under AddressSanitizer and UndefinedBehaviorSanitizer
# (with float-cast-overflow, every finding fatal), in a build of their own (build-asan/,
# CMake option GRANLAB_SANITIZE: the DEM libraries at -O1, the rest unoptimised, which
# compiles in half the time of -O1 throughout; the test executable holds the fast cases
# only).
# Called by .ci/run; by hand: bash .ci/sanitize.sh [FUZZ_SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
fuzz_seconds=${1:-20}
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O0" -DCMAKE_C_FLAGS_DEBUG="-O0" \
  -DGRANLAB_SANITIZE=ON -DGRANLAB_BUILD_BENCHMARKS=OFF > /dev/null
cmake --build build-asan -j2
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1
# every case the executable holds but the hidden-effect calibrations and the 1-versus-2-
# thread comparison (DEM runs of many minutes under the sanitizers; the calibration's
# parts are covered by the other [calibrate] cases): about 3 minutes on 2 cores
build-asan/tests/granlab_tests "~[hidden]~[determinism]"
python3 tests/fuzz/fuzz_config.py build-asan/granlab "$fuzz_seconds" 1
