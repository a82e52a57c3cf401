"""Sweep tests (issue 15): scripts/crvios_sweep.py on GNU parallel, resumed
after an interruption, and on a single-node Slurm on 127.0.0.1.

  sweep_test.py CASE CRVIOS SOURCE_DIR CACHE_DIR WORK_DIR
  CASE: parallel_resume | slurm | bad_input
The sims (two short clean presets) are rendered once into CACHE_DIR and
reused by every case and every later run. Exit 0 pass, 1 fail, 77 skip."""
import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "e2e"))
from e2e_common import SKIP, check, fail  # noqa: E402

CASE, CRVIOS, SOURCE, CACHE, WORK = sys.argv[1:6]
SWEEP = os.path.join(SOURCE, "scripts", "crvios_sweep.py")
sys.path.insert(0, os.path.join(SOURCE, "scripts"))
from sweep.results import MACHINE_COLUMNS  # noqa: E402

PHI = [60, 150]


def write_sweep(name="t", **extra):
    doc = {"name": name, "crvios": CRVIOS, "cache_dir": CACHE, "estimators": ["msckf"],
           "sequences": [{"name": "easy", "sim": {"preset": "easy", "duration_s": 2.5, "clean": True,
                                                 "args": ["--threads", "1"]}},
                         {"name": "medium", "sim": {"preset": "medium", "duration_s": 2.5, "clean": True,
                                                   "args": ["--threads", "1"]}}],
           "boards": ["i3"], "grid": {"frontend.max_features": PHI}}
    doc.update(extra)
    path = os.path.join(WORK, name + ".json")
    with open(path, "w") as f:
        json.dump(doc, f, indent=1)
    return path


def sweep(*args, env=None, timeout=240):
    p = subprocess.run(["/usr/bin/python3", SWEEP, *args], capture_output=True, text=True, timeout=timeout, env=env)
    print("$ crvios_sweep " + " ".join(args) + f"\n-> exit {p.returncode}\n{p.stdout[-3000:]}{p.stderr[-3000:]}")
    return p


def deterministic(results_file):
    """The results table without the machine-dependent columns, by point."""
    with open(results_file, newline="") as f:
        rows = list(csv.DictReader(f))
    return {r["point"]: {k: v for k, v in r.items() if k not in MACHINE_COLUMNS} for r in rows}


def check_table(results_file):
    table = deterministic(results_file)
    check(len(table) == 4, f"{results_file}: 4 points (2 sequences x 2 Phi), found {len(table)}")
    check(all(r["point_status"] == "finished" and r["complete"] == "true" for r in table.values()),
          "every point finished, its summary complete")
    check(sorted({int(r["frontend.max_features"]) for r in table.values()}) == PHI and
          all(float(r["parameters_final.frontend.max_features"]) == float(r["frontend.max_features"])
              for r in table.values()), "each point ran with its Phi (--set reached the estimator)")
    check(all(float(r["ate_trans_rmse_m"]) > 0 for r in table.values()), "every point has an ATE")
    return table


