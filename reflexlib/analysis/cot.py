"""∫CoT (docs/protocol.md §4 "∫CoT"): the quadratic CoT curve over measured speed, the paper's
200-point sum, the relative ∫CoT of Figs 10, 14 and 18 and the parameter substitution ranking of
Figs 11–12.

Curves are fitted to gait tables (columns ``target, steady, speed, cot`` and key columns such as
``A``, ``param`` or ``dataset``). A relative ∫CoT is the ratio of the integrals; mean ± std over
datasets uses ``ddof=0``, as the published scripts do (:mod:`reflexlib.analysis`, "Conventions").
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

__all__ = [
    "CotCurve", "cot_curve", "integrated_cot", "relative_integrated_cot",
    "substitution_ranking",
]


@dataclass(frozen=True)
class CotCurve:
    """CoT(v) = quadratic in measured speed v (``coef`` in np.polyfit order: v², v, 1).

    ``n`` gaits used; ``excluded``: targets left out because |speed − target| > max_miss;
    ``unsteady``: targets whose gait was not steady; ``speed_range``: (min, max) speed used.
    """
    coef: tuple
    n: int
    excluded: tuple = ()
    unsteady: tuple = ()
    speed_range: tuple = (np.nan, np.nan)

    def __call__(self, v):
        return np.polyval(np.asarray(self.coef), np.asarray(v, dtype=float))


def cot_curve(points: pd.DataFrame, *, max_miss: float | None = None) -> CotCurve:
    """Quadratic fit of CoT over measured speed through the steady gaits (docs/protocol.md §4 ∫CoT).

    With ``max_miss`` (Fig 14: 0.05 m/s) steady gaits with |speed − target| > max_miss are left
    out too and their targets recorded in ``excluded``. Raises ValueError with < 3 usable gaits.
    """
    steady = points["steady"].astype(bool).to_numpy()
    miss = np.zeros(len(points), dtype=bool)
    if max_miss is not None:
        miss = steady & (np.abs(points["speed"] - points["target"]).to_numpy() > max_miss)
    use = points[steady & ~miss]
    if len(use) < 3:
        raise ValueError(f"a quadratic CoT curve needs >= 3 usable gaits, got {len(use)}")
    v, c = use["speed"].to_numpy(float), use["cot"].to_numpy(float)
    return CotCurve(coef=tuple(float(w) for w in np.polyfit(v, c, 2)), n=len(use),
                    excluded=tuple(points.loc[miss, "target"].tolist()),
                    unsteady=tuple(points.loc[~steady, "target"].tolist()),
                    speed_range=(float(v.min()), float(v.max())))


def integrated_cot(curve, v_min: float, v_max: float, n: int = 200) -> float:
    """∫CoT = Σ_{j=0}^{n−1} CoT(v_j)·Δv, Δv = (v_max − v_min)/n, v_j = linspace(v_min, v_max, n).

    The paper's 200-point Riemann sum as its scripts compute it (docs/protocol.md §4): n points with
    both ends included, weighted by (v_max − v_min)/n: the trapezoid rule on that grid plus the
    ends' missing half weights, times (n − 1)/n.
    """
    if not v_max > v_min:
        raise ValueError(f"need v_max > v_min, got [{v_min}, {v_max}]")
    if n < 1:
        raise ValueError(f"need n >= 1, got {n}")
    return float(np.sum(curve(np.linspace(v_min, v_max, n))) * (v_max - v_min) / n)


def _integrals(table, key, dataset, v_range, max_miss, n):
    """∫CoT per key (rows, first-appearance order) and dataset (columns), and the v_range used."""
    curves = {}
    for (k, d), g in table.groupby([key, dataset], sort=False):
        try:
            curves[k, d] = cot_curve(g, max_miss=max_miss)
        except ValueError:
            curves[k, d] = None
    if v_range is None:   # the speeds every fitted curve covers: no extrapolation
        ok = [c for c in curves.values() if c is not None]
        if not ok:
            raise ValueError("no CoT curve could be fitted: give v_range explicitly")
        v_range = (max(c.speed_range[0] for c in ok), min(c.speed_range[1] for c in ok))
    v_range = (float(v_range[0]), float(v_range[1]))
    keys, sets = pd.unique(table[key]), pd.unique(table[dataset])
    out = pd.DataFrame(np.nan, index=pd.Index(keys, name=key), columns=sets)
    for (k, d), c in curves.items():
        if c is not None:
            out.loc[k, d] = integrated_cot(c, *v_range, n=n)
    return out, v_range


def _check_baseline(ints, baseline, key):
    if baseline not in ints.index:
        raise KeyError(f"baseline {baseline!r} not among the {key} values {list(ints.index)}")


def _summary(values: pd.DataFrame, ddof: int) -> pd.DataFrame:
    """mean, std (``ddof``; NaN with fewer than 2 values: one dataset has no spread to report)
    and n per row."""
    n = values.notna().sum(axis=1)
    std = values.std(axis=1, ddof=ddof).where(n >= 2)
    stats = pd.DataFrame({"mean": values.mean(axis=1), "std": std, "n": n})
    return pd.concat([stats, values], axis=1)


def relative_integrated_cot(table: pd.DataFrame, *, baseline, v_range=None, key: str = "A",
                            dataset: str = "dataset", max_miss: float | None = None,
                            n: int = 200, ddof: int = 0) -> pd.DataFrame:
    """Relative ∫CoT per key (Figs 10, 14, 18; docs/protocol.md §4): ∫CoT_key / ∫CoT_baseline, the
    ratio of the integrals (not the paper's bar convention, the mean of point-wise ratios).

    For each dataset a curve per key is fitted (:func:`cot_curve`, ``max_miss``), integrated on the
    same ``v_range`` (None: the common speed range of all fitted curves) and divided by the
    baseline key of the same dataset. Returns one row per key: ``mean``, ``std`` (``ddof``),
    ``n`` and one column per dataset; ``attrs["v_range"]`` and ``attrs["integrals"]`` (absolute).
    """
    ints, v_range = _integrals(table, key, dataset, v_range, max_miss, n)
    _check_baseline(ints, baseline, key)
    out = _summary(ints / ints.loc[baseline], ddof)
    out.attrs.update(v_range=v_range, integrals=ints)
    return out


def substitution_ranking(table: pd.DataFrame, *, baseline="base", v_range=None,
                         key: str = "param", dataset: str = "dataset", names=None,
                         max_miss: float | None = None, n: int = 200,
                         ddof: int = 0) -> pd.DataFrame:
    """Δ|∫CoT| = |∫CoT_k − ∫CoT_base| / ∫CoT_base per substituted parameter k (Figs 11–12, §4).

    ``table[key]`` names the substituted parameter, ``baseline`` the unsubstituted rows. Returns
    one row per parameter ranked by descending mean: ``rank`` (1 = largest), ``mean``, ``std``,
    ``n``, one column per dataset; ties keep the order of ``names`` (default: first appearance in
    the table), so the ranking is deterministic. A parameter with no value (n = 0: no dataset
    gave it a CoT curve) has no data to rank: it comes last, unranked (``rank`` is <NA>).
    """
    ints, v_range = _integrals(table, key, dataset, v_range, max_miss, n)
    _check_baseline(ints, baseline, key)
    base = ints.loc[baseline]
    delta = ((ints - base).abs() / base).drop(index=baseline)
    if names is not None:
        delta = delta.reindex(pd.Index(list(names), name=key))
    out = _summary(delta, ddof)
    order = np.argsort(-out["mean"].fillna(-np.inf).to_numpy(), kind="stable")
    out = out.iloc[order]
    ranked = int((out["n"] > 0).sum())          # the rows with data come first
    out.insert(0, "rank", pd.array(list(range(1, ranked + 1)) + [pd.NA] * (len(out) - ranked),
                                   dtype="Int64"))
    out.attrs.update(v_range=v_range, integrals=ints)
    return out
