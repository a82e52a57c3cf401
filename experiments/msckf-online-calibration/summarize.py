#!/usr/bin/python3
"""Tables of the online-calibration runs: accuracy, CPU per frame, and the
calibration each run ended with against the render's truth (sim.json).

  summarize.py RUN... [--truth SIM_JSON] [--true-td-ms T]

A run folder is a `crvios run --out` folder; calibration.csv is there when
msckf estimated something online.
"""
import argparse
import csv
import json
import math
import os

import numpy as np


def quat_to_rot(qx, qy, qz, qw):
    x, y, z, w = qx, qy, qz, qw
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def angle_deg(R):
    return math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2))))


def true_extrinsics(sim_json):
    d = json.load(open(sim_json))
    out = []
    for cam in d["calibration_truth"]["cameras"]:
        T = np.array(cam["true"]["T_b_c"]).reshape(4, 4).T  # column-major
        out.append(T)
    return out


def read_calibration(run):
    path = os.path.join(run, "calibration.csv")
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return list(csv.DictReader(f))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--truth", help="sim.json of the render (true extrinsics)")
    ap.add_argument("--true-td-ms", type=float, default=None, help="true t_d, ms (t_imu = t_cam + t_d)")
    a = ap.parse_args()
    truth = true_extrinsics(a.truth) if a.truth else None
    print("| run | ATE posyaw (m) | CPU/frame (ms) | final t_d (ms) | t_d within 1 ms from (s) | cam0 rot/trans error (deg/mm) | cam1 rot/trans error (deg/mm) |")
    print("|---|---|---|---|---|---|---|")
    for run in a.runs:
        s = json.load(open(os.path.join(run, "summary.json")))
        ate = s.get("ate_trans_rmse_m")
        cpu = 1e3 * s["estimator_cpu_seconds"] / max(1, s["frames_processed"])
        rows = read_calibration(run)
        td = conv = ""
        errs = ["", ""]
        if rows:
            last = rows[-1]
            td = f"{float(last['time_offset_ms']):.2f}"
            if a.true_td_ms is not None and last["time_offset_estimated"] == "1":
                t0 = int(rows[0]["t_ns"])
                start = None
                for r in rows:
                    ok = abs(float(r["time_offset_ms"]) - a.true_td_ms) < 1.0
                    if not ok:
                        start = None
                    elif start is None:
                        start = (int(r["t_ns"]) - t0) * 1e-9
                conv = "never" if start is None else f"{start:.1f}"
            if truth is not None:
                for k in range(min(2, len(truth))):
                    if f"cam{k}_qw" not in last:
                        continue
                    R = quat_to_rot(*(float(last[f"cam{k}_{c}"]) for c in ("qx", "qy", "qz", "qw")))
                    p = np.array([float(last[f"cam{k}_{c}"]) for c in ("x", "y", "z")])
                    Rt, pt = truth[k][:3, :3], truth[k][:3, 3]
                    errs[k] = f"{angle_deg(Rt.T @ R):.3f} / {1e3 * np.linalg.norm(p - pt):.1f}"
        print(f"| {os.path.basename(run.rstrip('/'))} | {ate:.4f} | {cpu:.2f} | {td} | {conv} | {errs[0]} | {errs[1]} |")


if __name__ == "__main__":
    main()
