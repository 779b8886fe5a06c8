"""The datasets' tables of notebook 01 (Fig 6, S1: measured, not extrapolated).

A dataset is the walking samples of the two CMA-ES chains of one seed (docs/protocol.md §1); each
chain's ``convergence.csv`` has one row per target and generation, with the control steps it
simulated (``steps``) and its wall seconds (``seconds``). From these, per dataset
(:func:`dataset_tables`):

* trials (generations logged × λ), walking samples, walking fraction (of the counted trials: the
  injected start mean is not counted, §1, as in the published logs), speed span, median CoT;
* control steps, chain seconds (both chains) and trials per chain-second;
* the **2-core wall equivalent**: per machine, the dataset's share of the study's chain-seconds
  on it × the study's wall time there, the wall being the longest chain's seconds on that machine
  (the chains run side by side, one process each with an equal share of the cores, as
  ``benchmarks/study_efficiency.py`` takes it: a chain holds the cores for its seconds whatever
  its trials cost, and a chain whose trials all fall early runs many cheap ones), summed over the
  machines; with its trials per second;
* the **physics-floor efficiency** (:func:`physics_floor_efficiency`): per machine, the dataset's
  control steps × that machine's bare control-step cost over its wall equivalent there, summed
  over the machines whose cost was measured (``efficiency_known`` is the share of the wall they
  hold), from the committed measurements ``<results>/benchmarks/study_efficiency*.json`` (written
  by ``benchmarks/study_efficiency.py --json``; each names its CPU, :func:`floors_by_cpu`).

A study carried over sessions runs on whatever machine each session gets, so each generation is
given the CPU of the run that computed it (:func:`chain_runs`): the ``run on`` line each run writes
first in ``chain.log``, or, for the runs of a chain folder from before that line existed, the
folder's record ``machines.json`` (:data:`MACHINES_JSON`), with its sources. A generation of
unknown CPU counts in the wall and trials, not in the efficiency.

Per chain target the walking fraction and speed median, beside the published chain's: the same
condition, dataset number, direction and target (``published_target``: the chain target over the
condition's ``target_scale``, docs/short_body_target.md) in the published run's search logs
(:func:`published_by_target`, the config's ``published_logs``), or, without them, normal 1's
(:data:`reflexlib.report.claims.PAPER_PER_TARGET`) for the normal condition; per dataset and machine the
efficiency's terms (``by_machine``).

A chain that lost walking and was replaced by a chain of another seed (its record
``<condition>/chains/replaced.json``, :class:`reflexlib.study.ReplacedChain`) is in no dataset;
its log is kept under the key ``(condition, dataset, replaced_key(chain))``, so its seconds count
in the study's wall, and :func:`replaced_table` lists it per target.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from .claims import PAPER_PER_TARGET
from ..search.convergence import counted_trials, walking_trials
from ..search.dataset import read_dataset, read_part
from ..search.status import chain_runs

__all__ = ["EFFICIENCY_JSON", "MACHINES_JSON", "PUBLISHED_CONDITION", "physics_floor_efficiency",
           "read_measurements", "floors_by_cpu", "chain_runs", "load_dataset", "published_by_target",
           "load_convergence", "dataset_tables", "SUMMARY_COLUMNS", "WALL_TIME_COLUMNS",
           "BY_TARGET_COLUMNS", "BY_MACHINE_COLUMNS", "replaced_key", "replaced_table", "REPLACED_COLUMNS"]

EFFICIENCY_JSON = Path("benchmarks") / "study_efficiency.json"
"""Where, under a results folder, ``study_efficiency.py --json`` writes by default; the dataset
tables read every ``benchmarks/study_efficiency*.json`` beside it (:func:`read_measurements`)."""
MACHINES_JSON = "machines.json"
"""In a condition's ``chains`` folder: ``{"runs": {"<n>": CPU or null}, "sources": {...}}``, the
CPU of each chain's run ``n`` (1, 2, ... in the order of its ``chain.log``) whose log has no ``run
on`` line; the same for every chain of the condition (they are started and stopped together)."""
PUBLISHED_CONDITION = "normal"
"""The condition whose chains the published per-target numbers (normal 1) describe."""
CHAINS = ("up", "down")
LOG_COLUMNS = ["target", "generation", "best_f", "mean_f", "walking", "sigma", "steps", "seconds", "chain"]
#: the columns of the summary (and of the by-machine table) that measure wall time, so differ from
#: one run of the same study to the next (everything else is a function of the study's data)
WALL_TIME_COLUMNS = ("chain_seconds", "trials_per_chain_second", "wall_equivalent_s",
                     "trials_per_wall_second", "c_step_us", "efficiency", "efficiency_known")
SUMMARY_COLUMNS = ["condition", "dataset", "n_trials", "n_walking", "walking_fraction", "speed_min",
                   "speed_max", "cot_median", "generations_logged", "n_walking_log", "targets_finished",
                   "control_steps", "chain_seconds", "trials_per_chain_second", "wall_equivalent_s",
                   "trials_per_wall_second", "c_step_us", "efficiency", "efficiency_known"]
BY_MACHINE_COLUMNS = ["condition", "dataset", "cpu", "generations", "control_steps", "chain_seconds",
                      "wall_equivalent_s", "c_step_us", "efficiency"]
REPLACED_COLUMNS = ["condition", "dataset", "chain", "lost_chain", "replaced_by", "target", "generations",
                    "n_trials", "walking_fraction", "control_steps", "chain_seconds", "why"]
BY_TARGET_COLUMNS = ["condition", "dataset", "chain", "target", "generations", "n_trials", "n_walking",
                     "walking_fraction", "best_f_final", "speed_median", "published_target",
                     "published_walking_fraction", "published_speed_median"]


def physics_floor_efficiency(steps, c_step, wall, cores):
    """The physics-floor efficiency: the time MuJoCo alone needs for the control steps
    simulated over the core-seconds they took,

        efficiency = steps × c_step / (wall × cores),

    with ``c_step`` the bare cost of one control step (4 ``mj_step``, the replay floor measured on
    the same machine) and ``wall`` the wall seconds on ``cores`` cores. 1.0: every core did nothing
    but MuJoCo's stepping. NaN when any input is NaN or the wall is not positive."""
    steps, c_step, wall, cores = (np.asarray(x, float) for x in (steps, c_step, wall, cores))
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.where(wall * cores > 0, steps * c_step / (wall * cores), np.nan)
    return float(e) if e.ndim == 0 else e


