"""Fits a region_init table (policies/README.md) from a sweep's results.

Criterion, per board b (the paper's "cheapest setting within a given
accuracy loss of the default", with the board's price of CPU):
  loss(s)  = median over the sweep's (sequence, seed) pairs of
             RMSE(s) / RMSE(default) - 1, paired on the same sequence and seed
  c_b(s)   = median of the cost column (default cpu_usage_percent, percent
             of this machine's core) x nu_ref / nu_max(b) / relative_ipc(b):
             percent of one emulated core of b
  feasible = { s : loss(s) <= epsilon }            (the default always is)
  chosen   = argmin over feasible of loss(s) + lambda * c_b(s) / 100
With lambda large this is the cheapest feasible setting on every board; a
finite lambda prices a point of core usage against a point of accuracy, so a
slower board (larger c_b for the same work) takes a cheaper setting, which
is what gives the polynomials their slope in nu_max. Then, per region with
sweep boards in it, each swept parameter is fitted as a polynomial in
nu_max (MHz, least squares, degree min(--degree, boards - 1)); a region
without a sweep board keeps the base table's outputs (said so in _fit).
"""
import argparse
import json
import math
import os
import statistics
import subprocess

from .results import read_results
from .spec import SOURCE_ROOT, SweepError, boards_catalogue, load_json


def classify(cores, ghz, r1=1.2, r2=2.1):
    """The rule of policies/region_init/region_init.cpp (classify_region)."""
    if cores <= 1 or ghz < r1:
        return "R1"
    return "R2" if ghz <= r2 else "R3"


def machine_ghz():
    """nu_ref: the fastest "cpu MHz" of /proc/cpuinfo, as the host reads it."""
    try:
        with open("/proc/cpuinfo") as f:
            mhz = [float(line.split(":")[1]) for line in f if line.startswith("cpu MHz")]
        return max(mhz) / 1000.0
    except (OSError, ValueError, IndexError):
        raise SweepError("cannot read the machine's clock from /proc/cpuinfo: give --reference-ghz")


def declared_defaults(crvios, estimator):
    p = subprocess.run([crvios, "plugins", "--json"], capture_output=True, text=True)
    if p.returncode != 0:
        raise SweepError(f"{crvios} plugins --json failed: {p.stderr.strip()}")
    for plugin in json.loads(p.stdout)["plugins"]:
        if plugin["id"] == estimator:
            return {q["id"]: q["default"] for q in plugin["parameters"]}
    raise SweepError(f"no estimator plugin {estimator!r} found by {crvios}")


def polyfit(xs, ys, degree):
    """Least-squares coefficients c0..cd (normal equations; d <= 2 here)."""
    n = degree + 1
    a = [[sum(x ** (i + j) for x in xs) for j in range(n)] for i in range(n)]
    b = [sum(y * x ** i for x, y in zip(xs, ys)) for i in range(n)]
    for col in range(n):  # Gauss-Jordan with partial pivoting
        piv = max(range(col, n), key=lambda r: abs(a[r][col]))
        a[col], a[piv], b[col], b[piv] = a[piv], a[col], b[piv], b[col]
        if abs(a[col][col]) < 1e-300:
            raise SweepError("polynomial fit is singular (boards at the same nu_max?)")
        for r in range(n):
            if r != col:
                f = a[r][col] / a[col][col]
                a[r] = [x - f * y for x, y in zip(a[r], a[col])]
                b[r] -= f * b[col]
    return [b[i] / a[i][i] for i in range(n)]


def evaluate(c, x):
    return sum(k * x ** i for i, k in enumerate(c))


def number(row, key):
    v = row.get(key, "")
    try:
        v = float(v)
    except ValueError:
        return None
    return v if math.isfinite(v) else None


def board_scores(rows, grid_ids, default, cost_key, nu_ref, board):
    """{setting: {loss, cost_emulated, pairs}} for one board's rows."""
    nu, ipc = float(board["freq_max_ghz"]), float(board.get("relative_ipc") or 1.0)
    by_setting = {}
    for r in rows:
        key = tuple(float(r[i]) for i in grid_ids)
        by_setting.setdefault(key, {})[(r["sequence"], r["seed"])] = r
    if default not in by_setting:
        raise SweepError(f"board {board['name']}: the sweep has no point at the default "
                         f"{dict(zip(grid_ids, default))}")
    base = by_setting[default]
    scores = {}
    for setting, pairs in by_setting.items():
        ratios, costs = [], []
        for pair, r in pairs.items():
            rmse, ref, cost = number(r, "ate_trans_rmse_m"), number(base.get(pair, {}), "ate_trans_rmse_m"), \
                number(r, cost_key)
            if rmse is None or ref is None or cost is None or ref <= 0 or r.get("diverged") == "true":
                ratios = None
                break
            ratios.append(rmse / ref)
            costs.append(cost * nu_ref / nu / ipc)
        if ratios is None or set(pairs) != set(base):
            continue  # a setting without every (sequence, seed) of the default is not compared
        scores[setting] = {"loss": statistics.median(ratios) - 1.0, "cost_emulated": statistics.median(costs),
                           "pairs": len(ratios)}
    return scores


