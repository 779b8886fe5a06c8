"""The robustness conditions of Fig 18 beside the published run: what each condition sets, where
it departs from the published script and why, and its datasets beside the published datasets
(samples, speed span, first-target walking fraction; docs/protocol.md, "Fig 18";
docs/published_numbers.md, "Fig 6 and the datasets").

Plain functions from a run's conditions (:class:`reflexlib.study.Condition`) and the dataset
tables of notebook 01 (:mod:`reflexlib.report.datasets`) to DataFrames, which the report renders.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
import pandas as pd

from .claims import PAPER_DATASETS

__all__ = ["Departure", "DEPARTURES", "SETTING_COLUMNS", "settings_table", "departures",
           "datasets_beside_published", "first_target_gaps", "DATASET_COLUMNS"]

SETTING_COLUMNS = ["condition", "body", "delays", "alpha_c", "alpha_v", "alpha_t", "sigma0",
                   "target_scale", "start", "gait_start_target"]
"""What sets a condition apart (docs/protocol.md §1, §3, "Fig 18"): the body, the sensory delays
in control steps (SIMBICON, hip, knee and ankle circuits: docs/controller.md, "Time delays"), the
cost weights (docs/objective.md), CMA-ES's first step σ0, the factor on the chain targets, the
start vector, and the target its generated gaits start from."""


@dataclass(frozen=True)
class Departure:
    """A setting of one of the paper's conditions that this project's default config sets unlike
    the published script, with the evidence for it (a page of docs/)."""

    condition: str
    setting: str
    script: float
    """The published script's value."""
    doc: str
    why: str


DEPARTURES = (
    Departure("short_body", "target_scale", 1.0, "docs/short_body_target.md",
              "at the logged targets the published search logs are impossible under the cost (a CoT "
              "below the basal rate); at 0.8 × them the first generation holds walkers at the "
              "published f, and 0.8 is the body's own scale"),
    Departure("short_body", "gait_start_target", 1.251, "docs/short_body_target.md",
              "0.8 × the protocol's 1.251, as its chain targets: 1.251 is about the normal reference "
              "gait's speed, the short body's walks at 0.93 m/s, and from 1.251 a provisional "
              "short-body modulator's gaits fell at every target and retry where from 1.0008 they "
              "all walked"),
    Departure("double_delay", "sigma0", 0.1, "docs/sigma0_double_delay.md",
              "the published chains' first walkers lie closer to their start than σ0 = 0.1 allows "
              "(an rms deviation of 0.016–0.026 at |m| = 1, against 0.045 at σ0 = 0.1: σ0 ≈ "
              "0.035–0.06); of the values run, 0.045 brings the mean f of the first 50 generations "
              "closest to the published chains'; at the later targets' resets too, the published "
              "mean f rises about as ours does at 0.045 (median 3,471 against 3,882 over the 5 "
              "generations after a reset), not as at 0.1 (5,700, with almost no walker)"),
    Departure("other_cost", "alpha_t", 0.0, "docs/known_differences.md",
              "with the torso term kept the published walkers score against the start gait as the "
              "normal condition's do; without it about 450 worse than the start gait itself, which "
              "is that gait's torso term"),
)


def _value(cond, setting: str):
    """A setting of :data:`SETTING_COLUMNS` of a :class:`reflexlib.study.Condition`."""
    s = cond.setup
    if setting == "body":
        return s.body if isinstance(s.body, str) else s.body.name
    if setting == "delays":
        return " ".join(str(int(d)) for d in s.delays)
    if setting in ("sigma0", "target_scale"):
        return float(getattr(cond, setting))
    if setting == "start":
        return s.start
    if setting == "gait_start_target":
        return float(cond.protocol.start_target)
    return float(getattr(s, setting))


def settings_table(conds: Mapping) -> pd.DataFrame:
    """One row per condition (``{name: Condition}``), the columns of :data:`SETTING_COLUMNS`."""
    return pd.DataFrame([{"condition": n, **{k: _value(c, k) for k in SETTING_COLUMNS[1:]}}
                         for n, c in conds.items()], columns=SETTING_COLUMNS)


