#!/usr/bin/env python3
"""A profile under a seeded random load: the given profile (resources mode
virtual) with its periodic stress replaced by a load of other processes on
the estimator's core that switches on and off at random.

  scripts/random_load_profile.py PROFILE.json --seed N --out OUT.json
      [--duration 120] [--on 0.2,5] [--off 0.2,5] [--load 30,95]

Each on and each off phase lasts a time drawn uniformly from its range (s);
each on phase loads the core by a percentage drawn uniformly from --load.
The schedule is resources.virtual.external_load, a piecewise-constant table
of (seconds from the first frame, percent), so the same seed gives the same
load on any machine. Relative plugin_dirs are not rewritten: write OUT next
to PROFILE, or use a profile without them.
"""
import argparse
import json
import random
import sys


def span(text, name):
    try:
        lo, hi = (float(x) for x in text.split(","))
    except ValueError:
        sys.exit(f"random_load_profile: --{name} takes LOW,HIGH, found {text!r}")
    if not (0 <= lo <= hi):
        sys.exit(f"random_load_profile: --{name} needs 0 <= LOW <= HIGH, found {text!r}")
    return lo, hi


def schedule(seed, duration, on, off, load):
    rng = random.Random(seed)
    points = [[0.0, 0.0]]
    t = rng.uniform(*off)
    while t < duration:
        points.append([round(t, 3), round(rng.uniform(*load), 1)])
        t += rng.uniform(*on)
        points.append([round(t, 3), 0.0])
        t += rng.uniform(*off)
    return points


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("profile")
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--duration", type=float, default=120.0, help="seconds of schedule (default 120)")
    ap.add_argument("--on", default="0.2,5", help="on-phase length range, s (default 0.2,5)")
    ap.add_argument("--off", default="0.2,5", help="off-phase length range, s (default 0.2,5)")
    ap.add_argument("--load", default="30,95", help="on-phase load range, percent (default 30,95)")
    a = ap.parse_args()
    try:
        with open(a.profile) as f:
            p = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        sys.exit(f"random_load_profile: {a.profile}: {e}")
    res = p.setdefault("resources", {})
    if res.get("mode") != "virtual":
        sys.exit(f"random_load_profile: {a.profile}: /resources/mode: expected \"virtual\" (the load is emulated)")
    res.pop("stress", None)
    res.setdefault("virtual", {})["external_load"] = schedule(a.seed, a.duration, span(a.on, "on"),
                                                              span(a.off, "off"), span(a.load, "load"))
    p["name"] = f"{p.get('name', 'profile')}-randomload-s{a.seed}"
    p["description"] = (f"{p.get('description', '')} Periodic stress replaced by a random load (seed {a.seed}: "
                        f"on {a.on} s, off {a.off} s, {a.load} %; scripts/random_load_profile.py).").strip()
    with open(a.out, "w") as f:
        json.dump(p, f, indent=2)
        f.write("\n")


if __name__ == "__main__":
    main()
