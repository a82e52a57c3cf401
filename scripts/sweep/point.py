"""One point of a sweep: its run folder (point.json with the coordinates and
the command; point-profile.json, the profile given to crvios run, with the
point's board; crvios writes its resolved profile.json beside it) and the
run itself. A point is finished when its summary.json says complete;
running a finished point does nothing, so every executor can resume."""
import copy
import json
import os
import shutil
import subprocess

from .spec import SOURCE_ROOT

OWN_FILES = ("point.json", "point-profile.json")


def point_dir(out, name):
    return os.path.join(out, "points", name)


def is_complete(folder):
    try:
        with open(os.path.join(folder, "summary.json")) as f:
            return json.load(f).get("complete") is True
    except (OSError, ValueError):
        return False


def point_profile(point):
    """The profile as run: the board replaces resources.cpu (and the
    relative IPC, when the board has one); folders are made absolute so the
    file works from the run folder."""
    prof = point["profile"]
    body = copy.deepcopy(prof["body"])
    body["name"] = prof["label"]
    if prof["file"]:
        base = os.path.dirname(prof["file"])
        body["plugin_dirs"] = [d if os.path.isabs(d) else os.path.normpath(os.path.join(base, d))
                               for d in body.get("plugin_dirs", [])]
        if not body["plugin_dirs"]:
            del body["plugin_dirs"]
    res = body.get("resources")
    if res is not None and not point["exclusive"] and res.get("core", -1) >= 0:
        # Shared points run side by side: one pin for all would put them on one core.
        res["core"] = -1
    board = point["board"]
    if board:
        res = body.setdefault("resources", {"mode": "virtual", "sample_period_s": 1.0, "core": 1})
        res["cpu"] = {k: board[k] for k in ("cores", "freq_max_ghz", "freq_min_ghz") if k in board}
        if "relative_ipc" in board:
            res.setdefault("virtual", {})["relative_ipc"] = board["relative_ipc"]
    return body


def effective_board(body):
    """The board of a point without one: the profile's own CPU override."""
    cpu = (body.get("resources") or {}).get("cpu")
    return dict(cpu, name="profile") if cpu else None


def write_point(out, point, dataset, crvios):
    """Writes the point's folder (unless finished) and returns its plan entry."""
    folder = point_dir(out, point["name"])
    os.makedirs(folder, exist_ok=True)
    profile_file = os.path.join(folder, "point-profile.json")
    cmd = [crvios, "run", profile_file, "--dataset", dataset, "--out", folder, "--quiet"]
    for k, v in point["set"].items():
        cmd += ["--set", f"{k}={v!r}" if isinstance(v, float) else f"{k}={v}"]
    entry = {"name": point["name"], "coordinates": point["coordinates"], "grid_ids": point["grid_ids"],
             "resources_mode": point["resources_mode"], "exclusive": point["exclusive"],
             "board": point["board"] or effective_board(point["profile"]["body"]), "dataset": dataset,
             "profile_source": point["profile"]["file"], "command": cmd, "cwd": SOURCE_ROOT}
    if not is_complete(folder):
        with open(profile_file, "w") as f:
            json.dump(point_profile(point), f, indent=2)
        with open(os.path.join(folder, "point.json"), "w") as f:
            json.dump(entry, f, indent=2)
    return entry


def pin_exclusive(folder, slot):
    """An exclusive point pinned by its profile gets the second core of its
    core pair: pair `slot` (GNU parallel's job slot, 1-based) of the cores
    this process may use; under Slurm the job's own two cores (slot 1)."""
    path = os.path.join(folder, "point-profile.json")
    with open(path) as f:
        body = json.load(f)
    res = body.get("resources") or {}
    if res.get("core", -1) < 0:
        return
    cpus = sorted(os.sched_getaffinity(0))
    res["core"] = cpus[(2 * max(1, slot) - 1) % len(cpus)]
    with open(path, "w") as f:
        json.dump(body, f, indent=2)


def run_point(folder, nice=0, slot=1):
    """Runs the point of `folder` unless finished; returns the exit code."""
    if is_complete(folder):
        return 0
    with open(os.path.join(folder, "point.json")) as f:
        entry = json.load(f)
    if entry["exclusive"]:
        pin_exclusive(folder, slot)
    # A run that was interrupted left a partial log: start it afresh.
    for name in os.listdir(folder):
        if name not in OWN_FILES:
            path = os.path.join(folder, name)
            shutil.rmtree(path) if os.path.isdir(path) and not os.path.islink(path) else os.remove(path)
    cmd = (["nice", "-n", str(nice)] if nice else []) + entry["command"]
    with open(os.path.join(folder, "crvios.log"), "w") as log:
        rc = subprocess.run(cmd, cwd=entry["cwd"], stdout=log, stderr=subprocess.STDOUT).returncode
    if rc == 0 and not is_complete(folder):
        return 1
    return rc