def read_measurements(results) -> list[dict]:
    """The committed step-cost measurements of ``results``: every
    ``benchmarks/study_efficiency*.json`` (:data:`EFFICIENCY_JSON`'s folder), by file name."""
    folder = (Path(results) / EFFICIENCY_JSON).parent
    return [json.loads(p.read_text()) for p in sorted(folder.glob("study_efficiency*.json"))]


def floors_by_cpu(measurements) -> dict:
    """``{CPU: bare control-step cost (s)}``: per CPU model named in the measurements
    (``measured["cpu"]``), the median of their ``c_step_s``. The floor of a shared host drifts
    by tens of percent within an hour, so one value per CPU, from every window measured on it."""
    by = {}
    for m in measurements:
        cpu = (m.get("measured") or {}).get("cpu")
        if cpu and np.isfinite(m.get("c_step_s", np.nan)):
            by.setdefault(cpu, []).append(float(m["c_step_s"]))
    return {cpu: float(np.median(v)) for cpu, v in by.items()}


def _runs_of_rows(runs: list[dict], n: int) -> tuple[np.ndarray, list]:
    """Per convergence row, the run that computed it and that run's CPU (None: unknown); of two
    runs from one row (a run stopped before its first generation, a new search), the later."""
    run, cpu = np.zeros(n, int), [None] * n
    for r in sorted(runs, key=lambda r: (r["first_row"], r["run"])):
        run[r["first_row"]:] = r["run"]
        cpu[r["first_row"]:] = [r["cpu"]] * (n - r["first_row"])
    return run, cpu


