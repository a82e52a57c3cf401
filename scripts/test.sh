#!/usr/bin/env bash
# Builds crvios and runs every test: the normal build (GCC, warnings as
# errors) with all tests, then the unit tests, the conformance suite and the
# fuzz corpus replay again under AddressSanitizer + UndefinedBehaviorSanitizer.
#
#   scripts/test.sh            # everything
#   CRVIOS_SKIP_SANITIZE=1 scripts/test.sh   # normal build only
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
jobs=$(nproc)
# Each stage prints the seconds since the start, so a CI log shows where the time goes.
start=$SECONDS
stage() { echo "== [$((SECONDS - start)) s] $*"; }

# Both builds are unity builds (a target's sources compiled a batch at a time,
# each header parsed and each template instantiated once per batch): half the
# compile time on two cores. Line tables only (-g1): backtraces and sanitizer
# reports keep file:line.
common=(-DCRVIOS_WERROR=ON -DCRVIOS_DEBUG_INFO=lines -DCMAKE_UNITY_BUILD=ON)
sanitize=1
[ "${CRVIOS_SKIP_SANITIZE:-0}" != 1 ] || sanitize=0
# clang for the sanitizer build: it compiles instrumented code in about half
# GCC's time (measured in the closing note of issue 13), and its ASan/UBSan
# are the reference implementations. Installed with the other packages.
extra=()
((sanitize)) && extra=(clang-14 libclang-rt-14-dev)

stage "build (GCC, RelWithDebInfo, -Werror, -g1, unity)"
CRVIOS_EXTRA_PACKAGES="${extra[*]}" CRVIOS_BUILD_DIR="$root/build" "$root/scripts/setup.sh" "${common[@]}"
# The short sequences the estimator tests render: rendered once, by the
# normal run, and copied from here by both runs (tests/support/src/sequences.cpp).
export CRVIOS_TEST_SEQUENCE_CACHE="$root/build/test-sequences"
rm -rf "$CRVIOS_TEST_SEQUENCE_CACHE"
stage "tests"
ctest --test-dir "$root/build" --output-on-failure -j "$jobs"

if ((sanitize)); then
  # Only what the sanitizer run tests: the ROS node and bag reader are tested
  # by the normal build alone.
  asan="$root/build-clang-asan"
  stage "build (clang, address + undefined sanitizers, unity)"
  CRVIOS_BUILD_DIR="$asan" "$root/scripts/setup.sh" "${common[@]}" -DCRVIOS_SANITIZE=ON -DCRVIOS_ROS=OFF \
    -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14
  # LeakSanitizer needs ptrace, which some containers forbid: then it says so
  # here and the run goes on without leak checking rather than failing every test.
  leaks=1
  probe=$(ASAN_OPTIONS=detect_leaks=1 "$asan/bin/test_core" --test-case=no-such-case 2>&1) || {
    if grep -q "LeakSanitizer has encountered a fatal error" <<< "$probe"; then
      echo "== LeakSanitizer SKIPPED: it cannot run in this environment (ptrace forbidden?); ASan and UBSan still run"
      leaks=0
    else
      echo "$probe" >&2
      exit 1
    fi
  }
  stage "unit tests, conformance suite and fuzz corpus replay under sanitizers (leak checking: $([ $leaks = 1 ] && echo on || echo off))"
  ASAN_OPTIONS=detect_leaks=$leaks UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir "$asan" --output-on-failure -j "$jobs" -L 'unit|conformance|fuzz'
fi
stage "done"
