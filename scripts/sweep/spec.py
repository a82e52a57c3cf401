"""Reads and validates a sweep description (sweep.schema.json) and expands it
into points: every combination of profile, sequence, seed, board and grid
value. Errors name the file and the JSON path."""
import itertools
import json
import os
import re

import jsonschema

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_ROOT = os.path.dirname(os.path.dirname(HERE))


class SweepError(Exception):
    """Bad sweep input: the message names the file and the JSON path."""


def json_path(parts):
    return "/" + "/".join(str(p) for p in parts)


# The nesting limit of the host's JSON readers (libs/core, crvios/core/json/nesting.hpp):
# json.load recurses once per level and a deep file ends in a RecursionError.
MAX_JSON_DEPTH = 64
# The longest JSON file read, as the host's profile limit (kMaxProfileBytes):
# sweep files and profiles are a few KB, and json and jsonschema take minutes on 100 MB.
MAX_JSON_BYTES = 16 << 20
# The pointer of a too deep file names this many levels, then "/…".
_SHOWN_LEVELS = 8
_SHOWN_KEY_CHARS = 32
# A string literal (escapes included; unterminated at the end of the text)
# or a bracket: brackets inside strings do not count.
_STRING = r'"[^"\\]*(?:\\.[^"\\]*)*"?'
_NESTING = re.compile(_STRING + r"|[][{}]", re.DOTALL)
# The same with the commas, which say where in an array or object one is.
_MEMBERS = re.compile(_STRING + r"|[][{},]", re.DOTALL)


def _pointer_at(text, end):
    """The RFC 6901 pointer of the value at text[end], as far as _SHOWN_LEVELS."""
    levels = []  # [is_object, expecting_key, key or index] of the shown levels
    depth = 0
    for m in _MEMBERS.finditer(text, 0, end):
        t = m.group()
        if t[0] == '"':
            if 1 <= depth <= _SHOWN_LEVELS and levels[-1][0] and levels[-1][1]:
                try:
                    key = json.loads(t)
                except ValueError:
                    key = t[1:-1]
                levels[-1][1:] = [False, key if len(key) <= _SHOWN_KEY_CHARS else key[:_SHOWN_KEY_CHARS] + "…"]
        elif t in "[{":
            depth += 1
            if depth <= _SHOWN_LEVELS:
                levels.append([t == "{", t == "{", "" if t == "{" else 0])
        elif t in "]}":
            if depth > 0:
                if depth <= _SHOWN_LEVELS:
                    levels.pop()
                depth -= 1
        elif 1 <= depth <= _SHOWN_LEVELS:  # a comma
            if levels[-1][0]:
                levels[-1][1] = True
            else:
                levels[-1][2] += 1
    pointer = "".join("/" + str(v).replace("~", "~0").replace("/", "~1") for _, _, v in levels)
    return pointer + ("/…" if depth > _SHOWN_LEVELS else "")


def json_too_deep(text, limit=MAX_JSON_DEPTH):
    """Where `text` first nests [ and { deeper than `limit`, found in one pass
    without parsing it: "<pointer>: JSON nested deeper than 64 levels (line L,
    column C)", or None."""
    depth = 0
    for m in _NESTING.finditer(text):
        t = m.group()
        if t in "[{":
            depth += 1
            if depth > limit:
                pos = m.start()
                line = text.count("\n", 0, pos) + 1
                column = pos - (text.rfind("\n", 0, pos) + 1) + 1
                return (f"{_pointer_at(text, pos)}: JSON nested deeper than {limit} levels "
                        f"(line {line}, column {column})")
        elif t in "]}" and depth > 0:
            depth -= 1
    return None


def load_json(path):
    try:
        with open(path) as f:
            text = f.read(MAX_JSON_BYTES + 1)
        if len(text.encode()) > MAX_JSON_BYTES:
            raise SweepError(f"{path}: larger than {MAX_JSON_BYTES >> 20} MiB, the most crvios_sweep reads "
                             "(sweep files and profiles are a few KB)")
    except OSError as e:
        raise SweepError(f"{path}: cannot read: {e.strerror}")
    except ValueError as e:  # not UTF-8
        raise SweepError(f"{path}: not JSON: {e}")
    deep = json_too_deep(text)
    if deep:
        raise SweepError(f"{path}: {deep}")
    try:
        return json.loads(text)
    except ValueError as e:
        raise SweepError(f"{path}: not JSON: {e}")


