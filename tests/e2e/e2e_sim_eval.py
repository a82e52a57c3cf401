#!/usr/bin/python3
"""End-to-end tests of `crvios sim`, `crvios eval` and of `crvios run` reading
real EuRoC data, through the command line a user types.

usage: e2e_sim_eval.py CASE CRVIOS SOURCE_DIR SHARED_DATA_DIR WORK_DIR
Exit 0 pass, 1 fail, 77 skip (ctest SKIP_RETURN_CODE) when the shared EuRoC
material or an optional Python module is absent. Standard library only,
except the plot case (numpy + matplotlib, as scripts/plot_trajectory.py).
"""
import json
import math
import os
import subprocess
import sys

from e2e_common import SKIP, BaseEnv, check


class Env(BaseEnv):
    def __init__(self, argv):
        super().__init__(argv)
        self.euroc = os.path.join(self.shared, "euroc")
        self.micro = os.path.join(self.euroc, "V1_01_micro")

    def need(self, *paths):
        for p in paths:
            if not os.path.exists(p):
                print("SKIP: shared EuRoC material not found: " + p)
                sys.exit(SKIP)

    def run(self, *args, timeout=600):
        return super().run(*args, timeout=timeout, tail=3000)


def read_asl(path):
    """EuRoC ground truth rows: (t_ns, [p(3), q wxyz(4), v(3), bg(3), ba(3)])."""
    rows = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            v = line.split(",")
            rows.append((int(v[0]), [float(x) for x in v[1:]]))
    return rows


def angle_deg(qa, qb):
    """Angle between two unit quaternions (w, x, y, z), degrees."""
    na = math.sqrt(sum(c * c for c in qa))
    nb = math.sqrt(sum(c * c for c in qb))
    d = abs(sum(a * b for a, b in zip(qa, qb))) / (na * nb)
    return math.degrees(2 * math.acos(min(1.0, d)))


def case_micro_clean(env):
    """`crvios run` on the real V1_01_micro reads every frame and IMU sample;
    the only log lines are the 4 counted skips the data itself requires (its
    cam1/data.csv lists 4 frames past cam0's last one, without PNGs)."""
    env.need(os.path.join(env.micro, "mav0"), os.path.join(env.euroc, "groundtruth", "V1_01_easy.tum"))
    out = os.path.join(env.work, "run")
    p = env.run("run", os.path.join(env.source, "profiles", "default.json"), "--dataset", env.micro, "--out", out,
                "--groundtruth", os.path.join(env.euroc, "groundtruth", "V1_01_easy.tum"))
    check(p.returncode == 0, "crvios run on V1_01_micro exits 0")
    s = json.load(open(os.path.join(out, "summary.json")))
    check(s["frames_total"] == 95 and s["frames_processed"] == 95, "all 95 real stereo frames read and processed")
    check(s["frames_failed"] == 0, "no frame failed")
    check(s["imu_refused"] == 0, "no IMU sample refused (%d)" % s["imu_refused"])
    check(s["imu_samples"] >= 940, "the IMU of the covered 4.7 s played (%d samples)" % s["imu_samples"])
    check(s["frames_skipped_dataset"] == 4, "exactly the 4 unpaired cam1 rows skipped (%d)" % s["frames_skipped_dataset"])
    log = [l for l in open(os.path.join(out, "log.txt")).read().splitlines() if l.strip()]
    unexpected = [l for l in log if not ("cam1/data.csv:" in l and "no cam0 frame" in l)]
    check(not unexpected, "no log line besides the 4 documented cam1 skips %s" % unexpected)
    check(s["log_messages"] == 4, "4 log messages in the summary (%d)" % s["log_messages"])
    bad = [l for l in p.stderr.splitlines() if "warning" in l.lower() or "error" in l.lower()]
    check(not bad, "no warning or error on stderr %s" % bad)
    check("ate_trans_rmse_m" in s and s["ate_matched_poses"] >= 40,
          "ATE against the real ground truth (%s poses)" % s.get("ate_matched_poses"))


