#!/usr/bin/python3
"""Prints the paper's results table (Table I/II layout: translation RMSE,
rotation RMSE, CPU usage, baseline vs CRVIOS, with the change) from the
summary.json of pairs of run folders.

  scripts/crvios_table.py NAME=BASELINE_RUN,CRVIOS_RUN [NAME=...] [--markdown]

Change columns follow the paper: baseline - CRVIOS (positive = CRVIOS better
or cheaper), and the relative change in percent of the baseline.
"""
import argparse
import json
import os
import sys


def summary(run_dir):
    path = os.path.join(run_dir, "summary.json")
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"crvios_table: {path}: {e}")


def cell(x, digits):
    return "-" if x is None else f"{x:.{digits}f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("pairs", nargs="+", help="NAME=BASELINE_RUN,CRVIOS_RUN")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    rows = []
    for pair in args.pairs:
        if "=" not in pair or "," not in pair:
            sys.exit(f"crvios_table: expected NAME=BASELINE_RUN,CRVIOS_RUN, found {pair!r}")
        name, runs = pair.split("=", 1)
        base_dir, crvios_dir = runs.split(",", 1)
        rows.append((name, summary(base_dir), summary(crvios_dir)))

    metrics = [("Trans. RMSE (m)", "ate_trans_rmse_m", 3), ("Rot. RMSE (deg)", "ate_rot_rmse_deg", 3),
               ("CPU usage %", "cpu_usage_percent", 1), ("frames processed", "frames_processed", 0),
               ("frames lost to lag", "frames_lost_lag", 0)]
    sep = " | " if args.markdown else "  "
    header = ["Dataset", "baseline", "CRVIOS", "change", "change %"]
    print(sep.join(f"{h:>16}" for h in header))
    if args.markdown:
        print("|".join(["---"] * len(header)))
    for title, key, digits in metrics:
        print(f"{title}")
        for name, b, c in rows:
            vb, vc = b.get(key), c.get(key)
            change = None if vb is None or vc is None else vb - vc
            pct = None if change is None or not vb else 100.0 * change / vb
            print(sep.join(f"{v:>16}" for v in [name, cell(vb, digits), cell(vc, digits), cell(change, digits),
                                                cell(pct, 1)]))


if __name__ == "__main__":
    main()