def load_dataset(results, cond: str, seed: int, folders: dict | None = None):
    """``(samples, known)`` of one dataset, read from its two chains (``folders`` {direction:
    chain folder name}, :meth:`reflexlib.study.Condition.chain_folders`; default
    ``seed<seed>_<direction>``), where its rows are stored once: ``known`` None when both chains
    are finished (every logged target's samples are in it, :func:`reflexlib.search.read_dataset`),
    else, for a study in progress, the finished parts so far and ``known`` the set of
    ``(chain, target)`` they hold; ``(None, set())`` when there is neither. The merged
    ``<cond>/datasets/seed<seed>.parquet`` (rule dataset) is a working copy and is not read."""
    R = Path(results) / cond
    folders = folders or {d: f"seed{seed}_{d}" for d in CHAINS}
    chains = [R / "chains" / folders[d] for d in CHAINS]
    if all((c / "summary.json").exists() for c in chains):
        return read_dataset(*chains), None
    frames, known = [], set()
    for d, c in zip(CHAINS, chains):
        for part in sorted((c / "parts").glob("*_target_*.parquet")):
            frames.append(read_part(part))
            known.add((d, round(float(part.stem.split("_target_")[1]), 3)))
    return (pd.concat(frames, ignore_index=True) if frames else None), known


def load_convergence(results, cond: str, seed: int, chain: str) -> pd.DataFrame | None:
    """A chain's ``convergence.csv`` with, from its ``chain.log`` (:func:`chain_runs`), the
    ``run`` and ``cpu`` of each generation (columns left out when the chain has no log); None
    when the chain has no convergence log."""
    folder = Path(results) / cond / "chains" / f"seed{seed}_{chain}"
    if not (folder / "convergence.csv").exists():
        return None
    conv = pd.read_csv(folder / "convergence.csv")
    if (folder / "chain.log").exists():
        ledger = folder.parent / MACHINES_JSON
        runs = chain_runs((folder / "chain.log").read_text(), conv,
                          json.loads(ledger.read_text()) if ledger.exists() else None)
        conv["run"], conv["cpu"] = _runs_of_rows(runs, len(conv))
    return conv


def replaced_key(chain: str) -> str:
    """The convergence key's chain name of a replaced (lost) chain: ``"down (lost)"``."""
    return f"{chain} (lost)"


def replaced_table(conds, run, convergence) -> pd.DataFrame:
    """Per replaced chain (the record ``chains/replaced.json``) and target: its generations,
    trials, walking fraction of the counted trials (from its log, key ``(cond, dataset,
    replaced_key(chain))``), control steps and seconds, the chain that replaced it and why."""
    rows = []
    for c in run:
        cond = conds[c]
        for r in cond.replaced:
            log = convergence.get((c, r.dataset, replaced_key(r.chain)))
            if log is None:
                continue
            for t, g in log.groupby("target", sort=False):
                n_c = counted_trials(g, cond.popsize)
                rows.append(dict(condition=c, dataset=r.dataset, chain=r.chain, lost_chain=r.lost,
                                 replaced_by=r.replacement, target=t, generations=len(g),
                                 n_trials=len(g) * cond.popsize,
                                 walking_fraction=float(walking_trials(g, cond.popsize).sum() / n_c.sum()),
                                 control_steps=_sum(g, "steps"), chain_seconds=_sum(g, "seconds"),
                                 why=r.why))
    return pd.DataFrame(rows, columns=REPLACED_COLUMNS).astype({"control_steps": "Int64"})


def _sum(log: pd.DataFrame, col: str) -> float:
    return float(log[col].sum()) if col in log and len(log) else np.nan


