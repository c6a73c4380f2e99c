#!/usr/bin/env bash
# Builds the libFuzzer harnesses (fuzz/: one per reader, plus the estimate pipeline) with clang,
# AddressSanitizer and UndefinedBehaviorSanitizer in build-fuzz/, replays the kept regression
# inputs (tests/data/regressions/<harness>/), then fuzzes each harness for SECONDS_PER_TARGET
# seconds (default 30) from its seeds (written by vbnoise_fuzz_seeds) and the corpus kept in
# build-fuzz/corpus/ from earlier runs. Exits non-zero when any harness finds a crash; the input
# is then in build-fuzz/findings/<harness>/ and the log in build-fuzz/logs/<harness>.log.
#   bash scripts/fuzz.sh [SECONDS_PER_TARGET]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-30}"
bash scripts/setup.sh
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DVBNOISE_BUILD_FUZZERS=ON -DVBNOISE_BUILD_TESTS=OFF -DVBNOISE_BUILD_BENCH=OFF >/dev/null
cmake --build build-fuzz -j "$(nproc)" --target vbnoise_fuzzers

out="$PWD/build-fuzz"
rm -rf "$out/seeds"
"$out/fuzz/vbnoise_fuzz_seeds" "$out/seeds"
symbolizer="$(command -v llvm-symbolizer-14 || command -v llvm-symbolizer || true)"
[ -z "$symbolizer" ] || export ASAN_SYMBOLIZER_PATH="$symbolizer"
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1

harnesses=(fuzz_ply fuzz_text fuzz_off fuzz_las fuzz_pcd fuzz_pcd_lzf fuzz_conf fuzz_estimate
  fuzz_point_stream)
failed=()
printf '%-14s %12s %10s %8s\n' harness executions exec/s corpus
for h in "${harnesses[@]}"; do
  mkdir -p "$out/corpus/$h" "$out/findings/$h" "$out/logs"
  log="$out/logs/$h.log"
  dict="fuzz/dict/${h#fuzz_}.dict"
  options=(-timeout=10 -rss_limit_mb=2048 -print_final_stats=1)
  [ -f "$dict" ] && options+=("-dict=$PWD/$dict")
  regressions="tests/data/regressions/$h"
  if [ -d "$regressions" ] && ! "$out/fuzz/$h" "${options[@]}" "$regressions"/* >"$log" 2>&1; then
    failed+=("$h (a kept regression input)")
    continue
  fi
  # In findings/ so that a crash-* file lands there; corpus first: new inputs go to it.
  if ! (cd "$out/findings/$h" && "$out/fuzz/$h" "${options[@]}" -max_total_time="$seconds" \
    "$out/corpus/$h" "$out/seeds/$h") >"$log" 2>&1; then
    failed+=("$h")
  fi
  executions="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)"
  rate="$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)"
  printf '%-14s %12s %10s %8s\n' "$h" "${executions:-?}" "${rate:-?}" \
    "$(find "$out/corpus/$h" -type f | wc -l)"
done
if [ ${#failed[@]} -gt 0 ]; then
  for h in "${failed[@]}"; do
    echo "fuzz: FAILED: $h" >&2
    tail -n 40 "$out/logs/${h%% *}.log" >&2
  done
  exit 1
fi
echo "fuzz: ${#harnesses[@]} harnesses, ${seconds} s each, no crash"
