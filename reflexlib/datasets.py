"""The datasets' tables of notebook 01 (Fig 6, S1; issue 12, "Measured, not extrapolated").

A dataset is the walking samples of the two CMA-ES chains of one seed (protocol.md §1); each
chain's ``convergence.csv`` has one row per target and generation, with the control steps it
simulated (``steps``) and its wall seconds (``seconds``). From these, per dataset
(:func:`dataset_tables`):

* trials (generations logged × λ), walking samples, walking fraction (of the counted trials: the
  injected start mean is not counted, §1, as in the published logs), speed span, median CoT;
* control steps, chain seconds (both chains) and trials per chain-second;
* the **2-core wall equivalent**: the dataset's share of the study's trials × the study's wall
  time, the wall being the longest chain's seconds (the chains run side by side from one start,
  sharing the machine, as ``benchmarks/study_efficiency.py`` takes it), with its trials per second;
* the **physics-floor efficiency** (:func:`physics_floor_efficiency`) from the bare control-step
  cost of a committed measurement, ``<results>/benchmarks/study_efficiency.json`` (written by
  ``benchmarks/study_efficiency.py --json``; NaN when absent).

and per chain target the walking fraction and speed median, beside the published ones
(normal 1, :data:`reflexlib.claims.PAPER_PER_TARGET`) for the normal condition.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from .claims import PAPER_PER_TARGET

__all__ = ["EFFICIENCY_JSON", "PUBLISHED_CONDITION", "physics_floor_efficiency", "read_measurement",
           "load_dataset", "load_convergence", "study_wall", "dataset_tables",
           "SUMMARY_COLUMNS", "WALL_TIME_COLUMNS", "BY_TARGET_COLUMNS"]

EFFICIENCY_JSON = Path("benchmarks") / "study_efficiency.json"
"""Where, under a results folder, the committed step-cost measurement lies."""
PUBLISHED_CONDITION = "normal"
"""The condition whose chains the published per-target numbers (normal 1) describe."""
CHAINS = ("up", "down")
LOG_COLUMNS = ["target", "generation", "best_f", "mean_f", "walking", "sigma", "steps", "seconds", "chain"]
#: the columns of the summary that measure wall time, so differ from one run of the same study to
#: the next (everything else is a function of the study's data)
WALL_TIME_COLUMNS = ("chain_seconds", "trials_per_chain_second", "wall_equivalent_s",
                     "trials_per_wall_second", "efficiency")
SUMMARY_COLUMNS = ["condition", "dataset", "n_trials", "n_walking", "walking_fraction", "speed_min",
                   "speed_max", "cot_median", "generations_logged", "n_walking_log", "targets_finished",
                   "control_steps", "chain_seconds", "trials_per_chain_second", "wall_equivalent_s",
                   "trials_per_wall_second", "c_step_us", "efficiency"]
BY_TARGET_COLUMNS = ["condition", "dataset", "chain", "target", "generations", "n_trials", "n_walking",
                     "walking_fraction", "best_f_final", "speed_median", "published_walking_fraction",
                     "published_speed_median"]


def physics_floor_efficiency(steps, c_step, wall, cores):
    """The physics-floor efficiency (issue 12): the time MuJoCo alone needs for the control steps
    simulated over the core-seconds they took,

        efficiency = steps × c_step / (wall × cores),

    with ``c_step`` the bare cost of one control step (4 ``mj_step``, the replay floor measured on
    the same machine) and ``wall`` the wall seconds on ``cores`` cores. 1.0: every core did nothing
    but MuJoCo's stepping. NaN when any input is NaN or the wall is not positive."""
    steps, c_step, wall, cores = (np.asarray(x, float) for x in (steps, c_step, wall, cores))
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.where(wall * cores > 0, steps * c_step / (wall * cores), np.nan)
    return float(e) if e.ndim == 0 else e


def read_measurement(results) -> dict | None:
    """The committed step-cost measurement of ``results`` (:data:`EFFICIENCY_JSON`), or None."""
    p = Path(results) / EFFICIENCY_JSON
    return json.loads(p.read_text()) if p.exists() else None


def load_dataset(results, cond: str, seed: int):
    """``(samples, known)``: the merged dataset ``<cond>/datasets/seed<seed>.parquet`` with
    ``known`` None (every logged target's samples are in it), or, for a study in progress, the
    finished parts of its two chains with ``known`` the set of ``(chain, target)`` they hold;
    ``(None, set())`` when there is neither."""
    R = Path(results) / cond
    merged = R / "datasets" / f"seed{seed}.parquet"
    if merged.exists():
        return pd.read_parquet(merged), None
    frames, known = [], set()
    for d in CHAINS:
        for part in sorted((R / "chains" / f"seed{seed}_{d}" / "parts").glob("*_target_*.parquet")):
            frames.append(pd.read_parquet(part))
            known.add((d, round(float(part.stem.split("_target_")[1]), 3)))
    return (pd.concat(frames, ignore_index=True) if frames else None), known


