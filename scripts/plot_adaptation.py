#!/usr/bin/python3
"""Plots how CRVIOS adapted a run (the paper's Fig. 4-5): Phi, Lambda, core
usage chi against chi_T, dropped / lost frames and, for a real-time run,
pose latency over time, with the
stress windows shaded red. Reads the run folder's frames.csv (columns:
profiles/README.md); works for baseline runs too (no policy diagnostics).

  scripts/plot_adaptation.py RUN_DIR [--out FILE.png] [--baseline RUN_DIR] [--title TEXT]
"""
import argparse
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PHI = "frontend.max_features"
LAMBDA = "backend.max_iterations"


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def diagnostics(text):
    """'policy.key=value;...' -> {'policy.key': value}."""
    out = {}
    for item in (text or "").split(";"):
        if "=" in item:
            key, value = item.split("=", 1)
            v = number(value)
            if v is not None:
                out[key.strip()] = v
    return out


def read_run(run_dir):
    path = os.path.join(run_dir, "frames.csv")
    if not os.path.isfile(path):
        sys.exit(f"plot_adaptation: {path}: no such file (expected a crvios run folder)")
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        missing = {"t_ns", "outcome", "chi", "stress_active"} - set(reader.fieldnames or [])
        if missing:
            sys.exit(f"plot_adaptation: {path}: missing columns {sorted(missing)}")
        rows = list(reader)
    if not rows:
        sys.exit(f"plot_adaptation: {path}: no frames")
    t0 = int(rows[0]["t_ns"])
    run = {"t": [], "outcome": [], "chi": [], "chi_T": [], "phi": [], "lambda": [], "stress": [],
           "process": [], "latency_ms": [], "has_phi": PHI in rows[0], "has_lambda": LAMBDA in rows[0]}
    for r in rows:
        run["t"].append((int(r["t_ns"]) - t0) * 1e-9)
        run["outcome"].append(r["outcome"])
        run["chi"].append(number(r["chi"]))
        run["process"].append(number(r.get("process_usage")))
        run["stress"].append(r["stress_active"] == "1")
        run["phi"].append(number(r.get(PHI)))
        run["lambda"].append(number(r.get(LAMBDA)))
        d = diagnostics(r.get("diagnostics"))
        run["chi_T"].append(d.get("delta_thresholds.chi_T", d.get("deadline.chi_T")))
        latency = number(r.get("latency_ns"))
        run["latency_ms"].append(latency * 1e-6 if latency is not None else None)
    return run


def stress_windows(run):
    """[(start_s, end_s)] of consecutive frames with stress_active."""
    windows, start = [], None
    for t, s in zip(run["t"], run["stress"]):
        if s and start is None:
            start = t
        if not s and start is not None:
            windows.append((start, t))
            start = None
    if start is not None:
        windows.append((start, run["t"][-1]))
    return windows


