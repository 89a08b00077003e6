"""A one-node SLURM cluster on localhost for the tests: munged, slurmctld and slurmd from Debian's
packages (slurmctld, slurmd, slurm-client, munge; `.ci/run` installs them), started in a folder of
their own and stopped by their pids.

The executor plugin's job step drops SLURM_CONF from a job's environment, so slurm.conf must be at
/etc/slurm/slurm.conf; whatever was there is put back afterwards. Without slurmdbd, job states come
from squeue (`--slurm-status-command squeue`), so finished jobs are kept visible (MinJobAge) for
several status polls. The daemons run as root (slurmd starts each job as its submitting user).
"""
from __future__ import annotations

import os
import shutil
import socket
import subprocess
import time
from pathlib import Path

DAEMONS = ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "scancel", "sinfo")
SLURM_CONF = Path("/etc/slurm/slurm.conf")
PORTS = (16817, 16818)  # not SLURM's defaults (6817, 6818), so that a real cluster is not touched


def unavailable() -> str | None:
    """Why no cluster can start here (None: it can)."""
    missing = [name for name in DAEMONS if shutil.which(name) is None and not Path(f"/usr/sbin/{name}").exists()]
    if missing:
        return (f"SLURM test cluster: {', '.join(missing)} not installed (apt-get install slurmctld slurmd "
                f"slurm-client munge; .ci/run does)")
    if os.geteuid() != 0:
        return "SLURM test cluster: slurmd must run as root (run the tests as root, as .ci/run does)"
    return None


def _binary(name: str) -> str:
    return shutil.which(name) or f"/usr/sbin/{name}"


def _free_memory_mb() -> int:
    out = subprocess.run([_binary("slurmd"), "-C"], capture_output=True, text=True, check=True).stdout
    real = int(next(f for f in out.split() if f.startswith("RealMemory=")).split("=")[1])
    return max(1000, real - 1000)  # below what slurmd reports, or the node is drained


class Cluster:
    """start() brings the cluster up (idle node within `timeout` seconds), stop() ends every daemon by
    its pid and restores /etc/slurm/slurm.conf."""

    def __init__(self, root: Path, cpus: int = 2, min_job_age_s: int = 300):
        self.root, self.cpus, self.min_job_age_s = Path(root), cpus, min_job_age_s
        self.node = socket.gethostname().split(".")[0]
        self.processes: dict[str, subprocess.Popen] = {}
        self.saved_conf: bytes | None = None
        self.env = {**os.environ, "SLURM_CONF": str(SLURM_CONF)}

    def _conf(self) -> str:
        r = self.root
        return "\n".join([
            "ClusterName=exobalance-test", f"SlurmctldHost={self.node}", "SlurmUser=root", "SlurmdUser=root",
            f"SlurmctldPort={PORTS[0]}", f"SlurmdPort={PORTS[1]}", "AuthType=auth/munge",
            f"AuthInfo=socket={r / 'munge' / 'munge.socket.2'}", f"StateSaveLocation={r / 'state'}",
            f"SlurmdSpoolDir={r / 'spool'}", f"SlurmctldPidFile={r / 'slurmctld.pid'}",
            f"SlurmdPidFile={r / 'slurmd.pid'}", f"SlurmctldLogFile={r / 'slurmctld.log'}",
            f"SlurmdLogFile={r / 'slurmd.log'}", "ProctrackType=proctrack/linuxproc", "TaskPlugin=task/none",
            "SelectType=select/cons_tres", "SelectTypeParameters=CR_Core_Memory", "JobAcctGatherType=jobacct_gather/none",
            "AccountingStorageType=accounting_storage/none", "MpiDefault=none", "ReturnToService=2",
            f"MinJobAge={self.min_job_age_s}", "SchedulerType=sched/backfill", "KillWait=5",
            f"NodeName={self.node} NodeAddr=127.0.0.1 CPUs={self.cpus} RealMemory={_free_memory_mb()} State=UNKNOWN",
            f"PartitionName=test Nodes={self.node} Default=YES MaxTime=INFINITE State=UP", ""])

    def start(self, timeout: float = 60.0) -> None:
        for sub in ("munge", "state", "spool"):
            (self.root / sub).mkdir(parents=True, exist_ok=True)
        munge = self.root / "munge"
        munge.chmod(0o755)  # the socket folder must be readable by clients
        key = self.root / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o400)
        self.root.chmod(0o700)
        self.saved_conf = SLURM_CONF.read_bytes() if SLURM_CONF.exists() else None
        SLURM_CONF.parent.mkdir(parents=True, exist_ok=True)
        SLURM_CONF.write_text(self._conf())
        self._spawn("munged", [_binary("munged"), "-F", f"--key-file={key}", f"--socket={munge / 'munge.socket.2'}",
                               f"--pid-file={self.root / 'munged.pid'}", f"--log-file={self.root / 'munged.log'}",
                               f"--seed-file={self.root / 'munged.seed'}", "--force"])
        self._wait(lambda: (munge / "munge.socket.2").exists(), timeout, "munged's socket")
        self._spawn("slurmctld", [_binary("slurmctld"), "-D", "-i", "-f", str(SLURM_CONF)])
        self._spawn("slurmd", [_binary("slurmd"), "-D", "-N", self.node, "-f", str(SLURM_CONF)])
        self._wait(lambda: self.node_state() == "idle", timeout, "an idle node")

    def _spawn(self, name: str, command: list[str]) -> None:
        log = open(self.root / f"{name}.out", "w")
        self.processes[name] = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=self.env)

    def _wait(self, ready, timeout: float, what: str) -> None:
        deadline = time.time() + timeout
        while time.time() < deadline:
            if ready():
                return
            for name, process in self.processes.items():
                if process.poll() is not None:
                    raise RuntimeError(f"{name} exited ({process.returncode}): {self.logs()}")
            time.sleep(0.2)
        raise RuntimeError(f"no {what} after {timeout:g} s: {self.logs()}")

    def node_state(self) -> str:
        done = subprocess.run([_binary("sinfo"), "-h", "-o", "%T"], capture_output=True, text=True, env=self.env)
        return done.stdout.strip()

    def jobs(self) -> list[tuple[str, str, str]]:
        """(job id, comment, state) of every job squeue shows; the executor plugin's comment names the
        job's rule (rule_<name>, then its wildcards)."""
        done = subprocess.run([_binary("squeue"), "-h", "-a", "-t", "all", "-o", "%i|%k|%T"], capture_output=True,
                              text=True, env=self.env)
        return [tuple(line.split("|")) for line in done.stdout.splitlines() if line.strip()]

    def logs(self) -> str:
        return " | ".join(f"{p.name}: {p.read_text()[-600:]}" for p in sorted(self.root.glob("*.log")) + sorted(
            self.root.glob("*.out")) if p.stat().st_size)

    def stop(self) -> None:
        for name in ("slurmd", "slurmctld", "munged"):
            process = self.processes.get(name)
            if process is not None and process.poll() is None:
                process.terminate()
                try:
                    process.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()
        if self.saved_conf is None:
            SLURM_CONF.unlink(missing_ok=True)
        else:
            SLURM_CONF.write_bytes(self.saved_conf)
