#!/usr/bin/env bash
# The main job on a built-in default: renders a synthetic stereo-inertial
# EuRoC-format sequence (the "medium" preset), runs the msckf estimator on it
# with the baseline profile and with the CRVIOS adaptive profile, and prints
# accuracy and CPU usage of both.
#
#   scripts/demo.sh [OUT_DIR]          default: runs/demo
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out="${1:-$root/runs/demo}"
"$root/scripts/setup.sh"
crvios="$root/build/bin/crvios"

data="$out/sim-medium"
if [ ! -f "$data/mav0/imu0/data.csv" ]; then
  echo "== rendering a synthetic sequence into $data"
  "$crvios" sim --out "$data" --preset medium --duration 40 --seed 1
fi
for profile in msckf msckf-crvios; do
  echo "== crvios run profiles/$profile.json"
  "$crvios" run "$root/profiles/$profile.json" --dataset "$data" --out "$out/$profile"
done
echo "== results"
/usr/bin/python3 - "$out" <<'PY'
import json, sys, os
out = sys.argv[1]
print(f"{'profile':16s} {'ATE trans (m)':>14s} {'ATE rot (deg)':>14s} {'CPU %':>8s} {'processed':>10s} {'dropped':>8s} {'lost':>6s}")
for p in ("msckf", "msckf-crvios"):
    s = json.load(open(os.path.join(out, p, "summary.json")))
    print(f"{p:16s} {s.get('ate_trans_rmse_m', float('nan')):14.3f} {s.get('ate_rot_rmse_deg', float('nan')):14.2f} "
          f"{s['cpu_usage_percent']:8.1f} {s['frames_processed']:10d} {s['frames_dropped_policy']:8d} {s['frames_lost_lag']:6d}")
PY
echo "outputs in $out/<profile>/ (trajectory.tum, frames.csv, summary.json)"
