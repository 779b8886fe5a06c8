"""Which chain makes a dataset's modulator walk badly: refits from other chains, and the samples
per chain target (beyond the paper; REPORT.md, "Why dataset 1's modulator walks worst").

A dataset is its two chains merged (docs/protocol.md §1), and its A = 1 modulator is fitted to every
walking sample of both (§2). When a dataset's generated gaits fall at some targets, two questions
say where the cause lies, and neither needs new search:

* refit the modulator from the up chain of one dataset and the down chain of another
  (:func:`swap_gaits`): the targets that walk again with another up (down) chain are the up
  (down) chain's doing;
* the chains' samples per target (:func:`samples_by_target`): how many, their speeds and CoT,
  how far the mean parameters move from one target to the next (a jump is two gait families
  that one polynomial has to bridge) and how much the samples at one speed disagree.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..physics import params as P
from .gait import gait_sweep
from .pwls import fit_modulator
from ..search.dataset import read_dataset

__all__ = ["swap_gaits", "samples_by_target", "speed_bins", "SWAP_COLUMNS"]

SWAP_COLUMNS = ["combo", "up", "down", "n_samples", "speed_min", "speed_max", "target", "steady",
                "speed", "cot", "attempts"]


def _scaled(X: np.ndarray) -> np.ndarray:
    """Parameters as fractions of their search box (params.BOUNDS), so that distances and
    spreads weigh the 56 alike."""
    lo, hi = P.BOUNDS[:, 0], P.BOUNDS[:, 1]
    return (X - lo) / (hi - lo)


def swap_gaits(chains: Path, combos: dict, cond, *, A: float = 1.0, workers: int = 1,
               cache_dir=None, progress=None) -> pd.DataFrame:
    """The generated gaits (docs/protocol.md §3, at ``cond.gait_targets``) of the A-modulator fitted
    (§2, ``cond.degree``, ``cond.M``) to the samples of each combination of chains.

    ``chains`` is the condition's chains folder; ``combos`` maps a name to ``(up, down)`` chain
    folder names, e.g. ``{"1 up + 2 down": ("seed1_up", "seed2_down")}``. One row per combo and
    target (:data:`SWAP_COLUMNS`)."""
    chains = Path(chains)
    mods, spans = {}, {}
    for name, (up, down) in combos.items():
        ds = read_dataset(chains / up, chains / down)
        mods[name] = fit_modulator(ds, A, degree=cond.degree, M=cond.M)
        spans[name] = (len(ds), float(ds["speed"].min()), float(ds["speed"].max()))
    g = gait_sweep(mods, cond.gait_targets, setup=cond.setup, protocol=cond.protocol,
                   workers=workers, cache_dir=cache_dir, progress=progress)
    g = g.rename(columns={"variant": "combo"})
    g["up"] = g["combo"].map(lambda c: combos[c][0])
    g["down"] = g["combo"].map(lambda c: combos[c][1])
    for i, col in enumerate(("n_samples", "speed_min", "speed_max")):
        g[col] = g["combo"].map(lambda c: spans[c][i])
    return g[SWAP_COLUMNS]


def samples_by_target(datasets: dict) -> pd.DataFrame:
    """Per dataset, chain and chain target: the walking samples (``n``), their speed (median,
    90th percentile, max), CoT median, the spread of their parameters (median over the 56 of the std,
    as a fraction of the search box) and ``jump``: how far the mean parameter vector moved from
    the chain's previous target (RMS over the 56, fraction of the box). ``datasets`` maps a
    dataset number to its samples (a merged dataset: columns NAMES, speed, cot, chain, target)."""
    rows = []
    for d, ds in datasets.items():
        for chain, g in ds.groupby("chain", sort=False):
            order = sorted(g["target"].unique(), reverse=(chain == "down"))
            prev = None
            for t in order:
                s = g[g["target"] == t]
                X = _scaled(s[list(P.NAMES)].to_numpy(float))
                mean = X.mean(axis=0)
                rows.append(dict(dataset=d, chain=chain, target=float(t), n=len(s),
                                 speed_median=float(s["speed"].median()),
                                 speed_q90=float(s["speed"].quantile(0.9)),
                                 speed_max=float(s["speed"].max()),
                                 cot_median=float(s["cot"].median()),
                                 spread=float(np.median(X.std(axis=0))),
                                 jump=np.nan if prev is None else float(np.sqrt(np.mean((mean - prev) ** 2)))))
                prev = mean
    return pd.DataFrame(rows)


def speed_bins(datasets: dict, edges) -> pd.DataFrame:
    """Per dataset and speed bin (``edges``, m/s): the samples in it, how many chain targets they
    come from (``targets``: those holding at least 10% of the bin), the CoT median and the
    parameters' disagreement there (median over the 56 of the std, fraction of the box)."""
    rows = []
    edges = np.asarray(edges, float)
    for d, ds in datasets.items():
        b = np.digitize(ds["speed"].to_numpy(float), edges) - 1
        for i in range(len(edges) - 1):
            s = ds[b == i]
            if not len(s):
                continue
            share = s.groupby(["chain", "target"]).size() / len(s)
            X = _scaled(s[list(P.NAMES)].to_numpy(float))
            rows.append(dict(dataset=d, v_lo=edges[i], v_hi=edges[i + 1], n=len(s),
                             targets=int((share >= 0.1).sum()),
                             sources=" ".join(f"{c} {t:g}" for (c, t), f in share.sort_values(ascending=False).items()
                                              if f >= 0.1),
                             cot_median=float(s["cot"].median()),
                             spread=float(np.median(X.std(axis=0)))))
    return pd.DataFrame(rows)
