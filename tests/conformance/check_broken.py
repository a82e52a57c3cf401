#!/usr/bin/env python3
"""Runs `crvios conformance` on the deliberately broken fixtures and checks
that the suite fails them AND names each planted fault (see
tests/plugins/broken/broken.c, F1..F7, and broken_policy.c, P1..P2), while the checks the fixture does
not break still pass (so the suite discriminates rather than failing all)."""
import json
import subprocess
import sys

crvios, broken, abi2, broken_policy = sys.argv[1:5]
errors = []


def run(path):
    p = subprocess.run([crvios, "conformance", path, "--json", "--timeout", "15", "--cycles", "3"],
                       capture_output=True, text=True, timeout=500)
    try:
        report = json.loads(p.stdout)
    except json.JSONDecodeError:
        sys.exit(f"not JSON from {path} (exit {p.returncode}):\n{p.stdout}\n{p.stderr}")
    checks = {c["id"]: c for lib in report["libraries"] for c in lib["checks"]}
    return p.returncode, report, checks


def expect(checks, check_id, outcomes, text=None, fault=""):
    c = checks.get(check_id)
    if c is None:
        errors.append(f"{fault}: check {check_id} missing from the report")
        return
    if c["outcome"] not in outcomes:
        errors.append(f"{fault}: {check_id} is {c['outcome']}, expected {'/'.join(outcomes)}: {c['message']}")
    elif text is not None and text not in c["message"]:
        errors.append(f"{fault}: {check_id} message does not name '{text}': {c['message']}")
    else:
        print(f"ok  {fault:4} {check_id:36} {c['outcome']:8} {c['message'][:110]}")


code, report, checks = run(broken)
if code != 1 or report["passed"]:
    errors.append(f"broken library: exit {code}, passed={report['passed']}; expected exit 1 and passed=false")
expect(checks, "library.descriptors", ["fail"], "empty version", "F1")
expect(checks, "params.descriptors", ["fail"], "'frontend.max_features': default 1000", "F1")
expect(checks, "params.refusals", ["fail"], "returned CRVIOS_OK, expected CRVIOS_ERR_OUT_OF_RANGE", "F2")
expect(checks, "params.before_start", ["fail"], "(before-start) after start returned CRVIOS_OK", "F2")
expect(checks, "estimator.bad_input.nan_imu", ["crash"], None, "F3")
expect(checks, "estimator.bad_input.frame_out_of_order", ["timeout"], None, "F4")
expect(checks, "estimator.replay", ["fail"], "quaternion not unit", "F5")
expect(checks, "library.exports", ["fail"], "crvios_broken_leaked_helper", "F6")
expect(checks, "create.refusals", ["fail"], "broken_estimatorX", "F7")
# What the fixture does right must not be flagged.
for ok in ["library.load", "library.negotiation", "library.cycles", "params.defaults", "estimator.lifecycle",
           "estimator.bad_input.wrong_image_size", "estimator.bad_input.unknown_pixel_format"]:
    expect(checks, ok, ["pass", "warn"], None, "ok")

code, report, checks = run(abi2)
if code != 1:
    errors.append(f"ABI-2 library: exit {code}, expected 1")
expect(checks, "library.load", ["fail"], "plugin speaks ABI 2, host speaks 1..1", "ABI")
expect(checks, "library.negotiation", ["skip"], None, "ABI")

code, report, checks = run(broken_policy)
if code != 1 or report["passed"]:
    errors.append(f"broken policy: exit {code}, passed={report['passed']}; expected exit 1 and passed=false")
expect(checks, "policy.determinism", ["fail"], "differs", "P1")
expect(checks, "policy.requested_params", ["fail"], "undeclared parameter 'frontend.max_feature'", "P2")
expect(checks, "policy.requested_params", ["fail"], "backend.max_iterations=1000 outside", "P2")
for ok in ["library.load", "library.exports", "library.negotiation", "library.descriptors", "library.cycles",
           "create.refusals", "params.descriptors", "params.refusals", "policy.lifecycle", "policy.bad_inputs"]:
    expect(checks, ok, ["pass", "warn"], None, "ok")

if errors:
    print("\n".join("FAIL " + e for e in errors))
    sys.exit(1)
print("all planted faults named")
