#!/usr/bin/python3
"""End-to-end tests of `crvios run` and `crvios profile check`.

usage: e2e_run.py CASE CRVIOS SOURCE_DIR SHARED_DATA_DIR WORK_DIR
Exit 0 pass, 1 fail, 77 skip (ctest SKIP_RETURN_CODE) when the shared EuRoC
material or an optional Python module is absent.
"""
import csv
import json
import os
import signal
import subprocess
import sys
import time

from e2e_common import SKIP, BaseEnv, check, fail


class Env(BaseEnv):
    def __init__(self, argv):
        super().__init__(argv)
        self.micro = os.path.join(self.shared, "euroc", "V1_01_micro")
        self.gt = os.path.join(self.shared, "euroc", "groundtruth", "V1_01_easy.tum")

    def need_data(self):
        if not os.path.isdir(os.path.join(self.micro, "mav0")):
            print("SKIP: shared EuRoC data not found at " + self.micro)
            sys.exit(SKIP)

    def profile(self, name, body):
        path = os.path.join(self.work, name)
        with open(path, "w") as f:
            f.write(body if isinstance(body, str) else json.dumps(body, indent=2))
        return path


def read_frames(path):
    with open(path, newline="") as f:
        text = f.read()
    rows = list(csv.reader(text.splitlines()))
    return text, rows


def check_frames_csv(path, min_rows):
    text, rows = read_frames(path)
    check(len(rows) >= 1 + min_rows, "%s has a header and >= %d rows (%d)" % (path, min_rows, len(rows) - 1))
    header = rows[0]
    check(header[:5] == ["t_ns", "frame_index", "outcome", "reason", "status"], "frames.csv header starts as documented")
    for c in ["frame_cpu_ns", "kappa_f", "kappa_p", "changes", "chi", "stress_active", "diagnostics"]:
        check(c in header, "frames.csv has column " + c)
    check(text.endswith("\n"), "frames.csv ends with a complete line")
    for i, r in enumerate(rows[1:]):
        if len(r) != len(header):
            fail("frames.csv row %d has %d fields, header %d" % (i + 1, len(r), len(header)))
        if r[2] not in ("processed", "dropped", "lost", "failed"):
            fail("frames.csv row %d outcome %r" % (i + 1, r[2]))
        int(r[0])
    times = [int(r[0]) for r in rows[1:]]
    check(times == sorted(times) and len(set(times)) == len(times), "frames.csv times strictly increase")
    return header, rows[1:]


def check_tum(path):
    with open(path) as f:
        text = f.read()
    lines = [l for l in text.splitlines() if l and not l.startswith("#")]
    for i, l in enumerate(lines):
        fields = l.split()
        if len(fields) != 8:
            fail("trajectory.tum line %d has %d fields" % (i + 1, len(fields)))
        values = [float(x) for x in fields]
        qn = sum(v * v for v in values[4:]) ** 0.5
        if abs(qn - 1) > 1e-6:
            fail("trajectory.tum line %d quaternion norm %f" % (i + 1, qn))
        if len(fields[0].split(".")[1]) != 9:
            fail("trajectory.tum line %d time without ns precision: %s" % (i + 1, fields[0]))
    check(not text or text.endswith("\n"), "trajectory.tum ends with a complete line")
    return lines


