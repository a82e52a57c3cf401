"""A single-node Slurm on 127.0.0.1 for a test: munged, slurmctld and slurmd
started in a private folder (their own key, sockets, state, ports), stopped
by their pids. Needs root (slurmd starts the jobs' steps) and the Debian
packages slurmctld, slurmd, slurm-client and munge."""
import os
import shutil
import signal
import socket
import subprocess
import time

PROGRAMS = ("munged", "mungekey", "slurmctld", "slurmd", "sbatch", "sinfo")


def missing():
    """Why this machine cannot run the cluster, or None."""
    absent = [p for p in PROGRAMS if shutil.which(p) is None]
    if absent:
        return "not installed: " + ", ".join(absent) + " (apt-get install slurmctld slurmd slurm-client munge)"
    if os.geteuid() != 0:
        return "slurmd must run as root here"
    return None


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class LocalSlurm:
    def __init__(self, work):
        self.work = os.path.abspath(work)
        self.pids = []
        self.env = dict(os.environ)

    def _write_conf(self):
        cpus = os.cpu_count()
        mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // (1 << 20) // 2
        w = self.work
        conf = f"""ClusterName=crviostest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort={free_port()}
SlurmdPort={free_port()}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={w}/munge/munge.socket
StateSaveLocation={w}/state
SlurmdSpoolDir={w}/spool
SlurmctldPidFile={w}/slurmctld.pid
SlurmdPidFile={w}/slurmd.pid
SlurmctldLogFile={w}/slurmctld.log
SlurmdLogFile={w}/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=localhost NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={mem} State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
"""
        with open(os.path.join(w, "slurm.conf"), "w") as f:
            f.write(conf)
        self.env["SLURM_CONF"] = os.path.join(w, "slurm.conf")

    def _start(self, cmd, pidfile):
        subprocess.run(cmd, env=self.env, check=True, capture_output=True, timeout=30)
        for _ in range(100):
            if os.path.exists(pidfile):
                with open(pidfile) as f:
                    text = f.read().strip()
                if text:
                    self.pids.append(int(text))
                    return
            time.sleep(0.05)
        raise RuntimeError(f"{cmd[0]} wrote no pid file {pidfile}")

    def start(self, timeout=30):
        w = self.work
        for d in ("munge", "state", "spool"):
            os.makedirs(os.path.join(w, d), mode=0o700, exist_ok=True)
        os.chmod(w, 0o700)
        key = os.path.join(w, "munge", "munge.key")
        subprocess.run(["mungekey", "--create", "--keyfile", key], check=True, capture_output=True)
        os.chmod(key, 0o600)
        self._write_conf()
        m = os.path.join(w, "munge")
        self._start(["munged", "--force", f"--socket={m}/munge.socket", f"--key-file={key}",
                     f"--pid-file={m}/munged.pid", f"--log-file={m}/munged.log", f"--seed-file={m}/munged.seed"],
                    f"{m}/munged.pid")
        self._start(["slurmctld", "-c", "-f", self.env["SLURM_CONF"]], os.path.join(w, "slurmctld.pid"))
        self._start(["slurmd", "-f", self.env["SLURM_CONF"]], os.path.join(w, "slurmd.pid"))
        end = time.time() + timeout
        while time.time() < end:
            p = subprocess.run(["sinfo", "-h", "-o", "%T"], env=self.env, capture_output=True, text=True)
            if p.returncode == 0 and p.stdout.strip() in ("idle", "mixed"):
                return
            time.sleep(0.2)
        raise RuntimeError("the node did not come up: " + self.logs())

    def logs(self):
        text = []
        for name in ("slurmctld.log", "slurmd.log", "munge/munged.log"):
            try:
                with open(os.path.join(self.work, name)) as f:
                    text.append(f"--- {name}\n" + f.read()[-1500:])
            except OSError:
                pass
        return "\n".join(text)

    def stop(self):
        for pid in reversed(self.pids):
            try:
                os.kill(pid, signal.SIGTERM)
            except ProcessLookupError:
                continue
            for _ in range(100):
                try:
                    os.kill(pid, 0)
                except ProcessLookupError:
                    break
                time.sleep(0.05)
        self.pids = []
