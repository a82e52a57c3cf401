#!/usr/bin/python3
"""The table of a scan.sh folder: per render, ATE (posyaw) and mean thread-CPU
ms per processed frame for every value, and per value the median over the
renders of the ratios to the reference value's run on the same render.

  experiments/okvis-cost/table.py OUT_DIR TAG REFERENCE_VALUE
"""
import collections
import csv
import glob
import json
import os
import re
import statistics
import sys


def main():
    root, tag, ref = sys.argv[1], sys.argv[2], sys.argv[3]
    rows = collections.defaultdict(dict)
    for f in glob.glob(os.path.join(root, f"{tag}-*", "summary.json")):
        s = json.load(open(f))
        if s.get("status") != "completed":
            continue
        m = re.match(rf"{re.escape(tag)}-(.*)-([^-]+)$", os.path.basename(os.path.dirname(f)))
        frames = list(csv.DictReader(open(os.path.join(os.path.dirname(f), "frames.csv"))))
        cpu = [int(x["frame_cpu_ns"]) / 1e6 for x in frames if x["outcome"] == "processed" and x["frame_cpu_ns"] not in ("", "0")]
        rows[m.group(1)][m.group(2)] = (s.get("ate_trans_rmse_m", float("nan")), statistics.mean(cpu))
    values = sorted({v for r in rows.values() for v in r}, key=float, reverse=True)
    print("| render | " + " | ".join(f"{v}: ATE m / CPU ms" for v in values) + " |")
    print("|---|" + "---|" * len(values))
    ratios, cpu_ratios = collections.defaultdict(list), collections.defaultdict(list)
    for render in sorted(rows):
        r = rows[render]
        print(f"| {render} | " + " | ".join(f"{r[v][0]:.4f} / {r[v][1]:.1f}" if v in r else "-" for v in values) + " |")
        if ref in r:
            for v in r:
                ratios[v].append(r[v][0] / r[ref][0])
                cpu_ratios[v].append(r[v][1] / r[ref][1])
    print()
    for v in values:
        if ratios[v]:
            print(f"{v}: {len(ratios[v])} renders, ATE / ref median {statistics.median(ratios[v]):.3f} "
                  f"(range {min(ratios[v]):.3f}-{max(ratios[v]):.3f}), CPU / ref median {statistics.median(cpu_ratios[v]):.3f}")


if __name__ == "__main__":
    main()
