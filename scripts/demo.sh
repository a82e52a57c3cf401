#!/usr/bin/env bash
# The main job on a built-in default: renders a synthetic stereo-inertial
# EuRoC-format sequence (30 s of the "medium" preset), runs the msckf
# estimator on it with the baseline profile (profiles/msckf.json) and with the
# CRVIOS adaptive profile (profiles/msckf-crvios.json, real-time player), and
# prints accuracy and CPU usage of both; then runs the baseline and the
# deadline policy under periodic stress (profiles/msckf-baseline-stress.json,
# profiles/msckf-realtime-stress.json), prints frames lost and pose latency
# beside accuracy and CPU, and draws each run's pictures with crvios plot. The sequence is rendered once and
# reused by later runs until the simulator's sources change.
#
#   scripts/demo.sh [OUT_DIR]          default: runs/demo
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out="${1:-$root/runs/demo}"
"$root/scripts/setup.sh"
crvios="${CRVIOS_BUILD_DIR:-$root/build}/bin/crvios"  # where setup.sh built it

data="$out/sim-medium"
# A sequence rendered by an older simulator is rendered again: the key is a
# hash of the simulator's sources and the render command.
render=(sim --out "$data" --preset medium --duration 30 --seed 1)
key=$(cd "$root" && { cat host/src/sim/*.cpp host/include/crvios/host/sim/*.hpp; echo "${render[*]}"; } | sha1sum | cut -d' ' -f1)
if [ ! -f "$data/mav0/imu0/data.csv" ] || [ "$(cat "$data/.model-key" 2>/dev/null)" != "$key" ]; then
  [ -d "$data" ] && echo "== $data was rendered by another simulator version: rendering it again"
  echo "== rendering a synthetic sequence into $data"
  rm -rf "$data"
  "$crvios" "${render[@]}"
  echo "$key" > "$data/.model-key"
fi
for profile in msckf msckf-crvios; do
  echo "== crvios run profiles/$profile.json"
  "$crvios" run "$root/profiles/$profile.json" --dataset "$data" --out "$out/$profile"
done
echo "== results"
/usr/bin/python3 - "$out" <<'PY'
import json, sys, os
out = sys.argv[1]
rows = {}
print(f"{'profile':14s} {'ATE trans (m)':>13s} {'ATE rot (deg)':>13s} {'CPU %':>7s} {'processed':>9s} {'dropped':>7s} {'lost':>5s}")
for p in ("msckf", "msckf-crvios"):
    s = json.load(open(os.path.join(out, p, "summary.json")))
    rows[p] = s
    print(f"{p:14s} {s.get('ate_trans_rmse_m', float('nan')):13.3f} {s.get('ate_rot_rmse_deg', float('nan')):13.2f} "
          f"{s['cpu_usage_percent']:7.1f} {s['frames_processed']:9d} {s['frames_dropped_policy']:7d} {s['frames_lost_lag']:5d}")
b, c = rows["msckf"], rows["msckf-crvios"]
if b["cpu_usage_percent"] > 0:
    change = 100 * (1 - c['cpu_usage_percent'] / b['cpu_usage_percent'])
    print(f"\nCRVIOS used {abs(change):.0f} % {'less' if change >= 0 else 'more'} CPU than the baseline "
          f"on this {b['sequence_seconds']:.0f} s sequence.")
print("""
  msckf         baseline: the stereo MSCKF with fixed parameters, every frame processed (offline player)
  msckf-crvios  the same estimator adapted online by the CRVIOS policies (real-time player)
  ATE           absolute trajectory error against the sequence's ground truth, RMSE after posyaw alignment
  CPU %         process CPU seconds / sequence seconds x 100 (100 = one core busy)
  dropped       frames the policies chose to skip;  lost: frames that arrived while the estimator was busy""")
PY
# A pose on time under load: the baseline and the deadline policy on the same
# sequence, in the real-time player on the virtual clock of an emulated i3
# whose core others take 88 % of from 15 s to 23 s.
for profile in msckf-baseline-stress msckf-realtime-stress; do
  echo "== crvios run profiles/$profile.json"
  "$crvios" run "$root/profiles/$profile.json" --dataset "$data" --out "$out/$profile"
  "$crvios" plot "$out/$profile" --out "$out/$profile/plots" > /dev/null
done
echo "== under periodic stress (88 % of the estimator's core for 8 s from 15 s)"
/usr/bin/python3 "$root/scripts/realtime_report.py" "$out/msckf-baseline-stress" "$out/msckf-realtime-stress"
cat <<'TXT'
  lost         frames that arrived while 3 waited for the estimator (never processed)
  p50/p99/max  pose latency: from a frame's arrival to its pose, on the emulated board
  recovery s   from the stress onset until the 1 s mean of chi is back under chi_T = 95 %
               ("never": not within the window)
TXT
echo "outputs in $out/<profile>/ (trajectory.tum, frames.csv, summary.json)"
echo "pictures in $out/<profile>/plots/ (trajectory.png, errors.png, adaptation.png: features, chi, drops, latency)"