def _cpu(log: pd.DataFrame) -> pd.Series:
    """Each generation's CPU (:func:`load_convergence`), "" where unknown or not recorded."""
    if "cpu" not in log:
        return pd.Series("", index=log.index)
    return log["cpu"].where(log["cpu"].notna(), "").astype(str)


def _chain_seconds(convergence) -> pd.DataFrame:
    """The chains' seconds per CPU (rows, ``""``: unknown) and chain (columns; NaN: none there)."""
    if not convergence:
        return pd.DataFrame(dtype=float)
    return pd.concat([g["seconds"].groupby(_cpu(g)).sum() for g in convergence.values()], axis=1)


def published_by_target(path) -> dict:
    """``{(condition, dataset, chain, target): (walking fraction, speed median)}`` of every chain
    target in the published run's search logs (``search_targets.csv``: one row per published
    chain and target, docs/protocol.md §1); {} when ``path`` is None or missing."""
    if path is None or not Path(path).exists():
        return {}
    logs = pd.read_csv(path)
    return {(r.condition, int(r.dataset), r.chain, round(float(r.target), 3)):
            (float(r.walking_fraction), float(r.speed_median)) for r in logs.itertuples()}


def _published(published: dict | None, cond: str, dataset: int, chain: str, target: float) -> tuple:
    t = round(float(target), 3)
    if published:
        return published.get((cond, int(dataset), chain, t), (np.nan, np.nan))
    if cond != PUBLISHED_CONDITION:
        return np.nan, np.nan
    return PAPER_PER_TARGET.get((chain, t), (np.nan, np.nan))