def load_convergence(results, cond: str, seed: int, chain: str) -> pd.DataFrame | None:
    q = Path(results) / cond / "chains" / f"seed{seed}_{chain}" / "convergence.csv"
    return pd.read_csv(q) if q.exists() else None


def _sum(log: pd.DataFrame, col: str) -> float:
    return float(log[col].sum()) if col in log and len(log) else np.nan


def _counted(log: pd.DataFrame, popsize: int) -> np.ndarray:
    """The counted trials of each logged generation: λ less the injected start mean (§1; its
    sample is not stored and the logs' walking fraction leaves it out)."""
    injected = log["injected"].fillna(0).to_numpy(float) if "injected" in log else np.zeros(len(log))
    return popsize - injected


def study_wall(convergence) -> float:
    """The study's wall seconds: the longest chain's (its generations' seconds summed)."""
    return max((_sum(g, "seconds") for g in convergence.values()), default=np.nan)


def _published(cond: str, chain: str, target: float) -> tuple:
    if cond != PUBLISHED_CONDITION:
        return np.nan, np.nan
    return PAPER_PER_TARGET.get((chain, round(float(target), 3)), (np.nan, np.nan))


def dataset_tables(conds, run, datasets, convergence, measurement: dict | None = None):
    """``(summary, by_target)`` of the datasets of the conditions ``run`` (see the module's
    docstring for the columns).

    ``conds`` maps a condition's name to its :class:`reflexlib.study.Condition`; ``datasets``
    maps ``(cond, seed)`` to :func:`load_dataset`'s ``(samples, known)``; ``convergence`` maps
    ``(cond, seed, chain)`` to a chain's log. The study is every chain in ``convergence``. A
    target's samples count only when ``known`` holds it (an unfinished target's samples are in
    its chain's checkpoint): its ``n_walking`` is NaN otherwise, and a dataset's walking fraction
    is over the trials of its finished targets. ``measurement``: :func:`read_measurement`'s dict
    (``c_step_s``, ``cores``), or None: ``c_step_us`` and ``efficiency`` are NaN."""
    popsize = {c: conds[c].popsize for c in conds}
    study_trials = sum(len(g) * popsize[c] for (c, _, _), g in convergence.items())
    wall = study_wall(convergence)
    c_step = measurement["c_step_s"] if measurement else np.nan
    cores = measurement["cores"] if measurement else np.nan
    rows, by_target = [], []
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
                n_c = float(_counted(g, cond.popsize).sum())
                is_known = known is None or (d, round(float(t), 3)) in known
                mine = (df["chain"] == d) & np.isclose(df["target"], t) if df is not None else None
                n_w = int(mine.sum()) if is_known and mine is not None else (0 if is_known else np.nan)
                done_trials += n_c if is_known else 0
                finished += is_known
                pub_w, pub_v = _published(c, d, t)
                by_target.append(dict(
                    condition=c, dataset=s, chain=d, target=t, generations=len(g), n_trials=n_t,
                    n_walking=n_w, walking_fraction=n_w / n_c if n_c else np.nan,
                    best_f_final=g["best_f"].iloc[-1],
                    speed_median=df.loc[mine, "speed"].median() if is_known and mine is not None else np.nan,
                    published_walking_fraction=pub_w, published_speed_median=pub_v))
            n_walk = 0 if df is None else len(df)
            steps, seconds = _sum(log, "steps"), _sum(log, "seconds")
            wall_eq = n_trials / study_trials * wall if study_trials else np.nan
            rows.append(dict(
                condition=c, dataset=s, n_trials=n_trials, n_walking=n_walk,
                walking_fraction=n_walk / done_trials if done_trials else np.nan,
                speed_min=ok["speed"].min() if has else np.nan,
                speed_max=ok["speed"].max() if has else np.nan,
                cot_median=ok["cot"].median() if has else np.nan,
                generations_logged=len(log),
                n_walking_log=(float((log["walking"] * _counted(log, cond.popsize)).sum())
                               if len(log) else np.nan),
                targets_finished=finished, control_steps=steps, chain_seconds=seconds,
                trials_per_chain_second=n_trials / seconds if seconds > 0 else np.nan,
                wall_equivalent_s=wall_eq,
                trials_per_wall_second=n_trials / wall_eq if wall_eq > 0 else np.nan,
                c_step_us=c_step * 1e6,
                efficiency=physics_floor_efficiency(steps, c_step, wall_eq, cores)))
    summary = pd.DataFrame(rows, columns=SUMMARY_COLUMNS).astype({"control_steps": "Int64"})
    return summary, pd.DataFrame(by_target, columns=BY_TARGET_COLUMNS).astype({"n_walking": "Int64"})
