"""The dataset folder of a point: an ASL folder as given, a `crvios sim`
recipe rendered once into the cache, or the first seconds of either (a cut
copy: csv files cut, everything else linked). Cache entries are named by
the sequence, the seed and a hash of the recipe, written under a temporary
name and renamed when whole, so an interrupted render is never used."""
import hashlib
import json
import os
import shutil
import subprocess

from .spec import SweepError


def _key(obj):
    return hashlib.sha1(json.dumps(obj, sort_keys=True).encode()).hexdigest()[:10]


def sim_command(crvios, sim, seed, out):
    cmd = [crvios, "sim", "--out", out, "--seed", str(seed)]
    if "trajectory" in sim:
        cmd += ["--trajectory", sim["trajectory"]]
    if "preset" in sim:
        cmd += ["--preset", sim["preset"]]
    if "duration_s" in sim:
        cmd += ["--duration", repr(float(sim["duration_s"]))]
    if sim.get("clean"):
        cmd.append("--clean")
    return cmd + list(sim.get("args", []))


def _atomic_dir(final, make):
    """Builds `final` through make(tmp) unless it is already there. Two
    sweeps sharing a cache may build the same entry at once: the first
    rename wins, the other copy is dropped."""
    if os.path.isdir(final):
        return final
    tmp = f"{final}.partial-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(os.path.dirname(final), exist_ok=True)
    make(tmp)
    try:
        os.rename(tmp, final)
    except OSError:
        if not os.path.isdir(final):
            raise
        shutil.rmtree(tmp, ignore_errors=True)
    return final


def _render(crvios, sim, seed, out, log):
    def make(tmp):
        cmd = sim_command(crvios, sim, seed, tmp)
        log(" ".join(cmd))
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            shutil.rmtree(tmp, ignore_errors=True)
            raise SweepError(f"crvios sim failed (exit {p.returncode}): {' '.join(cmd)}\n{p.stderr.strip()[-2000:]}")
    return _atomic_dir(out, make)


def _first_stamp(csv_file):
    with open(csv_file) as f:
        for line in f:
            if line.strip() and not line.startswith("#"):
                return int(line.split(",", 1)[0])
    raise SweepError(f"{csv_file}: no data line")


def _cut(source, seconds, out):
    mav0 = os.path.join(source, "mav0")
    if not os.path.isdir(mav0):
        raise SweepError(f"{source}: not an ASL folder (no mav0/)")
    t_end = _first_stamp(os.path.join(mav0, "cam0", "data.csv")) + int(round(seconds * 1e9))

    def make(tmp):
        for sub in sorted(os.listdir(mav0)):
            src = os.path.join(mav0, sub)
            dst = os.path.join(tmp, "mav0", sub)
            if not os.path.isdir(src):
                os.makedirs(os.path.dirname(dst), exist_ok=True)
                os.symlink(os.path.abspath(src), dst)
                continue
            os.makedirs(dst)
            for entry in sorted(os.listdir(src)):
                if entry != "data.csv":
                    os.symlink(os.path.abspath(os.path.join(src, entry)), os.path.join(dst, entry))
                    continue
                with open(os.path.join(src, entry)) as fin, open(os.path.join(dst, entry), "w") as fout:
                    for line in fin:
                        head = line.split(",", 1)[0].strip()
                        if line.startswith("#") or not head or int(head) <= t_end:
                            fout.write(line)
    return _atomic_dir(out, make)


def dataset_for(point, crvios, cache, log=lambda s: None):
    """The folder the point runs on, rendering or cutting it when needed."""
    seq, seed = point["sequence"], point["coordinates"]["seed"]
    if "sim" in seq:
        folder = os.path.join(cache, f"{seq['name']}-s{seed}-sim{_key(seq['sim'])}")
        folder = _render(crvios, seq["sim"], seed, folder, log)
    else:
        folder = seq["path"].replace("{seed}", str(seed))
        if not os.path.isdir(os.path.join(folder, "mav0")):
            raise SweepError(f"sequence {seq['name']}: {folder} is not an ASL folder (no mav0/)")
    if "duration_s" in seq:
        cut = os.path.join(cache, f"{seq['name']}-s{seed}-cut{seq['duration_s']:g}s-{_key([folder, seq['duration_s']])}")
        folder = _cut(folder, seq["duration_s"], cut)
    return folder
