"""The whole study's progress from its files: what ``reflexlib status`` prints and the summary
line the workflow prints on the terminal while it runs.

A study is the chains of protocol.md §1 (condition x seed x direction), then the datasets,
modulators (§2), gait tables (§3-§4), notebooks and the report. The workflow writes its plan
(:func:`write_plan`: every chain with its planned trials and every product, as paths relative to
the results folder) when it starts; :func:`study_status` reads where each part stands from the
files alone (checkpoints' ``convergence.csv``, ``settings.json``, products, the gait jobs' logs),
and :func:`progress_line` says it in one line. :class:`Reporter` prints that line every
``interval`` seconds from a daemon thread of the Snakemake process (the Snakefile's ``onstart:``).
Nothing here writes to a chain folder or takes its lock.
"""
from __future__ import annotations

import json
import math
import os
import re
import threading
import time
from pathlib import Path

from .search import chain_status
from .storage import write_atomic

__all__ = ["PLAN", "write_plan", "read_plan", "study_status", "progress_line", "items_eta", "Reporter"]

#: The plan's file, relative to the results folder.
PLAN = "logs/study_plan.json"
#: A chain counts as running when its convergence log changed within this many seconds, or
#: within 5 of its mean generation times if longer.
RUNNING_WINDOW = 600.0
_GAITS_DONE = re.compile(r"^(\d+)/(\d+) gaits(?:, (\d+) s)?", re.M)


def write_plan(results, chains: dict, products: dict) -> Path:
    """Write the study's plan under ``results``: ``chains`` maps a chain's name to (folder, planned
    trials), ``products`` a kind ("datasets", "gait tables", ...) to its files; a product given
    as (file, log) is a job whose log counts its items ("done/total gaits", rule gaits)."""
    root = Path(results)

    def rel(p):
        return os.path.relpath(p, root)

    plan = dict(written=time.strftime("%Y-%m-%d %H:%M:%S"),
                chains={n: dict(folder=rel(f), trials=int(t)) for n, (f, t) in chains.items()},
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


def _chain_folders(root: Path) -> list:
    """The chain folders under a results folder (one run level deeper too), without a plan."""
    return sorted(set(root.glob("*/chains/*/")) | set(root.glob("*/*/chains/*/")))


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


def study_status(results, plan="read", *, now: float | None = None) -> dict:
    """Where the study under ``results`` stands, from its files: the chains and products of
    ``plan`` (by default the plan :func:`write_plan` left there), else (no plan, or ``None``) the
    chain folders found.

    Per chain :func:`reflexlib.search.chain_status` plus ``running``: its ``convergence.csv``
    changed within :data:`RUNNING_WINDOW` s (or 5 mean generation times) of ``now``. Study:
    trials done of the planned total, walking samples over the counted trials done (the injected
    start mean is not counted, §1), and the chains' ETA: the remaining trials of every unfinished
    chain (started or not) over the sum of the running chains' measured rates (trials per second
    of their own latest generations, :data:`reflexlib.search.RATE_WINDOW` s of them, measured
    while they ran together), or, when none runs, over the
    unfinished started chains' rates (the time left if they run again as they did). Products:
    files present of planned, and for a missing gait table the items its job's log counts and
    the seconds its job needs for the rest at its rate so far (summed over the jobs under way).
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
    for name, (folder, trials) in planned.items():
        st = chain_status(folder)
        total = st.get("trials", trials)
        st["trials"] = total
        st.setdefault("trials_done", 0)
        conv = Path(folder) / "convergence.csv"
        window = RUNNING_WINDOW
        if st.get("generations_done"):
            window = max(window, 5 * st["seconds"] / st["generations_done"])
        st["running"] = (st["state"] == "running or stopped" and conv.exists()
                         and now - conv.stat().st_mtime <= window)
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
    products = {}
    for kind, files in (plan or {}).get("products", {}).items():
        done, items, items_total, items_eta_s = 0, 0, 0, 0.0
        for f in files:
            path, log = (f[0], f[1]) if isinstance(f, list) else (f, None)
            if (root / path).exists():
                done += 1
            elif log is not None and (d := _items_done(root / log)) is not None:
                items += d[0]
                items_total += d[1]
                items_eta_s += d[2]       # the jobs under way, as if one after the other
        products[kind] = dict(done=done, total=len(files), items=items, items_total=items_total,
                              items_eta_s=items_eta_s)
    known = all(st["trials"] is not None for st in chains.values())
    return dict(results=str(root), planned=plan is not None, chains=chains, products=products,
                chains_done=sum(st["state"] == "complete" for st in chains.values()),
                chains_running=sum(st["running"] for st in chains.values()),
                trials_done=sum(st["trials_done"] for st in chains.values()),
                trials=sum(st["trials"] for st in chains.values()) if known else None,
                walking_fraction=walking / counted if counted else math.nan,
                remaining=remaining, trials_per_s=rate,
                eta_s=remaining / rate if rate > 0 else (0.0 if remaining == 0 and known else math.nan),
                rate_of="running" if running_rate > 0 else "stopped")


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
    """The study in one line: chains complete and running of all, trials done of the total,
    walking fraction, the chains' ETA ("no chains" for a run without any); then each kind of
    product present of planned (with the items of the gait jobs under way and their ETA)."""
    n = len(st["chains"])
    trials = f"{st['trials_done']}/{st['trials']}" if st["trials"] else f"{st['trials_done']}"
    share = f" ({st['trials_done'] / st['trials']:.0%})" if st["trials"] else ""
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
    A failure to read the files is said in the line and the reporter goes on."""

    def __init__(self, results, interval: float, emit=print):
        self.results, self.interval, self.emit = results, float(interval), emit
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="study-progress", daemon=True)

    def line(self, *, ended: bool = False) -> str:
        """The line now; ``ended``: the workflow has ended, so no chain counts as running."""
        try:
            text = progress_line(study_status(self.results, now=math.inf if ended else None))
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
