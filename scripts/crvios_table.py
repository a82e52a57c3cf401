#!/usr/bin/python3
"""Prints the paper's results table (Table I/II layout: translation RMSE,
rotation RMSE, CPU usage, baseline vs CRVIOS, with the change) from the
summary.json of pairs of run folders.

  scripts/crvios_table.py NAME=BASELINE_RUN,CRVIOS_RUN [NAME=...] [--markdown] [--stress]
  scripts/crvios_table.py --sweep RESULTS.csv [--board B] [--where COLUMN=VALUE]... [--markdown]

--sweep reads a sweep's results table (scripts/crvios_sweep.py) instead:
Table I as the paper lays it out, one baseline / CRVIOS / change column
triple per estimator, one row per sequence, medians over the seeds. A
point with policies is a CRVIOS run, one without is the baseline; they pair
on estimator, sequence, seed and board (--board picks one when the sweep
has several; --where filters on any column, e.g. a grid coordinate;
--profiles keeps the points of the given profile labels, e.g. a baseline and
one of two CRVIOS variants).

--stress adds, per pair, the periodic-stress criteria read from the run
logs (frames.csv): for each stress onset the time until chi is back under
chi_T (first sample after the onset with chi < chi_T), frames lost to lag,
and whether the run stayed finite and within 1 m ATE (no divergence).

Pairs given with the same NAME (e.g. the same trajectory rendered with
different seeds) are repeated runs: the table shows the median of each
metric over them, and the change of the medians; --runs lists every pair.

Change columns follow the paper: baseline - CRVIOS (positive = CRVIOS better
or cheaper), and the relative change in percent of the baseline.
"""
import argparse
import csv
import json
import math
import os
import statistics
import sys


def summary(run_dir):
    path = os.path.join(run_dir, "summary.json")
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"crvios_table: {path}: {e}")


def stress_report(run_dir, chi_t_default=None):
    """Stress onsets, chi recovery per onset, frames lost during/outside stress."""
    path = os.path.join(run_dir, "frames.csv")
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"crvios_table: {path}: {e}")
    if not rows:
        return {"onsets": [], "recovery_s": [], "lost_in_stress": 0, "lost_outside": 0}
    t0 = int(rows[0]["t_ns"])
    onsets, recovery, pending = [], [], None
    chi_t = chi_t_default
    prev_stress, prev_chi = False, None
    lost_in, lost_out = 0, 0
    for r in rows:
        t = (int(r["t_ns"]) - t0) * 1e-9
        stress = r.get("stress_active") == "1"
        for item in (r.get("diagnostics") or "").split(";"):
            if item.startswith("delta_thresholds.chi_T="):
                chi_t = float(item.split("=", 1)[1])
        if r["outcome"] == "lost":
            if stress:
                lost_in += 1
            else:
                lost_out += 1
        if stress and not prev_stress:
            if pending is not None:
                recovery.append(None)
            onsets.append(t)
            pending = t
        chi = r.get("chi")
        chi = float(chi) if chi not in (None, "") else None
        # A new sample shows as a change of the logged chi; a sample equal to
        # the previous one changes nothing in the decision either.
        if pending is not None and chi is not None and chi_t is not None and t > pending and chi < chi_t and \
                chi != prev_chi:
            recovery.append(t - pending)
            pending = None
        prev_stress, prev_chi = stress, chi
    if pending is not None:
        recovery.append(None)
    return {"onsets": onsets, "recovery_s": recovery, "lost_in_stress": lost_in, "lost_outside": lost_out,
            "chi_T": chi_t}


KEYS = ["ate_trans_rmse_m", "ate_rot_rmse_deg", "cpu_usage_percent", "frames_processed", "frames_lost_lag"]


def cell(x, digits):
    return "-" if x is None else f"{x:.{digits}f}"


def median(runs, key):
    vals = [r.get(key) for r in runs]
    return None if any(v is None for v in vals) or not vals else statistics.median(vals)


