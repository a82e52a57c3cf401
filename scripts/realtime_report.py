#!/usr/bin/env python3
"""The real-time figures of runs: frames lost to lag, pose latency, the
longest gap between poses, how fast chi is back under chi_T after each
stress onset, accuracy and CPU.

  scripts/realtime_report.py RUN_DIR... [--chi-t 95] [--json] [--markdown]

Each RUN_DIR is a `crvios run` folder (summary.json, frames.csv). Recovery
is read from the chi column of frames.csv: every change of value is a new
resource sample, which covers the time since the previous one; the 1 s mean
at a sample is the time-weighted mean of the samples covering the second
before it. For each onset of a stress window (stress_active 0 -> 1) the
recovery is the time from the onset to the first sample after it whose 1 s
mean is under chi_T, once chi has first gone over chi_T in that window (a
window chi never crosses recovers in 0 s). The report gives the largest
recovery over the onsets of a run.
"""
import argparse
import csv
import json
import os
import statistics
import sys


def read_frames(run_dir):
    path = os.path.join(run_dir, "frames.csv")
    try:
        with open(path, newline="") as f:
            return list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"realtime_report: {path}: {e.strerror}")


def samples_of(rows):
    """(t_s, chi) of each resource sample seen in frames.csv, in time order."""
    out = []
    for r in rows:
        chi = r.get("chi", "")
        if chi == "":
            continue
        value = float(chi)
        if not out or out[-1][1] != value:
            out.append((int(r["t_ns"]) * 1e-9, value))
    return out


def mean_over_second(samples, k):
    """Time-weighted mean of the samples covering the second before sample k."""
    t_end = samples[k][0]
    t_start = t_end - 1.0
    total = weight = 0.0
    j = k
    while j > 0 and samples[j][0] > t_start:
        lo = max(samples[j - 1][0], t_start)
        w = samples[j][0] - lo
        total += w * samples[j][1]
        weight += w
        j -= 1
    return total / weight if weight > 0 else samples[k][1]


def recoveries(rows, chi_t):
    samples = samples_of(rows)
    onsets = []
    prev = "0"
    for r in rows:
        s = r.get("stress_active", "0")
        if s == "1" and prev != "1":
            onsets.append(int(r["t_ns"]) * 1e-9)
        prev = s
    out = []
    for onset in onsets:
        crossed = False
        recovery = None
        for k, (t, chi) in enumerate(samples):
            if t <= onset:
                continue
            m = mean_over_second(samples, k)
            if m >= chi_t:
                crossed = True
            elif crossed:
                recovery = t - onset
                break
            if t > onset + 8.0 and not crossed:
                recovery = 0.0
                break
        out.append(recovery if recovery is not None else (0.0 if not crossed else float("inf")))
    return onsets, out


def report(run_dir, chi_t):
    with open(os.path.join(run_dir, "summary.json")) as f:
        s = json.load(f)
    rows = read_frames(run_dir)
    onsets, rec = recoveries(rows, chi_t)
    lat = s.get("pose_latency", {})
    return {
        "run": run_dir,
        "ate_m": s.get("ate_trans_rmse_m"),
        "cpu_percent": s.get("cpu_usage_percent"),
        "processed": s.get("frames_processed"),
        "dropped": s.get("frames_dropped_policy"),
        "lost_lag": s.get("frames_lost_lag"),
        "p50_ms": lat.get("p50_ms"),
        "p99_ms": lat.get("p99_ms"),
        "max_ms": lat.get("max_ms"),
        "max_gap_s": lat.get("max_pose_gap_s"),
        "onsets": len(onsets),
        "worst_recovery_s": max(rec) if rec else None,
        "diverged": s.get("diverged"),
    }


COLUMNS = [("ATE (m)", "ate_m", 4), ("CPU %", "cpu_percent", 1), ("processed", "processed", 0),
           ("dropped", "dropped", 0), ("lost", "lost_lag", 0), ("p50 ms", "p50_ms", 1), ("p99 ms", "p99_ms", 1),
           ("max ms", "max_ms", 1), ("max gap s", "max_gap_s", 2), ("recovery s", "worst_recovery_s", 2)]


def fmt(v, digits):
    if v is None:
        return "-"
    if isinstance(v, float) and v == float("inf"):
        return "never"
    return f"{v:.{digits}f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="run folders")
    ap.add_argument("--chi-t", type=float, default=95.0, help="chi_T of the recovery criterion (default 95)")
    ap.add_argument("--json", action="store_true", help="one JSON object per run")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    rows = [report(r, args.chi_t) for r in args.runs]
    if args.json:
        for r in rows:
            print(json.dumps(r))
        return
    head = ["run"] + [c for c, _, _ in COLUMNS]
    if args.markdown:
        print("| " + " | ".join(head) + " |")
        print("|" + "|".join(["---"] * len(head)) + "|")
    else:
        print("  ".join(f"{h:>10}" for h in head))
    for r in rows:
        cells = [os.path.basename(os.path.normpath(r["run"]))] + [fmt(r[k], d) for _, k, d in COLUMNS]
        if args.markdown:
            print("| " + " | ".join(cells) + " |")
        else:
            print("  ".join(f"{c:>10}" for c in cells))
    if len(rows) > 1:
        med = {k: statistics.median([r[k] for r in rows if r[k] is not None] or [float("nan")]) for _, k, _ in COLUMNS}
        cells = ["median"] + [fmt(med[k], d) for _, k, d in COLUMNS]
        print(("| " + " | ".join(cells) + " |") if args.markdown else "  ".join(f"{c:>10}" for c in cells))


if __name__ == "__main__":
    main()
