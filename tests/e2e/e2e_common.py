"""What the e2e scripts share: the exit-code protocol ctest reads (0 pass,
1 fail, 77 skip) and running the crvios executable with its output logged."""
import os
import shutil
import subprocess
import sys

SKIP = 77


def fail(message):
    print("FAIL: " + message)
    sys.exit(1)


def check(condition, message):
    if not condition:
        fail(message)
    print("ok: " + message)


class BaseEnv:
    """argv: CASE CRVIOS SOURCE_DIR SHARED_DATA_DIR WORK_DIR; WORK_DIR is made empty."""

    def __init__(self, argv):
        self.crvios, self.source, self.shared, self.work = argv[2:6]
        shutil.rmtree(self.work, ignore_errors=True)
        os.makedirs(self.work)

    def run(self, *args, timeout=300, tail=None):
        p = subprocess.run([self.crvios, *args], capture_output=True, text=True, timeout=timeout)
        out, err = (p.stdout, p.stderr) if tail is None else (p.stdout[-tail:], p.stderr[-tail:])
        print("$ crvios " + " ".join(args) + "\n-> exit %d\nstdout: %s\nstderr: %s" % (p.returncode, out, err))
        return p
