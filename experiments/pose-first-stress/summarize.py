#!/usr/bin/env python3
"""The stress criterion per render and in the median, from run.sh's folders:

  experiments/pose-first-stress/summarize.py OUT_DIR ESTIMATOR [--stress NAME] [--baseline-dir DIR]

For each render with both runs: frames lost to lag, p99 and max pose
latency (ms), the RMSE ratio to the unstressed baseline, the highest 1 s
mean of chi in a stress window, the worst recovery (s) and the frames
whose pose went out before the back-end work. Then the medians and ranges.
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys

here = os.path.dirname(os.path.abspath(__file__))
report = os.path.join(here, "..", "..", "scripts", "realtime_report.py")


def figures(run_dir):
    out = subprocess.run([sys.executable, report, run_dir, "--json"], capture_output=True, text=True, check=True)
    data = json.loads(out.stdout)
    return data[0] if isinstance(data, list) else data


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("estimator")
    ap.add_argument("--stress", default=None, help="stress profile name (default ESTIMATOR-realtime-stress)")
    ap.add_argument("--baseline-dir", default=None, help="where the baseline runs are (default OUT)")
    a = ap.parse_args()
    stress = (a.stress or f"{a.estimator}-realtime-stress")[len(a.estimator) + 1:]
    base_dir = a.baseline_dir or a.out
    prefix = f"{a.estimator}-{stress}-"
    rows = []
    for name in sorted(os.listdir(a.out)):
        if not name.startswith(prefix) or name.endswith(".log"):
            continue
        render = name[len(prefix):]
        run = os.path.join(a.out, name)
        base = os.path.join(base_dir, f"{a.estimator}-baseline-i3-{render}")
        if not (os.path.exists(os.path.join(run, "summary.json")) and os.path.exists(os.path.join(base, "summary.json"))):
            continue
        x, b = figures(run), figures(base)
        if x["ate_m"] is None or b["ate_m"] is None:
            continue
        with open(os.path.join(run, "frames.csv"), newline="") as f:
            first = sum(1 for r in csv.DictReader(f) if r.get("pose_first") == "1")
        rows.append((render, x["lost_lag"], x["p99_ms"], x["max_ms"], x["ate_m"] / b["ate_m"], x["peak_chi_1s"],
                     x["worst_recovery_s"], first, b["ate_m"]))
    print(f"| render | lost | p99 ms | max ms | RMSE ratio | chi 1 s max | recovery s | poses first | baseline RMSE m |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r[0]} | {r[1]} | {r[2]:.0f} | {r[3]:.0f} | {r[4]:.2f} | {r[5]:.1f} | {r[6]:.2f} | {r[7]} | {r[8]:.4f} |")
    if not rows:
        sys.exit("summarize: no render with both runs")
    med = lambda k: statistics.median(r[k] for r in rows)
    rng = lambda k: f"{min(r[k] for r in rows):g}-{max(r[k] for r in rows):g}"
    print(f"\n{len(rows)} renders. Medians (range): lost {med(1):g} ({rng(1)}), p99 {med(2):.0f} ms "
          f"({min(r[2] for r in rows):.0f}-{max(r[2] for r in rows):.0f}), RMSE ratio {med(4):.3f} "
          f"({min(r[4] for r in rows):.2f}-{max(r[4] for r in rows):.2f}), chi max {med(5):.1f} "
          f"(up to {max(r[5] for r in rows):.1f}); runs within +15 %: {sum(1 for r in rows if r[4] <= 1.15)} of {len(rows)}")


if __name__ == "__main__":
    main()
