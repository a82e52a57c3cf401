#!/usr/bin/env bash
# The periodic stress and its unstressed baseline, one run each per render:
#   experiments/pose-first-stress/run.sh OUT_DIR ESTIMATOR RENDER...
# Run folders are OUT_DIR/<ESTIMATOR>-realtime-stress-<render> and
# OUT_DIR/<ESTIMATOR>-baseline-i3-<render>; a completed one is kept.
# PROFILE_DIR (default profiles/) and STRESS_PROFILE (default
# <ESTIMATOR>-realtime-stress) pick other profiles.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
crvios="${CRVIOS_BUILD_DIR:-$root/build}/bin/crvios"
out=$1 estimator=$2
shift 2
profiles="${PROFILE_DIR:-$root/profiles}"
stress="${STRESS_PROFILE:-$estimator-realtime-stress}"
mkdir -p "$out"
for render in "$@"; do
  for profile in "$stress" "$estimator-baseline-i3"; do
    dir="$out/$estimator-${profile#$estimator-}-$(basename "$render")"
    [ -f "$dir/summary.json" ] && grep -q '"status": "completed"' "$dir/summary.json" && continue
    "$crvios" run "$profiles/$profile.json" --quiet --dataset "$render" --out "$dir" > "$dir.log" 2>&1 || echo "failed: $dir"
  done
done
