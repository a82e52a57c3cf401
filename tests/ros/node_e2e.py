"""crvios_ros end to end on the loopback interface: a short rendered
sequence as a bag (ros.bag's), roscore on 127.0.0.1 at a free port, crvios_ros on the
msckf profile, `rosbag play` of the bag, `rosbag record` of the odometry;
the recorded odometry's ATE against the ground truth, and the node's
latency image -> odometry. argv: CRVIOS CRVIOS_ROS FIXTURE_DIR WORK_DIR.
Exit 0 pass, 1 fail, 77 skip (no roscore / rosbag on PATH)."""
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import xmlrpc.client

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "e2e"))
from e2e_common import SKIP, check, fail  # noqa: E402 (the e2e tests' exit-code protocol)

PROFILE = {
    "name": "msckf-ros-test",
    "estimator": {"plugin": "msckf", "params": {"frontend.max_features": 150, "backend.max_iterations": 10,
                                                "backend.window_size": 20}, "config": {}},
    "policies": [],
    "player": {"mode": "offline"},
    "output": {"progress": False},
}


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run(cmd, env=None, timeout=120):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    print("$ " + " ".join(cmd) + "\n-> exit %d\nstdout: %s\nstderr: %s" % (p.returncode, p.stdout[-2000:], p.stderr[-2000:]))
    return p


def wait_for(predicate, what, timeout_s):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            if predicate():
                return
        except (OSError, xmlrpc.client.Error):
            pass
        time.sleep(0.2)
    fail("timed out after %d s waiting for %s" % (timeout_s, what))


def subscribed(master, topic):
    code, _, state = master.getSystemState("/node_e2e")
    return code == 1 and any(t == topic and nodes for t, nodes in state[1])


def stop(process, name):
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
            fail(name + " did not stop within 30 s of SIGINT")


def odometry_to_tum(bag_path, tum_path):
    import rosbag  # python3-rosbag, installed with ROS
    n = 0
    with rosbag.Bag(bag_path) as bag, open(tum_path, "w") as out:
        for _, msg, _ in bag.read_messages(topics=["/crvios_ros/odometry"]):
            p, q = msg.pose.pose.position, msg.pose.pose.orientation
            out.write("%d.%09d %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n" % (
                msg.header.stamp.secs, msg.header.stamp.nsecs, p.x, p.y, p.z, q.x, q.y, q.z, q.w))
            n += 1
    return n


def read_diagnostics(bag_path):
    import rosbag
    with rosbag.Bag(bag_path) as bag:
        return [{kv.key: kv.value for kv in msg.status[0].values}
                for _, msg, _ in bag.read_messages(topics=["/crvios_ros/diagnostics"])]