def on_boards(rows, names, results_file):
    """The rows of a one-board sweep as if run on each named board: valid for
    policy-free points in resources mode virtual, whose run the board does
    not change (no policy reads the CPU spec; the monitor only logs chi)."""
    swept = sorted({r["board"] for r in rows})
    if len(swept) != 1:
        raise SweepError(f"{results_file}: --boards needs a sweep on one board, found {', '.join(swept)}")
    bad = [r["point"] for r in rows if r["resources_mode"] != "virtual"]
    if bad:
        raise SweepError(f"{results_file}: --boards: point {bad[0]} is not in resources mode virtual")
    known = boards_catalogue()
    out = []
    for name in names:
        if name not in known:
            raise SweepError(f"--boards: unknown board {name!r} (known: {', '.join(known)})")
        b = known[name]
        out += [dict(r, board=name, board_cores=str(b["cores"]), board_freq_max_ghz=str(b["freq_max_ghz"]),
                     board_relative_ipc=str(b.get("relative_ipc", ""))) for r in rows]
    return out


def fit_table(results_file, estimator, epsilon, lam, cost_key, nu_ref, defaults, base_table, degree, boards=None):
    rows = [r for r in read_results(results_file) if r["estimator"] == estimator and r["point_status"] == "finished"
            and r.get("policies", "[]") == "[]"]
    if not rows:
        raise SweepError(f"{results_file}: no finished point of {estimator} without policies")
    if boards:
        rows = on_boards(rows, boards, results_file)
    grid_ids = [k for k in rows[0]["grid_ids"].split(",") if k] if rows[0].get("grid_ids") else []
    if not grid_ids:
        raise SweepError(f"{results_file}: the sweep has no parameter grid")
    missing = [i for i in grid_ids if i not in defaults]
    if missing:
        raise SweepError(f"{estimator} declares no parameter {', '.join(missing)}")
    default = tuple(float(defaults[i]) for i in grid_ids)
    boards = {}
    for r in rows:
        boards.setdefault(r["board"], {"name": r["board"], "cores": int(r["board_cores"]),
                                       "freq_max_ghz": float(r["board_freq_max_ghz"]),
                                       "relative_ipc": number(r, "board_relative_ipc") or 1.0})
    fit = {"criterion": __doc__.split("Criterion, per board b", 1)[1].split("Then, per region")[0].strip(),
           "epsilon": epsilon, "lambda": lam, "cost_column": cost_key, "reference_ghz": nu_ref,
           "boards_from": "the sweep's own" if not boards else f"one-board sweep evaluated on {', '.join(boards)}",
           "results": os.path.relpath(results_file, SOURCE_ROOT) if results_file.startswith(SOURCE_ROOT)
           else results_file,
           "default": dict(zip(grid_ids, default)), "boards": {}, "regions": {}}
    chosen_by_region = {}
    for name, board in sorted(boards.items(), key=lambda kv: kv[1]["freq_max_ghz"]):
        scores = board_scores([r for r in rows if r["board"] == name], grid_ids, default, cost_key, nu_ref, board)
        feasible = {s: v for s, v in scores.items() if v["loss"] <= epsilon}
        best = min(feasible, key=lambda s: (feasible[s]["loss"] + lam * feasible[s]["cost_emulated"] / 100.0,
                                            feasible[s]["cost_emulated"]))
        region = classify(board["cores"], board["freq_max_ghz"])
        fit["boards"][name] = dict(board, region=region, chosen=dict(zip(grid_ids, best)),
                                   chosen_loss=scores[best]["loss"], chosen_cost=scores[best]["cost_emulated"],
                                   default_cost=scores[default]["cost_emulated"],
                                   settings=[dict(zip(grid_ids, s), **v) for s, v in sorted(scores.items())])
        chosen_by_region.setdefault(region, []).append((board["freq_max_ghz"] * 1000.0, best))
    regions = {}
    for region in ("R1", "R2", "R3"):
        if region not in chosen_by_region:
            if base_table is None or region not in base_table["regions"]:
                raise SweepError(f"no sweep board in {region} and no base table to take it from (--base-table)")
            regions[region] = base_table["regions"][region]
            fit["regions"][region] = {"fitted": False, "note": "no sweep board in this region: the base table's outputs"}
            continue
        pts = chosen_by_region[region]
        d = min(degree, len({x for x, _ in pts}) - 1)
        outputs, notes = {}, {}
        for j, pid in enumerate(grid_ids):
            xs, ys = [x for x, _ in pts], [s[j] for _, s in pts]
            c = polyfit(xs, ys, d)
            outputs[pid] = [round(k, 10) + 0.0 for k in c] + ([0.0] if d == 0 else [])
            notes[pid] = {"nu_mhz": xs, "chosen": ys, "fitted": [evaluate(c, x) for x in xs]}
        regions[region] = outputs
        fit["regions"][region] = {"fitted": True, "degree": d, "points": notes}
    return {"nu_unit": "MHz", "regions": regions, "_fit": fit}


