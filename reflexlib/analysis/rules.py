"""Which gaits enter a fit, and the ∫CoT tables of notebooks 04, 05 and 06 (docs/protocol.md §4
"Which points enter a fit"): the one recorded point rule (a variant and its baseline fitted on the
targets where both walk steadily, over their span), the tables of Figs 10, 12, 14 and 18, and the
leave-one-target-out check.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .cot import _summary, cot_curve, integrated_cot

__all__ = [
    "RANGE_GRID", "POINT_RULE", "point_rule", "rule_range", "paired_integrals", "rule_table",
    "ranked", "table_ranges", "leave_one_out",
]


#: The grid the ends of a ∫CoT range lie on (m/s): the published ranges 0.7–1.6, 0.8–1.6 and
#: 0.8–1.5 of the targets 0.75–1.6, 0.8–1.6 and 0.8–1.5 (the paper's "0.7" is the speed measured
#: at the target 0.75, docs/protocol.md §3).
RANGE_GRID = 0.1
#: The recorded rule of :func:`paired_integrals`, as the tables' ``rule`` column states it.
POINT_RULE = ("paired: per dataset, a variant and its baseline are fitted on the same targets, those "
              "where both walk steadily{miss}; ∫CoT over the span of those targets, its ends on the "
              "0.1 m/s grid at or below them, within cot_range{fixed}")


def point_rule(max_miss=None, left_out=None, fixed_range=None) -> str:
    """The text of the rule a table was made with (its ``rule`` column)."""
    miss = f" within {max_miss:g} m/s of the target" if max_miss is not None else ""
    fixed = ""
    if left_out or fixed_range:
        fixed = ("; then as the published script: without the gaits at "
                 + " ".join(f"{t:g}" for t in sorted(left_out or ())) + " m/s"
                 + (f", integrated over {fixed_range[0]:g}–{fixed_range[1]:g} m/s" if fixed_range else ""))
    return POINT_RULE.format(miss=miss, fixed=fixed)


def rule_range(targets, cot_range, grid: float = RANGE_GRID) -> tuple:
    """The ∫CoT range of a set of targets: their span, each end on the ``grid`` at or below it
    (target 0.75 → 0.7, as the paper), within ``cot_range``; (nan, nan) when empty."""
    t = [float(x) for x in targets]
    if not t:
        return (np.nan, np.nan)
    lo, hi = (round(np.floor(v / grid + 1e-6) * grid, 6) for v in (min(t), max(t)))
    return (max(lo, float(cot_range[0])), min(hi, float(cot_range[1])))


def _per_dataset(x, d):
    """``x[d]`` for a mapping, else ``x`` itself (one value for every dataset)."""
    return x.get(d, ()) if isinstance(x, dict) else x


def _walks(g, max_miss) -> np.ndarray:
    ok = g["steady"].astype(bool).to_numpy()
    if max_miss is not None:
        ok = ok & (np.abs(g["speed"] - g["target"]).to_numpy() <= max_miss)
    return ok


def _fit_integral(g, targets, v_range, n) -> float:
    """∫CoT of the gaits of ``g`` at ``targets`` over ``v_range``; NaN with fewer than 3 or no range."""
    use = g[np.round(g["target"].astype(float), 6).isin(targets)]
    lo, hi = v_range
    if len(use) < 3 or not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
        return np.nan
    return integrated_cot(cot_curve(use), lo, hi, n=n)


def paired_integrals(table: pd.DataFrame, *, key: str, baseline, cot_range, dataset: str = "dataset",
                     max_miss: float | None = None, left_out=(), ranges=None, n: int = 200) -> pd.DataFrame:
    """The ∫CoT of every variant and of its baseline by one rule (docs/protocol.md §4, "Which points
    enter a fit"; :data:`POINT_RULE`), per dataset: the variant and the baseline are fitted on the
    same targets, those where both walk steadily (and, with ``max_miss``, within max_miss m/s of
    the target: the rule of the paper's text for Fig 14), and integrated on one range, the span of
    those targets (:func:`rule_range`). With every gait steady this is the published scripts' fit
    of every gait. The baseline's own row uses every target it walks.

    ``left_out`` (targets, or {dataset: targets}) are left out of every fit first; ``ranges``
    replaces the rule's range: one (v_min, v_max) for every fit, or {(variant, dataset): range}
    (the leave-one-target-out check keeps each fit's range). One row per (variant, dataset):
    ``int``, ``int_base``, ``v_min``, ``v_max``, ``n_points``, ``targets`` (used) and ``dropped``
    (the variant's targets not used)."""
    rows = []
    for d, g in table.groupby(dataset, sort=False):
        out = {round(float(t), 6) for t in _per_dataset(left_out, d)}
        g = g[~np.round(g["target"].astype(float), 6).isin(out)]
        tg = np.round(g["target"].astype(float), 6)
        ok = _walks(g, max_miss)
        walks = {k: set(tg[ok & (g[key] == k).to_numpy()]) for k in pd.unique(g[key])}
        if baseline not in walks:
            raise KeyError(f"baseline {baseline!r} not among the {key} values of dataset {d}")
        gb = g[g[key] == baseline]
        for k in walks:
            gk = g[g[key] == k]
            common = sorted(walks[k] & walks[baseline])
            r = ranges.get((k, d)) if isinstance(ranges, dict) else ranges
            r = rule_range(common, cot_range) if r is None else (float(r[0]), float(r[1]))
            rows.append(dict(key=k, dataset=d, int=_fit_integral(gk, common, r, n),
                             int_base=_fit_integral(gb, common, r, n), v_min=r[0], v_max=r[1],
                             n_points=len(common), targets=" ".join(f"{t:g}" for t in common),
                             dropped=" ".join(f"{t:g}" for t in
                                              sorted(set(tg[(g[key] == k).to_numpy()]) - set(common)))))
    return pd.DataFrame(rows, columns=["key", "dataset", "int", "int_base", "v_min", "v_max", "n_points",
                                       "targets", "dropped"])


def rule_table(table: pd.DataFrame, *, key: str, baseline, cot_range, measure: str = "relative",
               keys=None, max_miss: float | None = None, left_out=(), ranges=None,
               dataset: str = "dataset", ddof: int = 0, rule: str | None = None) -> pd.DataFrame:
    """The table of Figs 10, 12, 14 and 18 from :func:`paired_integrals`: one row per variant
    (``keys``, default: the table's, baseline included) with ``mean``, ``std`` (``ddof``), ``n`` and
    per dataset the ``measure``: ``relative`` (``rel_dataset{d}`` = ∫CoT / ∫CoT_base, Figs 10, 14,
    18) or ``delta`` (``delta_dataset{d}`` = |∫CoT − ∫CoT_base| / ∫CoT_base, Fig 12), the integrals
    (``int_dataset{d}``, ``base_dataset{d}``), the fit's range (``v_min_dataset{d}``,
    ``v_max_dataset{d}``), the targets it used and left out (``targets_dataset{d}``,
    ``dropped_dataset{d}``); ``v_min``/``v_max`` the narrowest range over the datasets, ``max_miss``
    and ``rule`` (:func:`point_rule`). A variant no dataset can fit has NaN."""
    col = {"relative": "rel", "delta": "delta"}[measure]
    pi = paired_integrals(table, key=key, baseline=baseline, cot_range=cot_range, dataset=dataset,
                          max_miss=max_miss, left_out=left_out, ranges=ranges) if len(table) else None
    keys = list(keys) if keys is not None else (list(pd.unique(table[key])) if len(table) else [])
    out = pd.DataFrame({key: keys})
    sets = list(pd.unique(table[dataset])) if len(table) else []
    values = pd.DataFrame(index=keys)
    for d in sets:
        p = pi[pi["dataset"] == d].set_index("key").reindex(keys)
        ratio = p["int"] / p["int_base"]
        values[d] = (ratio if measure == "relative" else (ratio - 1).abs()).to_numpy(float)
        for name, src in (("int", "int"), ("base", "int_base"), ("v_min", "v_min"), ("v_max", "v_max"),
                          ("targets", "targets"), ("dropped", "dropped")):
            out[f"{name}_dataset{d}"] = p[src].to_numpy()
    stats = _summary(values, ddof)
    out.insert(1, "mean", stats["mean"].to_numpy(float))
    out.insert(2, "std", stats["std"].to_numpy(float))
    out.insert(3, "n", stats["n"].to_numpy(int))
    for i, d in enumerate(sets):
        out.insert(4 + i, f"{col}_dataset{d}", values[d].to_numpy(float))
    lo = [c for c in out.columns if c.startswith("v_min_dataset")]
    hi = [c for c in out.columns if c.startswith("v_max_dataset")]
    out["v_min"] = out[lo].astype(float).max(axis=1) if lo else np.nan
    out["v_max"] = out[hi].astype(float).min(axis=1) if hi else np.nan
    out["max_miss"] = max_miss
    out["rule"] = rule or point_rule(max_miss)
    return out


def ranked(t: pd.DataFrame) -> pd.DataFrame:
    """Rows by descending ``mean`` (Fig 12), ties in their order, with ``rank`` (1 = largest) as
    the second column; rows with n = 0 have no data to rank: last, ``rank`` <NA>."""
    order = np.argsort(-t["mean"].astype(float).fillna(-np.inf).to_numpy(), kind="stable")
    out = t.iloc[order].reset_index(drop=True)
    k = int((out["n"] > 0).sum())
    out.insert(1, "rank", pd.array(list(range(1, k + 1)) + [pd.NA] * (len(out) - k), dtype="Int64"))
    return out


def table_ranges(t: pd.DataFrame, key: str) -> dict:
    """{(variant, dataset): (v_min, v_max)} of a :func:`rule_table` (each fit's range), to keep the
    ranges when the table is made again without a target (:func:`leave_one_out`)."""
    out = {}
    for c in t.columns:
        if c.startswith("v_min_dataset"):
            d = c[len("v_min_dataset"):]
            d = int(d) if d.isdigit() else d
            for k, lo, hi in zip(t[key], t[c], t[f"v_max_dataset{d}"]):
                out[k, d] = (float(lo), float(hi))
    return out


def leave_one_out(table: pd.DataFrame, make, *, key: str, dataset: str = "dataset") -> pd.DataFrame:
    """The leave-one-target-out check (beyond the paper; no new simulation): ``make(left_out=...,
    ranges=...)`` (a :func:`rule_table` call with its other arguments bound) made once per dataset
    and target of ``table``, that target left out of every fit of that dataset, each fit on the
    range it had with every target. The tables stacked, with ``omit_dataset`` and ``omit_target``."""
    full = make(left_out=(), ranges=None)
    ranges = table_ranges(full, key)
    parts = []
    for d, g in table.groupby(dataset, sort=False):
        for t in sorted(set(np.round(g["target"].astype(float), 6))):
            p = make(left_out={d: [t]}, ranges=ranges)
            p.insert(0, "omit_target", t)
            p.insert(0, "omit_dataset", d)
            parts.append(p)
    return pd.concat(parts, ignore_index=True) if parts else full.iloc[:0]
