#!/usr/bin/python3
"""Plots of a sweep (scripts/crvios_sweep.py).

  scripts/plot_sweep.py scatter RESULTS.csv --out DIR [--board B]
      per estimator, DIR/scatter-<estimator>.png: translation RMSE against
      CPU usage, one small dot per point, one marker per setting (median
      over its sequences and seeds), colour by board; CRVIOS points (points
      run with policies) as stars.
  scripts/plot_sweep.py fit TABLE.json --out PNG [--compare OTHER_TABLE.json]
      a fitted region table (crvios_sweep.py fit): per swept parameter, the
      setting chosen on each board against nu_max, and the fitted polynomial
      of each region over the region's range (and OTHER_TABLE's, dashed).
"""
import argparse
import csv
import json
import os
import statistics
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

REGION_MHZ = {"R1": (600.0, 1200.0), "R2": (1200.0, 2100.0), "R3": (2100.0, 3500.0)}


def num(r, k):
    try:
        return float(r[k])
    except (KeyError, ValueError):
        return None


def scatter(args):
    with open(args.results, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r.get("point_status") == "finished"]
    if args.board:
        rows = [r for r in rows if r["board"] == args.board]
    if not rows:
        sys.exit(f"plot_sweep: {args.results}: no finished point")
    os.makedirs(args.out, exist_ok=True)
    for est in sorted({r["estimator"] for r in rows}):
        fig, ax = plt.subplots(figsize=(7, 5))
        mine = [r for r in rows if r["estimator"] == est]
        grid_ids = [g for g in (mine[0].get("grid_ids") or "").split(",") if g]
        boards = sorted({r["board"] for r in mine})
        profiles = sorted({r["profile"] for r in mine})
        colours = dict(zip(boards, plt.rcParams["axes.prop_cycle"].by_key()["color"] * 4))
        groups = {}
        for r in mine:
            crvios = r.get("policies", "[]") != "[]"
            key = (r["board"], r["profile"], crvios) + tuple(r.get(g, "") for g in grid_ids)
            groups.setdefault(key, []).append(r)
        for key, rs in sorted(groups.items()):
            board, _, crvios = key[:3]
            xs = [num(r, "cpu_usage_percent") for r in rs]
            ys = [num(r, "ate_trans_rmse_m") for r in rs]
            pts = [(x, y) for x, y in zip(xs, ys) if x is not None and y is not None]
            if not pts:
                continue
            ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=8, alpha=0.3, color=colours[board])
            mx, my = statistics.median(p[0] for p in pts), statistics.median(p[1] for p in pts)
            ax.scatter([mx], [my], s=120 if crvios else 40, marker="*" if crvios else "o", color=colours[board],
                       edgecolors="k" if crvios else "none", zorder=3)
            label = ",".join(f"{g.split('.')[-1]}={float(v):g}" for g, v in zip(grid_ids, key[3:]) if v != "")
            name = key[1] if len(profiles) > 1 else ("CRVIOS" if crvios else "")
            if label or name:
                ax.annotate(f"{name} {label}".strip(), (mx, my), fontsize=6, xytext=(3, 3), textcoords="offset points")
        for b in boards:
            ax.scatter([], [], color=colours[b], label=f"board {b}")
        ax.scatter([], [], marker="*", color="grey", edgecolors="k", s=120, label="CRVIOS (with policies)")
        ax.set_xlabel("CPU usage % (process CPU / sequence time, this machine)")
        ax.set_ylabel("translation RMSE (m, posyaw)")
        ax.set_title(f"{est}: accuracy vs CPU, {len(mine)} points (large: median of a setting)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        out = os.path.join(args.out, f"scatter-{est}.png")
        fig.tight_layout()
        fig.savefig(out, dpi=120)
        plt.close(fig)
        print(f"wrote {out}")


def evaluate(c, x):
    return sum(k * x ** i for i, k in enumerate(c))


def poly_of(output):
    return output["poly"] if isinstance(output, dict) else output


def fit_plot(args):
    with open(args.table) as f:
        table = json.load(f)
    other = None
    if args.compare:
        with open(args.compare) as f:
            other = json.load(f)
    fit = table.get("_fit")
    if not fit:
        sys.exit(f"plot_sweep: {args.table}: no _fit (not a table written by crvios_sweep.py fit)")
    params = list(fit["default"])
    fig, axes = plt.subplots(1, len(params), figsize=(4.5 * len(params), 4), squeeze=False)
    for ax, pid in zip(axes[0], params):
        for b in fit["boards"].values():
            ax.scatter([b["freq_max_ghz"] * 1000] * len(b["settings"]), [s[pid] for s in b["settings"]], s=10,
                       color="lightgrey", zorder=1)
            ax.scatter([b["freq_max_ghz"] * 1000], [b["chosen"][pid]], color="C0", zorder=3)
            ax.annotate(b["name"], (b["freq_max_ghz"] * 1000, b["chosen"][pid]), fontsize=7, xytext=(4, 4),
                        textcoords="offset points")
        for region, (lo, hi) in REGION_MHZ.items():
            xs = [lo + (hi - lo) * i / 50 for i in range(51)]
            if fit["regions"][region]["fitted"]:
                ax.plot(xs, [evaluate(table["regions"][region][pid], x) for x in xs], color="C0",
                        label="fitted" if region == "R2" else None)
            if other and pid in other["regions"].get(region, {}) and not (
                    isinstance(other["regions"][region][pid], dict) and other["regions"][region][pid].get("per_cell")):
                ax.plot(xs, [evaluate(poly_of(other["regions"][region][pid]), x) for x in xs], "--", color="C1",
                        label=os.path.basename(args.compare) if region == "R2" else None)
        for x in (1200, 2100):
            ax.axvline(x, color="k", lw=0.5, alpha=0.4)
        ax.set_xlabel("nu_max (MHz)")
        ax.set_title(pid)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"chosen per board (grey: swept), eps {fit['epsilon']}, lambda {fit['lambda']}", fontsize=9)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    s = sub.add_parser("scatter")
    s.add_argument("results")
    s.add_argument("--out", required=True)
    s.add_argument("--board")
    s.set_defaults(func=scatter)
    f = sub.add_parser("fit")
    f.add_argument("table")
    f.add_argument("--out", required=True)
    f.add_argument("--compare")
    f.set_defaults(func=fit_plot)
    args = ap.parse_args()
    args.func(args)


if __name__ == "__main__":
    main()