def case_sim_gt(env):
    """`crvios sim --trajectory V1_02_medium.csv --no-images` over the whole
    file: the written ground truth equals the input within interpolation
    error at the input's own stamps."""
    gt = os.path.join(env.euroc, "groundtruth", "V1_02_medium.csv")
    env.need(gt)
    out = os.path.join(env.work, "v102")
    p = env.run("sim", "--out", out, "--trajectory", gt, "--no-images")
    check(p.returncode == 0, "crvios sim --no-images exits 0")
    rows_in = read_asl(gt)
    rows_out = read_asl(os.path.join(out, "mav0", "state_groundtruth_estimate0", "data.csv"))
    check(rows_out[0][0] == rows_in[0][0], "output starts at the input's first stamp")
    check(len(rows_out) >= 0.99 * len(rows_in), "the whole file replayed (%d rows from %d)" % (len(rows_out), len(rows_in)))
    check(os.path.isfile(os.path.join(out, "mav0", "imu0", "data.csv")), "IMU written")
    check(not os.path.exists(os.path.join(out, "mav0", "cam0", "data")) or
          not os.listdir(os.path.join(out, "mav0", "cam0", "data")), "no images with --no-images")
    j = 0
    n = 0
    sp = sr = sv = 0.0
    worst_p = worst_r = 0.0
    for t, r in rows_in:
        if t > rows_out[-1][0]:
            break
        while j + 1 < len(rows_out) and abs(rows_out[j + 1][0] - t) < abs(rows_out[j][0] - t):
            j += 1
        if abs(rows_out[j][0] - t) > 1000:  # both at 200 Hz; the input jitters by < 1 us
            continue
        o = rows_out[j][1]
        ep = math.sqrt(sum((a - b) ** 2 for a, b in zip(r[0:3], o[0:3])))
        er = angle_deg(r[3:7], o[3:7])
        sp += ep * ep
        sr += er * er
        sv += sum((a - b) ** 2 for a, b in zip(r[7:10], o[7:10]))
        worst_p = max(worst_p, ep)
        worst_r = max(worst_r, er)
        n += 1
    check(n >= 0.99 * len(rows_out), "%d poses compared at common stamps" % n)
    rp, rr, rv = math.sqrt(sp / n), math.sqrt(sr / n), math.sqrt(sv / n)
    print("numbers: whole V1_02 (%d poses): position RMS %.3f mm, max %.3f mm; rotation RMS %.4f deg, max %.4f deg; "
          "velocity RMS %.4f m/s" % (n, rp * 1e3, worst_p * 1e3, rr, worst_r, rv))
    check(rp < 0.5e-3, "position RMS %.3f mm < 0.5 mm" % (rp * 1e3))
    check(worst_p < 3e-3, "position max %.3f mm < 3 mm" % (worst_p * 1e3))
    check(rr < 0.05, "rotation RMS %.4f deg < 0.05 deg" % rr)
    check(rv < 0.03, "velocity RMS %.4f m/s < 0.03 m/s" % rv)
    check(all(abs(a - b) < 1e-9 for a, b in zip(rows_out[0][1][10:16], rows_in[0][1][10:16])),
          "initial biases are the file's first-row biases")


def case_eval_evo(env):
    """`crvios eval` on evo's public V1_02 pair. References: the numpy
    implementation in tests/unit/eval/reference_eval.py (rpg association:
    se3 0.0917309 m; evo's nearest-stamp association: 0.0917271 m)."""
    gt = os.path.join(env.euroc, "groundtruth", "V1_02_medium.csv")
    est = os.path.join(env.euroc, "trajectories", "V1_02_estimate_evo.tum")
    env.need(gt, est)
    p = env.run("eval", "--gt", gt, "--est", est, "--align", "se3", "--json")
    check(p.returncode == 0, "crvios eval exits 0")
    check("4 pose(s) repeat the previous timestamp" in p.stderr, "the 4 repeated stamps are reported")
    j = json.loads(p.stdout)
    a = j["ate"]
    check(a["matched"] == 798, "798 poses matched (%d)" % a["matched"])
    check(abs(a["trans_rmse_m"] - 0.0917309) < 1e-6, "se3 ATE %.7f m = 0.0917309 (rpg definition)" % a["trans_rmse_m"])
    check(abs(a["trans_rmse_m"] - 0.0917271) < 1e-3, "within 1 mm of evo's 0.0917271 m")
    check(abs(a["rot_rmse_deg"] - 2.716670) < 1e-4, "rotation ATE %.6f deg" % a["rot_rmse_deg"])
    re = j["relative_error"]
    check(len(re) == 5 and re[0]["count"] == 690 and abs(re[0]["trans_pct"]["rmse"] - 1.668700) < 1e-5,
          "relative error at 10 %% (7.58 m): %d sub-trajectories, %.6f %%" % (re[0]["count"], re[0]["trans_pct"]["rmse"]))
    p = env.run("eval", "--gt", gt, "--est", est, "--align", "posyaw")
    check(p.returncode == 0 and "0.0918" in p.stdout, "text report, posyaw ATE 0.0918 m")