def departures(conds: Mapping) -> list[tuple[Departure, object]]:
    """The :data:`DEPARTURES` that hold for ``conds`` (``{name: Condition}``): a condition of that
    name whose setting differs from the script's, with its value."""
    out = []
    for d in DEPARTURES:
        if d.condition in conds:
            v = _value(conds[d.condition], d.setting)
            if not np.isclose(float(v), d.script):
                out.append((d, v))
    return out


DATASET_COLUMNS = ["condition", "dataset", "n_trials", "published_trials", "n_walking",
                   "published_walking", "speed_min", "published_speed_min", "speed_max",
                   "published_speed_max", "first_up", "published_first_up", "first_down",
                   "published_first_down", "targets", "per_target_gap_median", "per_target_gap_max"]
"""The columns of :func:`datasets_beside_published`: the first targets' walking fractions
(``first_up``, ``first_down``) and the per-target gaps |ours − published| in fraction points over
the ``targets`` with a published log."""


def _first(wt: pd.DataFrame, chain: str, target: float, column: str) -> float:
    r = wt[(wt["chain"] == chain) & np.isclose(wt["target"].astype(float), target)]
    return float(r[column].iloc[0]) if len(r) and column in r else np.nan


def datasets_beside_published(summary: pd.DataFrame | None, by_target: pd.DataFrame | None,
                              conds: Mapping) -> pd.DataFrame:
    """Per dataset of ``conds`` (``{name: Condition}``) in ``summary`` (notebook 01's
    ``dataset_summary``), its trials, walking samples and speed span beside the published dataset
    of the same number (:data:`reflexlib.report.claims.PAPER_DATASETS`; NaN where the paper has
    none), and from ``by_target`` (``dataset_walking_by_target``, whose ``published_*`` columns come
    from the published search logs) the walking fraction of each chain's first target and the
    per-target gaps, beside the published chain's."""
    rows = []
    for _, r in (summary.iterrows() if summary is not None else []):
        name, d = r["condition"], int(r["dataset"])
        if name not in conds:
            continue
        paper = PAPER_DATASETS.get(name)
        has = paper is not None and d <= len(paper["samples"])
        row = dict(condition=name, dataset=d, n_trials=int(r["n_trials"]),
                   published_trials=paper["trials"] if has else np.nan, n_walking=int(r["n_walking"]),
                   published_walking=paper["samples"][d - 1] if has else np.nan,
                   speed_min=float(r["speed_min"]),
                   published_speed_min=paper["span"][d - 1][0] if has else np.nan,
                   speed_max=float(r["speed_max"]),
                   published_speed_max=paper["span"][d - 1][1] if has else np.nan)
        wt = (by_target[(by_target["condition"] == name) & (by_target["dataset"] == d)]
              if by_target is not None else pd.DataFrame(columns=["chain", "target"]))
        for chain in ("up", "down"):
            first = conds[name].chains[chain][0]
            row[f"first_{chain}"] = _first(wt, chain, first, "walking_fraction")
            row[f"published_first_{chain}"] = _first(wt, chain, first, "published_walking_fraction")
        gap = ((wt["walking_fraction"] - wt["published_walking_fraction"]).abs().dropna()
               if "published_walking_fraction" in wt else pd.Series(dtype=float))
        row.update(targets=len(gap), per_target_gap_median=float(gap.median()) if len(gap) else np.nan,
                   per_target_gap_max=float(gap.max()) if len(gap) else np.nan)
        rows.append(row)
    return pd.DataFrame(rows, columns=DATASET_COLUMNS)


def first_target_gaps(beside: pd.DataFrame) -> pd.DataFrame:
    """Per condition of :func:`datasets_beside_published`'s table: the mean first-target walking
    fraction over its chains, ours and the published run's (each over the chains it has), their
    difference in fraction points, and the number of chains of each."""
    rows = []
    for name, g in beside.groupby("condition", sort=False):
        ours = g[["first_up", "first_down"]].to_numpy(float).ravel()
        pub = g[["published_first_up", "published_first_down"]].to_numpy(float).ravel()
        ours, pub = ours[np.isfinite(ours)], pub[np.isfinite(pub)]
        o = float(ours.mean()) if len(ours) else np.nan
        p = float(pub.mean()) if len(pub) else np.nan
        rows.append(dict(condition=name, ours=o, published=p, gap=o - p, chains=len(ours),
                         published_chains=len(pub)))
    return pd.DataFrame(rows, columns=["condition", "ours", "published", "gap", "chains", "published_chains"])