def lambda_scan(fit, lams):
    """Per lambda, the setting each board of a fitted table's _fit would take:
    lines "lambda L: board=setting ...", "same on every board" when no board
    differs. Shows where in lambda the boards' choices split, i.e. whether a
    price of CPU exists at which the polynomials get a slope in nu_max."""
    ids = list(fit["default"])
    lines = []
    for lam in lams:
        chosen = {}
        for name, b in fit["boards"].items():
            feasible = [s for s in b["settings"] if s["loss"] <= fit["epsilon"]]
            best = min(feasible, key=lambda s: (s["loss"] + lam * s["cost_emulated"] / 100.0, s["cost_emulated"]))
            chosen[name] = "/".join(f"{best[i]:g}" for i in ids)
        if len(set(chosen.values())) == 1:
            lines.append(f"lambda {lam:g}: {next(iter(chosen.values()))} on every board")
        else:
            lines.append(f"lambda {lam:g}: " + ", ".join(f"{n} {c}" for n, c in chosen.items()))
    return [f"settings as {'/'.join(ids)}"] + lines


def lambda_list(text):
    """argparse type of --scan-lambda: comma-separated finite numbers >= 0."""
    try:
        lams = [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}")
    bad = [x for x in lams if not math.isfinite(x) or x < 0]
    if bad:
        raise argparse.ArgumentTypeError(f"expected lambdas >= 0, got {bad[0]:g}")
    return lams


def cmd_fit(args):
    base = None
    if args.base_table:
        base = load_json(args.base_table)
    defaults = declared_defaults(args.crvios, args.estimator)
    nu_ref = args.reference_ghz or machine_ghz()
    table = fit_table(os.path.abspath(args.results), args.estimator, args.epsilon, args.lam, args.cost, nu_ref,
                      defaults, base, args.degree, args.boards.split(",") if args.boards else None)
    f = table["_fit"]
    table = {"_comment": f"region_init table for {args.estimator} fitted from a sweep (scripts/crvios_sweep.py fit; "
                         f"the criterion, the sweep's scores per board and the fit are under _fit): "
                         f"epsilon {args.epsilon}, lambda {args.lam}, cost {args.cost}.", **table}
    text = json.dumps(table, indent=1)
    with open(args.out, "w") as out:
        out.write(text + "\n")
    for name, b in f["boards"].items():
        print(f"{name} ({b['freq_max_ghz']} GHz, {b['region']}): {b['chosen']}  loss {100 * b['chosen_loss']:+.1f} %, "
              f"cost {b['chosen_cost']:.1f} vs default {b['default_cost']:.1f} % of an emulated core")
    for region, r in f["regions"].items():
        print(f"{region}: " + (json.dumps(table["regions"][region]) if r["fitted"] else r["note"]))
    print(f"wrote {args.out}")
    if args.scan_lambda:
        for line in lambda_scan(f, args.scan_lambda):
            print(line)
    return 0


def add_parser(sub):
    p = sub.add_parser("fit", help="fit a region_init table from a sweep's results.csv")
    p.add_argument("results")
    p.add_argument("--estimator", required=True)
    p.add_argument("--out", required=True, help="the table file to write")
    p.add_argument("--epsilon", type=float, default=0.10, help="accuracy loss allowed against the default (0.10: 10 %%)")
    p.add_argument("--lambda", dest="lam", type=float, default=1.0,
                   help="price of one emulated core (in RMSE ratio) in the choice; large = cheapest feasible")
    p.add_argument("--cost", default="cpu_usage_percent", help="results column for the CPU cost")
    p.add_argument("--reference-ghz", type=float, help="this machine's clock (default: /proc/cpuinfo)")
    p.add_argument("--base-table", help="table whose outputs regions without sweep boards keep")
    p.add_argument("--boards", help="i3,rpi4,...: evaluate a one-board sweep of policy-free virtual-mode points on "
                                    "these boards of boards.json")
    p.add_argument("--degree", type=int, default=1, help="polynomial degree in nu_max (at most boards - 1)")
    p.add_argument("--scan-lambda", metavar="L1,L2,...", type=lambda_list,
                   help="also print, for each of these lambdas, the setting each board would take")
    p.add_argument("--crvios", default=os.path.join(SOURCE_ROOT, "build", "bin", "crvios"))
    p.set_defaults(func=cmd_fit)
