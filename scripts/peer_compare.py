#!/usr/bin/python3
"""Side by side: a crvios profile and an external VIO runner on the same
dataset folders, one table of ATE and per-frame CPU for both.

  peer_compare.py --profile P.json --peer 'CMD {dataset} {traj} {frames}' DATASET... [--out DIR]

The peer is any program, given by path in --peer: a command line (split as
a shell would, not run through one) in which {dataset}, {traj} and {frames}
are replaced by the dataset folder, the trajectory it must write (TUM:
t x y z qx qy qz qw, the IMU pose in its world frame) and the per-frame CSV
it must write: a header with a `cpu_ms` column (thread CPU per processed
frame) and optionally `initialized` (rows with 0 are left out). The shared
OpenVINS runner writes both (its README). No peer code lives here.

Both trajectories are scored by `crvios eval --align posyaw` against the
dataset's ground truth. CPU is compared within one call only: the two run
back to back on the same machine. Exit 0; 2 on bad arguments or a peer or
crvios run that failed (named, with its log).
"""
import argparse
import csv
import json
import os
import shlex
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def die(message):
    print("peer_compare: " + message, file=sys.stderr)
    sys.exit(2)


def run_logged(cmd, log_path, what):
    with open(log_path, "w") as log:
        try:
            p = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT)
        except OSError as e:
            die(f"{what}: cannot run {cmd[0]}: {e.strerror}")
    if p.returncode != 0:
        die(f"{what} exited {p.returncode}; its output: {log_path}")


def ate(crvios, gt, traj):
    p = subprocess.run([crvios, "eval", "--gt", gt, "--est", traj, "--align", "posyaw", "--json"],
                       capture_output=True, text=True)
    if p.returncode != 0:
        return None
    return json.loads(p.stdout)["ate"]["trans_rmse_m"]


def crvios_cpu_ms(frames_csv):
    with open(frames_csv) as f:
        return [float(r["frame_cpu_ns"]) * 1e-6 for r in csv.DictReader(f)
                if r["outcome"] == "processed" and r["frame_cpu_ns"]]


def peer_cpu_ms(frames_csv):
    if not os.path.isfile(frames_csv):
        die(f"the peer wrote no frames file {frames_csv}")
    with open(frames_csv) as f:
        reader = csv.DictReader(f)
        if reader.fieldnames is None or "cpu_ms" not in reader.fieldnames:
            die(f"{frames_csv}: no cpu_ms column (header: {reader.fieldnames})")
        out = []
        for line, r in enumerate(reader, start=2):
            if r.get("initialized", "1") == "0":
                continue
            try:
                out.append(float(r["cpu_ms"]))
            except (TypeError, ValueError):
                die(f"{frames_csv}:{line}: cpu_ms is not a number: {r['cpu_ms']!r}")
        return out


def groundtruth(dataset, given):
    if given is not None:
        if not os.path.isfile(given):
            die(f"--groundtruth {given}: no such file")
        return given
    path = os.path.join(dataset, "mav0", "state_groundtruth_estimate0", "data.csv")
    if os.path.isfile(path):
        return path
    die(f"{dataset}: no mav0/state_groundtruth_estimate0/data.csv to score against (give --groundtruth)")


