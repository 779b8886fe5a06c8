"""A throw-away single-node SLURM cluster with real accounting, for testing profiles/slurm.

Five daemons, each started in its foreground mode as a child of this process and stopped by its
pid: munged, mariadbd (the accounting database), slurmdbd, slurmctld and slurmd. Everything they
write lives in one temporary directory; the daemons listen on their own ports so that they do not
meet a real cluster's. One node ``localhost`` with 2 CPUs, one partition, one account registered
with ``sacctmgr`` (the executor plugin checks the account with ``sacctmgr`` and reads job states
with ``sacct``).

Needs root (the daemons switch users, and ``/etc/slurm/slurm.conf`` must be the real path of the
config: the jobstep plugin clears every ``SLURM_*`` variable, ``SLURM_CONF`` included, before its
inner ``srun``) and the Debian packages ``slurm-wlm slurmdbd munge mariadb-server``.
:func:`unavailable` names what is missing.

By hand:  ``sudo .venv/bin/python tests/slurm_cluster.py`` starts one and waits for Ctrl-C; the
environment to use it is printed (``SLURM_CONF``).
"""
from __future__ import annotations

import ctypes
import os
import pwd
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from pathlib import Path

#: the real path the jobs' inner ``srun`` reads (see the module docstring)
SYSTEM_CONF = Path("/etc/slurm/slurm.conf")
#: the daemons' executables and the clients the test and the executor plugin call
PROGRAMS = ("munged", "munge", "mariadbd", "mariadb-install-db", "mariadb", "mariadb-admin",
            "slurmdbd", "slurmctld", "slurmd", "sbatch", "srun", "sacct", "sacctmgr", "scontrol",
            "sinfo", "squeue", "scancel")
PACKAGES = "slurm-wlm slurmdbd munge mariadb-server"
#: slurmctld, slurmd, slurmdbd, MariaDB: away from SLURM's defaults (6817-6819) and MySQL's (3306)
PORTS = dict(slurmctld=16817, slurmd=16818, slurmdbd=16819, mariadb=13306)


def _port_in_use(port: int) -> bool:
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return True
    return False


def unavailable() -> str | None:
    """Why a cluster cannot be started here (a reason to skip), or None."""
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        return "needs root (the SLURM daemons switch users and the config must be /etc/slurm/slurm.conf)"
    missing = [p for p in PROGRAMS if shutil.which(p) is None and not Path("/usr/sbin", p).exists()]
    if missing:
        return f"missing {', '.join(missing)} (apt-get install {PACKAGES})"
    try:
        pwd.getpwnam("mysql")
    except KeyError:
        return f"no system user 'mysql' (apt-get install {PACKAGES})"
    if _ours(SYSTEM_CONF):                      # a stale one is removed when the cluster starts
        if not _stale_link(SYSTEM_CONF):
            return f"{SYSTEM_CONF} is a running test cluster's: another test cluster is running here"
    elif SYSTEM_CONF.exists() or SYSTEM_CONF.is_symlink():
        return f"{SYSTEM_CONF} exists: this machine has its own SLURM configuration, not touched"
    busy = [f"{name} {port}" for name, port in PORTS.items() if _port_in_use(port)]
    if busy:
        return f"ports in use ({', '.join(busy)}): another test cluster is running here"
    return None


def _ours(path: Path) -> bool:
    """A symlink into a cluster directory of ours (``reflexlib-slurm-``)."""
    return path.is_symlink() and "reflexlib-slurm-" in os.readlink(path)


def _stale_link(path: Path, port: int = PORTS["slurmctld"]) -> bool:
    """A symlink left by a cluster of ours that was not torn down (its process was killed): it
    points into a ``reflexlib-slurm-`` directory, and that directory is gone or no slurmctld
    listens on our port. Left in place it would make every SLURM client on the machine (the
    executor plugin runs ``scontrol show config`` whenever Snakemake starts) wait about 9 s for a
    controller that is not there, and the tests skip."""
    return _ours(path) and (not path.exists() or not _port_in_use(port))


