"""The whole study's progress from its files: what ``reflexlib status`` prints and the summary
line the workflow prints on the terminal while it runs.

A study is the chains of docs/protocol.md §1 (condition x seed x direction), then the datasets,
modulators (§2), gait tables (§3-§4), notebooks and the report. The workflow writes its plan
(:func:`write_plan`: every chain job with its planned trials, every chain of the study, and every
product, as paths relative to the results folder) when it starts; :func:`study_status` reads
where each part stands from the files alone (checkpoints' ``convergence.csv``, ``settings.json``,
``chain.log``, products, the gait jobs' logs), and :func:`progress_line` says it in one line.
:class:`Reporter` prints that line every ``interval`` seconds from a daemon thread of the
Snakemake process (the Snakefile's ``onstart:``).

A chain runs while a process holds its lock (:func:`lock_held`, read from the kernel's table of
locks, where a clone has no lock file at all), and its times are those it recorded
(:func:`last_generation_time`: its run's start in ``chain.log`` plus the seconds of the
generations that run logged), not file dates, which a checkout or a copy sets. Nothing here
writes to a chain folder or takes its lock.
"""
from __future__ import annotations

import calendar
import json
import math
import os
import re
import socket
import threading
import time
from pathlib import Path

from .status import chain_runs, chain_status
from ..io.storage import write_atomic

__all__ = ["PLAN", "write_plan", "read_plan", "study_status", "progress_line", "items_eta", "Reporter",
           "lock_held", "last_generation_time", "chain_label", "shared_finish"]

#: The plan's file, relative to the results folder.
PLAN = "logs/study_plan.json"
#: Where a chain's lock cannot be read (another host's, no /proc/locks), it counts as running
#: when its logs grew within this many seconds, or within 5 of its mean generation times if longer.
RUNNING_WINDOW = 600.0
_GAITS_DONE = re.compile(r"^(\d+)/(\d+) gaits(?:, (\d+) s)?", re.M)
#: a run's first line in chain.log, and its machine line with the run's start (reflexlib.search)
_RUN = re.compile(r"^\d+ trials: ChainSettings\(")
_STARTED = re.compile(r"^run on .*, started (\d{4}-\d\d-\d\d \d\d:\d\d) UTC\s*$")
_HOLDER = re.compile(r"^pid (\d+) on (\S+) since ")


def write_plan(results, chains: dict, products: dict, study_chains: dict | None = None) -> Path:
    """Write the study's plan under ``results``: ``chains`` maps the name of a chain job of this
    run to (folder, planned trials), ``study_chains`` likewise every chain of the study's
    conditions, finished or not (the datasets' chains and those they replaced), ``products`` a
    kind ("datasets", "gait tables", ...) to its files; a product given as (file, log) is a job
    whose log counts its items ("done/total gaits", rule gaits)."""
    root = Path(results)

    def rel(p):
        return os.path.relpath(p, root)

    def listed(cs):
        return {n: dict(folder=rel(f), trials=int(t)) for n, (f, t) in cs.items()}

    plan = dict(written=time.strftime("%Y-%m-%d %H:%M:%S"), chains=listed(chains),
                study_chains=listed(study_chains or {}),
                products={k: [[rel(x) for x in p] if isinstance(p, (list, tuple)) else rel(p)
                              for p in v] for k, v in products.items()})
    path = root / PLAN
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, lambda p: p.write_text(json.dumps(plan, indent=1) + "\n"))
    return path


def read_plan(results) -> dict | None:
    """The plan the last run of the workflow wrote under ``results`` (None if there is none)."""
    path = Path(results) / PLAN
    return json.loads(path.read_text()) if path.exists() else None


def _chain_folders(root: Path, deeper: bool = True) -> list:
    """The chain folders under a results folder (with ``deeper``, one run level deeper too)."""
    found = set(root.glob("*/chains/*/")) | (set(root.glob("*/*/chains/*/")) if deeper else set())
    return sorted(f for f in found if f.is_dir())


