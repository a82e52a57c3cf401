#!/usr/bin/env python3
"""The CLI around plugins: `crvios plugins` lists the C example plugins with
their parameters, `--path` adds a directory and reports libraries that fail
to load, `crvios conformance` resolves a plugin id and refuses unknown ids."""
import json
import subprocess
import sys

crvios, broken_dir = sys.argv[1:3]
errors = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        errors.append(what)


p = subprocess.run([crvios, "plugins", "--json"], capture_output=True, text=True, timeout=120)
check(p.returncode == 0, f"crvios plugins --json exits 0 (got {p.returncode}: {p.stderr.strip()})")
listing = json.loads(p.stdout)
by_id = {x["id"]: x for x in listing["plugins"]}
dr = by_id.get("imu_dead_reckoning")
check(dr is not None and dr["kind"] == "estimator", "imu_dead_reckoning listed as an estimator")
if dr:
    params = {x["id"]: x for x in dr["parameters"]}
    rs = params.get("init.rest_samples", {})
    check(rs.get("type") == "integer" and rs.get("min") == 10 and rs.get("max") == 4000 and rs.get("default") == 200
          and rs.get("mutability") == "before_start" and rs.get("unit") == "samples",
          "init.rest_samples: integer, [10, 4000], default 200, samples, before start")
    check(params.get("integration.velocity_damping", {}).get("mutability") == "online",
          "integration.velocity_damping is online")
    check(dr["file"].endswith("crvios_c_examples.so"), "file of imu_dead_reckoning named")
check(by_id.get("fixed_decimation", {}).get("kind") == "policy", "fixed_decimation listed as a policy")
check("broken_estimator" not in by_id, "the broken fixture is not on the default path")

p = subprocess.run([crvios, "plugins", "--json", "--path", broken_dir], capture_output=True, text=True, timeout=120)
listing = json.loads(p.stdout)
ids = [x["id"] for x in listing["plugins"]]
check("broken_estimator" in ids, "--path adds the broken fixtures' directory")
fails = {f["file"].rsplit("/", 1)[-1]: f["reason"] for f in listing["failures"]}
check("plugin speaks ABI 2, host speaks 1..1" in fails.get("crvios_abi2_only.so", ""),
      "the ABI-2 library is listed as failed, with both versions")

p = subprocess.run([crvios, "plugins"], capture_output=True, text=True, timeout=120)
check(p.returncode == 0 and "init.rest_samples" in p.stdout and "before start" in p.stdout,
      "human listing shows parameters and mutability")

p = subprocess.run([crvios, "conformance", "fixed_decimation", "--json"], capture_output=True, text=True, timeout=300)
report = json.loads(p.stdout) if p.stdout.strip().startswith("{") else {"libraries": []}
tested = {c["plugin"] for lib in report["libraries"] for c in lib["checks"] if c["plugin"]}
check(p.returncode == 0 and tested == {"fixed_decimation"},
      f"conformance by id tests that plugin only and passes (exit {p.returncode}, tested {sorted(tested)})")

p = subprocess.run([crvios, "conformance", "no_such_plugin"], capture_output=True, text=True, timeout=300)
check(p.returncode == 2 and "no plugin with id 'no_such_plugin'" in p.stderr,
      f"unknown id: exit 2 with a message (exit {p.returncode}: {p.stderr.strip()[:200]})")

sys.exit(1 if errors else 0)
