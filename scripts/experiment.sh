#!/usr/bin/env bash
# The CRVIOS experiment of issue 5 (the paper's Section V on our synthetic
# sequences): msckf baseline vs CRVIOS on the same emulated board (i3-4010U,
# Raspberry Pi 4B; offline player, resources mode virtual), and the
# periodic-stress pair in the real-time player on the virtual clock. Prints
# the table in the paper's layout and the stress criteria, and plots the
# adaptation (Fig. 4-5).
#
#   scripts/experiment.sh OUT_DIR SEQUENCE_DIR...
#     SEQUENCE_DIR  EuRoC-format folders with ground truth, made by
#                   `crvios sim --trajectory <real EuRoC ground truth> [--seed N]`.
#                   Folders named NAME-sN (the same trajectory, seed N) are
#                   repeated runs of NAME: the table shows their medians.
#   CRVIOS=path/to/crvios overrides the executable (default build/bin/crvios);
#   ESTIMATOR=vins or ESTIMATOR=okvis runs that estimator's profiles instead of msckf's.
#   SKIP_STRESS=1 leaves the stress runs out; SKIP_DONE=1 keeps runs whose
#   summary.json says complete.
#
# Runs one at a time. Every number comes from CPU time (the process's, and
# the estimator thread's per frame for the emulated board), which other load
# on this machine inflates (shared caches, SMT siblings): run it idle.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
if [ "$#" -lt 2 ]; then
  echo "usage: scripts/experiment.sh OUT_DIR SEQUENCE_DIR..." >&2
  echo "  e.g. build/bin/crvios sim --trajectory ../shared/data/euroc/groundtruth/V1_02_medium.csv --out sim/V1_02" >&2
  exit 2
fi
out="$1"
shift
sequences=("$@")
crvios="${CRVIOS:-$root/build/bin/crvios}"
est="${ESTIMATOR:-msckf}"  # profiles/<est>-{baseline,crvios}-{i3,rpi4,stress}.json
mkdir -p "$out"

for p in ${est}-baseline-i3 ${est}-crvios-i3 ${est}-baseline-rpi4 ${est}-crvios-rpi4 ${est}-baseline-stress \
         ${est}-crvios-stress; do
  "$crvios" profile check "$root/profiles/$p.json" > /dev/null
done

run() {  # profile sequence_dir
  local name
  name="$1-$(basename "$2")"
  if [ "${SKIP_DONE:-0}" = 1 ] && grep -q '"complete": true' "$out/$name/summary.json" 2> /dev/null; then
    return
  fi
  echo "== $name"
  "$crvios" run "$root/profiles/$1.json" --dataset "$2" --out "$out/$name" 2>&1 | tail -3
}

profiles=(${est}-baseline-i3 ${est}-crvios-i3 ${est}-baseline-rpi4 ${est}-crvios-rpi4)
[ "${SKIP_STRESS:-0}" = 1 ] || profiles+=(${est}-baseline-stress ${est}-crvios-stress)
for seq in "${sequences[@]}"; do
  for p in "${profiles[@]}"; do run "$p" "$seq"; done
done

table() {  # board
  local args=()
  for seq in "${sequences[@]}"; do
    local s
    s=$(basename "$seq")
    args+=("${s%-s[0-9]*}=$out/${est}-baseline-$1-$s,$out/${est}-crvios-$1-$s")
  done
  echo
  echo "## $1 (${est} baseline vs CRVIOS)"
  /usr/bin/python3 "$root/scripts/crvios_table.py" --markdown "${args[@]}" ${2:-}
}
table i3
table rpi4
if [ "${SKIP_STRESS:-0}" != 1 ]; then
  table stress --stress
  for seq in "${sequences[@]}"; do
    s=$(basename "$seq")
    /usr/bin/python3 "$root/scripts/plot_adaptation.py" "$out/${est}-crvios-stress-$s" \
      --baseline "$out/${est}-baseline-stress-$s" --out "$out/adaptation-stress-$s.png" \
      --title "${est} + CRVIOS, emulated i3-4010U, periodic stress, $s"
  done
fi
for seq in "${sequences[@]}"; do
  s=$(basename "$seq")
  /usr/bin/python3 "$root/scripts/plot_adaptation.py" "$out/${est}-crvios-i3-$s" --out "$out/adaptation-i3-$s.png" \
    --title "${est} + CRVIOS, emulated i3-4010U, $s"
done