def lock_held(folder) -> bool | None:
    """Whether a process holds the chain's lock (:func:`reflexlib.search.chain_lock`), read from
    the kernel's table of POSIX locks (``/proc/locks``): False without a lock file (a chain never
    run here, or a clone), None where the table cannot tell (no ``/proc/locks``, or a lock file
    whose holder names another host, which a lock over NFS leaves out of this one's table). The
    lock file is opened only when the table has no lock on it, so never in a process holding it
    (closing any descriptor of a file drops its process's locks on it)."""
    lock = Path(folder) / "lock"
    try:
        st = lock.stat()
    except FileNotFoundError:
        return False
    except OSError:
        return None
    try:
        table = Path("/proc/locks").read_text()
    except OSError:
        return None
    key = f"{os.major(st.st_dev):02x}:{os.minor(st.st_dev):02x}:{st.st_ino}"
    if any("POSIX" in line and "->" not in line and key in line.split() for line in table.splitlines()):
        return True
    try:
        holder = _HOLDER.match(lock.read_text(errors="replace"))
    except OSError:
        return None
    return None if holder is not None and holder[2] != socket.gethostname() else False


def _run_starts(log_text: str) -> list:
    """Per run of a chain's ``chain.log`` (each begins with its settings line), the UTC start its
    machine line records (s since the epoch, to the minute), None for a run that logged none."""
    starts = []
    for line in log_text.splitlines():
        if _RUN.match(line):
            starts.append(None)
        elif starts and (m := _STARTED.match(line)):
            starts[-1] = float(calendar.timegm(time.strptime(m[1], "%Y-%m-%d %H:%M")))
    return starts


def last_generation_time(folder) -> float | None:
    """When the chain in ``folder`` finished its last logged generation (s since the epoch), from
    what it recorded: the start of the run that computed that generation (its ``run on ...,
    started`` line in ``chain.log``, to the minute) plus the seconds of that run's generations in
    ``convergence.csv`` (rows placed by :func:`reflexlib.search.status.chain_runs`). None when the
    chain logged no generation or that run logged no start (runs from before it did)."""
    import pandas as pd
    folder = Path(folder)
    conv_path, log_path = folder / "convergence.csv", folder / "chain.log"
    if not conv_path.exists() or not log_path.exists():
        return None
    conv = pd.read_csv(conv_path)
    if not len(conv):
        return None
    text = log_path.read_text(errors="replace")
    runs, starts = chain_runs(text, conv), _run_starts(text)
    computed = [(r["first_row"], r["run"]) for r in runs if r["first_row"] < len(conv)]
    if not computed or len(starts) != len(runs):
        return None
    first, run = max(computed)               # of two runs from one row, the later (chain_runs)
    start = starts[run - 1]
    return None if start is None else start + float(conv["seconds"].iloc[first:].sum())


def _starting(folder: Path, now: float, since: float) -> bool:
    """Whether a run of the chain has begun and not yet taken its lock (it checks the physics
    first, which takes a while with a cold numba cache): ``chain.log`` written since ``since``
    (the plan's writing: this run's start) and within :data:`RUNNING_WINDOW` s of ``now``, its
    last run's settings line not yet followed by its machine line (written under the lock)."""
    log = folder / "chain.log"
    try:
        written = log.stat().st_mtime
        if written < since or written < now - RUNNING_WINDOW:
            return False
        lines = log.read_text(errors="replace").splitlines()
    except OSError:
        return False
    runs = [i for i, line in enumerate(lines) if _RUN.match(line)]
    return bool(runs) and not any(line.startswith("run on ") for line in lines[runs[-1]:])


def _running(st: dict, folder: Path, now: float, since: float = -math.inf) -> bool:
    """Whether the chain computes now: its lock held, or its run begun and about to take it
    (:func:`_starting`), or, where the lock cannot be read, its logs grown within
    :data:`RUNNING_WINDOW` s (or 5 mean generation times) of ``now`` (infinite: the workflow has
    ended, no chain of it runs)."""
    if st["state"] == "complete" or math.isinf(now):
        return False
    held = lock_held(folder)
    if held is not None:
        return held or _starting(folder, now, since)
    window = RUNNING_WINDOW
    if st.get("generations_done"):
        window = max(window, 5 * st["seconds"] / st["generations_done"])
    logs = [p for p in (folder / "convergence.csv", folder / "chain.log") if p.exists()]
    return bool(logs) and now - max(p.stat().st_mtime for p in logs) <= window


def _popsize(folder: Path) -> int:
    """The trials of one generation of the chain (its settings.json), 0 before it wrote them."""
    try:
        return int(json.loads((folder / "settings.json").read_text())["popsize"])
    except (OSError, ValueError, KeyError):
        return 0


