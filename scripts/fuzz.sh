#!/usr/bin/env bash
# Builds the libFuzzer harnesses (tests/fuzz) with clang, ASan and UBSan into
# build-fuzz/ and runs each for SECONDS (default 600), one after the other.
#
#   scripts/fuzz.sh [SECONDS] [HARNESS...]
#
# Each harness starts from its corpus in tests/fuzz/corpus/<harness>/ and
# writes what it finds to a scratch corpus, build-fuzz/corpus/<harness>/
# (the committed corpus is not touched: pick what is worth keeping and copy
# it there). Crash, leak and timeout inputs land in build-fuzz/findings/.
# Prints, per harness, exec/s, coverage (libFuzzer's cov: edges, ft:
# features), the scratch corpus size and the crash files.
#
# Environment: CRVIOS_FUZZ_BUILD_DIR (default build-fuzz), CRVIOS_FUZZ_JOBS
# (build jobs, default 1), CRVIOS_FUZZ_NICE (nice level of the fuzzers and
# the build, default 19), CLANG_VERSION (default 14).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
seconds=${1:-600}
shift || true
harnesses=("$@")
((${#harnesses[@]})) || harnesses=(profile euroc_csv trajectory sensor_yaml plugin_abi)
build=${CRVIOS_FUZZ_BUILD_DIR:-$root/build-fuzz}
jobs=${CRVIOS_FUZZ_JOBS:-1}
nice_level=${CRVIOS_FUZZ_NICE:-19}
clang_version=${CLANG_VERSION:-14}

for tool in "clang-$clang_version" "clang++-$clang_version"; do
  command -v "$tool" > /dev/null || { echo "fuzz.sh: $tool not found (apt-get install clang-$clang_version)" >&2; exit 2; }
done

launcher=()
if command -v ccache > /dev/null; then
  export CCACHE_BASEDIR="$root" CCACHE_NOHASHDIR=1
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
generator=()
[ -f "$build/CMakeCache.txt" ] || generator=(-G Ninja)
# fuzzer-no-link instruments every library for coverage; only the harness
# executables link libFuzzer's main (tests/fuzz/CMakeLists.txt).
cmake -S "$root" -B "$build" "${generator[@]}" "${launcher[@]}" \
  -DCMAKE_C_COMPILER="clang-$clang_version" -DCMAKE_CXX_COMPILER="clang++-$clang_version" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCRVIOS_SANITIZE=ON -DCRVIOS_FUZZ_LIBFUZZER=ON \
  -DCMAKE_C_FLAGS="-fsanitize=fuzzer-no-link" -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link" > /dev/null
targets=()
for h in "${harnesses[@]}"; do targets+=("fuzz_$h"); done
nice -n "$nice_level" cmake --build "$build" -j "$jobs" --target "${targets[@]}"

mkdir -p "$build/findings" "$build/logs"
# LeakSanitizer needs ptrace, which some containers forbid: probe it once
# and, where it cannot run, say so and fuzz without leak checks rather than
# report every input as a failure.
probe=$(ASAN_OPTIONS=detect_leaks=1 "$build/bin/fuzz_${harnesses[0]}" -runs=1 2>&1 < /dev/null || true)
detect_leaks=1
if grep -q "LeakSanitizer has encountered a fatal error" <<< "$probe"; then
  detect_leaks=0
  echo "fuzz.sh: LeakSanitizer does not work here (ptrace refused): leak detection skipped"
fi
export ASAN_OPTIONS="detect_leaks=$detect_leaks:abort_on_error=1:symbolize=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"

summary=()
status=0
for h in "${harnesses[@]}"; do
  scratch="$build/corpus/$h"
  findings="$build/findings/$h"
  mkdir -p "$scratch" "$findings"
  log="$build/logs/$h.log"
  echo "== $h: ${seconds}s (log $log)"
  set +e
  # The committed corpus is read (second folder), new inputs go to scratch.
  nice -n "$nice_level" "$build/bin/fuzz_$h" "$scratch" "$root/tests/fuzz/corpus/$h" \
    -max_total_time="$seconds" -max_len=16384 -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$findings/" > "$log" 2>&1
  rc=$?
  set -e
  last=$(grep -E '^#[0-9]+' "$log" | tail -1 || true)
  execs=$(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}' || true)
  rate=$(grep -E '^stat::average_exec_per_sec' "$log" | awk '{print $2}' || true)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<< "$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<< "$last")
  crashes=$(find "$findings" -type f | wc -l)
  line="$h: execs ${execs:-?}, ${rate:-?} exec/s, cov ${cov:-?}, ft ${ft:-?}, corpus $(find "$scratch" -type f | wc -l) files, crash/timeout/oom files $crashes (exit $rc)"
  echo "$line"
  find "$findings" -type f | sed 's/^/    /'
  summary+=("$line")
  [ "$rc" -eq 0 ] || status=1
done
echo "== summary"
printf '%s\n' "${summary[@]}"
exit "$status"