def _remove_stale(path: Path) -> None:
    """Remove a stale link of ours (:func:`_stale_link`) and what its cluster left in /tmp."""
    target = Path(os.readlink(path))
    path.unlink()
    if target.parent.name.startswith("reflexlib-slurm-") and target.parent.parent == Path(tempfile.gettempdir()):
        shutil.rmtree(target.parent, ignore_errors=True)


def _die_with_parent() -> None:
    """In a daemon's child before exec: SIGTERM when the test process dies, even by SIGKILL
    (Linux prctl PR_SET_PDEATHSIG; mariadbd drops it when it switches to the mysql user)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


def _which(name: str) -> str:
    return shutil.which(name) or str(Path("/usr/sbin", name))


class ClusterError(RuntimeError):
    """A daemon did not start; the message carries the tail of its log."""


class SlurmCluster:
    """``with SlurmCluster() as c:`` starts the cluster, ``c.env`` is the environment for clients
    and for snakemake; leaving the block stops every daemon and removes the directory (kept with
    ``keep=True``, for its logs)."""

    def __init__(self, *, cpus: int = 2, partition: str = "compute", account: str = "reflexlib",
                 name: str = "reflexlib", keep: bool = False):
        self.cpus, self.partition, self.account, self.name = cpus, partition, account, name
        self.keep = keep
        self.base: Path | None = None
        self.procs: dict[str, subprocess.Popen] = {}
        self._logs: dict[str, list[Path]] = {}
        self.env = dict(os.environ)

    # -- files -------------------------------------------------------------------------------

    def _write_files(self) -> None:
        b = self.base = Path(tempfile.mkdtemp(prefix="reflexlib-slurm-"))
        b.chmod(0o755)                          # mysql must reach its data directory
        for d in ("state", "spool", "log", "run", "munge-run"):
            (b / d).mkdir()
        (b / "munge-key").mkdir(mode=0o700)
        (b / "munge-run").chmod(0o755)          # slurmdbd cannot connect to munge otherwise
        key = b / "munge-key" / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o400)
        self.munge_socket = b / "munge-run" / "munge.socket.2"
        mysql = pwd.getpwnam("mysql")
        for d in ("mysql", "mysql-run"):       # mariadbd writes only here, as mysql
            (b / d).mkdir()
            os.chown(b / d, mysql.pw_uid, mysql.pw_gid)
        self.mysql_socket = b / "mysql-run" / "mysqld.sock"
        self.db_password = os.urandom(12).hex()
        auth = f"AuthType=auth/munge\nAuthInfo=socket={self.munge_socket}\n"
        mem_mb = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 2**20
        self.real_memory = int(mem_mb * 0.9)
        self.conf = b / "slurm.conf"
        self.conf.write_text(
            f"ClusterName={self.name}\nSlurmctldHost=localhost\n"
            f"SlurmctldPort={PORTS['slurmctld']}\nSlurmdPort={PORTS['slurmd']}\n"
            "SlurmUser=root\nSlurmdUser=root\n" + auth + "CredType=cred/munge\n"
            f"StateSaveLocation={b}/state\nSlurmdSpoolDir={b}/spool\n"
            f"SlurmctldPidFile={b}/run/slurmctld.pid\nSlurmdPidFile={b}/run/slurmd.pid\n"
            f"SlurmctldLogFile={b}/log/slurmctld.log\nSlurmdLogFile={b}/log/slurmd.log\n"
            # no cgroups and no systemd here: processes tracked by their parent ids
            "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n"
            "SelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\n"
            "SlurmdParameters=config_overrides\nReturnToService=2\nMpiDefault=none\n"
            "SchedulerType=sched/backfill\nMailProg=/bin/true\nKillWait=5\nInactiveLimit=0\n"
            "AccountingStorageType=accounting_storage/slurmdbd\nAccountingStorageHost=localhost\n"
            f"AccountingStoragePort={PORTS['slurmdbd']}\nAccountingStoragePass={self.munge_socket}\n"
            "AccountingStoreFlags=job_comment\n"
            "JobAcctGatherType=jobacct_gather/linux\nJobCompType=jobcomp/none\n"
            f"NodeName=localhost NodeAddr=127.0.0.1 CPUs={self.cpus} RealMemory={self.real_memory} "
            "State=UNKNOWN\n"
            f"PartitionName={self.partition} Nodes=localhost Default=YES MaxTime=INFINITE State=UP\n")
        dbd = b / "slurmdbd.conf"                # next to slurm.conf, where slurmdbd looks
        dbd.write_text(
            auth + f"DbdHost=localhost\nDbdPort={PORTS['slurmdbd']}\nSlurmUser=root\n"
            f"LogFile={b}/log/slurmdbd.log\nPidFile={b}/run/slurmdbd.pid\n"
            "StorageType=accounting_storage/mysql\nStorageHost=127.0.0.1\n"
            f"StoragePort={PORTS['mariadb']}\nStorageUser=slurm\nStoragePass={self.db_password}\n"
            "StorageLoc=slurm_acct_db\n")
        dbd.chmod(0o600)                         # slurmdbd refuses a readable one
        self.env["SLURM_CONF"] = str(self.conf)

    # -- processes -----------------------------------------------------------------------------

    def _start(self, name: str, argv: list[str], log: str) -> None:
        out = open(self.base / "log" / f"{name}.out", "wb")
        self.procs[name] = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, env=self.env,
                                            stdin=subprocess.DEVNULL, preexec_fn=_die_with_parent)
        self._logs[name] = [self.base / "log" / f"{name}.out"] + ([self.base / log] if log else [])

    def _wait(self, name: str, ready, timeout: float = 60.0) -> None:
        t0 = time.time()
        while time.time() - t0 < timeout:
            if self.procs[name].poll() is not None:
                raise ClusterError(f"{name} exited with {self.procs[name].returncode}\n{self._tail(name)}")
            if ready():
                return
            time.sleep(0.3)
        raise ClusterError(f"{name} not ready after {timeout:.0f} s\n{self._tail(name)}")

    def _tail(self, name: str) -> str:
        text = []
        for p in self._logs.get(name, []):
            if p.exists():
                text.append(f"--- {p}\n" + "\n".join(p.read_text(errors="replace").splitlines()[-30:]))
        return "\n".join(text)

    def run(self, *argv: str, check: bool = True, timeout: float = 60) -> subprocess.CompletedProcess:
        """A client command (sacct, sacctmgr, scontrol, ...) against this cluster."""
        r = subprocess.run(list(argv), env=self.env, capture_output=True, text=True, timeout=timeout)
        if check and r.returncode != 0:
            raise ClusterError(f"{' '.join(argv)} failed ({r.returncode}): {r.stdout}{r.stderr}")
        return r

    def _ok(self, *argv: str) -> bool:
        try:
            return self.run(*argv, check=False, timeout=20).returncode == 0
        except subprocess.TimeoutExpired:
            return False

    def _sql(self, sql: str) -> None:
        self.run("mariadb", "--no-defaults", "-S", str(self.mysql_socket), "-u", "root", "-e", sql)

    def start(self) -> "SlurmCluster":
        self._write_files()
        b = self.base
        try:
            self._start("munged", [_which("munged"), "-F", "--force",
                                   f"--key-file={b}/munge-key/munge.key", f"--socket={self.munge_socket}",
                                   f"--pid-file={b}/run/munged.pid", f"--log-file={b}/log/munged.log",
                                   f"--seed-file={b}/run/munge.seed", "--num-threads=2"], "log/munged.log")
            self._wait("munged", lambda: self._ok("munge", "-n", "-S", str(self.munge_socket)))

            self.run("mariadb-install-db", "--no-defaults", "--user=mysql", f"--datadir={b}/mysql",
                     "--auth-root-authentication-method=socket", "--skip-test-db", timeout=180)
            self._start("mariadbd", [_which("mariadbd"), "--no-defaults", "--user=mysql",
                                     f"--datadir={b}/mysql", f"--socket={self.mysql_socket}",
                                     f"--port={PORTS['mariadb']}", "--bind-address=127.0.0.1",
                                     f"--pid-file={b}/mysql-run/mariadbd.pid",
                                     f"--log-error={b}/mysql-run/mariadbd.log",
                                     "--innodb-buffer-pool-size=64M", "--skip-log-bin"],
                        "mysql-run/mariadbd.log")
            self._wait("mariadbd", lambda: self._ok("mariadb-admin", "--no-defaults", "-S",
                                                    str(self.mysql_socket), "ping"))
            for host in ("localhost", "127.0.0.1"):
                self._sql(f"CREATE USER 'slurm'@'{host}' IDENTIFIED BY '{self.db_password}'; "
                          f"GRANT ALL ON slurm_acct_db.* TO 'slurm'@'{host}';")

            self._start("slurmdbd", [_which("slurmdbd"), "-D"], "log/slurmdbd.log")
            self._wait("slurmdbd", lambda: self._ok("sacctmgr", "-n", "list", "cluster"))
            self.run("sacctmgr", "-i", "add", "cluster", self.name)
            self.run("sacctmgr", "-i", "add", "account", self.account, "Description=tests",
                     "Organization=reflexlib")
            self.run("sacctmgr", "-i", "add", "user", "root", f"Account={self.account}",
                     f"DefaultAccount={self.account}")

            SYSTEM_CONF.parent.mkdir(parents=True, exist_ok=True)
            if _stale_link(SYSTEM_CONF):
                _remove_stale(SYSTEM_CONF)
            SYSTEM_CONF.symlink_to(self.conf)
            self._linked = True
            self._start("slurmctld", [_which("slurmctld"), "-D", "-i"], "log/slurmctld.log")
            self._wait("slurmctld", lambda: "UP" in self.run("scontrol", "ping", check=False).stdout)
            self._start("slurmd", [_which("slurmd"), "-D", "-N", "localhost"], "log/slurmd.log")
            self._wait("slurmd", lambda: self.run("sinfo", "-h", "-o", "%T", check=False).stdout.strip()
                       == "idle")
        except BaseException:
            self.stop()
            raise
        return self

    def stop(self) -> None:
        """Cancel every job, stop the daemons (newest first) by pid, remove what was written."""
        try:
            if "slurmctld" in self.procs and self.procs["slurmctld"].poll() is None:
                self.run("scancel", "--full", "--user", "root", check=False)
                t0 = time.time()
                while time.time() - t0 < 30 and self.run("squeue", "-h", check=False).stdout.strip():
                    time.sleep(0.5)
        except subprocess.TimeoutExpired:
            pass                                 # the daemons are stopped below all the same
        for name in reversed(list(self.procs)):
            p = self.procs[name]
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
                try:
                    p.wait(20)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait(10)
        self.procs.clear()
        if getattr(self, "_linked", False) and SYSTEM_CONF.is_symlink():
            SYSTEM_CONF.unlink()
            self._linked = False
        if self.base is not None and not self.keep:
            shutil.rmtree(self.base, ignore_errors=True)

    def __enter__(self) -> "SlurmCluster":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    # -- accounting ----------------------------------------------------------------------------

    def sacct(self, *fields: str) -> list[dict]:
        """Every job allocation the accounting database holds (no steps), one dict a job."""
        r = self.run("sacct", "-a", "-X", "-n", "-P", "-S", "2000-01-01", "-o", ",".join(fields))
        return [dict(zip(fields, line.split("|"))) for line in r.stdout.splitlines() if line]


def interrupt(*_):
    """A signal handler that unwinds like Ctrl-C (so that the cluster is torn down)."""
    raise KeyboardInterrupt


if __name__ == "__main__":
    signal.signal(signal.SIGTERM, interrupt)
    why = unavailable()
    if why:
        raise SystemExit(f"cannot start a SLURM cluster: {why}")
    with SlurmCluster(keep=False) as c:
        print(f"SLURM cluster up; partition {c.partition}, account {c.account}; use\n"
              f"  export SLURM_CONF={c.conf}\nCtrl-C (or SIGTERM) stops it.", flush=True)
        try:
            signal.pause()
        except KeyboardInterrupt:
            pass
