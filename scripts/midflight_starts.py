#!/usr/bin/python3
"""Mid-flight starts: each estimator started at points of a sequence while
it moves, against the run started at rest.

For every dataset folder and estimator profile:
  * one run of the whole sequence (started at rest);
  * one run per start point S (every --step s from --first s, while --window
    s remain after S): `crvios run --start S --duration WINDOW`, so that the
    estimator gets no IMU before its first frame, as in flight.
Per start point: the time from the first played frame to the first pose,
and the ATE (posyaw, `crvios eval`) over the WINDOW s from the first played
frame, divided by the ATE of the same WINDOW s cut from the run started at
rest, each aligned on its own. A start succeeds when its first pose comes
within the estimator's bound (--stereo-bound s, --mono-bound s for a
profile with dataset.cameras 1) and the ratio is at most --max-ratio.

Writes OUT/runs.csv (one row per start) and OUT/table.md (per estimator:
success rate, median time to first pose, median ATE ratio). Runs already
complete in OUT are reused, so an interrupted measurement resumes.

  scripts/midflight_starts.py --dataset DIR [--dataset DIR ...] \\
      [--profile profiles/msckf.json ...] [--out runs/midflight] [--jobs 1]
"""
import argparse
import concurrent.futures
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def frame_times_ns(dataset):
    path = os.path.join(dataset, "mav0", "cam0", "data.csv")
    out = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            out.append(int(line.split(",")[0]))
    if not out:
        raise SystemExit(f"{path}: no frames")
    return out


def groundtruth(dataset):
    path = os.path.join(dataset, "mav0", "state_groundtruth_estimate0", "data.csv")
    if not os.path.exists(path):
        raise SystemExit(f"{dataset}: no mav0/state_groundtruth_estimate0/data.csv")
    return path


def read_tum(path):
    """(t_ns, line) per pose; t in the file is in seconds."""
    out = []
    if not os.path.exists(path):
        return out
    with open(path) as f:
        for line in f:
            parts = line.split()
            if len(parts) != 8 or line.startswith("#"):
                continue
            out.append((round(float(parts[0]) * 1e9), line if line.endswith("\n") else line + "\n"))
    return out


def run(crvios, profile, dataset, out, start=None, duration=None):
    summary = os.path.join(out, "summary.json")
    if os.path.exists(summary):
        with open(summary) as f:
            if json.load(f).get("status") == "completed":
                return summary
    cmd = [crvios, "run", profile, "--dataset", dataset, "--out", out, "--quiet"]
    if start is not None:
        cmd += ["--start", f"{start:g}", "--duration", f"{duration:g}"]
    done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{done.stdout}")
    return summary


