#!/usr/bin/python3
"""Smoke test of `crvios bench`: renders a 4 s synthetic sequence, benches
profiles/msckf.json on it (1 offline run, 1 real-time run) and checks that
every reported number is finite and that the table names msckf's stages
(crvios.stage_times/1) and the totals.

usage: bench_smoke.py CRVIOS SOURCE_DIR WORK_DIR   (exit 0 pass, 1 fail)
"""
import json
import math
import os
import shutil
import subprocess
import sys


def fail(message):
    print("FAIL: " + message)
    sys.exit(1)


def run(*args):
    p = subprocess.run(list(args), capture_output=True, text=True, timeout=280)
    print("$ " + " ".join(args) + "\n-> exit %d\nstdout: %s\nstderr: %s" % (p.returncode, p.stdout[-4000:], p.stderr[-2000:]))
    if p.returncode != 0:
        fail("exit %d" % p.returncode)
    return p.stdout


def numbers(node, path=""):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from numbers(v, path + "/" + k)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from numbers(v, "%s[%d]" % (path, i))
    elif isinstance(node, (int, float)) and not isinstance(node, bool):
        yield path, float(node)


def main():
    crvios, source, work = sys.argv[1:4]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    seq = os.path.join(work, "seq")
    run(crvios, "sim", "--out", seq, "--preset", "easy", "--duration", "4", "--seed", "3")
    out = os.path.join(work, "bench")
    table = run(crvios, "bench", os.path.join(source, "profiles", "msckf.json"), "--dataset", seq, "--out", out,
                "--runs", "1", "--realtime-runs", "1")
    for stage in ("frontend.pyramids", "frontend.tracking", "frontend.detection", "backend.update",
                  "front-end total", "back-end total", "whole frame", "real time", "frames lost to lag"):
        if stage not in table:
            fail("the table does not name '%s'" % stage)
    with open(os.path.join(out, "bench.json")) as f:
        report = json.load(f)
    found = list(numbers(report))
    bad = [p for p, v in found if not math.isfinite(v)]
    if bad:
        fail("non-finite numbers in bench.json: " + ", ".join(bad))
    off = report["offline"]["median_over_runs"]
    for key in ("frontend_ms", "backend_ms", "frame_ms"):
        if not off[key]["frames"] > 10 or not off[key]["median"] > 0 or not off[key]["p95"] >= off[key]["median"]:
            fail("offline %s: %s" % (key, off[key]))
    if not report["stages"]["available"]:
        fail("msckf reports no stages: %s" % report["stages"])
    st = report["stages"]["median_over_runs"]
    for key in ("frontend.pyramids", "frontend.tracking", "frontend.detection"):
        if not st[key]["median"] > 0:
            fail("stage %s: %s" % (key, st[key]))
    rt = report["realtime"]["median_over_runs"]
    if not rt["cpu_seconds"]["value"] > 0 or not rt["sequence_seconds"]["value"] > 3:
        fail("real time: %s" % rt)
    print("ok: %d finite numbers, every stage reported" % len(found))


if __name__ == "__main__":
    main()