def plot_adaptation(run_dir, out, baseline_dir=None, title=None):
    """Writes the adaptation figure of run_dir to the PNG out (also what
    scripts/plot_run.py, behind `crvios plot`, calls)."""
    run = read_run(run_dir)
    base = read_run(baseline_dir) if baseline_dir else None

    # Real-time runs also get the pose latency.
    timed = any(v is not None for v in run["latency_ms"])
    panels = 5 if timed else 4
    fig, axes = plt.subplots(panels, 1, figsize=(10, 11 if timed else 9), sharex=True,
                             gridspec_kw={"height_ratios": [2, 1.3, 2, 1, 1.5][:panels]})
    windows = stress_windows(run)
    for ax in axes:
        for a, b in windows:
            ax.axvspan(a, b, color="red", alpha=0.15, lw=0)
        ax.grid(alpha=0.3)

    ax = axes[0]
    if run["has_phi"]:
        ax.step(run["t"], run["phi"], where="post", color="tab:blue", label="Φ (max features)")
    ax.set_ylabel("Φ")
    ax.legend(loc="upper right", fontsize=8)

    ax = axes[1]
    if run["has_lambda"]:
        ax.step(run["t"], run["lambda"], where="post", color="tab:green", label="Λ (max iterations)")
    ax.set_ylabel("Λ")
    ax.legend(loc="upper right", fontsize=8)

    ax = axes[2]
    ax.step(run["t"], [c if c is not None else float("nan") for c in run["chi"]], where="post",
            color="black", lw=0.6, label="χ (core usage, latest sample)")
    # The mean over the second before each frame: what a 1 s sample reads.
    mean, window = [], []
    for t, c in zip(run["t"], run["chi"]):
        if c is not None:
            window.append((t, c))
        while window and window[0][0] <= t - 1.0:
            window.pop(0)
        mean.append(sum(v for _, v in window) / len(window) if window else float("nan"))
    ax.plot(run["t"], mean, color="tab:red", lw=1.2, label="χ, 1 s mean")
    if any(c is not None for c in run["chi_T"]):
        ax.step(run["t"], [c if c is not None else float("nan") for c in run["chi_T"]], where="post",
                color="tab:orange", ls="--", label="χ_T")
    if base is not None:
        ax.step(base["t"], [c if c is not None else float("nan") for c in base["chi"]], where="post",
                color="gray", alpha=0.7, label="χ baseline")
    ax.set_ylim(0, 105)
    ax.set_ylabel("core usage %")
    ax.legend(loc="upper right", fontsize=8)

    ax = axes[3]
    # Dropped / lost frames per second (bars) over the run.
    span = int(run["t"][-1]) + 1
    dropped = [0] * span
    lost = [0] * span
    for t, o in zip(run["t"], run["outcome"]):
        if o == "dropped":
            dropped[int(t)] += 1
        elif o == "lost":
            lost[int(t)] += 1
    seconds = list(range(span))
    ax.bar(seconds, dropped, width=1.0, align="edge", color="tab:purple", alpha=0.7, label="dropped by policy")
    ax.bar(seconds, lost, width=1.0, align="edge", bottom=dropped, color="tab:red", alpha=0.8,
           label="lost to lag")
    if base is not None:
        base_lost = [0] * (int(base["t"][-1]) + 1)
        for t, o in zip(base["t"], base["outcome"]):
            if o == "lost":
                base_lost[int(t)] += 1
        ax.step(range(len(base_lost)), base_lost, where="post", color="gray", label="lost to lag (baseline)")
    ax.set_ylabel("frames / s")
    ax.legend(loc="upper right", fontsize=8)

    if timed:
        ax = axes[4]
        points = [(t, v) for t, v in zip(run["t"], run["latency_ms"]) if v is not None]
        ax.plot([t for t, _ in points], [v for _, v in points], ".", ms=2, color="tab:blue", label="pose latency")
        if base is not None:
            bp = [(t, v) for t, v in zip(base["t"], base["latency_ms"]) if v is not None]
            ax.plot([t for t, _ in bp], [v for _, v in bp], ".", ms=2, color="gray", alpha=0.5,
                    label="pose latency (baseline)")
        ax.set_yscale("log")
        ax.set_ylabel("ms")
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time since the first frame (s)")

    n = len(run["outcome"])
    n_drop = run["outcome"].count("dropped")
    n_lost = run["outcome"].count("lost")
    title = title or os.path.basename(os.path.normpath(run_dir))
    fig.suptitle(f"{title}: {n} frames, {n_drop} dropped, {n_lost} lost; stress shaded red", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir")
    ap.add_argument("--out", help="PNG to write (default RUN_DIR/adaptation.png)")
    ap.add_argument("--baseline", help="a baseline run folder whose chi is drawn for comparison")
    ap.add_argument("--title")
    args = ap.parse_args()
    out = args.out or os.path.join(args.run_dir, "adaptation.png")
    plot_adaptation(args.run_dir, out, args.baseline, args.title)
    print(out)


if __name__ == "__main__":
    main()
