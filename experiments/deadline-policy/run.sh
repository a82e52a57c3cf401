#!/usr/bin/env bash
# Reproduces the runs of this record: every profile below on every render
# given, one run at a time (the virtual clock makes the outcome depend only
# on CPU times, but a neighbour on the other core still inflates those).
#
#   experiments/deadline-policy/run.sh OUT_DIR DATA_ROOT SEQ-sSEED...
#
# DATA_ROOT/SEQ-sSEED is a render, e.g. made by
#   crvios sim --trajectory shared/data/euroc/groundtruth/V1_02_medium.csv --seed 2 --duration 55 --out DATA_ROOT/V1_02-s2
# Run folders are OUT_DIR/<profile>-<SEQ>-s<seed>; summarize.py OUT_DIR makes the tables.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
crvios="${CRVIOS_BUILD_DIR:-$root/build}/bin/crvios"
out=$1 data=$2
shift 2
mkdir -p "$out"
for render in "$@"; do
  seed=${render##*-s}
  for est in msckf vins okvis; do
    profiles=("$root/profiles/$est-baseline-i3.json" "$root/profiles/$est-baseline-stress.json"
              "$root/profiles/$est-realtime-stress.json" "$root/profiles/$est-crvios-stress.json"
              "$root/profiles/$est-crvios-realtime-stress.json"
              "$here/profiles/$est-realtime-i3.json" "$here/profiles/$est-baseline-realtime-i3.json"
              "$here/profiles/$est-realtime-randomload-s$seed.json" "$here/profiles/$est-baseline-randomload-s$seed.json"
              "$root/profiles/$est-crvios-realtime-i3.json" "$root/profiles/$est-crvios-i3.json"
              "$root/profiles/$est-crvios-realtime-rpi4.json" "$root/profiles/$est-baseline-rpi4.json"
              "$root/profiles/$est-crvios-rpi4.json")
    for p in "${profiles[@]}"; do
      [ -f "$p" ] || continue
      dir="$out/$(basename "$p" .json)-$render"
      [ -f "$dir/summary.json" ] && grep -q '"status": "completed"' "$dir/summary.json" && continue
      "$crvios" run "$p" --dataset "$data/$render" --out "$dir" --quiet > "$dir.log" 2>&1 || echo "failed: $dir"
    done
  done
done
"$here/summarize.py" "$out"
