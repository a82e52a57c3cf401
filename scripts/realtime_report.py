#!/usr/bin/env python3
"""The real-time figures of runs: frames lost to lag, pose latency, the
longest gap between poses, how fast chi is back under chi_T after each
stress onset, accuracy and CPU.

  scripts/realtime_report.py RUN_DIR... [--chi-t 95] [--json] [--markdown]

Each RUN_DIR is a `crvios run` folder (summary.json, frames.csv). Recovery
is read from the chi column of frames.csv and the run's sample period
(profile.json): a sample of 1 s or more is itself a 1 s mean; with shorter
samples the 1 s mean at a frame is the mean of the latest samples at the
frames of the second before it. For each onset of a stress window (stress_active 0 -> 1) the
recovery is the time from the onset to the first frame after it at which
the 1 s mean is under chi_T, once it has first gone over chi_T in that
window (a window it never crosses recovers in 0 s). The report gives the
largest recovery over the onsets of a run, and the highest 1 s mean inside
the stress windows.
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


def chi_means(rows, period_s):
    """(t_s, 1 s mean of chi) at each frame that has a resource sample.

    With samples of 1 s or longer the latest sample is itself the mean over
    its period. With shorter ones the mean is that of the latest samples
    seen at the frames of the second before (frames come at a steady rate,
    so this weighs each sample by the time it was the latest)."""
    out = []
    window = []
    for r in rows:
        if r.get("chi", "") == "":
            continue
        t = int(r["t_ns"]) * 1e-9
        chi = float(r["chi"])
        if period_s >= 1.0:
            out.append((t, chi))
            continue
        window.append((t, chi))
        while window and window[0][0] <= t - 1.0:
            window.pop(0)
        out.append((t, sum(c for _, c in window) / len(window)))
    return out


def recoveries(rows, chi_t, period_s):
    means = chi_means(rows, period_s)
    onsets = []
    prev = "0"
    for r in rows:
        s = r.get("stress_active", "0")
        if s == "1" and prev != "1":
            onsets.append(int(r["t_ns"]) * 1e-9)
        prev = s
    out = []
    peak = None
    stress_times = [int(r["t_ns"]) * 1e-9 for r in rows if r.get("stress_active") == "1"]
    if stress_times:
        inside = set(round(t, 6) for t in stress_times)
        vals = [m for t, m in means if round(t, 6) in inside]
        peak = max(vals) if vals else None
    for onset in onsets:
        crossed = False
        recovery = None
        for t, m in means:
            if t <= onset:
                continue
            if m >= chi_t:
                crossed = True
            elif crossed:
                recovery = t - onset
                break
            if t > onset + 8.0 and not crossed:
                recovery = 0.0
                break
        out.append(recovery if recovery is not None else (0.0 if not crossed else float("inf")))
    return onsets, out, peak


def report(run_dir, chi_t):
    with open(os.path.join(run_dir, "summary.json")) as f:
        s = json.load(f)
    rows = read_frames(run_dir)
    period = 1.0
    try:
        with open(os.path.join(run_dir, "profile.json")) as f:
            period = float(json.load(f).get("resources", {}).get("sample_period_s", 1.0))
    except (OSError, ValueError):
        pass
    onsets, rec, peak = recoveries(rows, chi_t, period)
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
        "peak_chi_1s": peak,
        "diverged": s.get("diverged"),
    }


COLUMNS = [("ATE (m)", "ate_m", 4), ("CPU %", "cpu_percent", 1), ("processed", "processed", 0),
           ("dropped", "dropped", 0), ("lost", "lost_lag", 0), ("p50 ms", "p50_ms", 1), ("p99 ms", "p99_ms", 1),
           ("max ms", "max_ms", 1), ("max gap s", "max_gap_s", 2), ("recovery s", "worst_recovery_s", 2),
           ("chi 1s max", "peak_chi_1s", 1)]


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
    if len(rows) >= 3:
        med = {k: statistics.median([r[k] for r in rows if r[k] is not None] or [float("nan")]) for _, k, _ in COLUMNS}
        cells = ["median"] + [fmt(med[k], d) for _, k, d in COLUMNS]
        print(("| " + " | ".join(cells) + " |") if args.markdown else "  ".join(f"{c:>10}" for c in cells))


if __name__ == "__main__":
    main()
