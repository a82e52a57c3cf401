#!/usr/bin/python3
"""A stand-in for an external VIO runner, for scripts/peer_compare.py's test:
it writes the dataset's ground truth at the cam0 stamps (offset by a
constant, which posyaw alignment removes) as its trajectory and 2.5 ms per
frame, the first frame not initialized.

  fake_peer.py DATASET TRAJ FRAMES GROUNDTRUTH.tum [--exit N]
"""
import csv
import os
import sys


def main():
    dataset, traj, frames, gt_path = sys.argv[1:5]
    if "--exit" in sys.argv:
        print("fake peer: failing as asked")
        sys.exit(int(sys.argv[sys.argv.index("--exit") + 1]))
    mav0 = os.path.join(dataset, "mav0")
    gt = []  # (t_ns, [x y z qw qx qy qz])
    with open(gt_path) as f:
        for line in f:
            v = line.split()
            if v and not v[0].startswith("#"):
                x = [float(c) for c in v[1:8]]
                gt.append((round(float(v[0]) * 1e9), x[0:3] + [x[6], x[3], x[4], x[5]]))
    stamps = []
    with open(os.path.join(mav0, "cam0", "data.csv")) as f:
        for row in csv.reader(f):
            if row and not row[0].startswith("#"):
                stamps.append(int(row[0]))
    j = 0
    with open(traj, "w") as t, open(frames, "w") as fr:
        fr.write("t_cam,cpu_ms,initialized\n")
        first = True
        for s in stamps:
            if s < gt[0][0] or s > gt[-1][0]:
                continue
            while j + 1 < len(gt) and gt[j + 1][0] <= s:
                j += 1
            p, q = gt[j][1][0:3], gt[j][1][3:7]  # q: w x y z
            t.write(f"{s * 1e-9:.9f} {p[0] + 1.0} {p[1] - 2.0} {p[2] + 0.5} {q[1]} {q[2]} {q[3]} {q[0]}\n")
            fr.write(f"{s},2.5,{0 if first else 1}\n")
            first = False


if __name__ == "__main__":
    main()
