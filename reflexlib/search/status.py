"""Where a chain stands, from its files alone: :func:`chain_status` (trials, walking samples,
rate, ETA, lost walking) and :func:`chain_runs` (which run of the chain, on which CPU, computed
which rows of its convergence log)."""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd

from .convergence import counted_trials, walking_trials

__all__ = ["chain_status", "chain_runs", "LOST_WALKING", "RATE_WINDOW"]

#: Generations in a row without a walking trial after which `reflexlib status` says a chain has
#: lost walking (seed 1 down of the normal study: none of 300 at 0.8 m/s; the slowest recovery
#: seen, seed 2 down at 0.9 m/s, had walkers in 1.8% of its first 50 generations' trials).
LOST_WALKING = 50

#: Seconds of a chain's own latest generations its rate (and ETA) is measured over: a study carried
#: across sessions runs on other machines and shares the cores with other work at times, so the
#: rate that predicts the rest is the recent one, not the chain's mean since its start.
RATE_WINDOW = 3600.0


def chain_status(out) -> dict:
    """Where a chain folder stands, from its files alone (no lock taken, nothing written):
    ``state`` ("not started", "running or stopped", "complete"), trials done of the total,
    walking samples of the counted trials (the injected start mean is not counted), the walking
    fraction per target (counted trials, as the published logs),
    simulated control steps and chain wall seconds (sums of ``convergence.csv``), trials per
    second of chain time over its latest generations (:data:`RATE_WINDOW` s of them, at least
    one; ``rate_window_s`` the seconds they took), the chain's ETA at that rate, and
    ``without_walker``: how many of its
    last generations had no walking trial (a chain that has lost walking, see
    :data:`LOST_WALKING`, gains no sample again: nothing in the protocol brings it back)."""
    out = Path(out)
    settings = json.loads((out / "settings.json").read_text()) if (out / "settings.json").exists() else None
    conv = pd.read_csv(out / "convergence.csv") if (out / "convergence.csv").exists() else pd.DataFrame()
    if settings is None:
        return dict(folder=str(out), state="not started")
    lam, G = settings["popsize"], settings["generations"]
    total = lam * G * len(settings["targets"])
    done = lam * len(conv)
    counted = counted_trials(conv, lam)
    walking = np.round(walking_trials(conv, lam)) if len(conv) else np.zeros(0)
    per_target = {}
    for t, g in conv.assign(w=walking, n=counted).groupby("target", sort=False) if len(conv) else []:
        per_target[float(t)] = dict(generations=len(g), walking_fraction=float(g.w.sum() / g.n.sum()),
                                    first_walker=(int(g.generation[g.w > 0].iloc[0]) + 1   # 1-based
                                                  if (g.w > 0).any() else None))
    seconds = float(conv["seconds"].sum()) if len(conv) else 0.0
    latest = np.cumsum(conv["seconds"].to_numpy()[::-1]) if len(conv) else np.zeros(0)
    recent = max(1, int(np.searchsorted(latest, RATE_WINDOW, side="right"))) if len(conv) else 0
    window = float(latest[recent - 1]) if recent else 0.0
    rate = lam * recent / window if window > 0 else float("nan")
    walked = np.flatnonzero(walking > 0)
    without = len(conv) - 1 - int(walked[-1]) if len(walked) else len(conv)
    complete = (out / "summary.json").exists() and done == total
    return dict(folder=str(out), state="complete" if complete else "running or stopped",
                chain=settings["chain"], seed=settings["seed"], trials_done=done, trials=total,
                target=float(conv["target"].iloc[-1]) if len(conv) else settings["targets"][0],
                generation=int(conv["generation"].iloc[-1]) + 1 if len(conv) else 0,
                generations_done=len(conv),
                trials_counted=int(counted.sum()), walking_samples=int(walking.sum()), per_target=per_target,
                control_steps=int(conv["steps"].sum()) if "steps" in conv else None,
                seconds=seconds, trials_per_s=rate, rate_window_s=window, without_walker=without,
                eta_s=(total - done) / rate if rate == rate and rate > 0 else float("nan"))


_HEADER = re.compile(r"^\d+ trials: ChainSettings\(")
_MACHINE = re.compile(r"^run on (?P<host>[^:]+): (?P<cpu>.*), (?P<cpus>\d+) CPUs, numpy's ")
_RESUMED = re.compile(r"^resumed at target (?P<k>\d+) \((?P<v>[\d.]+) m/s\), generation (?P<gen>\d+)")


def chain_runs(log_text: str, convergence: pd.DataFrame, ledger: dict | None = None) -> list[dict]:
    """The runs of a chain in its ``chain.log`` (each starts with a ``<n> trials: ChainSettings``
    line), as ``[{"run": n, "cpu": ..., "first_row": i}]``: run ``n`` computed the rows
    ``first_row`` up to the next run's of ``convergence`` (rows are appended in order, and each
    run starts at the generation its ``resumed at`` line names; the first at row 0; one that
    resumed nowhere, a finished chain written again, computed none). ``cpu`` is the run's
    ``run on`` line's, else ``ledger["runs"][str(n)]`` (:data:`reflexlib.report.datasets.MACHINES_JSON`), else None.
    Reading only the run boundaries, not each generation's line, the rows are placed even where
    a run's progress lines were lost."""
    runs = []
    for line in log_text.splitlines():
        if _HEADER.match(line):
            runs.append({"run": len(runs) + 1, "cpu": None, "resumed": None, "complete": False})
        elif runs and (m := _MACHINE.match(line)):
            runs[-1]["cpu"] = m["cpu"]
        elif runs and (m := _RESUMED.match(line)):
            runs[-1]["resumed"] = (float(m["v"]), int(m["gen"]))
        elif runs and line.startswith("chain already complete"):
            runs[-1]["complete"] = True
    known = (ledger or {}).get("runs", {})
    t = convergence["target"].to_numpy(float) if len(convergence) else np.zeros(0)
    g = convergence["generation"].to_numpy(int) if len(convergence) else np.zeros(0, int)
    out, n = [], len(convergence)
    for r in runs:
        if r["complete"]:
            first = n
        elif r["resumed"] is None:      # a new search (the first run, or a folder emptied)
            first = 0
        else:
            hit = np.flatnonzero(np.isclose(t, r["resumed"][0]) & (g == r["resumed"][1]))
            first = int(hit[0]) if len(hit) else n
        out.append({"run": r["run"], "cpu": r["cpu"] or known.get(str(r["run"])), "first_row": first})
    return out
