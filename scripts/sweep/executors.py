"""The engines that run a sweep's points: GNU parallel on this machine, or
a Slurm array job. Both run `crvios_sweep.py exec POINT_FOLDER` once per
point; that command does nothing for a finished point, which is what makes
a second invocation resume (the joblog is kept as a record, not trusted
for resuming: the plan may have changed in between)."""
import os
import shlex
import shutil
import subprocess

from .spec import SweepError, SOURCE_ROOT

SCRIPT = os.path.join(SOURCE_ROOT, "scripts", "crvios_sweep.py")
PYTHON = "/usr/bin/python3"


def usable_cores():
    return len(os.sched_getaffinity(0))


def job_counts(cores, jobs=None):
    """Shared points (resources mode virtual/scripted: CPU figures are not the
    point) run one per core; exclusive ones (mode proc: CPU measured) one per
    core pair, so a sibling run does not share its core."""
    shared = jobs or cores
    return {"shared": max(1, shared), "exclusive": max(1, min(shared, cores // 2))}


def exec_command(folder, nice, slot=None):
    return [PYTHON, SCRIPT, "exec", folder] + (["--nice", str(nice)] if nice else []) + \
        (["--slot", slot] if slot else [])


def todo_lists(out, lists):
    """(kind, listing file, folders) per kind with points to run, exclusive
    first; each listing is DIR/plan/<kind>.todo, one point folder a line."""
    for kind in ("exclusive", "shared"):
        folders = lists.get(kind) or []
        if folders:
            listing = os.path.join(out, "plan", f"{kind}.todo")
            with open(listing, "w") as f:
                f.write("".join(folder + "\n" for folder in folders))
            yield kind, listing, folders


def run_parallel(out, lists, jobs=None, nice=0, log=print):
    """lists: {"shared"|"exclusive": [point folder]}. Exclusive points run
    first, on their own, then the shared ones. Returns parallel's status."""
    if shutil.which("parallel") is None:
        raise SweepError("GNU parallel is not installed (apt-get install parallel)")
    counts = job_counts(usable_cores(), jobs)
    status = 0
    for kind, listing, folders in todo_lists(out, lists):
        cmd = ["parallel", "--will-cite", "--jobs", str(counts[kind]), "--joblog",
               os.path.join(out, "plan", f"joblog-{kind}.tsv"), "--halt", "never", "--arg-file", listing,
               *exec_command("{}", nice, "{%}")]
        log(f"{kind}: {len(folders)} point(s), {counts[kind]} at a time: {shlex.join(cmd)}")
        rc = subprocess.run(cmd).returncode
        status = status or rc
    return status


def sbatch_script(out, kind, listing, count, nice, cpus, extra):
    logs = os.path.join(out, "slurm")
    lines = ["#!/bin/bash",
             f"#SBATCH --job-name=crvios-sweep-{kind}",
             f"#SBATCH --array=0-{count - 1}",
             f"#SBATCH --cpus-per-task={cpus}",
             f"#SBATCH --output={logs}/{kind}-%A_%a.out",
             f"#SBATCH --chdir={SOURCE_ROOT}"]
    lines += [f"#SBATCH {a}" for a in extra]
    lines += ["# one point per array task: the task's line of the list (a finished point is skipped)",
              f"folder=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" {shlex.quote(listing)})",
              "exec " + shlex.join(exec_command("FOLDER", nice)).replace("FOLDER", '"$folder"')]
    return "\n".join(lines) + "\n"


def submit(script_file, dependency=None, wait=False):
    cmd = ["sbatch", "--parsable"] + ([f"--dependency=afterany:{dependency}"] if dependency else []) + \
          (["--wait"] if wait else []) + [script_file]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise SweepError(f"{shlex.join(cmd)} failed (exit {p.returncode}): {p.stderr.strip()}")
    return p.stdout.strip().split(";")[0]


def run_slurm(out, lists, nice=0, wait=False, extra=(), log=print):
    """One array job per kind of point, then a job that writes results.csv
    once they are over (afterany: a failed point leaves its row empty)."""
    if shutil.which("sbatch") is None:
        raise SweepError("sbatch not found (Slurm is not installed; see scripts/sweep/README.md)")
    logs = os.path.join(out, "slurm")
    os.makedirs(logs, exist_ok=True)
    job_ids = []
    for kind, listing, folders in todo_lists(out, lists):
        cpus = 2 if kind == "exclusive" else 1
        script = os.path.join(logs, f"{kind}.sbatch")
        with open(script, "w") as f:
            f.write(sbatch_script(out, kind, listing, len(folders), nice, cpus, extra))
        job_ids.append(submit(script))
        log(f"{kind}: {len(folders)} point(s) as array job {job_ids[-1]} ({script})")
    collect = os.path.join(logs, "collect.sbatch")
    with open(collect, "w") as f:
        f.write("\n".join(["#!/bin/bash", "#SBATCH --job-name=crvios-sweep-collect",
                           f"#SBATCH --output={logs}/collect-%j.out", f"#SBATCH --chdir={SOURCE_ROOT}",
                           *[f"#SBATCH {a}" for a in extra],
                           "exec " + shlex.join([PYTHON, SCRIPT, "collect", out])]) + "\n")
    collect_id = submit(collect, ":".join(job_ids) if job_ids else None, wait)
    log(f"results: job {collect_id} writes {os.path.join(out, 'results.csv')}" + (" (done)" if wait else ""))
