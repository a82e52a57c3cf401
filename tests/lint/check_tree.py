#!/usr/bin/python3
"""Tree lint: the tracked files carry no absolute path of a developer's
machine and do not date themselves by work sittings.

  check_tree.py SOURCE_DIR        exit 0 clean, 1 hits found, 77 skipped
  check_tree.py --self-test       the patterns on made-up lines

Why: a path such as a home folder or a scratch run folder means nothing on
another machine (results name files relative to a data root instead:
scripts/sweep/README.md), and "the seventh session" dates a sentence by
when it was written, not by anything a reader can look up (commits and
CHANGELOG.md dates do that).

The files are the ones `git ls-files` lists. Without git, or outside a git
checkout, the check says so and exits 77 (ctest: skipped).
"""
import os
import re
import subprocess
import sys

SKIP = 77

# A path counts when it starts a token: at the line start or after a space,
# a quote, a bracket, '=', ':' or ','. That leaves out the tail of a longer
# path such as ${CMAKE_BINARY_DIR}/tmp/x or build/tmp/x.
START = r"(?:^|(?<=[\s\"'`(\[{=:,<>]))"
MACHINE_PATHS = [
    ("/work/", re.compile(START + r"/work/")),
    ("/root/", re.compile(START + r"/root/")),
    ("/home/<user>/", re.compile(START + r"/home/[A-Za-z_][A-Za-z0-9_.-]*/")),
    ("/Users/<user>/", re.compile(START + r"/Users/[A-Za-z_][A-Za-z0-9_.-]*/")),
    # /tmp/<folder>/...: a run folder. A bare /tmp/name (a made-up value in a
    # test, a socket name) is not a place on a machine one could mean.
    ("/tmp/<run folder>/", re.compile(START + r"/tmp/[A-Za-z0-9_.+-]+/")),
]

ORDINAL = (r"(?:first|second|third|fourth|fifth|sixth|seventh|eighth|ninth|tenth|eleventh|twelfth|"
           r"thirteenth|fourteenth|fifteenth|sixteenth|seventeenth|eighteenth|nineteenth|twentieth|"
           r"twenty-[a-z]+|thirtieth|\d+(?:st|nd|rd|th))")
LATE_ORDINAL = (r"(?:fourth|fifth|sixth|seventh|eighth|ninth|tenth|eleventh|twelfth|thirteenth|fourteenth|"
                r"fifteenth|sixteenth|seventeenth|eighteenth|nineteenth|twentieth|twenty-[a-z]+)")
SITTING_WORDS = [
    # "the seventh session", "fourteenth-session renders", "3rd sitting"
    ("<ordinal> session", re.compile(r"\b" + ORDINAL + r"[- ](?:work[- ])?(?:session|sitting)s?\b", re.I)),
    # "sitting" in the sense of a work sitting (the word has no other use here)
    ("sitting", re.compile(r"\bsittings?\b", re.I)),
    # "this session's binary", "the next session", "before the session ended"
    ("session (of work)", re.compile(
        r"\b(?:this|that|next|previous|prior|later|earlier|last|same|current|work)\s+sessions?\b|"
        r"\b(?:in|within|during|per)\s+(?:a|one|the|each)\s+session\b|"
        r"\bsession\s+(?:ended|could|ran|did|was\s+over|had)\b|"
        r"\bsessions?\s+(?:ago|before\s+this)\b", re.I)),
    # "(eighteenth ...)", "since the fourteenth," "the ninth and earlier"
    ("<ordinal> (a work sitting)", re.compile(
        r"\(\s*" + LATE_ORDINAL + r"\b(?![- ](?:order|newest|oldest|root|power|of))|"
        r"\b(?:since|until|before|after)\s+the\s+" + LATE_ORDINAL + r"\b|"
        r"\b" + LATE_ORDINAL + r"\s+and\s+(?:earlier|later)\b", re.I)),
]
# A work-log heading: a Markdown heading about sittings, or a heading that is
# a date or a log.
HEADINGS = [
    ("work-log heading (session/sitting)", re.compile(r"^#{1,6}\s.*\b(?:sessions?|sittings?)\b", re.I)),
    ("work-log heading (log/diary)", re.compile(r"^#{1,6}\s.*\b(?:work\s*log|lab\s+notebook|diary)\b", re.I)),
]
# Changelog headings are dates by design.
DATE_HEADING_OK = {"CHANGELOG.md"}

# Files whose content is not prose or paths: fuzz inputs, images, binaries.
SKIP_PREFIXES = ("tests/fuzz/corpus/",)
SKIP_SUFFIXES = (".png", ".jpg", ".jpeg", ".gif", ".pdf", ".so", ".a", ".bag", ".db3", ".gz", ".zip")
# This file spells the patterns out.
SELF = "tests/lint/check_tree.py"


