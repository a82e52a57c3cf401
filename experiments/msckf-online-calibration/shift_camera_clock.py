#!/usr/bin/python3
"""Makes a copy of an ASL (EuRoC) folder whose camera clock is off the IMU's.

The images (symlinked) keep their stamps; the IMU and the ground truth are
restamped by -offset, so the image stamped t was taken at IMU time
t - offset: what `crvios sim --time-offset-ms offset` renders, without
rendering again. The written calibration is left as it was (offset 0), as a
user's would be.

  shift_camera_clock.py SRC OUT --offset-ms T
"""
import argparse
import os
import shutil
import sys


def shift_csv(src, dst, offset_ns):
    with open(src) as f, open(dst, "w") as out:
        for line in f:
            if line.startswith("#") or not line.strip():
                out.write(line)
                continue
            stamp, rest = line.split(",", 1)
            out.write(f"{int(stamp) - offset_ns},{rest}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("src")
    ap.add_argument("out")
    ap.add_argument("--offset-ms", type=float, required=True)
    a = ap.parse_args()
    src, out = os.path.join(a.src, "mav0"), os.path.join(a.out, "mav0")
    if not os.path.isdir(src):
        sys.exit(f"{a.src}: no mav0/ folder")
    offset_ns = round(a.offset_ms * 1e6)
    os.makedirs(out, exist_ok=True)
    for entry in sorted(os.listdir(src)):
        s, d = os.path.join(src, entry), os.path.join(out, entry)
        if entry in ("imu0", "state_groundtruth_estimate0"):
            os.makedirs(d, exist_ok=True)
            for f in os.listdir(s):
                if f == "data.csv":
                    shift_csv(os.path.join(s, f), os.path.join(d, f), offset_ns)
                else:
                    shutil.copy(os.path.join(s, f), os.path.join(d, f))
        elif os.path.isdir(s):
            if os.path.lexists(d):
                continue
            os.symlink(os.path.abspath(s), d)
        else:
            shutil.copy(s, d)


if __name__ == "__main__":
    main()