METRICS = [("Trans. RMSE (m)", "ate_trans_rmse_m", 4), ("Rot. RMSE (deg)", "ate_rot_rmse_deg", 3),
           ("CPU usage %", "cpu_usage_percent", 1), ("frames processed", "frames_processed", 0),
           ("frames lost to lag", "frames_lost_lag", 0)]


def change(vb, vc):
    """baseline - CRVIOS and its percentage of the baseline (None when unknown)."""
    d = None if vb is None or vc is None else vb - vc
    return d, (None if d is None or not vb else 100.0 * d / vb)


def sweep_pairs(results_file, board, where, profiles=None):
    """{estimator: {sequence: [(baseline, crvios)]}} from a sweep's results.csv."""
    try:
        with open(results_file, newline="") as f:
            rows = [r for r in csv.DictReader(f) if r.get("point_status") == "finished"]
    except OSError as e:
        sys.exit(f"crvios_table: {results_file}: {e.strerror}")
    for cond in where:
        col, _, val = cond.partition("=")
        rows = [r for r in rows if r.get(col) == val]
    boards = sorted({r["board"] for r in rows})
    if board is None and len(boards) > 1:
        sys.exit(f"crvios_table: {results_file} has boards {', '.join(boards)}: pick one with --board")
    rows = [r for r in rows if board is None or r["board"] == board]
    if profiles:
        rows = [r for r in rows if r["profile"] in profiles]

    def numbers(r):
        out = {}
        for k in KEYS:
            try:
                out[k] = float(r[k])
            except (KeyError, ValueError):
                out[k] = None
        return out

    runs = {}
    for r in rows:
        role = "baseline" if r.get("policies", "[]") == "[]" else "crvios"
        key = (r["estimator"], r["sequence"], r["seed"])
        if role in runs.setdefault(key, {}):
            sys.exit(f"crvios_table: {results_file}: two {role} points for {key} (filter with --where, e.g. on a grid "
                     "coordinate)")
        runs[key][role] = numbers(r)
    table = {}
    for (est, seq, _), pair in sorted(runs.items()):
        if "baseline" in pair and "crvios" in pair:
            table.setdefault(est, {}).setdefault(seq, []).append((pair["baseline"], pair["crvios"]))
    if not table:
        sys.exit(f"crvios_table: {results_file}: no baseline / CRVIOS pair")
    return table