def dataset_tables(conds, run, datasets, convergence, floors: dict | None = None, cores=np.nan,
                   published: dict | None = None):
    """``(summary, by_target, by_machine)`` of the datasets of the conditions ``run`` (see the
    module's docstring for the columns).

    ``conds`` maps a condition's name to its :class:`reflexlib.study.Condition`; ``datasets``
    maps ``(cond, seed)`` to :func:`load_dataset`'s ``(samples, known)``; ``convergence`` maps
    ``(cond, dataset, chain)`` to the log of the dataset's chain (:func:`load_convergence`; a
    replaced chain's under :func:`replaced_key`, in no dataset). The study is every chain in
    ``convergence``. A target's samples count only when ``known`` holds it (an unfinished
    target's samples are in its chain's checkpoint): its ``n_walking`` is NaN otherwise, and a
    dataset's walking fraction is over the trials of its finished targets. ``floors``: the bare
    control-step cost (s) per CPU (:func:`floors_by_cpu`; key ``""`` for generations of no
    recorded CPU, or for logs without a ``cpu`` column), ``cores`` the cores the study shared;
    without them ``c_step_us`` and ``efficiency`` are NaN. ``published``: the published chains'
    numbers per target (:func:`published_by_target`), set beside each target of the dataset with
    the same condition and number; None: normal 1's beside every normal dataset.

    Per machine m (a CPU), the dataset's wall equivalent is its chains' share of the study's
    chain-seconds on m × the study's wall on m (its longest chain's seconds there: the chains run
    side by side, so the longest one's generations span the study's time), and

        efficiency = Σ_m steps_m × c_m / (cores × Σ_m wall_m),

    over the machines with a floor c_m; ``efficiency_known`` is their share of the dataset's wall
    equivalent, ``c_step_us`` their steps-weighted floor."""
    floors = floors or {}
    per_chain = _chain_seconds(convergence)
    walls, study_seconds = per_chain.max(axis=1), per_chain.sum(axis=1)     # the study's wall; all chains'
    rows, by_target, by_machine = [], [], []
    for c in run:
        cond = conds[c]
        for s in cond.seeds:
            df, known = datasets.get((c, s), (None, set()))
            logs = [convergence[c, s, d].assign(chain=d) for d in CHAINS if (c, s, d) in convergence]
            log = pd.concat(logs, ignore_index=True) if logs else pd.DataFrame(columns=LOG_COLUMNS)
            n_trials = len(log) * cond.popsize
            ok = df[np.isfinite(df["speed"]) & np.isfinite(df["cot"])] if df is not None else None
            has = ok is not None and len(ok)
            done_trials, finished = 0, 0
            for (d, t), g in log.groupby(["chain", "target"], sort=False):
                n_t = len(g) * cond.popsize
                n_c = float(counted_trials(g, cond.popsize).sum())
                is_known = known is None or (d, round(float(t), 3)) in known
                mine = (df["chain"] == d) & np.isclose(df["target"], t) if df is not None else None
                n_w = int(mine.sum()) if is_known and mine is not None else (0 if is_known else np.nan)
                done_trials += n_c if is_known else 0
                finished += is_known
                pub_t = round(float(t) / cond.target_scale, 3)     # the logs' target
                pub_w, pub_v = _published(published, c, s, d, pub_t)
                by_target.append(dict(
                    condition=c, dataset=s, chain=d, target=t, generations=len(g), n_trials=n_t,
                    n_walking=n_w, walking_fraction=n_w / n_c if n_c else np.nan,
                    best_f_final=g["best_f"].iloc[-1],
                    speed_median=df.loc[mine, "speed"].median() if is_known and mine is not None else np.nan,
                    published_target=pub_t, published_walking_fraction=pub_w,
                    published_speed_median=pub_v))
            wall_eq = physics = wall_floor = steps_floor = 0.0
            for cpu, g in log.groupby(_cpu(log), sort=False):
                sec_m = _sum(g, "seconds")
                w = sec_m / study_seconds[cpu] * walls[cpu] if study_seconds[cpu] > 0 else np.nan
                c_m = floors.get(cpu, np.nan)
                steps_m = _sum(g, "steps")
                wall_eq += w
                if np.isfinite(c_m):
                    physics += steps_m * c_m
                    wall_floor += w
                    steps_floor += steps_m
                by_machine.append(dict(
                    condition=c, dataset=s, cpu=cpu or "not recorded", generations=len(g),
                    control_steps=steps_m, chain_seconds=sec_m, wall_equivalent_s=w,
                    c_step_us=c_m * 1e6, efficiency=physics_floor_efficiency(steps_m, c_m, w, cores)))
            n_walk = 0 if df is None else len(df)
            steps, seconds = _sum(log, "steps"), _sum(log, "seconds")
            rows.append(dict(
                condition=c, dataset=s, n_trials=n_trials, n_walking=n_walk,
                walking_fraction=n_walk / done_trials if done_trials else np.nan,
                speed_min=ok["speed"].min() if has else np.nan,
                speed_max=ok["speed"].max() if has else np.nan,
                cot_median=ok["cot"].median() if has else np.nan,
                generations_logged=len(log),
                n_walking_log=(float(walking_trials(log, cond.popsize).sum())
                               if len(log) else np.nan),
                targets_finished=finished, control_steps=steps, chain_seconds=seconds,
                trials_per_chain_second=n_trials / seconds if seconds > 0 else np.nan,
                wall_equivalent_s=wall_eq if len(log) else np.nan,
                trials_per_wall_second=n_trials / wall_eq if wall_eq > 0 else np.nan,
                c_step_us=physics / steps_floor * 1e6 if steps_floor else np.nan,
                efficiency=(physics_floor_efficiency(physics, 1.0, wall_floor, cores)
                            if steps_floor else np.nan),
                efficiency_known=wall_floor / wall_eq if wall_eq > 0 else np.nan))
    summary = pd.DataFrame(rows, columns=SUMMARY_COLUMNS).astype({"control_steps": "Int64"})
    return (summary,
            pd.DataFrame(by_target, columns=BY_TARGET_COLUMNS).astype({"n_walking": "Int64"}),
            pd.DataFrame(by_machine, columns=BY_MACHINE_COLUMNS).astype({"control_steps": "Int64"}))