def tracked_files(root):
    try:
        p = subprocess.run(["git", "-C", root, "ls-files", "-z"], capture_output=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired) as e:
        return None, f"git is not available ({e})"
    if p.returncode != 0:
        return None, f"{root} is not a git checkout ({p.stderr.decode(errors='replace').strip()})"
    return [f for f in p.stdout.decode().split("\0") if f], None


def check_line(line, is_markdown):
    """[(what, matched text)] for one line."""
    hits = []
    for what, rx in MACHINE_PATHS:
        for m in rx.finditer(line):
            hits.append((f"absolute path of a machine ({what})", line[m.start():m.start() + 60].split()[0]))
    for what, rx in SITTING_WORDS:
        for m in rx.finditer(line):
            hits.append((f"work-sitting reference ({what})", m.group(0)))
    if is_markdown:
        for what, rx in HEADINGS:
            if rx.search(line):
                hits.append((what, line.strip()[:80]))
    return hits


def check_wrap(prev, line):
    """[(what, text)] for a sitting reference that a line break splits
    ("the fourteenth" / "session's renders")."""
    tail = " ".join(prev.split()[-3:])
    head = " ".join(line.split()[:3])
    if not tail or not head:
        return []
    joined = tail + " " + head
    return [(f"work-sitting reference ({what}, across a line break)", m.group(0))
            for what, rx in SITTING_WORDS for m in rx.finditer(joined)
            if m.start() < len(tail) < m.end()]


def check_tree(root):
    files, why = tracked_files(root)
    if files is None:
        print(f"SKIP: tree lint: {why}")
        return SKIP
    hits = 0
    checked = 0
    for rel in files:
        if rel == SELF or rel.startswith(SKIP_PREFIXES) or rel.lower().endswith(SKIP_SUFFIXES):
            continue
        path = os.path.join(root, rel)
        try:
            with open(path, "rb") as f:
                data = f.read()
        except OSError:
            continue  # deleted in the work tree, not yet in the index
        if b"\0" in data[:8192]:
            continue  # binary
        checked += 1
        md = rel.endswith(".md") and os.path.basename(rel) not in DATE_HEADING_OK
        prev = ""
        for n, line in enumerate(data.decode("utf-8", errors="replace").splitlines(), 1):
            for what, text in check_line(line, md) + check_wrap(prev, line):
                print(f"{rel}:{n}: {what}: '{text}'")
                hits += 1
            prev = line
    if hits:
        print(f"FAIL: tree lint: {hits} hit(s) in {checked} tracked text file(s). Paths: name them relative "
              "to the source tree or to a data root. Sittings: say what is, date history in CHANGELOG.md.")
        return 1
    print(f"tree lint: {checked} tracked text file(s), no machine path, no work-sitting reference")
    return 0


def self_test():
    bad = ["see /work/data/real/V1_02-s1", "  \"path\": \"/root/x/y\"", "cd /home/alice/src",
           "out=/tmp/run3/points", "(eighteenth session)", "the seventeenth session measured",
           "fourteenth-session renders", "this session's binary", "fit in a session", "before the session ended",
           "since the fourteenth the stand", "(thirteenth):", "The ninth and earlier", "a sitting"]
    good = ["/usr/bin/python3", "/proc/stat", "/dev/null", "/sys/devices/system/cpu", "/cam0/image_raw",
            "\"/estimator/params\"", "${CMAKE_CURRENT_BINARY_DIR}/tmp/bag_run", "EnvGuard env(\"/tmp/crvios_a\")",
            "def kill_session(sid):", "as a lost login session ends them all", "start_new_session=True",
            "a ROS session", "the first frame", "fourth-order central differences", "a tenth of a degree",
            "the third-newest clone with the fourth-newest", "processes of session {sid}", "build/tmp/x/y"]
    failed = [s for s in bad if not check_line(s, False)] + [s for s in good if check_line(s, False)]
    if not check_line("## Eleventh session: the fit", True) or check_line("## Parameters", True):
        failed.append("headings")
    if not check_wrap("renders of the fourteenth", "session, seeds 1-3") or check_wrap("the first", "frame"):
        failed.append("line breaks")
    for s in failed:
        print(f"self-test: wrong verdict for {s!r}")
    print("tree lint self-test: " + ("FAIL" if failed else "pass"))
    return 1 if failed else 0


if __name__ == "__main__":
    if len(sys.argv) == 2 and sys.argv[1] == "--self-test":
        sys.exit(self_test())
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sys.exit(check_tree(os.path.abspath(sys.argv[1])))
