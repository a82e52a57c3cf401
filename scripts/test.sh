#!/usr/bin/env bash
# Builds crvios and runs every test: the normal build (warnings as errors),
# then the unit tests and the conformance suite again under
# AddressSanitizer + UndefinedBehaviorSanitizer.
#
#   scripts/test.sh            # everything
#   CRVIOS_SKIP_SANITIZE=1 scripts/test.sh   # normal build only
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
jobs=$(nproc)

echo "== build (RelWithDebInfo, -Werror)"
CRVIOS_BUILD_DIR="$root/build" "$root/scripts/setup.sh" -DCRVIOS_WERROR=ON
echo "== tests"
ctest --test-dir "$root/build" --output-on-failure -j "$jobs"

if [ "${CRVIOS_SKIP_SANITIZE:-0}" != 1 ]; then
  echo "== build (address + undefined sanitizers)"
  CRVIOS_BUILD_DIR="$root/build-asan" "$root/scripts/setup.sh" -DCRVIOS_WERROR=ON -DCRVIOS_SANITIZE=ON
  echo "== unit tests and conformance suite under sanitizers"
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir "$root/build-asan" --output-on-failure -j "$jobs" -L 'unit|conformance'
fi