def chain_label(st: dict) -> str:
    """A chain's state in a word or two: done, running (starting: before its first settings
    are written), stopped, not started."""
    if st["state"] == "complete":
        return "done"
    if st.get("running"):
        return "starting" if st["state"] == "not started" else "running"
    return "not started" if st["state"] == "not started" else "stopped"


def _made_since(path: Path, since: float) -> bool:
    """Whether ``path`` is there and was written since ``since`` (the plan's time): a planned
    product that is there from before is one the run will make again, not one it has made."""
    try:
        return path.stat().st_mtime >= since
    except OSError:
        return False


def _written(plan: dict | None) -> float:
    """When ``plan`` was written (s since the epoch; its local time), -inf without one."""
    try:
        return time.mktime(time.strptime(plan["written"], "%Y-%m-%d %H:%M:%S"))
    except (TypeError, KeyError, ValueError, OverflowError):
        return -math.inf


def _chain(folder: Path, trials, now: float, since: float = -math.inf) -> dict:
    """A chain's status (:func:`reflexlib.search.chain_status`) with its planned ``trials`` where
    it has no settings yet, ``running``, the trials of the generation under way, ``last_time``
    (:func:`last_generation_time`) and its ``label`` (:func:`chain_label`)."""
    st = chain_status(folder)
    st["trials"] = st.get("trials", trials)
    st.setdefault("trials_done", 0)
    st["running"] = _running(st, Path(folder), now, since)
    st["under_way"] = _popsize(Path(folder)) if st["running"] else 0
    st["last_time"] = last_generation_time(folder) if st["state"] != "not started" else None
    st["label"] = chain_label(st)
    return st


def _items_done(log: Path):
    """(done, total, seconds left) from a gait job's log ("done/total gaits, t s" lines), or None;
    the seconds left are the gaits to do at the rate since the log's first line (the gaits found
    in the cache come first), NaN until two lines tell a rate."""
    if not log.exists():
        return None
    found = _GAITS_DONE.findall(log.read_text(errors="replace"))
    if not found:
        return None
    (d0, _, t0), (d, n, t) = found[0], found[-1]
    d0, d, n = int(d0), int(d), int(n)
    rate = (d - d0) / (float(t) - float(t0)) if t0 and t and float(t) > float(t0) else 0.0
    return d, n, (n - d) / rate if rate > 0 else math.nan


def shared_finish(work: dict, cores: float, per_chain: float = 1.0) -> dict:
    """When each chain finishes if ``work`` (chain -> core-seconds left) runs on ``cores`` cores
    shared equally among the unfinished chains, none taking more than ``per_chain`` cores (a
    chain job's workers; the study runs them with 1): seconds from now per chain. As chains finish,
    the others' shares grow, until the last ones are held to ``per_chain`` each: the finish is
    the water-filling of the cores (docs/study.md, "The chains' core time left")."""
    left = {k: float(w) for k, w in work.items()}
    done, t = {}, 0.0
    while left:
        speed = min(per_chain, cores / len(left))          # cores each unfinished chain gets
        first = min(left.values())
        t += first / speed
        for k in list(left):
            left[k] -= first
            if left[k] <= 1e-9 * max(1.0, first):
                done[k] = t
                del left[k]
    return done


def _finish_times(chains: dict, cores: float) -> dict:
    """Each unfinished chain's finish (s from now) under :func:`shared_finish`: a chain's
    core-seconds per trial are its share while its rate was measured (the running chains shared
    ``cores``, each at most one; where none runs, those with a measured rate as if together) over
    its rate; a chain with no rate yet (not started) costs their mean per trial. Empty where no
    chain has a rate."""
    todo = {n: st for n, st in chains.items() if st["state"] != "complete" and st["trials"] is not None}
    measured = {n: st for n, st in todo.items() if st.get("trials_per_s", math.nan) > 0}
    together = [n for n in measured if todo[n]["running"]] or list(measured)
    if not together:
        return {}
    share = min(1.0, cores / len(together))
    per_trial = {n: share / st["trials_per_s"] for n, st in measured.items()}
    mean = sum(per_trial.values()) / len(per_trial)
    work = {n: (st["trials"] - st["trials_done"]) * per_trial.get(n, mean) for n, st in todo.items()}
    return shared_finish(work, cores)