def fmt(x, digits):
    return "n/a" if x is None else f"{x:.{digits}f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("datasets", nargs="+", help="ASL folders (holding mav0/) with ground truth")
    ap.add_argument("--profile", required=True, help="crvios profile JSON")
    ap.add_argument("--peer", required=True, help="the peer's command line with {dataset} {traj} {frames}")
    ap.add_argument("--peer-name", default="peer", help="its name in the table")
    ap.add_argument("--crvios", default=os.path.join(HERE, "..", "build", "bin", "crvios"))
    ap.add_argument("--out", default="peer-compare", help="folder for both systems' outputs")
    ap.add_argument("--groundtruth", action="append", default=None,
                    help="ground truth (EuRoC csv or TUM) of a dataset without its own; once per dataset, in order")
    ap.add_argument("--json", action="store_true", help="also write OUT/peer_compare.json")
    a = ap.parse_args()
    if not os.access(a.crvios, os.X_OK):
        die(f"{a.crvios}: no crvios executable (build it, or give --crvios)")
    if not os.path.isfile(a.profile):
        die(f"{a.profile}: no such profile")
    try:
        template = shlex.split(a.peer)
    except ValueError as e:
        die(f"--peer: {e}")
    if not template:
        die("--peer is empty")
    for key in ("{dataset}", "{traj}", "{frames}"):
        if not any(key in part for part in template):
            die(f"--peer must contain {key}")
    names = [os.path.basename(os.path.normpath(d)) for d in a.datasets]
    if len(set(names)) != len(names):
        die("two datasets have the same folder name: " + ", ".join(names))
    if a.groundtruth is not None and len(a.groundtruth) != len(a.datasets):
        die(f"--groundtruth given {len(a.groundtruth)} times for {len(a.datasets)} datasets")
    rows = []
    for k, (dataset, name) in enumerate(zip(a.datasets, names)):
        if not os.path.isdir(os.path.join(dataset, "mav0")):
            die(f"{dataset}: no mav0/ folder")
        gt = groundtruth(dataset, a.groundtruth[k] if a.groundtruth else None)
        out = os.path.join(a.out, name)
        os.makedirs(out, exist_ok=True)
        run_dir = os.path.join(out, "crvios")
        run_logged([a.crvios, "run", a.profile, "--dataset", dataset, "--out", run_dir, "--quiet"] +
                   (["--groundtruth", gt] if a.groundtruth else []),
                   os.path.join(out, "crvios.log"), f"crvios run on {dataset}")
        traj, frames = os.path.join(out, "peer.tum"), os.path.join(out, "peer-frames.csv")
        cmd = [part.replace("{dataset}", dataset).replace("{traj}", traj).replace("{frames}", frames)
               for part in template]
        run_logged(cmd, os.path.join(out, "peer.log"), f"{a.peer_name} on {dataset}")
        c, p = crvios_cpu_ms(os.path.join(run_dir, "frames.csv")), peer_cpu_ms(frames)
        row = {"dataset": name,
               "crvios_ate_m": ate(a.crvios, gt, os.path.join(run_dir, "trajectory.tum")),
               "crvios_frames": len(c),
               "crvios_cpu_mean_ms": statistics.fmean(c) if c else None,
               "crvios_cpu_median_ms": statistics.median(c) if c else None,
               "peer_ate_m": ate(a.crvios, gt, traj) if os.path.isfile(traj) else None,
               "peer_frames": len(p),
               "peer_cpu_mean_ms": statistics.fmean(p) if p else None,
               "peer_cpu_median_ms": statistics.median(p) if p else None}
        row["cpu_ratio_mean"] = (row["crvios_cpu_mean_ms"] / row["peer_cpu_mean_ms"]
                                 if row["crvios_cpu_mean_ms"] and row["peer_cpu_mean_ms"] else None)
        rows.append(row)
    peer = a.peer_name
    print(f"| dataset | crvios ATE (m) | crvios CPU mean / median (ms) | {peer} ATE (m) | {peer} CPU mean / median (ms) | CPU ratio (mean) |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['dataset']} | {fmt(r['crvios_ate_m'], 4)} | {fmt(r['crvios_cpu_mean_ms'], 2)} / {fmt(r['crvios_cpu_median_ms'], 2)} "
              f"| {fmt(r['peer_ate_m'], 4)} | {fmt(r['peer_cpu_mean_ms'], 2)} / {fmt(r['peer_cpu_median_ms'], 2)} | {fmt(r['cpu_ratio_mean'], 2)} |")
    if a.json:
        with open(os.path.join(a.out, "peer_compare.json"), "w") as f:
            json.dump({"profile": a.profile, "peer": a.peer, "rows": rows}, f, indent=2)


if __name__ == "__main__":
    main()