def validate(doc, schema_file, file):
    """Every schema violation, one per line, deepest path first."""
    validator = jsonschema.Draft202012Validator(load_json(schema_file))
    errors = sorted(validator.iter_errors(doc), key=lambda e: (list(map(str, e.absolute_path)), e.message))
    if errors:
        lines = []
        for e in errors:
            # oneOf/anyOf report on the parent; their best sub-error says more.
            best = jsonschema.exceptions.best_match(e.context) if e.context else e
            lines.append(f"{file}: {json_path(best.absolute_path)}: {best.message}")
        raise SweepError("\n".join(dict.fromkeys(lines)))


def boards_catalogue():
    doc = load_json(os.path.join(HERE, "boards.json"))
    return {k: dict(v, name=k) for k, v in doc.items() if not k.startswith("_")}


def _resolve(base, path):
    return path if os.path.isabs(path) else os.path.normpath(os.path.join(base, path))


DATA_ROOT = "{data_root}"


def default_data_root():
    """The data root when a sweep is given none: $CRVIOS_DATA_ROOT, else the
    current directory."""
    return os.path.abspath(os.environ.get("CRVIOS_DATA_ROOT") or os.getcwd())


def _resolve_data(base, data_root, path):
    """A spec path: "{data_root}/..." below the sweep's data root, any other
    relative path from the spec's folder."""
    if path == DATA_ROOT or path.startswith(DATA_ROOT + "/"):
        return os.path.normpath(data_root + path[len(DATA_ROOT):])
    return _resolve(base, path)


def grid_axes(grid, file):
    """[(ids tuple, [values tuple ...])]: a ',' key moves its ids together."""
    axes = []
    for key, values in grid.items():
        ids = tuple(key.split(","))
        rows = []
        for i, v in enumerate(values):
            row = tuple(v) if isinstance(v, list) else (v,)
            if len(row) != len(ids):
                raise SweepError(f"{file}: /grid/{key}/{i}: expected {len(ids)} value(s), one per id of {key!r}, "
                                 f"found {json.dumps(v)}")
            rows.append(row)
        if len(set(rows)) != len(rows):
            raise SweepError(f"{file}: /grid/{key}: a value is listed twice")
        axes.append((ids, rows))
    seen = [i for ids, _ in axes for i in ids]
    for i in seen:
        if seen.count(i) > 1:
            raise SweepError(f"{file}: /grid: parameter {i!r} appears in two keys")
    return axes


def value_text(v):
    return str(int(v)) if float(v).is_integer() else repr(float(v))


