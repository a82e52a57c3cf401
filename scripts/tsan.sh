#!/usr/bin/env bash
# The player's threads (reader, estimator, resource monitor, stress) under
# ThreadSanitizer, end to end: builds the host, msckf and the three policies
# with -fsanitize=thread into build-tsan (CRVIOS_TSAN_BUILD_DIR), renders a
# short clean sequence and runs it in the real-time player on the wall clock
# with the periodic stress, then the offline player. Exits non-zero on any
# ThreadSanitizer report (halt_on_error) or a failed run.
#
#   scripts/tsan.sh [SECONDS]   sequence length, default 20
#
# Not part of scripts/test.sh: a ThreadSanitizer build of the host and a
# plugin costs about as much as the ASan build, which CI's time budget does
# not leave room for twice.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
seconds="${1:-20}"
build="${CRVIOS_TSAN_BUILD_DIR:-$root/build-tsan}"
generator=()
[ -f "$build/CMakeCache.txt" ] || generator=(-G Ninja)
launcher=()
command -v ccache > /dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
cmake -S "$root" -B "$build" "${generator[@]}" "${launcher[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCRVIOS_SANITIZE_THREAD=ON -DCRVIOS_BUILD_TESTS=OFF > /dev/null
cmake --build "$build" -j"${CRVIOS_JOBS:-2}" --target crvios msckf region_init agility_dropper delta_thresholds

work="$build/tsan-run"
rm -rf "$work"
mkdir -p "$work"
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$root/scripts/tsan.supp ${TSAN_OPTIONS:-}"
crvios="$build/bin/crvios"
# The sequence is rendered by the normal build when there is one: the
# renderer is not what is checked, and instrumented it renders at 0.4 frames/s.
render="$crvios"
[ -x "$root/build/bin/crvios" ] && render="$root/build/bin/crvios"
"$render" sim --clean --preset medium --duration "$seconds" --seed 3 --out "$work/seq" --threads 1 > "$work/sim.log"
# msckf with the three policies in real time on the wall clock, with this
# machine's CPU monitored and loaded by stress threads: reader, estimator,
# monitor and stress threads all run concurrently. (Under ThreadSanitizer
# the estimator is several times slower, so frames are lost to lag: that is
# the point, the queue's full path runs too.)
/usr/bin/python3 - "$root/profiles/msckf-crvios-stress.json" "$work/tsan-profile.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
p["name"] = "tsan-msckf-crvios-wall"
p["resources"] = {"mode": "proc", "sample_period_s": 0.5, "core": -1,
                  "stress": {"start_s": 3, "period_s": 8, "duration_s": 3, "load_percent": 50, "method": "threads"}}
p["player"] = {"mode": "realtime", "rate": 1.0, "queue_size": 3, "clock": "wall"}
json.dump(p, open(sys.argv[2], "w"), indent=2)
PY
"$crvios" run "$work/tsan-profile.json" --dataset "$work/seq" --out "$work/stress" --quiet 2>&1 | tee "$work/stress.log"
"$crvios" run "$root/profiles/msckf-crvios.json" --dataset "$work/seq" --out "$work/offline" --quiet 2>&1 |
  tee "$work/offline.log"
echo "tsan.sh: no ThreadSanitizer report; runs in $work"
