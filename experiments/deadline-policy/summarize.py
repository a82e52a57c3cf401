#!/usr/bin/env python3
"""The tables of this record from a folder of run folders named
<profile>-<SEQ>-s<seed> (as run.sh writes them).

  experiments/deadline-policy/summarize.py RUNS_DIR [--csv runs.csv]

Per estimator and sequence, medians over the seeds found of: translation
RMSE (posyaw) and its ratio to the same render's unstressed baseline
(<estimator>-baseline-i3), frames lost to lag, p99 pose latency, the worst
chi recovery after an onset and the highest 1 s mean of chi in the stress
windows (scripts/realtime_report.py), and CPU %.
"""
import argparse
import csv
import os
import re
import statistics
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
import realtime_report  # noqa: E402

NAME = re.compile(r"^(?P<profile>.+)-(?P<seq>V\d_\d\d)-s(?P<seed>\d+)$")
GROUPS = [
    ("stress", ["baseline-stress", "crvios-stress", "realtime-stress", "crvios-realtime-stress"]),
    ("no load", ["baseline-realtime-i3", "realtime-i3"]),
    ("random load", ["baseline-randomload", "realtime-randomload"]),
    ("i3", ["crvios-i3", "crvios-realtime-i3"]),
    ("rpi4", ["baseline-rpi4", "crvios-rpi4", "crvios-realtime-rpi4"]),
    ("real load (stress-ng)", ["baseline-stressng", "realtime-stressng"]),
]


def collect(root):
    runs = {}
    for d in sorted(os.listdir(root)):
        m = NAME.match(d)
        path = os.path.join(root, d)
        if not m or not os.path.isfile(os.path.join(path, "summary.json")):
            continue
        profile = re.sub(r"-s\d+$", "", m["profile"]) if "randomload" in m["profile"] else m["profile"]
        est, _, variant = profile.partition("-")
        try:
            r = realtime_report.report(path, 95.0)
        except (OSError, ValueError, KeyError):
            continue
        if r["ate_m"] is None:
            continue
        runs.setdefault(est, {}).setdefault(m["seq"], {}).setdefault(variant, {})[int(m["seed"])] = r
    return runs


def med(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def fmt(v, digits):
    if v is None:
        return "-"
    if v == float("inf"):
        return "never"
    return f"{v:.{digits}f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs")
    ap.add_argument("--csv", help="also write one row per run to this file (run folder names only)")
    a = ap.parse_args()
    runs = collect(a.runs)
    if a.csv:
        keys = ["ate_m", "cpu_percent", "processed", "dropped", "lost_lag", "p50_ms", "p99_ms", "max_ms",
                "max_gap_s", "onsets", "worst_recovery_s", "peak_chi_1s", "diverged"]
        with open(a.csv, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["run", "estimator", "sequence", "seed", "profile"] + keys)
            for est in sorted(runs):
                for seq in sorted(runs[est]):
                    for variant in sorted(runs[est][seq]):
                        for seed, r in sorted(runs[est][seq][variant].items()):
                            w.writerow([os.path.basename(os.path.normpath(r["run"])), est, seq, seed,
                                        f"{est}-{variant}"] + [r[k] for k in keys])
    head = ["estimator", "sequence", "profile", "seeds", "ATE m", "ATE / unstressed", "lost", "p99 ms", "max gap s",
            "recovery s", "chi 1s max", "CPU %", "CPU / baseline"]
    for title, variants in GROUPS:
        print(f"\n### {title}\n")
        print("| " + " | ".join(head) + " |")
        print("|" + "|".join(["---"] * len(head)) + "|")
        for est in sorted(runs):
            for seq in sorted(runs[est]):
                by = runs[est][seq]
                reference = by.get("baseline-i3", {})
                cpu_ref_name = {"rpi4": "baseline-rpi4", "i3": "baseline-i3", "no load": "baseline-realtime-i3",
                                "random load": "baseline-randomload",
                                "real load (stress-ng)": "baseline-stressng"}.get(title, "baseline-stress")
                cpu_ref = by.get(cpu_ref_name, {})
                for v in variants:
                    seeds = sorted(by.get(v, {}))
                    if not seeds:
                        continue
                    rs = [by[v][s] for s in seeds]
                    ratios = [by[v][s]["ate_m"] / reference[s]["ate_m"] for s in seeds if s in reference]
                    cpu = [by[v][s]["cpu_percent"] / cpu_ref[s]["cpu_percent"] for s in seeds
                           if s in cpu_ref and cpu_ref[s]["cpu_percent"]]
                    cells = [est, seq, v, ",".join(map(str, seeds)), fmt(med(r["ate_m"] for r in rs), 4),
                             fmt(med(ratios), 3), fmt(med(r["lost_lag"] for r in rs), 0),
                             fmt(med(r["p99_ms"] for r in rs), 1), fmt(med(r["max_gap_s"] for r in rs), 2),
                             fmt(max((r["worst_recovery_s"] for r in rs if r["worst_recovery_s"] is not None),
                                     default=None), 2),
                             fmt(max((r["peak_chi_1s"] for r in rs if r["peak_chi_1s"] is not None), default=None), 1),
                             fmt(med(r["cpu_percent"] for r in rs), 1), fmt(med(cpu), 3)]
                    print("| " + " | ".join(cells) + " |")
    print("\nmedians over the seeds listed; lost: median per run; recovery and chi 1s max: the worst run; "
          "ATE / unstressed: per seed against <estimator>-baseline-i3 on the same render, then the median")


if __name__ == "__main__":
    main()