def case_run_default(env):
    env.need_data()
    out = os.path.join(env.work, "run")
    p = env.run("run", os.path.join(env.source, "profiles", "default.json"), "--dataset", env.micro,
                "--out", out, "--groundtruth", env.gt)
    check(p.returncode == 0, "crvios run profiles/default.json exits 0")
    for f in ["trajectory.tum", "frames.csv", "summary.json", "profile.json", "log.txt"]:
        check(os.path.isfile(os.path.join(out, f)), f + " written")
    s = json.load(open(os.path.join(out, "summary.json")))
    for key in ["frames_total", "frames_processed", "frames_dropped_policy", "frames_lost_lag",
                "frames_skipped_dataset", "sequence_seconds", "wall_seconds", "cpu_seconds",
                "cpu_usage_percent", "estimator", "profile", "parameters_final"]:
        check(key in s, "summary.json has " + key)
    check(s["complete"] is True, "summary.json complete")
    host_cpu = s.get("host_cpu", {})
    check(host_cpu.get("processors", 0) >= 1 and "model_name" in host_cpu,
          "summary.json names the CPU that measured the times (%s)" % host_cpu)
    check("virtual_scale" not in host_cpu, "no virtual scale outside resources mode virtual")
    check(s["frames_total"] == 95, "95 frames of V1_01_micro played (%d)" % s["frames_total"])
    check(s["frames_processed"] + s["frames_dropped_policy"] + s["frames_lost_lag"] + s["frames_failed"]
          == s["frames_total"], "frame counts add up")
    check(s["frames_processed"] == 95, "offline, no policies: every frame processed")
    check(s["estimator"] == "imu_dead_reckoning" and s["profile"] == "default", "summary names estimator and profile")
    check(abs(s["cpu_usage_percent"] - s["cpu_seconds"] / s["sequence_seconds"] * 100) < 1e-6,
          "cpu_usage_percent = cpu_seconds / sequence_seconds x 100")
    check(4.5 < s["sequence_seconds"] < 7.0, "sequence_seconds %.3f (4.7 s of frames + IMU lead)" % s["sequence_seconds"])
    check(s["parameters_final"].get("init.rest_samples") == 200, "profile parameter applied and reported")
    header, rows = check_frames_csv(os.path.join(out, "frames.csv"), 95)
    check(len(rows) == 95, "one frames.csv row per frame")
    poses = check_tum(os.path.join(out, "trajectory.tum"))
    check(len(poses) == s["poses_written"] and len(poses) > 0, "%d poses in trajectory.tum" % len(poses))
    check("ate_trans_rmse_m" in s and "ate_rot_rmse_deg" in s, "ATE computed against the given ground truth")
    check(s["ate_matched_poses"] > 10, "ATE matched %d poses" % s["ate_matched_poses"])
    print("numbers: ATE %.3f m / %.3f deg over %d poses (IMU-only dead reckoning), cpu %.3f s for %.3f s, wall %.3f s"
          % (s["ate_trans_rmse_m"], s["ate_rot_rmse_deg"], s["ate_matched_poses"], s["cpu_seconds"],
             s["sequence_seconds"], s["wall_seconds"]))
    resolved = json.load(open(os.path.join(out, "profile.json")))
    check(resolved["name"] == "default" and resolved["player"]["mode"] == "offline", "resolved profile copied")
    p = env.run("profile", "check", os.path.join(out, "profile.json"))
    check(p.returncode == 0, "the resolved profile.json is itself a valid profile")


def case_run_policy(env):
    env.need_data()
    prof = env.profile("decimate.json", {
        "name": "decimate", "estimator": {"plugin": "imu_dead_reckoning"},
        "policies": [{"plugin": "fixed_decimation", "params": {"decimation.every_n": 4}}]})
    out = os.path.join(env.work, "run")
    p = env.run("run", prof, "--dataset", env.micro, "--out", out, "--set", "fixed_decimation:decimation.every_n=5")
    check(p.returncode == 0, "run with a policy exits 0")
    s = json.load(open(os.path.join(out, "summary.json")))
    header, rows = check_frames_csv(os.path.join(out, "frames.csv"), 95)
    dropped = [r for r in rows if r[2] == "dropped"]
    check(s["frames_dropped_policy"] == len(dropped) and len(dropped) > 0,
          "%d frames dropped by the policy, counted in the summary" % len(dropped))
    check(all(r[3].startswith("fixed_decimation") for r in dropped), "drop reasons name the policy")
    check(all("multiple of 5" in r[3] for r in dropped), "--set overrode the policy's parameter (every 5th frame)")
    status_by_index = {int(r[1]): r[4] for r in rows}
    expected = [i for i in status_by_index if (i + 1) % 5 == 0 and status_by_index.get(i - 1) not in (None, "initializing")]
    check(sorted(int(r[1]) for r in dropped) == expected,
          "every 5th frame after initialization dropped (%d frames)" % len(expected))
    d = header.index("diagnostics")
    check(any("fixed_decimation." in r[d] for r in rows), "policy diagnostics in frames.csv")
    # never while initializing: the status of each dropped frame's predecessor is not initializing
    status = {int(r[1]): r[4] for r in rows}
    check(all(status.get(int(r[1]) - 1, "initializing") != "initializing" for r in dropped),
          "no drop right after an initializing frame")