def ate_rmse(crvios, gt, poses, begin_ns, end_ns):
    """posyaw ATE translation RMSE of the poses in [begin_ns, end_ns]; None without two poses."""
    cut = [line for t, line in poses if begin_ns <= t <= end_ns]
    if len(cut) < 2:
        return None
    with tempfile.NamedTemporaryFile("w", suffix=".tum", delete=False) as f:
        f.writelines(cut)
        path = f.name
    try:
        done = subprocess.run([crvios, "eval", "--gt", gt, "--est", path, "--align", "posyaw", "--json"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if done.returncode != 0:
            return None
        return json.loads(done.stdout)["ate"]["trans_rmse_m"]
    finally:
        os.unlink(path)


def start_points(times, first, step, window, count):
    span = (times[-1] - times[0]) * 1e-9
    points = []
    s = first
    while len(points) < count and s + window <= span:
        points.append(s)
        s += step
    return points


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dataset", action="append", required=True, help="ASL folder with ground truth (repeatable)")
    ap.add_argument("--profile", action="append", help="profile (repeatable); default the shipped msckf, okvis, vins")
    ap.add_argument("--crvios", default=os.path.join(ROOT, "build", "bin", "crvios"))
    ap.add_argument("--out", default="runs/midflight")
    ap.add_argument("--first", type=float, default=10.0, help="first start, s after the first frame")
    ap.add_argument("--step", type=float, default=8.0)
    ap.add_argument("--points", type=int, default=10, help="most start points per sequence")
    ap.add_argument("--window", type=float, default=30.0, help="s played and scored after each start")
    ap.add_argument("--stereo-bound", type=float, default=1.5)
    ap.add_argument("--mono-bound", type=float, default=3.0)
    ap.add_argument("--max-ratio", type=float, default=1.5)
    ap.add_argument("--jobs", type=int, default=1, help="runs at a time")
    ap.add_argument("--report-only", action="store_true", help="no runs: the table from the runs already in OUT")
    args = ap.parse_args()
    profiles = args.profile or [os.path.join(ROOT, "profiles", p + ".json") for p in ("msckf", "okvis", "vins")]

    tasks = []  # (dataset, profile, start or None)
    plan = {}
    for dataset in args.dataset:
        times = frame_times_ns(dataset)
        points = start_points(times, args.first, args.step, args.window, args.points)
        if not points:
            print(f"{dataset}: shorter than {args.first + args.window} s, skipped", file=sys.stderr)
            continue
        plan[dataset] = (times, points)
        for profile in profiles:
            tasks.append((dataset, profile, None))
            tasks += [(dataset, profile, s) for s in points]

    def folder(dataset, profile, start):
        name = os.path.basename(os.path.normpath(dataset))
        est = os.path.splitext(os.path.basename(profile))[0]
        return os.path.join(args.out, name, est, "rest" if start is None else f"start_{start:g}")

    def do(task):
        dataset, profile, start = task
        return run(args.crvios, profile, dataset, folder(*task), start, None if start is None else args.window)

    failed = []
    if args.report_only:
        tasks = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = {pool.submit(do, t): t for t in tasks}
        for n, fut in enumerate(concurrent.futures.as_completed(futures), 1):
            try:
                fut.result()
                print(f"[{n}/{len(tasks)}] {folder(*futures[fut])}", file=sys.stderr)
            except RuntimeError as e:
                failed.append(futures[fut])
                print(f"[{n}/{len(tasks)}] {e}", file=sys.stderr)

    rows = []
    for dataset, (times, points) in plan.items():
        gt = groundtruth(dataset)
        for profile in profiles:
            with open(profile) as f:
                cameras = json.load(f).get("dataset", {}).get("cameras", 2)
            bound = args.mono_bound if cameras == 1 else args.stereo_bound
            rest_dir = folder(dataset, profile, None)
            rest = []
            if os.path.exists(os.path.join(rest_dir, "summary.json")):
                with open(os.path.join(rest_dir, "summary.json")) as f:
                    if json.load(f).get("status") == "completed":
                        rest = read_tum(os.path.join(rest_dir, "trajectory.tum"))
            if not rest:
                continue  # no reference (yet)
            for s in points:
                out = folder(dataset, profile, s)
                summary_path = os.path.join(out, "summary.json")
                if not os.path.exists(summary_path):
                    continue
                with open(summary_path) as f:
                    summary = json.load(f)
                if summary.get("status") != "completed":
                    continue  # still running, or stopped
                begin = summary["play_window"]["begin_t_ns"]
                end = begin + round(args.window * 1e9)
                poses = read_tum(os.path.join(out, "trajectory.tum"))
                first = (poses[0][0] - begin) * 1e-9 if poses else None
                ate = ate_rmse(args.crvios, gt, poses, begin, end)
                ate_rest = ate_rmse(args.crvios, gt, rest, begin, end)
                ratio = ate / ate_rest if ate is not None and ate_rest else None
                ok = first is not None and first <= bound and ratio is not None and ratio <= args.max_ratio
                rows.append({"dataset": os.path.basename(os.path.normpath(dataset)),
                             "estimator": os.path.splitext(os.path.basename(profile))[0],
                             "start_s": s, "first_pose_s": first, "ate_m": ate, "ate_rest_m": ate_rest,
                             "ratio": ratio, "bound_s": bound, "success": ok})
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "runs.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["dataset", "estimator", "start_s", "first_pose_s", "ate_m", "ate_rest_m",
                                          "ratio", "bound_s", "success"])
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()})

    def med(values):
        values = [v for v in values if v is not None]
        return f"{statistics.median(values):.3f}" if values else "-"

    lines = ["| estimator | starts | success | first pose (median, s) | never initialized | ATE ratio (median) |",
             "|---|---|---|---|---|---|"]
    for est in dict.fromkeys(r["estimator"] for r in rows):
        rs = [r for r in rows if r["estimator"] == est]
        ok = sum(r["success"] for r in rs)
        never = sum(r["first_pose_s"] is None for r in rs)
        lines.append(f"| {est} | {len(rs)} | {ok}/{len(rs)} ({100.0 * ok / len(rs):.0f} %) | "
                     f"{med([r['first_pose_s'] for r in rs])} | {never} | {med([r['ratio'] for r in rs])} |")
    table = "\n".join(lines) + "\n"
    with open(os.path.join(args.out, "table.md"), "w") as f:
        f.write(table)
    print(table)
    if failed:
        print(f"{len(failed)} runs failed", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