def kill_session(sid):
    """SIGKILL every process of session sid, as a lost login session ends
    them all. Killing the process group is not enough: GNU parallel starts
    each job in a process group of its own, so a running point would outlive
    the kill, finish, and race the resumed sweep's count."""
    end = time.time() + 30
    while time.time() < end:
        alive = []
        for pid in os.listdir("/proc"):
            if not pid.isdigit():
                continue
            try:
                with open(f"/proc/{pid}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            # After the command name: state, ppid, pgrp, session; zombies
            # are dead already.
            if int(fields[3]) == sid and fields[0] != "Z":
                alive.append(int(pid))
        if not alive:
            return
        for pid in alive:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        time.sleep(0.05)
    fail(f"processes of session {sid} survived SIGKILL for 30 s")


def case_parallel_resume():
    path = write_sweep()
    full = os.path.join(WORK, "full")
    if sweep("run", path, "--out", full, "--jobs", "2", "--data-root", WORK).returncode != 0:
        fail("the uninterrupted sweep failed")
    a = check_table(os.path.join(full, "results.csv"))
    check_relative_paths(os.path.join(full, "results.csv"), "full")

    # Interrupted: one point at a time, killed (the whole session, as a lost
    # login would be) once the first point has finished.
    part = os.path.join(WORK, "resumed")
    p = subprocess.Popen(["/usr/bin/python3", SWEEP, "run", path, "--out", part, "--jobs", "1"],
                         start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    points = os.path.join(part, "points")
    first = None
    end = time.time() + 120
    while time.time() < end and first is None and p.poll() is None:
        for name in sorted(os.listdir(points)) if os.path.isdir(points) else []:
            if '"complete": true' in open_text(os.path.join(points, name, "summary.json")):
                first = name
        time.sleep(0.05)
    kill_session(p.pid)
    p.wait()
    check(first is not None, "the interrupted sweep finished one point before the kill")
    summary_first = os.path.join(points, first, "summary.json")
    stamp = os.stat(summary_first).st_mtime_ns
    done = [n for n in os.listdir(points) if '"complete": true' in open_text(os.path.join(points, n, "summary.json"))]
    check(len(done) < 4, f"the kill left points unfinished ({len(done)} of 4 finished)")

    r = sweep("run", path, "--out", part, "--jobs", "2")
    check(r.returncode == 0, "the resumed sweep finished")
    check(f"{len(done)} finished before, {4 - len(done)} to run" in r.stdout, "resuming runs only the unfinished points")
    check(os.stat(summary_first).st_mtime_ns == stamp, "a finished point is not run again")
    b = check_table(os.path.join(part, "results.csv"))
    # Folders differ by the sweep's out dir; everything else must match.
    strip = {k: {c: v for c, v in row.items() if c != "folder"} for k, row in b.items()}
    check(strip == {k: {c: v for c, v in row.items() if c != "folder"} for k, row in a.items()},
          "interrupted + resumed gives the uninterrupted results table (deterministic columns)")


def check_relative_paths(results_file, out_name):
    """The path columns name files relative to the sweep's data root."""
    from sweep.results import PATH_COLUMNS  # noqa: E402
    with open(results_file, newline="") as f:
        rows = list(csv.DictReader(f))
    paths = [r[c] for r in rows for c in PATH_COLUMNS if r.get(c)]
    check(paths and not any(os.path.isabs(p) for p in paths),
          f"results.csv names no absolute path ({[p for p in paths if os.path.isabs(p)][:2]})")
    check(all(r["folder"].startswith(out_name + "/points/") for r in rows),
          f"folder relative to the data root: {rows[0]['folder']}")
    check(all(os.path.isdir(os.path.join(WORK, r["dataset"], "mav0")) for r in rows),
          "dataset resolves from the data root to the ASL folder the point ran on")


def check_data_root_paths():
    """{data_root}/... in a spec's path is below --data-root; other relative
    paths stay relative to the spec's folder."""
    from sweep.spec import Sweep  # noqa: E402
    path = write_sweep("data_root", sequences=[{"name": "a", "path": "{data_root}/real/A-s{seed}"},
                                               {"name": "b", "path": "real/B-s{seed}"}])
    s = Sweep(path, "/data/here")
    got = [q["path"] for q in s.sequences]
    check(got == ["/data/here/real/A-s{seed}", os.path.join(WORK, "real", "B-s{seed}")],
          f"spec paths resolved against the data root and the spec's folder; got {got}")


def open_text(path):
    try:
        with open(path) as f:
            return f.read()
    except OSError:
        return ""


def case_slurm():
    import slurm_local
    why = slurm_local.missing()
    if why:
        print(f"SKIP: Slurm test: {why}")
        sys.exit(SKIP)
    path = write_sweep("slurm")
    cluster = slurm_local.LocalSlurm(os.path.join(WORK, "cluster"))
    # ctest's timeout sends SIGTERM: stop the daemons on the way out.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit("FAIL: terminated"))
    try:
        cluster.start()
        out = os.path.join(WORK, "out")
        r = sweep("run", path, "--out", out, "--slurm", "--wait", env=cluster.env)
        check(r.returncode == 0, "sbatch --wait: the array job and the collect job ran")
        check("as array job" in r.stdout, "the points went as one Slurm array job")
        script = open_text(os.path.join(out, "slurm", "shared.sbatch"))
        check("#SBATCH --array=0-3" in script, "one array task per point")
        check_table(os.path.join(out, "results.csv"))
        logs = [n for n in os.listdir(os.path.join(out, "slurm")) if n.startswith("shared-") and n.endswith(".out")]
        check(len(logs) == 4, f"four array tasks left their Slurm log ({len(logs)})")
    except RuntimeError as e:
        fail(f"{e}\n{cluster.logs()}")
    finally:
        cluster.stop()


def case_bad_input():
    path = write_sweep("bad", grid={"frontend.max_features": [60, "x"]}, boards=["i3", "nosuchboard"])
    r = sweep("check", path)
    check(r.returncode == 2, "a bad sweep file exits 2")
    check("/grid/frontend.max_features/1" in r.stderr, "the error names the JSON path of the bad value")
    path = write_sweep("bad2", boards=["nosuchboard"])
    r = sweep("check", path)
    check(r.returncode == 2 and "/boards/0: unknown board 'nosuchboard'" in r.stderr, "an unknown board is named")
    path = write_sweep("bad3", grid={"frontend.grid_rows,frontend.grid_cols": [[3, 4], [5]]})
    r = sweep("check", path)
    check(r.returncode == 2 and "/grid/frontend.grid_rows,frontend.grid_cols/1: expected 2 value(s)" in r.stderr,
          "a joint grid value of the wrong length is named")
    # Deeper than the host's JSON readers take (64 levels): a clear error at the
    # place, not json's RecursionError. Brackets in a string are no nesting.
    path = os.path.join(WORK, "deep.json")
    with open(path, "w") as f:
        f.write('{"name": "deep", "note": "' + "[" * 1000 + '",\n "grid": ' + "[" * 100000 + "]" * 100000 + "}")
    r = sweep("check", path)
    check(r.returncode == 2 and f"{path}: /grid/0/0/0/0/0/0/0/…: JSON nested deeper than 64 levels (line 2, column 73)"
          in r.stderr and "Traceback" not in r.stderr, "a sweep file nested too deep is refused with its JSON path")
    with open(path, "w") as f:
        f.write('{"name": "big", "note": "' + "x" * (16 << 20) + '"}')
    r = sweep("check", path)
    check(r.returncode == 2 and f"{path}: larger than 16 MiB" in r.stderr, "a sweep file over 16 MiB is refused unparsed")
    path = write_sweep("bad4", order="seeds")
    r = sweep("check", path)
    check(r.returncode == 2 and "/order" in r.stderr, "an unknown point order is named by its JSON path")
    # "renders" starts the points of one (sequence, seed) together, profiles and grid within it.
    path = write_sweep("order", order="renders", estimators=["msckf", "vins"], seeds=[1, 2])
    r = sweep("check", path)
    names = [line for line in r.stdout.splitlines() if "__" in line]
    renders = [tuple(n.split("__")[1:3]) for n in names]
    check(r.returncode == 0 and len(names) == 16, f"16 points (2 estimators x 2 sequences x 2 seeds x 2 Phi), "
          f"found {len(names)}")
    check(renders == [(q, s) for q in ("easy", "medium") for s in ("s1", "s2") for _ in range(4)],
          f"order renders: each render's 4 points adjacent, renders in the product's order; got {renders}")
    check([n.split("__")[0] for n in names[:4]] == ["msckf", "msckf", "vins", "vins"],
          "within a render the product's order stays (profile, then grid)")
    r = sweep("check", write_sweep("default_order", estimators=["msckf", "vins"]))
    names = [line for line in r.stdout.splitlines() if "__" in line]
    check([n.split("__")[0] for n in names] == ["msckf"] * 4 + ["vins"] * 4, "the default order is profile first")
    check_lambda_scan()
    check_data_root_paths()


def check_lambda_scan():
    """fit --scan-lambda on a made-up fit: setting 150 is 2 % more accurate than
    60 and costs 30 points more of a slow board's core, 15 of a fast one's: the
    slow board takes 60 once lambda * 0.30 > 0.02, the fast one once
    lambda * 0.15 > 0.02, so they differ for lambda in (0.067, 0.133). Setting
    400 would win at lambda 1 but is infeasible (loss 8 % > epsilon 5 %)."""
    from sweep.fit import lambda_scan  # noqa: E402
    fit = {"epsilon": 0.05, "default": {"frontend.max_features": 150.0}, "boards": {
        "slow": {"settings": [{"frontend.max_features": 60.0, "loss": 0.02, "cost_emulated": 30.0},
                              {"frontend.max_features": 150.0, "loss": 0.0, "cost_emulated": 60.0},
                              {"frontend.max_features": 400.0, "loss": 0.08, "cost_emulated": 5.0}]},
        "fast": {"settings": [{"frontend.max_features": 60.0, "loss": 0.02, "cost_emulated": 15.0},
                              {"frontend.max_features": 150.0, "loss": 0.0, "cost_emulated": 30.0},
                              {"frontend.max_features": 400.0, "loss": 0.08, "cost_emulated": 2.5}]}}}
    lines = lambda_scan(fit, [0.0, 0.1, 1.0])
    check(lines == ["settings as frontend.max_features", "lambda 0: 150 on every board",
                    "lambda 0.1: slow 60, fast 150", "lambda 1: 60 on every board"],
          f"lambda scan: the boards split between the two prices, the infeasible setting never taken; got {lines}")
    r = subprocess.run([sys.executable, SWEEP, "fit", "x.csv", "--estimator", "msckf", "--out", "t.json",
                        "--scan-lambda", "0.1,x"], capture_output=True, text=True)
    check(r.returncode == 2 and "--scan-lambda" in r.stderr and "'0.1,x'" in r.stderr,
          f"a bad --scan-lambda is named; got {r.returncode}: {r.stderr.strip()[-200:]}")


def main():
    shutil.rmtree(WORK, ignore_errors=True)
    os.makedirs(WORK)
    os.makedirs(CACHE, exist_ok=True)
    if shutil.which("parallel") is None and CASE == "parallel_resume":
        print("SKIP: GNU parallel is not installed (apt-get install parallel)")
        sys.exit(SKIP)
    {"parallel_resume": case_parallel_resume, "slurm": case_slurm, "bad_input": case_bad_input}[CASE]()


if __name__ == "__main__":
    main()