def case_misspelled(env):
    bad = env.profile("misspelled.json", '{\n  "name": "bad",\n  "estimator": {"plugin": "imu_dead_reckoning", "parmas": {}}\n}\n')
    p = env.run("profile", "check", bad)
    check(p.returncode == 2, "profile check refuses a misspelled key with exit 2")
    check("/estimator/parmas" in p.stderr and "did you mean 'params'?" in p.stderr,
          "the message names the path and the hint")
    p = env.run("run", bad, "--dataset", env.micro, "--out", os.path.join(env.work, "never"))
    check(p.returncode == 2 and "/estimator/parmas" in p.stderr, "crvios run refuses it before running")
    check(not os.path.exists(os.path.join(env.work, "never")), "no run folder made for a refused profile")
    # 100,000 nested arrays overflowed the JSON parser's stack (SIGSEGV): now refused, exit 2, before parsing.
    head = '{"name": "d", "estimator": {"plugin": "imu_dead_reckoning", "config": {"a": '
    deep = env.profile("deep.json", head + "[" * 100000 + "]" * 100000 + "}}}")
    # Root, estimator and config are 3 levels: the 62nd array is the 65th.
    error = f"{deep}: /estimator/config/a/0/0/0/0/0/…: JSON nested deeper than 64 levels (line 1, column {len(head) + 62})"
    never = os.path.join(env.work, "never")
    for command in (["profile", "check", deep], ["run", deep, "--dataset", env.micro, "--out", never]):
        p = env.run(*command)
        check(p.returncode == 2 and error in p.stderr,
              f"crvios {command[0]} refuses a profile nested too deep with its path")
    syntax = env.profile("syntax.json", '{\n  "name": "x",\n  "estimator": {"plugin": "imu_dead_reckoning",}\n}\n')
    p = env.run("profile", "check", syntax)
    check(p.returncode == 2 and "syntax.json:3:" in p.stderr, "a JSON syntax error names file:line")
    params = env.profile("params.json", {"name": "p", "estimator": {"plugin": "imu_dead_reckoning", "params": {
        "init.rest_samples": 2.5, "integration.gravity": 20, "init.rest_sample": 100}},
        "policies": [{"plugin": "fixed_decimaton"}], "player": {"rate": "fast"}})
    p = env.run("profile", "check", params)
    check(p.returncode == 2, "profile check refuses bad structure")
    check("/player/rate" in p.stderr, "structure errors reported first")
    params2 = env.profile("params2.json", {"name": "p", "estimator": {"plugin": "imu_dead_reckoning", "params": {
        "init.rest_samples": 250.5, "integration.gravity": 20, "init.rest_sample": 100}},
        "policies": [{"plugin": "fixed_decimaton"}]})
    p = env.run("profile", "check", params2)
    check(p.returncode == 2 and "4 problems" in p.stderr, "every plugin-level problem is collected (4)")
    for fragment in ["/estimator/params/init.rest_samples: 'init.rest_samples'", "expects an integer",
                     "/estimator/params/integration.gravity", "expects a value in [9.7, 9.9]",
                     "did you mean 'init.rest_samples'?", "/policies/0/plugin", "did you mean 'fixed_decimation'?"]:
        check(fragment in p.stderr, "profile check explains: " + fragment)
    p = env.run("profile", "check", os.path.join(env.source, "profiles", "default.json"))
    check(p.returncode == 0 and "ok" in p.stdout, "profiles/default.json passes profile check")


