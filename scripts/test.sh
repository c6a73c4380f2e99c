#!/usr/bin/env bash
# Sets up, builds and runs every test: once in Release, once under AddressSanitizer and
# UndefinedBehaviorSanitizer. Exits non-zero on the first failure.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j "$(nproc)"

echo "== the same tests under AddressSanitizer + UndefinedBehaviorSanitizer (clang) =="
# clang, where the Release build has GCC: it compiles the sanitized build in half GCC's time
# (5.9 against 11.4 minutes on 2 cores; the tests then take about as long, 342 s against 321 s),
# and the code gets a second compiler's warnings.
# The compiler is named, not taken from CXX, so that a build-asan/ configured with GCC switches.
cmake -S . -B build-asan -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DVBNOISE_SANITIZE=ON -DVBNOISE_BUILD_BENCH=OFF
cmake --build build-asan
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build-asan --output-on-failure -j "$(nproc)"
