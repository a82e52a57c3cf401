"""The results table of a sweep: one row per point, its coordinates, its
status and every summary.json field (nested objects flattened with '.',
lists as JSON)."""
import csv
import json
import os

from .point import is_complete

# Columns that depend on the machine's load or on where the sweep lives, not
# on the point: what stays out when two runs of a sweep are compared.
MACHINE_COLUMNS = ("cpu_seconds", "cpu_usage_percent", "estimator_cpu_seconds", "wall_seconds", "folder", "dataset",
                   "profile_file", "groundtruth")
# Columns that hold a file or folder: written relative to the sweep's data
# root, so a results table names no folder of the machine it ran on.
PATH_COLUMNS = ("folder", "dataset", "profile_file", "groundtruth")


def relative_to(value, data_root):
    if isinstance(value, str) and os.path.isabs(value):
        return os.path.relpath(value, data_root)
    return value


def flatten(obj, prefix=""):
    flat = {}
    for k, v in obj.items():
        key = prefix + k
        if isinstance(v, dict):
            flat.update(flatten(v, key + "."))
        elif isinstance(v, list):
            flat[key] = json.dumps(v, sort_keys=True)
        else:
            flat[key] = v
    return flat


def load_plan(out):
    path = os.path.join(out, "plan", "points.json")
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        raise SystemExit(f"crvios_sweep: {path}: {e} (run the sweep first)")


def rows(out, data_root=None):
    """The table; path columns relative to data_root (default: the one the
    sweep ran with, from its plan, else the current directory)."""
    plan = load_plan(out)
    data_root = os.path.abspath(data_root or plan.get("data_root") or os.getcwd())
    coord_cols, table = [], []
    for entry in plan["points"]:
        folder = os.path.join(out, "points", entry["name"])
        finished = is_complete(folder)
        row = {}
        if finished:
            with open(os.path.join(folder, "summary.json")) as f:
                row.update(flatten(json.load(f)))
        # The coordinates win over summary fields of the same name (the
        # summary's profile and estimator are the same values).
        row.update({"point": entry["name"], "folder": folder, "resources_mode": entry["resources_mode"],
                    "exclusive": entry["exclusive"], "point_status": "finished" if finished else "missing"})
        for k in PATH_COLUMNS:
            if k in row:
                row[k] = relative_to(row[k], data_root)
        for k, v in entry["coordinates"].items():
            if k not in coord_cols:
                coord_cols.append(k)
            row[k] = v
        board = entry.get("board") or {}
        row.update({"board_cores": board.get("cores", ""), "board_freq_max_ghz": board.get("freq_max_ghz", ""),
                    "board_relative_ipc": board.get("relative_ipc", ""), "grid_ids": ",".join(entry["grid_ids"])})
        table.append(row)
    head = ["point"] + coord_cols + ["point_status", "resources_mode", "exclusive", "board_cores", "board_freq_max_ghz",
                                      "board_relative_ipc", "grid_ids", "folder"]
    rest = sorted({k for r in table for k in r} - set(head))
    return head + rest, table


def write_results(out, file=None, data_root=None):
    columns, table = rows(out, data_root)
    file = file or os.path.join(out, "results.csv")
    tmp = file + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, restval="")
        w.writeheader()
        for r in table:
            w.writerow({k: ("true" if v is True else "false" if v is False else v) for k, v in r.items()})
    os.replace(tmp, file)
    return file, sum(r["point_status"] == "finished" for r in table), len(table)


def read_results(file):
    with open(file, newline="") as f:
        return list(csv.DictReader(f))
