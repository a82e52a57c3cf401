#!/usr/bin/python3
"""Sweeps of crvios runs on an existing engine (GNU parallel here, Slurm on
a cluster): scripts/sweep/README.md.

  crvios_sweep.py check SWEEP.json                   validate, list the points
  crvios_sweep.py run SWEEP.json --out DIR [--data-root D] [--jobs N] [--nice N] [--slurm [--wait] [--sbatch-arg A]...]
  crvios_sweep.py collect DIR [--data-root D]         (re)write DIR/results.csv
  crvios_sweep.py status DIR                          finished / missing points
  crvios_sweep.py fit RESULTS.csv ...                 region table from a sweep (--help)
  crvios_sweep.py exec POINT_FOLDER                   one point (what the engines run)

`run` renders or cuts the sequences the unfinished points need, writes
every point's folder (DIR/points/<coordinates>/point.json,
point-profile.json),
runs the unfinished ones and writes DIR/results.csv. Running it again
resumes: finished points (summary.json complete) are not run again.
Exit 0 when every point finished, 1 when some did not, 2 for bad input.

The data root (--data-root, default $CRVIOS_DATA_ROOT, else the current
directory) is where "{data_root}/..." paths of the spec point, and what the
path columns of results.csv (folder, dataset, profile_file, groundtruth) are
written relative to: a results table names no folder of the machine it ran on.
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from sweep import executors, fit, point, results, sequences  # noqa: E402
from sweep.spec import Sweep, SweepError  # noqa: E402


def log(msg):
    print("crvios_sweep: " + msg, flush=True)


def prepare(sweep, out):
    """Point folders and the plan; sequences for unfinished points only."""
    out = os.path.abspath(out)
    os.makedirs(os.path.join(out, "plan"), exist_ok=True)
    if not os.access(sweep.crvios, os.X_OK):
        raise SweepError(f"{sweep.file}: /crvios: {sweep.crvios} is not an executable (build it, or set crvios)")
    cache = sweep.cache_dir(out)
    entries, lists = [], {"shared": [], "exclusive": []}
    for p in sweep.points():
        folder = point.point_dir(out, p["name"])
        finished = point.is_complete(folder)
        dataset = "" if finished else sequences.dataset_for(p, sweep.crvios, cache, log)
        if finished:
            with open(os.path.join(folder, "point.json")) as f:
                entries.append(json.load(f))
            continue
        entries.append(point.write_point(out, p, dataset, sweep.crvios))
        lists["exclusive" if p["exclusive"] else "shared"].append(folder)
    with open(os.path.join(out, "plan", "points.json"), "w") as f:
        json.dump({"sweep": sweep.file, "name": sweep.name, "data_root": sweep.data_root, "points": entries}, f,
                  indent=1)
    return out, entries, lists


def cmd_check(args):
    sweep = Sweep(args.sweep, args.data_root)
    pts = sweep.points()
    for p in pts:
        print(("[proc] " if p["exclusive"] else "") + p["name"])
    exclusive = sum(p["exclusive"] for p in pts)
    log(f"{args.sweep}: valid, {len(pts)} point(s), {exclusive} exclusive (resources mode proc: one per core pair)")
    return 0


def cmd_run(args):
    sweep = Sweep(args.sweep, args.data_root)
    out, entries, lists = prepare(sweep, args.out)
    todo = len(lists["shared"]) + len(lists["exclusive"])
    log(f"{len(entries)} point(s), {len(entries) - todo} finished before, {todo} to run")
    if args.slurm:
        executors.run_slurm(out, lists, args.nice, args.wait, args.sbatch_arg, log)
        return report_results(out) if args.wait else 0
    if todo:
        executors.run_parallel(out, lists, args.jobs, args.nice, log)
    return report_results(out)


def report_results(out, data_root=None):
    file, done, total = results.write_results(out, data_root=data_root)
    log(f"{file}: {done} of {total} point(s) finished")
    return 0 if done == total else 1


def cmd_collect(args):
    return report_results(os.path.abspath(args.out), args.data_root)


def cmd_status(args):
    _, table = results.rows(os.path.abspath(args.out))
    for r in table:
        if r["point_status"] != "finished":
            print("missing " + r["point"])
    log(f"{sum(r['point_status'] == 'finished' for r in table)} of {len(table)} point(s) finished")
    return 0


def cmd_exec(args):
    return point.run_point(os.path.abspath(args.folder), args.nice, args.slot)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    data_root_help = ("where the spec's {data_root}/... paths point and what results.csv's paths are relative to "
                      "(default: $CRVIOS_DATA_ROOT, else the current directory)")
    c = sub.add_parser("check")
    c.add_argument("sweep")
    c.add_argument("--data-root", help=data_root_help)
    c.set_defaults(func=cmd_check)
    r = sub.add_parser("run")
    r.add_argument("sweep")
    r.add_argument("--out", required=True)
    r.add_argument("--data-root", help=data_root_help)
    r.add_argument("--jobs", type=int, help="points at a time (default: the usable cores; proc points: half)")
    r.add_argument("--nice", type=int, default=0, help="run each point under nice -n N")
    r.add_argument("--slurm", action="store_true", help="submit array jobs with sbatch instead of GNU parallel")
    r.add_argument("--wait", action="store_true", help="--slurm: return when results.csv is written")
    r.add_argument("--sbatch-arg", action="append", default=[], help="--slurm: an #SBATCH line, e.g. --partition=x")
    r.set_defaults(func=cmd_run)
    for name, func in (("collect", cmd_collect), ("status", cmd_status)):
        s = sub.add_parser(name)
        s.add_argument("out")
        if name == "collect":
            s.add_argument("--data-root", help="what the path columns are relative to (default: the sweep's own, "
                                               "from DIR/plan/points.json)")
        s.set_defaults(func=func)
    e = sub.add_parser("exec")
    e.add_argument("folder")
    e.add_argument("--nice", type=int, default=0)
    e.add_argument("--slot", type=int, default=1, help="GNU parallel's job slot: which core pair (proc points)")
    e.set_defaults(func=cmd_exec)
    fit.add_parser(sub)
    args = ap.parse_args()
    try:
        return args.func(args)
    except SweepError as e:
        print("crvios_sweep: " + str(e), file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