def study_status(results, plan="read", *, now: float | None = None, others: bool = True,
                 cores: float | None = None) -> dict:
    """Where the study under ``results`` stands, from its files: the chains and products of
    ``plan`` (by default the plan :func:`write_plan` left there), else (no plan, or ``None``) the
    chain folders found.

    Per chain :func:`reflexlib.search.chain_status` plus ``running`` (its lock held:
    :func:`lock_held`), ``under_way`` (the trials of the generation a running chain computes),
    ``last_time`` (:func:`last_generation_time`) and ``label``. ``others``: the same for every
    chain of the study that is no job of the plan (finished before, or left out of the run's
    targets): the plan's ``study_chains`` and the chain folders of the run's conditions found
    under ``results`` (with ``others`` False, none: the progress line does not show them).
    Study (of the plan's chain jobs): trials done of the planned total, the trials under way,
    walking samples over the counted trials done (the injected start mean is not counted, §1),
    the sum of the running chains' measured rates (trials per second of their own latest
    generations, :data:`reflexlib.search.RATE_WINDOW` s of them, measured while they ran
    together), or, when none runs, of the unfinished started chains' rates (as they ran before),
    and the chains' ETA: when the last unfinished chain (started or not) finishes as the others'
    cores pass to it (:func:`shared_finish` over ``cores``, by default this machine's CPUs), each
    chain's own in its ``finish_s``. Products:
    files of planned made since the plan was written (one there from before is still to be made
    again), and for a missing gait table the items its job's log counts and the seconds its job
    needs for the rest at its rate so far (summed over the jobs under way).
    """
    root = Path(results)
    plan = read_plan(root) if plan == "read" else plan
    now = time.time() if now is None else now
    if plan is not None:
        planned = {n: (root / c["folder"], c["trials"]) for n, c in plan["chains"].items()}
    else:
        planned = {str(f.relative_to(root)): (f, None) for f in _chain_folders(root)}
    chains, remaining, counted, walking = {}, 0, 0, 0
    running_rate, stopped_rate = 0.0, 0.0
    since = _written(plan)
    for name, (folder, trials) in planned.items():
        st = _chain(folder, trials, now, since)
        total = st["trials"]
        if st["state"] != "complete" and total is not None:
            remaining += total - st["trials_done"]
            rate = st.get("trials_per_s", math.nan)
            if rate == rate:
                running_rate += rate if st["running"] else 0.0
                stopped_rate += rate
        counted += st.get("trials_counted", 0)
        walking += st.get("walking_samples", 0)
        chains[name] = st
    rate = running_rate if running_rate > 0 else stopped_rate
    finish = _finish_times(chains, cores or os.cpu_count() or 1)
    for name, st in chains.items():
        st["finish_s"] = finish.get(name, 0.0 if st["state"] == "complete" else math.nan)
    products = {}
    for kind, files in (plan or {}).get("products", {}).items():
        done, items, items_total, items_eta_s = 0, 0, 0, 0.0
        for f in files:
            path, log = (f[0], f[1]) if isinstance(f, list) else (f, None)
            if _made_since(root / path, since):
                done += 1
            elif log is not None and (d := _items_done(root / log)) is not None:
                items += d[0]
                items_total += d[1]
                items_eta_s += d[2]       # the jobs under way, as if one after the other
        products[kind] = dict(done=done, total=len(files), items=items, items_total=items_total,
                              items_eta_s=items_eta_s)
    known = all(st["trials"] is not None for st in chains.values())
    return dict(results=str(root), planned=plan is not None, chains=chains, products=products,
                others=_other_chains(root, plan, chains, now) if others else {},
                chains_done=sum(st["state"] == "complete" for st in chains.values()),
                chains_running=sum(st["running"] for st in chains.values()),
                trials_done=sum(st["trials_done"] for st in chains.values()),
                trials_under_way=sum(st["under_way"] for st in chains.values()),
                trials=sum(st["trials"] for st in chains.values()) if known else None,
                walking_fraction=walking / counted if counted else math.nan,
                remaining=remaining, trials_per_s=rate,
                eta_s=(max(finish.values()) if finish and remaining else
                       0.0 if remaining == 0 and (known or rate > 0) else math.nan),
                rate_of="running" if running_rate > 0 else "stopped")


