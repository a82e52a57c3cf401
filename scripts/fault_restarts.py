#!/usr/bin/python3
"""Warm against cold restarts of an isolated estimator under injected faults (issue 34).

usage: scripts/fault_restarts.py SEQUENCE_DIR [SEQUENCE_DIR ...] [--estimators msckf,okvis,vins] [--runs ...]
                                 [--crashes 400,800,1200] [--hang 800] [--out DIR]
                                 [--crvios build/bin/crvios] [--skip-existing]

For every estimator (its shipped baseline profile, profiles/<estimator>.json,
offline, progress off) and every sequence, one after the other:
  - inproc:     in-process, no fault (the CPU reference);
  - iso:        isolated ("isolation": "process"), no fault: the same run
                without faults for the RMSE ratio, and the isolation cost;
  - crash-warm: isolated, CRVIOS_FAULT_INJECT=crash@400,crash@800,crash@1200;
  - crash-cold: the same with "warm_restart": false;
  - hang-warm, hang-cold: one hang@800 (ended by isolation_timeout_s, 5 s).
An estimator without crvios.warm_start/1 (vins) starts cold either way; its
"-cold" runs are then skipped (they would repeat the "-warm" ones).

Per fault run and per fault: the status, the sequence time from the fault's
frame to the first pose after it (resume_s), the step between the last pose
before it and that pose against the ground truth's step over the same time
(continuity), the frames lost (summary.json's frames_lost: not processed),
and the frames from the fault to the first pose; per run the posyaw ATE over
all poses written (one alignment, summary.json) and its ratio to the "iso"
run's. Isolation cost: the CPU of the whole process tree per processed frame
(getrusage RUSAGE_CHILDREN around each run), iso / inproc. Writes
results.json and runs.csv into --out; prints one line per run and the tables.
"""
import argparse
import bisect
import csv
import json
import math
import os
import resource
import statistics
import subprocess
import sys


def children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def write_profile(base, path, isolated, warm):
    with open(base) as f:
        p = json.load(f)
    p.pop("$schema", None)
    p["estimator"]["isolation"] = "process" if isolated else "in_process"
    p["estimator"]["warm_restart"] = warm
    p.setdefault("output", {})["progress"] = False
    with open(path, "w") as f:
        json.dump(p, f, indent=2)
    return path


def read_tum(path):
    poses = []
    with open(path) as f:
        for line in f:
            v = line.split()
            if len(v) >= 4 and not line.startswith("#"):
                poses.append((int(round(float(v[0]) * 1e9)), float(v[1]), float(v[2]), float(v[3])))
    return poses


def read_groundtruth(sequence):
    path = os.path.join(sequence, "mav0", "state_groundtruth_estimate0", "data.csv")
    t, p = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            v = line.split(",")
            t.append(int(v[0]))
            p.append((float(v[1]), float(v[2]), float(v[3])))
    return t, p


def gt_at(gt, t_ns):
    times, pos = gt
    k = min(max(bisect.bisect_left(times, t_ns), 1), len(times) - 1)
    a = (t_ns - times[k - 1]) / max(1, times[k] - times[k - 1])
    return tuple(pos[k - 1][i] + a * (pos[k][i] - pos[k - 1][i]) for i in range(3))


def dist(a, b):
    return math.sqrt(sum((a[i] - b[i]) ** 2 for i in range(3)))


def frame_cpu_median_ms(out):
    """The median frame_cpu_ns of the processed frames (the estimator's CPU for a frame)."""
    with open(os.path.join(out, "frames.csv"), newline="") as f:
        ns = [int(r["frame_cpu_ns"]) for r in csv.DictReader(f)
              if r["outcome"] == "processed" and r["frame_cpu_ns"] not in ("", "-1")]
    return statistics.median(ns) * 1e-6 if ns else None


def frame_times(out):
    with open(os.path.join(out, "frames.csv"), newline="") as f:
        return [int(r["t_ns"]) for r in csv.DictReader(f)]


def run(args, profile, out, faults):
    env = dict(os.environ)
    env.pop("CRVIOS_FAULT_INJECT", None)
    if faults:
        env["CRVIOS_FAULT_INJECT"] = faults
    cmd = ["nice", "-n", "5", args.crvios, "run", profile, "--dataset", args.sequence_now, "--out", out, "--quiet"]
    before = children_cpu()
    proc = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if proc.returncode != 0:
        sys.exit("crvios run failed (%d): %s" % (proc.returncode, proc.stderr[-2000:]))
    cpu = children_cpu() - before
    with open(os.path.join(out, "summary.json")) as f:
        s = json.load(f)
    return {"tree_cpu_s": cpu, "summary": s}