class Sweep:
    def __init__(self, file, data_root=None):
        self.file = os.path.abspath(file)
        self.base = os.path.dirname(self.file)
        self.data_root = os.path.abspath(data_root) if data_root else default_data_root()
        doc = load_json(self.file)
        validate(doc, os.path.join(HERE, "sweep.schema.json"), file)
        self.doc = doc
        self.name = doc["name"]
        self.seeds = doc.get("seeds", [1])
        self.fixed = doc.get("set", {})
        self.order = doc.get("order", "profiles")
        self.axes = grid_axes(doc.get("grid", {}), file)
        self.crvios = _resolve(self.base, doc["crvios"]) if "crvios" in doc else \
            os.path.join(SOURCE_ROOT, "build", "bin", "crvios")
        self.profiles = self._profiles(doc)
        self.boards = self._boards(doc)
        self.sequences = self._sequences(doc)

    def cache_dir(self, out):
        return _resolve_data(self.base, self.data_root, self.doc["cache_dir"]) if "cache_dir" in self.doc else \
            os.path.join(out, "sequences")

    def _profiles(self, doc):
        profiles = []
        for i, p in enumerate(doc.get("profiles", [])):
            entry = {"file": p} if isinstance(p, str) else p
            path = _resolve(self.base, entry["file"])
            body = load_json(path)
            if not isinstance(body, dict) or "estimator" not in body:
                raise SweepError(f"{self.file}: /profiles/{i}: {path} is not a profile (no estimator)")
            label = entry.get("label") or os.path.splitext(os.path.basename(path))[0]
            profiles.append({"label": label, "file": path, "body": body})
        for est in doc.get("estimators", []):
            profiles.append({"label": est, "file": None,
                             "body": {"name": est, "estimator": {"plugin": est}, "policies": [],
                                      "resources": {"mode": "virtual", "sample_period_s": 1.0}}})
        labels = [p["label"] for p in profiles]
        for label in labels:
            if labels.count(label) > 1:
                raise SweepError(f"{self.file}: /profiles: label {label!r} used twice (give {{\"label\": ...}})")
        return profiles

    def _boards(self, doc):
        if "boards" not in doc:
            return [None]
        known = boards_catalogue()
        boards = []
        for i, b in enumerate(doc["boards"]):
            if isinstance(b, str):
                if b not in known:
                    raise SweepError(f"{self.file}: /boards/{i}: unknown board {b!r} (known: {', '.join(known)}; "
                                     "or give {name, cores, freq_max_ghz})")
                b = known[b]
            boards.append(b)
        names = [b["name"] for b in boards]
        if len(set(names)) != len(names):
            raise SweepError(f"{self.file}: /boards: a board name is listed twice")
        return boards

    def _sequences(self, doc):
        seqs = []
        for i, s in enumerate(doc["sequences"]):
            s = dict(s)
            if "path" in s:
                s["path"] = _resolve_data(self.base, self.data_root, s["path"])
            if "sim" in s:
                sim = dict(s["sim"])
                if "preset" in sim and "trajectory" in sim:
                    raise SweepError(f"{self.file}: /sequences/{i}/sim: give preset or trajectory, not both")
                if "trajectory" in sim:
                    sim["trajectory"] = _resolve_data(self.base, self.data_root, sim["trajectory"])
                s["sim"] = sim
            seqs.append(s)
        names = [s["name"] for s in seqs]
        if len(set(names)) != len(names):
            raise SweepError(f"{self.file}: /sequences: a name is listed twice")
        return seqs

    def points(self):
        """Every point: its coordinates and the run's settings, in a fixed order."""
        grid_ids = [i for ids, _ in self.axes for i in ids]
        combos = list(itertools.product(*[rows for _, rows in self.axes])) if self.axes else [()]
        points = []
        for prof, seq, seed, board, combo in itertools.product(self.profiles, self.sequences, self.seeds,
                                                               self.boards, combos):
            values = [v for row in combo for v in row]
            params = dict(zip(grid_ids, values))
            mode = (prof["body"].get("resources") or {}).get("mode", "proc")
            board_name = board["name"] if board else "profile"
            name = "__".join([prof["label"], seq["name"], f"s{seed}", board_name] +
                             [f"{k}={value_text(v)}" for k, v in params.items()])
            points.append({
                "name": name,
                "coordinates": dict({"profile": prof["label"], "estimator": prof["body"]["estimator"]["plugin"],
                                     "sequence": seq["name"], "seed": seed, "board": board_name}, **params),
                "grid_ids": grid_ids,
                "resources_mode": mode,
                "exclusive": mode == "proc",
                "profile": prof, "sequence": seq, "board": board,
                "set": dict(self.fixed, **params),
            })
        if self.order == "renders":
            # A virtual-mode CPU figure is thread CPU time, which other load on the machine inflates;
            # runs compared with each other have to share their load, so start them together.
            # sorted() is stable: within a render the product's order stays.
            key = {(s["name"], seed): i for i, (s, seed) in
                   enumerate(itertools.product(self.sequences, self.seeds))}
            points.sort(key=lambda p: key[(p["sequence"]["name"], p["coordinates"]["seed"])])
        return points