def case_killed(env):
    env.need_data()
    prof = env.profile("rt.json", {"name": "rt", "estimator": {"plugin": "imu_dead_reckoning"},
                                   "player": {"mode": "realtime", "rate": 1.0, "queue_size": 2}})
    out = os.path.join(env.work, "run")
    proc = subprocess.Popen([env.crvios, "run", prof, "--dataset", env.micro, "--out", out],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    time.sleep(3.5)
    check(proc.poll() is None, "the real-time run is still going after 3.5 s")
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    header, rows = check_frames_csv(os.path.join(out, "frames.csv"), 10)
    check(len(rows) < 95, "killed mid-run (%d of 95 frames logged)" % len(rows))
    poses = check_tum(os.path.join(out, "trajectory.tum"))
    check(len(poses) >= 5, "trajectory.tum readable with %d poses" % len(poses))
    summary = os.path.join(out, "summary.json")
    if os.path.exists(summary):
        s = json.load(open(summary))
        check(s["complete"] is False, "the partial summary.json parses and says it is partial")


def case_unreadable_png(env):
    """A frame whose PNG cannot be decoded is one failed frame, counted once."""
    env.need_data()
    data = os.path.join(env.work, "micro_bad_png")
    src = os.path.join(env.micro, "mav0")
    bad = None
    for folder, _, files in os.walk(src):
        dst = os.path.join(data, "mav0", os.path.relpath(folder, src))
        os.makedirs(dst, exist_ok=True)
        for name in sorted(files):
            target = os.path.join(dst, name)
            if bad is None and folder.endswith(os.path.join("cam1", "data")) and name.endswith(".png"):
                bad = target  # the first cam1 image: garbage bytes
                with open(target, "w") as f:
                    f.write("this is not a PNG")
            else:
                os.symlink(os.path.join(folder, name), target)
    check(bad is not None, "a cam1 PNG replaced by garbage")
    out = os.path.join(env.work, "run_bad_png")
    p = env.run("run", os.path.join(env.source, "profiles", "default.json"), "--dataset", data, "--out", out)
    check(p.returncode == 0, "the run goes on past an unreadable PNG (exit %d)" % p.returncode)
    s = json.load(open(os.path.join(out, "summary.json")))
    check(s["frames_total"] == 95, "all 95 frames reach the player (%d)" % s["frames_total"])
    check(s["frames_failed"] == 1, "the frame with the bad PNG failed (%d)" % s["frames_failed"])
    check(s["frames_images_unreadable"] == 1, "and is the one unreadable image (%d)" % s["frames_images_unreadable"])
    # V1_01_micro's own 4 cam1 rows past cam0's end are its only dataset skips.
    check(s["frames_skipped_dataset"] == 4, "it is not also counted as a dataset skip (%d, the 4 unpaired rows)"
          % s["frames_skipped_dataset"])
    check(s["frames_processed"] + s["frames_dropped_policy"] + s["frames_lost_lag"] + s["frames_failed"]
          == s["frames_total"], "frame counts add up")
    _, rows = check_frames_csv(os.path.join(out, "frames.csv"), 95)
    failed = [r for r in rows if r[2] == "failed"]
    check(len(failed) == 1 and bad in failed[0][3], "frames.csv: the failed row names the file (%s)" % failed)
    check("1 failed" in p.stdout, "the run's report says 1 failed")
    log = open(os.path.join(out, "log.txt")).read()
    check(bad in log, "log.txt names the unreadable file")


def case_schema(env):
    try:
        import jsonschema
    except ImportError:
        print("SKIP: python3 jsonschema not installed")
        sys.exit(SKIP)
    schema = json.load(open(os.path.join(env.source, "profiles", "profile.schema.json")))
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    folder = os.path.join(env.source, "profiles")
    for name in sorted(os.listdir(folder)):
        if name.endswith(".json") and name != "profile.schema.json":
            errors = list(validator.iter_errors(json.load(open(os.path.join(folder, name)))))
            check(not errors, "profiles/%s valid against the schema %s" % (name, [e.message for e in errors]))
    bad = {"name": "x", "estimator": {"plugin": "y", "parmas": {}}}
    check(list(validator.iter_errors(bad)), "the schema refuses a misspelled key too")


CASES = {"run_default": case_run_default, "run_policy": case_run_policy, "misspelled": case_misspelled,
         "killed": case_killed, "schema": case_schema, "unreadable_png": case_unreadable_png}

if __name__ == "__main__":
    CASES[sys.argv[1]](Env(sys.argv))
    print("PASS")