def main():
    crvios, crvios_ros, fixture, work = sys.argv[1:5]
    for tool in ("roscore", "rosbag"):
        if shutil.which(tool) is None:
            print("skipped: %s not on PATH (install ROS 1 as ros/README.md says)" % tool)
            return SKIP
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    # The 4 s rendered sequence and its bag that ros.bag (test_bag_run.cpp)
    # wrote, its ctest fixture: rendering is the slow part.
    data, bag = os.path.join(fixture, "data"), os.path.join(fixture, "seq.bag")
    if not os.path.isfile(bag):
        fail(bag + " is missing: run ros.bag first (ctest does, it is this test's fixture)")
    with open(os.path.join(data, "mav0", "cam0", "data.csv")) as f:
        frames = sum(1 for line in f if line.strip() and not line.startswith("#"))
    profile = os.path.join(work, "profile.json")
    with open(profile, "w") as f:
        json.dump(PROFILE, f)

    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:%d" % port, ROS_IP="127.0.0.1",
               ROS_HOME=os.path.join(work, "ros_home"), ROS_LOG_DIR=os.path.join(work, "ros_log"))
    env.pop("ROS_HOSTNAME", None)
    master = xmlrpc.client.ServerProxy(env["ROS_MASTER_URI"])
    logs = {name: open(os.path.join(work, name + ".log"), "w") for name in ("roscore", "crvios_ros", "record")}
    processes = []
    try:
        core = subprocess.Popen(["roscore", "-p", str(port)], env=env, stdout=logs["roscore"], stderr=subprocess.STDOUT)
        processes.append((core, "roscore"))
        wait_for(lambda: master.getSystemState("/node_e2e")[0] == 1, "roscore at " + env["ROS_MASTER_URI"], 30)
        node = subprocess.Popen([crvios_ros, profile, "--calib", data, "--out", os.path.join(work, "run_ros")],
                                env=env, stdout=logs["crvios_ros"], stderr=subprocess.STDOUT)
        processes.insert(0, (node, "crvios_ros"))
        record = subprocess.Popen(["rosbag", "record", "-O", os.path.join(work, "odometry.bag"), "/crvios_ros/odometry",
                                   "/crvios_ros/diagnostics", "__name:=node_e2e_record"], env=env, stdout=logs["record"], stderr=subprocess.STDOUT)
        processes.insert(0, (record, "rosbag record"))
        for topic in ("/imu0", "/cam0/image_raw", "/cam1/image_raw"):
            wait_for(lambda: subscribed(master, topic), "crvios_ros to subscribe to " + topic, 60)
        wait_for(lambda: subscribed(master, "/crvios_ros/odometry"), "rosbag record to subscribe", 30)
        check(run(["rosbag", "play", "-q", "-d", "1", bag], env=env, timeout=120).returncode == 0,
              "rosbag play plays the bag")
        time.sleep(2)  # the last frames through the estimator and the recorder
        for process, name in processes:
            stop(process, name)
        processes = []
    finally:
        for process, name in processes:
            if process.poll() is None:
                process.kill()
                process.wait()
        for f in logs.values():
            f.close()
    with open(os.path.join(work, "crvios_ros.log")) as f:
        node_log = f.read()
    print("crvios_ros log (tail):\n" + node_log[-1500:])
    check(node.returncode == 0, "crvios_ros exits 0 on SIGINT")
    with open(os.path.join(work, "run_ros", "summary.json")) as f:
        summary = json.load(f)
    print("summary: " + json.dumps(summary))
    check(summary["frames_total"] == frames, "the node played every frame of the bag (%d of %d)" % (summary["frames_total"], frames))
    tum = os.path.join(work, "odometry.tum")
    n = odometry_to_tum(os.path.join(work, "odometry.bag"), tum)
    check(n >= frames // 2 and n == summary["poses_published"],
          "%d odometry messages recorded, as many as the node published" % n)
    diagnostics = read_diagnostics(os.path.join(work, "odometry.bag"))
    check(len(diagnostics) == frames, "one diagnostics message per frame (%d)" % len(diagnostics))
    last = diagnostics[-1]
    print("last diagnostics: " + json.dumps(last))
    check(all(k in last for k in ("outcome", "kappa_f", "kappa_p", "frames_dropped_policy", "frames_lost_lag")) and
          any(k.startswith("param.") for k in last), "diagnostics carry the decisions and the parameters")
    check(int(last["frames_processed"]) == summary["frames_processed"], "diagnostics count the processed frames")
    gt = os.path.join(data, "mav0", "state_groundtruth_estimate0", "data.csv")
    p = run([crvios, "eval", "--gt", gt, "--est", tum, "--json"])
    check(p.returncode == 0, "crvios eval on the recorded odometry")
    ate = json.loads(p.stdout)
    rmse = ate.get("ate", ate).get("trans_rmse_m") if isinstance(ate.get("ate", ate), dict) else None
    print("eval: " + p.stdout)
    check(rmse is not None and rmse < 0.1, "ATE of the recorded odometry %s m < 0.1 m" % rmse)
    print("latency image -> odometry: median %.3f ms, p95 %.3f ms, max %.3f ms over %d frames" % (
        summary["latency_ms_median"], summary["latency_ms_p95"], summary["latency_ms_max"], summary["poses_published"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
