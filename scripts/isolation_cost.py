#!/usr/bin/python3
"""What estimator isolation costs and how fast it recovers (issue 13).

usage: scripts/isolation_cost.py SEQUENCE_DIR [--runs 3] [--out DIR] [--crvios build/bin/crvios]
                                 [--profile profiles/msckf.json]

Runs the profile offline on SEQUENCE_DIR alternately in-process and isolated
("isolation": "process"), --runs times each, and reports per processed frame
  - the CPU time of the whole run: the crvios process and every worker it
    reaped (getrusage RUSAGE_CHILDREN around each run), the number to compare;
  - summary.json's cpu_seconds (host process + the workers' own reports);
  - the median frame_cpu_ns of frames.csv (the estimator's CPU for a frame;
    isolated: the worker's in add_frame plus the host thread's in passing it);
medians over the runs, and the ratio isolated / in-process. Then one more
isolated run in which the worker is sent SIGSEGV twice from outside (a
real plugin's crash, at 1/3 and 2/3 of the sequence), and the restarts'
recovery times from its summary.json; and whether the isolated trajectory is
the in-process one. Run it on an otherwise idle machine: all of it is CPU time.
"""
import argparse
import csv
import json
import os
import resource
import signal
import statistics
import subprocess
import sys
import time


def children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def write_profile(base, isolation, path):
    with open(base) as f:
        p = json.load(f)
    p.pop("$schema", None)
    p["estimator"]["isolation"] = isolation
    p.setdefault("output", {})["progress"] = False
    p["name"] = p["name"] + "-" + isolation
    with open(path, "w") as f:
        json.dump(p, f, indent=2)
    return path


def frame_cpu_median(out):
    with open(os.path.join(out, "frames.csv"), newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["outcome"] == "processed" and r["frame_cpu_ns"] not in ("", "-1")]
    return statistics.median(int(r["frame_cpu_ns"]) for r in rows) * 1e-6


def run(args, profile, out, crash_at=()):
    cmd = ["nice", "-n", "10", args.crvios, "run", profile, "--dataset", args.sequence, "--out", out, "--quiet"]
    before = children_cpu()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    start = time.monotonic()
    for at in crash_at:
        time.sleep(max(0.0, at - (time.monotonic() - start)))
        # The crvios process is the child of `nice` (exec'd: same pid); its worker is its child.
        workers = subprocess.run(["pgrep", "-P", str(proc.pid), "-f", "crvios-estimator-worker"],
                                 capture_output=True, text=True).stdout.split()
        for pid in workers:
            os.kill(int(pid), signal.SIGSEGV)
    _, err = proc.communicate()
    if proc.returncode != 0:
        sys.exit("crvios run failed (%d): %s" % (proc.returncode, err[-2000:]))
    cpu = children_cpu() - before
    with open(os.path.join(out, "summary.json")) as f:
        s = json.load(f)
    return {"tree_cpu_s": cpu, "summary_cpu_s": s["cpu_seconds"], "frames": s["frames_processed"],
            "frame_cpu_ms": frame_cpu_median(out), "wall_s": s["wall_seconds"], "summary": s,
            "trajectory": open(os.path.join(out, "trajectory.tum")).read()}


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("sequence")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--out", default="runs/isolation_cost")
    ap.add_argument("--crvios", default=os.path.join(here, "..", "build", "bin", "crvios"))
    ap.add_argument("--profile", default=os.path.join(here, "..", "profiles", "msckf.json"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    profiles = {m: write_profile(args.profile, m, os.path.join(args.out, m + ".json")) for m in ("in_process", "process")}
    results = {"in_process": [], "process": []}
    for k in range(args.runs):
        for mode in ("in_process", "process"):
            r = run(args, profiles[mode], os.path.join(args.out, "%s-%d" % (mode, k)))
            results[mode].append(r)
            print("%-10s run %d: %.3f s tree CPU, %.3f s summary CPU, %d frames, %.3f ms/frame (tree), "
                  "frame_cpu median %.3f ms, wall %.2f s" % (mode, k, r["tree_cpu_s"], r["summary_cpu_s"], r["frames"],
                                                             r["tree_cpu_s"] / r["frames"] * 1e3, r["frame_cpu_ms"],
                                                             r["wall_s"]), flush=True)
    report = {"sequence": args.sequence, "runs": args.runs}
    for key, per_frame in (("tree_cpu_ms_per_frame", lambda r: r["tree_cpu_s"] / r["frames"] * 1e3),
                           ("summary_cpu_ms_per_frame", lambda r: r["summary_cpu_s"] / r["frames"] * 1e3),
                           ("frame_cpu_median_ms", lambda r: r["frame_cpu_ms"])):
        med = {m: statistics.median(per_frame(r) for r in results[m]) for m in results}
        report[key] = {"in_process": med["in_process"], "process": med["process"],
                       "ratio": med["process"] / med["in_process"]}
        print("%-26s median in-process %.4f, isolated %.4f, ratio %.4f" %
              (key, med["in_process"], med["process"], med["process"] / med["in_process"]))
    identical = all(r["trajectory"] == results["in_process"][0]["trajectory"] for m in results for r in results[m])
    report["trajectories_identical"] = identical
    print("trajectories identical across all runs and modes:", identical)
    wall = statistics.median(r["wall_s"] for r in results["process"])
    crash = run(args, profiles["process"], os.path.join(args.out, "process-crashed"), crash_at=(wall / 3, 2 * wall / 3))
    events = crash["summary"]["estimator_restart_events"]
    report["restarts"] = events
    for e in events:
        print("restart at frame %d (%s): recovery %.3f s, %d frames lost" %
              (e["frame_index"], e["reason"], e["recovery_seconds"] or -1, e["frames_lost"]))
    with open(os.path.join(args.out, "isolation_cost.json"), "w") as f:
        json.dump(report, f, indent=2)


if __name__ == "__main__":
    main()
