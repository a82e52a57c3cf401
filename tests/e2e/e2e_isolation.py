#!/usr/bin/python3
"""End-to-end tests of estimator isolation ("isolation": "process"): a plugin
that crashes (SIGSEGV) or hangs on its N-th frame does not take the host
down; the same plugin in the host's process does; msckf isolated gives the
trajectory it gives in-process.

usage: e2e_isolation.py CASE CRVIOS SOURCE_DIR SHARED_DATA_DIR WORK_DIR BROKEN_PLUGIN_DIR
Exit 0 pass, 1 fail, 77 skip when the shared EuRoC material is absent.
"""
import json
import os
import resource
import signal
import subprocess
import sys

from e2e_common import check
from e2e_run import Env, check_frames_csv, check_tum

FAULT_FRAME = 30
FRAMES = 95  # V1_01_micro's stereo frames
# Each fresh instance counts its frames from 0: it faults again FAULT_FRAME
# frames after the restart, i.e. on frames 30, 61 and 92.
FAULT_FRAMES = [FAULT_FRAME, 2 * FAULT_FRAME + 1, 3 * FAULT_FRAME + 2]


class IsolationEnv(Env):
    def __init__(self, argv):
        super().__init__(argv)
        self.broken = argv[6]

    def fixture_profile(self, plugin, isolation, timeout_s=None):
        estimator = {"plugin": plugin, "config": {"fault_frame": FAULT_FRAME}, "isolation": isolation}
        if timeout_s is not None:
            estimator["isolation_timeout_s"] = timeout_s
        return self.profile(plugin + "-" + isolation + ".json",
                            {"name": plugin, "estimator": estimator, "plugin_dirs": [self.broken],
                             "output": {"progress": False}})


def summary_of(out):
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def check_survived(env, plugin, reason, timeout_s=None):
    """The run completes; every fault is one restart; the outputs hold everything."""
    env.need_data()
    out = os.path.join(env.work, "run")
    p = env.run("run", env.fixture_profile(plugin, "process", timeout_s), "--dataset", env.micro, "--out", out,
                "--groundtruth", env.gt, timeout=120)
    check(p.returncode == 0, "the isolated run of %s completes (exit %d)" % (plugin, p.returncode))
    s = summary_of(out)
    check(s["complete"] is True and s["status"] == "completed", "summary.json: completed")
    check(s["estimator_isolation"] == "process", "summary.json: estimator_isolation process")
    check(s["estimator_restarts"] == len(FAULT_FRAMES), "3 restarts counted (%s)" % s["estimator_restarts"])
    events = s["estimator_restart_events"]
    check([e["frame_index"] for e in events] == FAULT_FRAMES, "restarted at frames %s" % FAULT_FRAMES)
    check(all(e["reason"] == reason for e in events), "every restart's reason is %s" % reason)
    check(all(e["frames_lost"] == 1 for e in events), "one frame lost per restart (the one in the failed call)")
    check(all(e["recovery_seconds"] is not None and e["recovery_seconds"] > 0 for e in events),
          "every restart has a recovery time (%s)" % [e["recovery_seconds"] for e in events])
    check(s["frames_total"] == FRAMES and s["frames_failed"] == len(FAULT_FRAMES),
          "all %d frames logged, %d failed" % (FRAMES, len(FAULT_FRAMES)))
    _, rows = check_frames_csv(os.path.join(out, "frames.csv"), FRAMES)
    failed = [r for r in rows if r[2] == "failed"]
    check([int(r[1]) for r in failed] == FAULT_FRAMES, "frames.csv: the faulting frames are the failed ones")
    check(all(reason in r[3] for r in failed), "frames.csv: each failed row says %s" % reason)
    poses = check_tum(os.path.join(out, "trajectory.tum"))
    check(len(poses) == FRAMES - len(FAULT_FRAMES) == s["poses_written"],
          "trajectory.tum: a pose for every processed frame (%d)" % len(poses))
    frame_times = [int(r[0]) for r in rows]
    first = [int(round(float(l.split()[0]) * 1e9)) for l in poses[:FAULT_FRAME]]
    check(all(abs(a - b) < 1000 for a, b in zip(first, frame_times[:FAULT_FRAME])),
          "the poses before the first fault are kept, at their frames' times")
    check("ate_trans_rmse_m" in s and 0 < s["ate_matched_poses"] <= len(poses),
          "ATE computed over the estimated poses the ground truth covers (%s)" % s.get("ate_matched_poses"))
    log = open(os.path.join(out, "log.txt")).read()
    check(log.count("restarting it") == len(FAULT_FRAMES), "log.txt notes every restart")


def case_crash(env):
    check_survived(env, "crash_on_frame", "SIGSEGV")


def case_hang(env):
    check_survived(env, "hang_on_frame", "timeout", timeout_s=0.3)


def case_in_process_crash(env):
    """Documented: without isolation a crashing plugin takes the host down."""
    env.need_data()
    out = os.path.join(env.work, "run")
    no_core = lambda: resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    p = subprocess.run([env.crvios, "run", env.fixture_profile("crash_on_frame", "in_process"), "--dataset",
                        env.micro, "--out", out], capture_output=True, text=True, timeout=120, preexec_fn=no_core)
    print("exit %d\nstderr: %s" % (p.returncode, p.stderr[-2000:]))
    check(p.returncode == -signal.SIGSEGV, "in-process, the host dies of the plugin's SIGSEGV (exit %d)"
          % p.returncode)
    _, rows = check_frames_csv(os.path.join(out, "frames.csv"), FAULT_FRAME)
    check(len(rows) == FAULT_FRAME, "frames.csv holds the %d frames before the crash, whole" % FAULT_FRAME)
    check(summary_of(out)["complete"] is False, "summary.json is the partial one: the run did not complete")


def case_msckf(env):
    """msckf isolated: the same trajectory as in-process (offline player, no policies)."""
    env.need_data()
    trajectories = {}
    for isolation in ("in_process", "process"):
        prof = env.profile("msckf-" + isolation + ".json", {
            "name": "msckf-" + isolation,
            "estimator": {"plugin": "msckf", "isolation": isolation,
                          "params": {"frontend.max_features": 150, "backend.max_iterations": 10,
                                     "backend.window_size": 20}},
            "output": {"progress": False}})
        out = os.path.join(env.work, isolation)
        p = env.run("run", prof, "--dataset", env.micro, "--out", out, timeout=240)
        check(p.returncode == 0, "msckf %s completes" % isolation)
        s = summary_of(out)
        check(s["estimator_restarts"] == 0, "msckf %s: no restart" % isolation)
        trajectories[isolation] = open(os.path.join(out, "trajectory.tum")).read()
        check(len(check_tum(os.path.join(out, "trajectory.tum"))) > 20, "msckf %s estimated a trajectory" % isolation)
    check(trajectories["in_process"] == trajectories["process"], "isolated and in-process trajectories are identical")


CASES = {"crash": case_crash, "hang": case_hang, "in_process_crash": case_in_process_crash, "msckf": case_msckf}

if __name__ == "__main__":
    CASES[sys.argv[1]](IsolationEnv(sys.argv))
    print("PASS")
