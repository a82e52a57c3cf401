#!/usr/bin/env bash
# Builds crvios and runs every test: the normal build (warnings as errors),
# then the unit tests, the conformance suite and the fuzz corpus replay again
# under AddressSanitizer + UndefinedBehaviorSanitizer.
#
#   scripts/test.sh            # everything
#   CRVIOS_SKIP_SANITIZE=1 scripts/test.sh   # normal build only
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
jobs=$(nproc)
# Each stage prints the seconds since the start, so a CI log shows where the time goes.
start=$SECONDS
stage() { echo "== [$((SECONDS - start)) s] $*"; }

# Line tables only (-g1): backtraces and sanitizer reports keep file:line, the
# build is a quarter to a third faster than with full DWARF.
stage "build (RelWithDebInfo, -Werror, -g1)"
CRVIOS_BUILD_DIR="$root/build" "$root/scripts/setup.sh" -DCRVIOS_WERROR=ON -DCRVIOS_DEBUG_INFO=lines
stage "tests"
ctest --test-dir "$root/build" --output-on-failure -j "$jobs"

if [ "${CRVIOS_SKIP_SANITIZE:-0}" != 1 ]; then
  stage "build (address + undefined sanitizers)"
  CRVIOS_BUILD_DIR="$root/build-asan" "$root/scripts/setup.sh" -DCRVIOS_WERROR=ON -DCRVIOS_SANITIZE=ON \
    -DCRVIOS_DEBUG_INFO=lines
  # LeakSanitizer needs ptrace, which some containers forbid: then it says so
  # here and the run goes on without leak checking rather than failing every test.
  leaks=1
  probe=$(ASAN_OPTIONS=detect_leaks=1 "$root/build-asan/bin/test_core" --test-case=no-such-case 2>&1) || {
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
    ctest --test-dir "$root/build-asan" --output-on-failure -j "$jobs" -L 'unit|conformance|fuzz'
fi
stage "done"