def case_plot(env):
    """scripts/plot_trajectory.py draws the evo pair into a PNG."""
    gt = os.path.join(env.euroc, "groundtruth", "V1_02_medium.csv")
    est = os.path.join(env.euroc, "trajectories", "V1_02_estimate_evo.tum")
    env.need(gt, est)
    probe = subprocess.run(["/usr/bin/python3", "-c", "import numpy, matplotlib"], capture_output=True)
    if probe.returncode != 0:
        print("SKIP: python3-numpy / python3-matplotlib not installed")
        sys.exit(SKIP)
    png = os.path.join(env.work, "plot.png")
    p = subprocess.run(["/usr/bin/python3", os.path.join(env.source, "scripts", "plot_trajectory.py"), "--gt", gt,
                        "--est", est, "--out", png, "--crvios", env.crvios], capture_output=True, text=True, timeout=300)
    print(p.stdout, p.stderr)
    check(p.returncode == 0, "plot_trajectory.py exits 0")
    with open(png, "rb") as f:
        check(f.read(8) == b"\x89PNG\r\n\x1a\n", "a PNG written")
    check(os.path.getsize(png) > 20000, "the PNG has content (%d bytes)" % os.path.getsize(png))


def case_peer_compare(env):
    """scripts/peer_compare.py runs msckf and a stand-in peer (ground truth
    at the cam0 stamps, 2.5 ms a frame) on the real V1_01_micro and prints
    one table; a failing peer and a template without {traj} are refused."""
    gt = os.path.join(env.euroc, "groundtruth", "V1_01_easy.tum")
    env.need(os.path.join(env.micro, "mav0"), gt)
    script = os.path.join(env.source, "scripts", "peer_compare.py")
    fake = os.path.join(env.source, "tests", "e2e", "fake_peer.py")
    profile = os.path.join(env.source, "profiles", "msckf.json")
    out = os.path.join(env.work, "compare")

    def compare(peer, *extra):
        cmd = ["/usr/bin/python3", script, "--crvios", env.crvios, "--profile", profile, "--peer", peer,
               "--peer-name", "fake", "--out", out, "--groundtruth", gt, *extra, env.micro]
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        print("$ " + " ".join(cmd) + "\n-> exit %d\nstdout: %s\nstderr: %s" % (p.returncode, p.stdout, p.stderr))
        return p

    p = compare(f"/usr/bin/python3 {fake} {{dataset}} {{traj}} {{frames}} {gt}", "--json")
    check(p.returncode == 0, "peer_compare exits 0")
    row = next(line for line in p.stdout.splitlines() if line.startswith("| V1_01_micro "))
    check("| fake ATE (m) |" in p.stdout, "the table names the peer")
    with open(os.path.join(out, "peer_compare.json")) as f:
        r = json.load(f)["rows"][0]
    check(r["peer_ate_m"] is not None and r["peer_ate_m"] < 1e-3, "the peer's ground-truth trajectory scores ~0 after posyaw (%s)" % r["peer_ate_m"])
    with open(os.path.join(out, "V1_01_micro", "peer.tum")) as f:
        written = sum(1 for _ in f)
    check(abs(r["peer_cpu_mean_ms"] - 2.5) < 1e-9 and r["peer_frames"] == written - 1 and written > 50,
          "the peer's initialized frames and CPU read (%d of %d frames)" % (r["peer_frames"], written))
    check(r["crvios_frames"] >= 90 and r["crvios_cpu_mean_ms"] > 0, "crvios's processed frames and CPU read")
    check(abs(r["cpu_ratio_mean"] - r["crvios_cpu_mean_ms"] / 2.5) < 1e-9, "the CPU ratio is crvios's mean over the peer's")
    check(r["crvios_ate_m"] is not None and r["crvios_ate_m"] < 0.05, "msckf at rest on the micro clip (%s m)" % r["crvios_ate_m"])
    check(row.count("|") == 7, "one table row per dataset")

    p = compare(f"/usr/bin/python3 {fake} {{dataset}} {{traj}} {{frames}} {gt} --exit 3")
    check(p.returncode == 2 and "fake on" in p.stderr and "exited 3" in p.stderr and "peer.log" in p.stderr,
          "a failing peer is named, with its exit code and log")
    p = compare(f"/usr/bin/python3 {fake} {{dataset}} {{frames}} {gt}")
    check(p.returncode == 2 and "{traj}" in p.stderr, "a template without {traj} is refused")


CASES = {"micro_clean": case_micro_clean, "peer_compare": case_peer_compare, "sim_gt": case_sim_gt, "eval_evo": case_eval_evo, "plot": case_plot}

if __name__ == "__main__":
    CASES[sys.argv[1]](Env(sys.argv))
    print("PASS")