def fault_metrics(out, summary, gt):
    poses = read_tum(os.path.join(out, "trajectory.tum"))
    times = [p[0] for p in poses]
    frames = frame_times(out)
    rows = []
    for e in summary.get("estimator_restart_events", []):
        t_f = e["t_ns"]
        k = bisect.bisect_left(times, t_f)
        before = poses[k - 1] if k > 0 else None
        after_k = bisect.bisect_right(times, t_f)
        after = poses[after_k] if after_k < len(poses) else None
        row = {"frame_index": e["frame_index"], "reason": e["reason"], "start": e.get("start", "cold"),
               "frames_lost": e["frames_lost"], "recovery_wall_s": e["recovery_seconds"]}
        if after is None or before is None:
            row.update({"resume_s": None, "step_m": None, "gt_step_m": None, "frames_to_pose": None})
        else:
            row["resume_s"] = (after[0] - t_f) * 1e-9
            row["step_m"] = dist(before[1:], after[1:])
            row["gt_step_m"] = dist(gt_at(gt, before[0]), gt_at(gt, after[0]))
            row["frames_to_pose"] = bisect.bisect_right(frames, after[0]) - bisect.bisect_left(frames, t_f)
        rows.append(row)
    return rows


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("sequences", nargs="+")
    ap.add_argument("--estimators", default="msckf,okvis,vins")
    ap.add_argument("--crashes", default="400,800,1200")
    ap.add_argument("--hang", default="800")
    ap.add_argument("--out", default="runs/fault_restarts")
    ap.add_argument("--crvios", default=os.path.join(here, "..", "build", "bin", "crvios"))
    ap.add_argument("--profiles", default=os.path.join(here, "..", "profiles"))
    ap.add_argument("--skip-existing", action="store_true", help="reuse the runs results.json in --out has")
    ap.add_argument("--runs", default="inproc,iso,crash-warm,crash-cold,hang-warm,hang-cold",
                    help="which of the runs to make (the tables cover every run in results.json)")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    crash_spec = ",".join("crash@" + c for c in args.crashes.split(","))
    hang_spec = "hang@" + args.hang
    results_path = os.path.join(args.out, "results.json")
    results = json.load(open(results_path)) if args.skip_existing and os.path.exists(results_path) else []
    done = {(r["estimator"], r["sequence"], r["run"]) for r in results}
    for sequence in args.sequences:
        args.sequence_now = sequence
        seq = os.path.basename(os.path.normpath(sequence))
        gt = read_groundtruth(sequence)
        for est in args.estimators.split(","):
            base = os.path.join(args.profiles, est + ".json")
            prof = {k: write_profile(base, os.path.join(args.out, "%s-%s.json" % (est, k)), iso, warm)
                    for k, iso, warm in (("inproc", False, True), ("iso", True, True), ("cold", True, False))}
            plan = [("inproc", prof["inproc"], ""), ("iso", prof["iso"], ""), ("crash-warm", prof["iso"], crash_spec),
                    ("crash-cold", prof["cold"], crash_spec), ("hang-warm", prof["iso"], hang_spec),
                    ("hang-cold", prof["cold"], hang_spec)]
            plan = [p for p in plan if p[0] in args.runs.split(",")]
            ref_ate = None
            for name, profile, faults in plan:
                prior = [r for r in results if (r["estimator"], r["sequence"], r["run"]) == (est, seq, name)]
                out = os.path.join(args.out, "%s-%s-%s" % (est, seq, name))
                if prior:
                    r = prior[0]
                    if "frame_cpu_median_ms" not in r and os.path.exists(os.path.join(out, "frames.csv")):
                        r["frame_cpu_median_ms"] = frame_cpu_median_ms(out)
                else:
                    if name.endswith("-cold") and not any(
                            x["estimator"] == est and x["sequence"] == seq and x["run"] == name.replace("cold", "warm")
                            and x["warm_starts"] > 0 for x in results):
                        continue  # no warm start to compare with: the cold run would repeat the warm one
                    raw = run(args, profile, out, faults)
                    s = raw["summary"]
                    r = {"estimator": est, "sequence": seq, "run": name, "faults": faults, "status": s["status"],
                         "frames_processed": s["frames_processed"], "frames_total": s["frames_total"],
                         "poses_written": s.get("poses_written"), "ate_m": s.get("ate_trans_rmse_m"),
                         "tree_cpu_ms_per_frame": raw["tree_cpu_s"] / max(1, s["frames_processed"]) * 1e3,
                         "frame_cpu_median_ms": frame_cpu_median_ms(out),
                         "warm_starts": s.get("warm_starts", 0), "cold_starts": s.get("cold_starts", 0),
                         "restarts": s.get("estimator_restarts", 0), "faults_seen": fault_metrics(out, s, gt)}
                    results.append(r)
                    with open(results_path, "w") as f:
                        json.dump(results, f, indent=2)
                if name == "iso":
                    ref_ate = r["ate_m"]
                r["ate_ratio"] = r["ate_m"] / ref_ate if ref_ate and r["ate_m"] is not None else None
                resumes = ", ".join("%s" % ("%.2f" % x["resume_s"] if x["resume_s"] is not None else "never")
                                    for x in r["faults_seen"])
                print("%-6s %-9s %-10s %-10s ATE %s m (x%s) %.2f ms/frame CPU; warm %d cold %d; resume [%s] s" %
                      (est, seq, name, r["status"], "%.4f" % r["ate_m"] if r["ate_m"] is not None else "-",
                       "%.2f" % r["ate_ratio"] if r["ate_ratio"] else "-", r["tree_cpu_ms_per_frame"],
                       r["warm_starts"], r["cold_starts"], resumes), flush=True)
    with open(results_path, "w") as f:
        json.dump(results, f, indent=2)
    with open(os.path.join(args.out, "runs.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["estimator", "sequence", "run", "status", "poses_written", "ate_m", "ate_ratio",
                    "tree_cpu_ms_per_frame", "frame_cpu_median_ms",
                    "warm_starts", "cold_starts", "fault_frame", "reason", "start", "resume_s", "step_m", "gt_step_m",
                    "frames_lost", "frames_to_pose"])
        for r in results:
            for x in r["faults_seen"] or [{}]:
                w.writerow([r["estimator"], r["sequence"], r["run"], r["status"], r["poses_written"], r["ate_m"],
                            r.get("ate_ratio"), "%.4f" % r["tree_cpu_ms_per_frame"], r.get("frame_cpu_median_ms"),
                            r["warm_starts"], r["cold_starts"],
                            x.get("frame_index"), x.get("reason"), x.get("start"), x.get("resume_s"),
                            x.get("step_m"), x.get("gt_step_m"), x.get("frames_lost"), x.get("frames_to_pose")])
    # Medians over the sequences (seeds).
    print("\nestimator run         completed  median ATE ratio  resumed<=0.2s  median resume s  "
          "median |step-gt_step| m  frames lost (sum)  poses written (median)")
    for est in args.estimators.split(","):
        for name in ("crash-warm", "crash-cold", "hang-warm", "hang-cold"):
            rs = [r for r in results if r["estimator"] == est and r["run"] == name]
            if not rs:
                continue
            faults = [x for r in rs for x in r["faults_seen"]]
            resumed = [x for x in faults if x["resume_s"] is not None and x["resume_s"] <= 0.2]
            resume = [x["resume_s"] for x in faults if x["resume_s"] is not None]
            cont = [abs(x["step_m"] - x["gt_step_m"]) for x in faults if x["step_m"] is not None]
            ratios = [r["ate_ratio"] for r in rs if r["ate_ratio"] is not None]
            poses = statistics.median(r["poses_written"] or 0 for r in rs)
            print("%-9s %-12s %d/%d       %-17s %d/%d          %-16s %-24s %-18d %d" % (
                est, name, sum(r["status"] == "completed" for r in rs), len(rs),
                "%.3f" % statistics.median(ratios) if ratios else "-", len(resumed), len(faults),
                "%.3f" % statistics.median(resume) if resume else "never", "%.3f" % statistics.median(cont) if cont else "-",
                sum(x["frames_lost"] for x in faults), poses))
    print("\nisolation cost per processed frame, medians over sequences: the CPU of the process tree "
          "(getrusage), and the median frame_cpu_ns")
    for est in args.estimators.split(","):
        for key in ("tree_cpu_ms_per_frame", "frame_cpu_median_ms"):
            inp = [r[key] for r in results if r["estimator"] == est and r["run"] == "inproc" and r.get(key)]
            iso = [r[key] for r in results if r["estimator"] == est and r["run"] == "iso" and r.get(key)]
            if inp and iso:
                print("%-6s %-22s in-process %.3f ms, isolated %.3f ms, ratio %.4f" % (
                    est, key, statistics.median(inp), statistics.median(iso),
                    statistics.median(iso) / statistics.median(inp)))


if __name__ == "__main__":
    main()
