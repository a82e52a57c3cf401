#!/usr/bin/python3
"""Tables of the time-offset runs: ATE, its ratio to the same estimator and
mode on the synchronized render, the final t_d, when t_d came within 1 ms
of the truth, and the estimator's mean CPU per frame; then medians over seeds.

  summarize.py RUNS_DIR

Run folders are `crvios run --out` folders named EST-MODE-OFFSET-sSEED
(with the run's output beside them as EST-MODE-OFFSET-sSEED.log),
e.g. vins-online-p20-s1: OFFSET is the render's --time-offset-ms (p20 =
+20, m20 = -20, 0), so the true t_d is -OFFSET ms (t_imu = t_cam + t_d).
"""
import csv
import json
import os
import re
import statistics
import sys

NAME = re.compile(r"^(?P<est>[a-z]+)-(?P<mode>[a-z]+)-(?P<off>p20|m20|0)-s(?P<seed>\d+)$")
OFFSET_MS = {"p20": 20.0, "m20": -20.0, "0": 0.0}


def read_csv(path):
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return list(csv.DictReader(f))


def run_row(path, true_td_ms):
    s = json.load(open(os.path.join(path, "summary.json")))
    frames = read_csv(os.path.join(path, "frames.csv"))
    cpu = [int(r["frame_cpu_ns"]) for r in frames if r.get("frame_cpu_ns") not in (None, "")]
    out = {"ate": s.get("ate_trans_rmse_m"), "cpu_ms": 1e-6 * sum(cpu) / max(1, len(cpu)), "td": None, "conv": None}
    cal = read_csv(os.path.join(path, "calibration.csv"))
    if cal and cal[-1]["time_offset_estimated"] == "1":
        out["td"] = float(cal[-1]["time_offset_ms"])
        # Counted from the run's first frame; None: not within 1 ms at the end.
        t0 = int(frames[0]["t_ns"]) if frames else int(cal[0]["t_ns"])
        start = None
        for r in cal:
            if abs(float(r["time_offset_ms"]) - true_td_ms) < 1.0:
                if start is None:
                    start = 1e-9 * (int(r["t_ns"]) - t0)
            else:
                start = None
        out["conv"] = start
    return out


def fmt(v, spec):
    return "" if v is None else format(v, spec)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    root = sys.argv[1]
    runs = {}
    for name in sorted(os.listdir(root)):
        m = NAME.match(name)
        log = os.path.join(root, name + ".log")
        # Finished runs only: crvios prints its cpu line last.
        if not m or not os.path.exists(log) or "cpu:" not in open(log).read():
            continue
        key = (m["est"], m["mode"], m["off"], int(m["seed"]))
        runs[key] = run_row(os.path.join(root, name), -OFFSET_MS[m["off"]])
    print("| estimator | t_d mode | render offset (ms) | seed | ATE posyaw (m) | / same mode at 0 ms | / held at 0 ms | final t_d (ms) | within 1 ms from (s) | CPU/frame (ms) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    groups = {}
    for (est, mode, off, seed), r in sorted(runs.items()):
        zero = runs.get((est, mode, "0", seed))
        held = runs.get((est, "held", "0", seed))
        ratio = r["ate"] / zero["ate"] if zero and zero["ate"] and r["ate"] is not None else None
        ratio_held = r["ate"] / held["ate"] if held and held["ate"] and r["ate"] is not None else None
        conv = "never" if r["td"] is not None and r["conv"] is None else fmt(r["conv"], ".1f")
        print(f"| {est} | {mode} | {OFFSET_MS[off]:+.0f} | {seed} | {fmt(r['ate'], '.4f')} | {fmt(ratio, '.2f')} | {fmt(ratio_held, '.2f')} | "
              f"{fmt(r['td'], '.2f')} | {conv} | {r['cpu_ms']:.2f} |")
        groups.setdefault((est, mode, off), []).append((r, ratio, ratio_held))
    print()
    print("| estimator | t_d mode | render offset (ms) | seeds | ATE median (m) | / same mode at 0 ms, median | / held at 0 ms, median | final t_d median (ms) | within 1 ms from, median (s) | CPU/frame median (ms) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    med = lambda xs: statistics.median(xs) if xs else None
    for (est, mode, off), rs in sorted(groups.items()):
        ates = [r["ate"] for r, _, _ in rs if r["ate"] is not None]
        ratios = [q for _, q, _ in rs if q is not None]
        ratios_held = [q for _, _, q in rs if q is not None]
        tds = [r["td"] for r, _, _ in rs if r["td"] is not None]
        convs = [r["conv"] for r, _, _ in rs if r["conv"] is not None]
        never = sum(1 for r, _, _ in rs if r["td"] is not None and r["conv"] is None)
        conv = fmt(med(convs), ".1f") + (f" ({never} never)" if never else "")
        print(f"| {est} | {mode} | {OFFSET_MS[off]:+.0f} | {len(rs)} | {fmt(med(ates), '.4f')} | {fmt(med(ratios), '.2f')} | "
              f"{fmt(med(ratios_held), '.2f')} | {fmt(med(tds), '.2f')} | {conv} | {med([r['cpu_ms'] for r, _, _ in rs]):.2f} |")


if __name__ == "__main__":
    main()
