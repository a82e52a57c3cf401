#!/usr/bin/env bash
# One crvios run per render and setting, one at a time:
#   experiments/okvis-cost/scan.sh OUT_DIR PROFILE TAG 'ID=V ...' RENDER...
# e.g. scan.sh RUNS profiles/okvis.json it 'backend.max_iterations=10 backend.max_iterations=4' DATA/V1_02-s1
# Run folders are OUT_DIR/TAG-<render>-<value>, where <value> is the setting's value.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
crvios="${CRVIOS_BUILD_DIR:-$root/build}/bin/crvios"
out=$1 profile=$2 tag=$3 settings=$4
shift 4
mkdir -p "$out"
for render in "$@"; do
  for s in $settings; do
    dir="$out/$tag-$(basename "$render")-${s#*=}"
    [ -f "$dir/summary.json" ] && grep -q '"status": "completed"' "$dir/summary.json" && continue
    "$crvios" run "$profile" --quiet --dataset "$render" --out "$dir" --set "$s" > "$dir.log" 2>&1 || echo "failed: $dir"
  done
done