def print_table_one(table, markdown):
    """The paper's Table I: per metric block, a row per sequence and a
    baseline / CRVIOS / change / change % group per estimator."""
    estimators = list(table)
    sequences = sorted({s for est in table.values() for s in est})
    head = ["Dataset"] + [h for e in estimators for h in (e, "CRVIOS", "change", "change %")]
    sep = " | " if markdown else "  "
    line = (lambda cells: "| " + sep.join(cells) + " |") if markdown else (lambda cells: sep.join(f"{c:>12}" for c in cells))
    print(line(head))
    if markdown:
        print("|" + "|".join(["---"] * len(head)) + "|")
    for title, key, digits in METRICS[:3]:
        print(line([f"**{title}**" if markdown else title] + [""] * (len(head) - 1)))
        for seq in sequences:
            cells = [seq]
            for est in estimators:
                pairs = table[est].get(seq, [])
                vb, vc = median([b for b, _ in pairs], key), median([c for _, c in pairs], key)
                d, pct = change(vb, vc)
                cells += [cell(vb, digits), cell(vc, digits), cell(d, digits), cell(pct, 1)]
            print(line(cells))
    counts = ", ".join(f"{est}: {sum(len(p) for p in table[est].values())} pairs" for est in estimators)
    print(f"\nmedians over seeds; change = baseline - CRVIOS (positive: CRVIOS better or cheaper); {counts}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("pairs", nargs="*", help="NAME=BASELINE_RUN,CRVIOS_RUN")
    ap.add_argument("--sweep", help="a sweep's results.csv: Table I with every estimator in it")
    ap.add_argument("--board", help="--sweep: the board (when the sweep has several)")
    ap.add_argument("--where", action="append", default=[], help="--sweep: keep rows with COLUMN=VALUE")
    ap.add_argument("--profiles", help="--sweep: only these profile labels (BASELINE,CRVIOS,...)")
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--stress", action="store_true", help="add the periodic-stress criteria from frames.csv")
    ap.add_argument("--runs", action="store_true", help="also list every pair's values")
    args = ap.parse_args()
    if args.sweep:
        print_table_one(sweep_pairs(args.sweep, args.board, args.where,
                                    args.profiles.split(",") if args.profiles else None), args.markdown)
        return
    if not args.pairs:
        ap.error("give NAME=BASELINE_RUN,CRVIOS_RUN pairs or --sweep RESULTS.csv")
    groups = {}  # name -> [(baseline summary, crvios summary)], in the order given
    stress_dirs = []
    for pair in args.pairs:
        if "=" not in pair or "," not in pair:
            sys.exit(f"crvios_table: expected NAME=BASELINE_RUN,CRVIOS_RUN, found {pair!r}")
        name, runs = pair.split("=", 1)
        base_dir, crvios_dir = runs.split(",", 1)
        groups.setdefault(name, []).append((summary(base_dir), summary(crvios_dir)))
        if args.stress:
            stress_dirs.append((name, base_dir, crvios_dir))

    rows = [(name + (f" (median of {len(p)})" if len(p) > 1 else ""), {k: median([b for b, _ in p], k) for k in KEYS},
             {k: median([c for _, c in p], k) for k in KEYS}) for name, p in groups.items()]
    if args.runs:
        rows += [(f"{name} #{i + 1}", b, c) for name, p in groups.items() if len(p) > 1 for i, (b, c) in enumerate(p)]

    sep = " | " if args.markdown else "  "
    header = ["Dataset", "baseline", "CRVIOS", "change", "change %"]
    print(sep.join(f"{h:>16}" for h in header))
    if args.markdown:
        print("|".join(["---"] * len(header)))
    for title, key, digits in METRICS:
        print(f"{title}")
        for name, b, c in rows:
            vb, vc = b.get(key), c.get(key)
            d, pct = change(vb, vc)
            print(sep.join(f"{v:>16}" for v in [name, cell(vb, digits), cell(vc, digits), cell(d, digits),
                                                cell(pct, 1)]))

    if stress_dirs:
        print()
        print("periodic stress" + (" (chi_T from the CRVIOS run; recovery = first chi sample < chi_T after the onset)"))
        head = ["run", "onsets (s)", "chi < chi_T after (s)", "lost in stress", "lost outside", "ATE (m)", "diverged"]
        if args.markdown:
            print("| " + " | ".join(head) + " |")
            print("|" + "|".join(["---"] * len(head)) + "|")
        chi_t = None
        for name, base_dir, crvios_dir in stress_dirs:
            c = stress_report(crvios_dir)
            chi_t = c.get("chi_T")
            for label, d, rep in ((name + " baseline", base_dir, stress_report(base_dir, chi_t)),
                                  (name + " CRVIOS", crvios_dir, c)):
                s = summary(d)
                ate = s.get("ate_trans_rmse_m")
                diverged = ate is None or not math.isfinite(ate) or ate > 1.0
                rec = ", ".join("-" if r is None else f"{r:.2f}" for r in rep["recovery_s"])
                vals = [label, ", ".join(f"{o:.1f}" for o in rep["onsets"]), rec, str(rep["lost_in_stress"]),
                        str(rep["lost_outside"]), cell(ate, 4), "yes" if diverged else "no"]
                print(("| " + " | ".join(vals) + " |") if args.markdown else "  ".join(vals))


if __name__ == "__main__":
    main()