def _other_chains(root: Path, plan: dict | None, jobs: dict, now: float) -> dict:
    """The study's chains that are no job of ``plan``: its ``study_chains``, then the chain
    folders of the run's conditions (``<results>/<condition>/chains/*``) with settings, in name
    order; none without a plan (every folder found is then a job of the study line)."""
    if plan is None:
        return {}
    listed = {n: (root / c["folder"], c["trials"]) for n, c in plan.get("study_chains", {}).items()}
    for f in _chain_folders(root, deeper=False):
        if (f / "settings.json").exists():
            listed.setdefault(str(f.relative_to(root)), (f, None))
    seen = {Path(c["folder"]).resolve() for c in jobs.values()}
    since = _written(plan)
    return {n: _chain(folder, trials, now, since) for n, (folder, trials) in sorted(listed.items())
            if Path(folder).resolve() not in seen}


def _hours(seconds: float) -> str:
    if seconds != seconds:
        return "?"
    if seconds < 60:
        return "< 1 min"
    return f"{seconds / 60:.0f} min" if seconds < 5400 else f"{seconds / 3600:.1f} h"


def items_eta(p: dict) -> str:
    """", ETA …" of the gait jobs under way, when their logs tell a rate."""
    eta = p.get("items_eta_s", math.nan)
    return f", ETA {_hours(eta)}" if eta == eta and p["items"] < p["items_total"] else ""


def progress_line(st: dict) -> str:
    """The study in one line: chains complete and running of all, trials done of the total (and
    those of the generations under way), walking fraction, the chains' ETA ("no chains" for a
    run without any); then each kind of product present of planned (with the items of the gait
    jobs under way and their ETA)."""
    n = len(st["chains"])
    trials = f"{st['trials_done']}/{st['trials']}" if st["trials"] else f"{st['trials_done']}"
    share = f" ({st['trials_done'] / st['trials']:.0%})" if st["trials"] else ""
    if st.get("trials_under_way"):                # the generations the running chains compute
        share += f" + {st['trials_under_way']} under way"
    walking = "-" if st["walking_fraction"] != st["walking_fraction"] else f"{st['walking_fraction']:.0%}"
    parts = [f"chains {st['chains_done']}/{n} done, {st['chains_running']} running: "
             f"{trials} trials{share}, walking {walking}" if n else "no chains"]
    if st["remaining"] == 0 and n:
        parts[0] += ", all trials done"
    elif st["trials_per_s"] > 0 and n:
        parts[0] += (f", ETA {_hours(st['eta_s'])} at {st['trials_per_s']:.2f} trials/s"
                     + ("" if st["rate_of"] == "running" else " (as measured before)"))
    for kind, p in st["products"].items():
        under_way = (f" (+{p['items']}/{p['items_total']} gaits under way{items_eta(p)})"
                     if p["items_total"] else "")
        parts.append(f"{kind} {p['done']}/{p['total']}{under_way}")
    return " | ".join(parts)


class Reporter:
    """Prints :func:`progress_line` of a study through ``emit`` at the start, every ``interval``
    seconds and at :meth:`stop`, from a daemon thread (it ends with the process at the latest).
    It counts the plan under ``results`` as it is when the reporter is made (the one its run has
    just written), not a plan another run writes there later. A failure to read the files is said
    in the line and the reporter goes on."""

    def __init__(self, results, interval: float, emit=print):
        self.results, self.interval, self.emit = results, float(interval), emit
        try:
            self.plan = read_plan(results)
        except (OSError, ValueError) as e:     # said in each line, as a file read later would be
            self.plan = e
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="study-progress", daemon=True)

    def line(self, *, ended: bool = False) -> str:
        """The line now; ``ended``: the workflow has ended, so no chain counts as running."""
        try:
            if isinstance(self.plan, Exception):
                raise self.plan
            text = progress_line(study_status(self.results, self.plan, others=False,
                                              now=math.inf if ended else None))
        except Exception as e:      # noqa: BLE001  (the workflow must go on whatever a file holds)
            text = f"unavailable ({type(e).__name__}: {e})"
        return time.strftime("[%H:%M:%S] study: ") + text

    def _run(self):
        while not self._stop.wait(self.interval):
            self.emit(self.line())

    def start(self) -> None:
        self.emit(self.line())
        if self.interval > 0:
            self._thread.start()

    def stop(self) -> None:
        """End the thread and print the last line (once)."""
        if not self._stop.is_set():
            self._stop.set()
            if self._thread.is_alive():
                self._thread.join(timeout=5)
            self.emit(self.line(ended=True))
