"""The paper's claims for the normal condition, and a verdict for each from a run's tables.

Each claim is plain data (figure, what the paper says, the paper's number) and a pure function
from the run's tables (pandas DataFrames keyed by file stem, e.g. ``"fig14_circuits"``; a missing
table is None) to ``(ours, n, verdict, why)``. :func:`verdicts` returns one row per claim, which
the report renders and writes to ``tables/claims.csv``.

The paper's numbers are those of ``docs/published_numbers.md`` (recomputed from the authors' released
data) and ``docs/protocol.md``; ours are mean ± std over datasets with ``np.std`` (ddof = 0, as the
published scripts), computed here from the tables' per-dataset columns (``rel_dataset{d}``,
``delta_dataset{d}``), not from their summary columns.

Verdicts (:data:`VERDICTS`): **reproduced** (within the tolerance named below), **partly**
(the direction or part of the claim holds, not the size or the whole), **not reproduced**,
**not testable** (nothing to compare: no table, n = 0, or a run smaller than the paper's where the
number scales with the run) and **not applicable** (a claim about our own datasets in a run that
has none by design: the paper's own modulators). The tolerances are module constants, each
justified in its docstring from the paper's own spread, fixed before looking at our numbers.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np
import pandas as pd

from ..study import format_A

__all__ = ["Context", "Claim", "CLAIMS", "PAPER_DATASETS", "PAPER_SUBSTITUTION", "PAPER_VARIANTS", "VERDICTS",
           "verdicts", "covering", "substitution_sizes", "paper_marks", "mean_std", "protocol_note",
           "leave_one_out_verdicts", "survival"]

REPRODUCED, PARTLY, NOT_REPRODUCED = "reproduced", "partly", "not reproduced"
NOT_TESTABLE, NOT_APPLICABLE = "not testable", "not applicable"
VERDICTS = (REPRODUCED, PARTLY, NOT_REPRODUCED, NOT_TESTABLE, NOT_APPLICABLE)

# ---------------------------------------------------------------- the paper's numbers
PAPER_TRIALS = 17 * 300 * 20
"""Trials of one published dataset (docs/protocol.md §1: 17 targets × 300 generations × λ = 20)."""
PAPER_GENERATIONS = 300
PAPER_DATASETS = {
    "normal": dict(trials=PAPER_TRIALS, samples=(51_053, 49_171, 52_822),
                   span=((0.565, 1.691), (0.580, 1.634), (0.563, 1.615))),
    "short_body": dict(trials=13 * 300 * 20, samples=(50_450, 50_427), span=((0.298, 1.161), (0.281, 1.149))),
    "double_delay": dict(trials=PAPER_TRIALS, samples=(42_204, 28_300), span=((0.465, 1.808), (0.596, 1.731))),
    "other_cost": dict(trials=PAPER_TRIALS, samples=(46_207, 44_136), span=((0.613, 1.763), (0.613, 1.643))),
}
"""Per condition, the published datasets 1, 2 (, 3): trials, walking samples and speed span (m/s)
(docs/published_numbers.md, "Fig 6 and the datasets"; the short body's up chains ran 4 targets,
docs/protocol.md, "Fig 18")."""
PAPER_SAMPLES = PAPER_DATASETS["normal"]["samples"]
PAPER_SPEED_MIN = tuple(lo for lo, _ in PAPER_DATASETS["normal"]["span"])
PAPER_SPEED_MAX = tuple(hi for _, hi in PAPER_DATASETS["normal"]["span"])
PAPER_FIRST_TARGET = {"up": (1.3, (0.393, 0.429, 0.407)), "down": (1.2, (0.426, 0.373))}
"""Walking fraction of each chain's first target in the published logs (docs/protocol.md §1)."""
PAPER_PER_TARGET = {
    ("down", 1.2): (0.426, 1.188), ("down", 1.1): (0.411, 1.099), ("down", 1.0): (0.437, 0.988),
    ("down", 0.9): (0.386, 0.923), ("down", 0.8): (0.383, 0.888), ("down", 0.7): (0.365, 0.808),
    ("down", 0.6): (0.447, 0.733), ("down", 0.5): (0.338, 0.684), ("down", 0.4): (0.312, 0.648),
    ("up", 1.3): (0.393, 1.231), ("up", 1.4): (0.662, 1.291), ("up", 1.5): (0.754, 1.359),
    ("up", 1.6): (0.801, 1.424), ("up", 1.7): (0.755, 1.476), ("up", 1.8): (0.634, 1.501),
    ("up", 1.9): (0.577, 1.548), ("up", 2.0): (0.472, 1.602),
}
"""Normal dataset 1, per chain target: (walking fraction, speed median of its walking samples),
from the published logs (docs/published_numbers.md, "Normal 1 per target"; up 2.0 ran 272 generations)."""
PAPER_TARGETS = (0.75, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6)
PAPER_COT = (0.44, 0.57)
PAPER_REL_A = {10.0: (0.99685, 0.00180), 100.0: (0.99493, 0.00162), 1e4: (0.99283, 0.00243),
               1e6: (0.99105, 0.00286)}
"""Fig 10: relative ∫CoT (ratio of integrals) mean ± std, n = 3."""
PAPER_SUBSTITUTION = {"G_HFL": (0.0112, 0.0065), "l_off_HAM": (0.0089, 0.0040), "theta_ref": (0.0071, 0.0048),
                      "l_off_HFL": (0.0036, 0.0022), "kp_SP_HFL": (0.0032, 0.0016), "d_SP": (0.0028, 0.0014),
                      "q_VAS": (0.0027, 0.0018)}
"""Fig 12: Δ|∫CoT| mean ± std (n = 3) of the paper's seven largest single-parameter substitutions."""
PAPER_TOP = {k: m for k, (m, _) in PAPER_SUBSTITUTION.items() if m > 0.005}
"""Fig 12: the only parameters whose substitution moves ∫CoT by more than 0.5% (n = 3)."""
PAPER_VARIANTS = {
    "normal": dict(circuit1=(0.99627, 0.00655), circuit2=(0.99103, 0.00652),
                   circuits12=(0.98626, 0.00236), all=(0.99119, 0.00282)),
    "short_body": dict(circuit1=(0.99253, 0.01240), circuit2=(0.99525, 0.00317),
                       circuits12=(0.98779, 0.00311), all=(0.98273, 0.00282)),
    "double_delay": dict(circuit1=(1.00103, 0.00089), circuit2=(0.99025, 0.00036),
                         circuits12=(0.98949, 0.00247), all=(0.98900, 0.00310)),
    "other_cost": dict(circuit1=(0.98859, 0.00616), circuit2=(0.99384, 0.00329),
                       circuits12=(0.98414, 0.00181), all=(0.98934, 0.00059)),
}
"""Figs 14 and 18: relative ∫CoT of circuit 1, circuit 2, circuits 1&2 and all 56 (the largest A;
10² for the doubled delay), each (mean, std), n = 3 (normal) or 2 (docs/published_numbers.md,
"Fig 14 and Fig 18")."""
PAPER_CIRCUITS = {c: (v["circuits12"], v["all"]) for c, v in PAPER_VARIANTS.items()}
"""(circuits 1&2, all 56) of :data:`PAPER_VARIANTS`."""
PAPER_TRACKING = {"a": (0.034, 0.25), "b": (0.028, 0.275)}
"""Fig 9: RMS error against a 1 s moving average (m/s) and best lag (s), schedules (a), (b)."""
PAPER_FIG8_SPEEDS = (0.9, 1.25, 1.6)
PAPER_PROTOCOL = dict(start_target=1.251, ramp_step=0.005, ramp_every=10, switch_x=5.0,
                      measure_from=20.0, measure_to=50.0, max_steps=100_000)
"""The generated-gait protocol of docs/protocol.md §3 (the retry's count and seed aside)."""

# ---------------------------------------------------------------- tolerances
SAMPLES_TOL = 0.10
"""A dataset's walking samples reproduce the paper's when within 10% outside the published
range 49,171–52,822 (the three published datasets differ by 7%); within 50% is *partly*."""
FRACTION_TOL = 0.05
"""First-target walking fraction: the mean over chains within 5 percentage points of the
published range 37.3–42.9% (the published chains differ by 5.6 points); within 10 points is
*partly* (the issue's early gate stops below 30%)."""
TARGET_FRACTION_TOL = 0.10
"""Walking fraction per target: our mean over datasets within 10 percentage points of normal 1's
at every target (:data:`PAPER_PER_TARGET`); within it at half the targets or more is *partly*.
The published list is one dataset's, whose first-target fraction alone differs by up to 5.6
points from the other datasets' (:data:`FRACTION_TOL`), and successive published targets differ by
up to 27 points (up 1.3 → 1.4): 10 points, twice FRACTION_TOL, fixed before our per-target numbers."""
SPAN_TOL = 0.05
"""Speed span: the mean slowest and fastest sample within 0.05 m/s of the published means (the
published datasets differ by up to 0.076 m/s at the fast end; 0.05 m/s is also the paper's
max_miss for a gait's speed). A span that still covers the gait targets 0.75–1.6 is *partly*."""
STEADY_PARTLY = 0.9
"""Generated gaits: all steady reproduces "steady at every target for every A"; at least 90%
steady is *partly*."""
SPEED_TOL = 0.05
"""Speed error of a steady gait: the paper's "within about 0.04 m/s" taken as ≤ 0.05 m/s (the
max_miss beyond which Fig 14 leaves a gait out) for every gait; for the median only, *partly*."""
COT_TOL = 0.02
"""CoT range of the steady gaits: each end within 0.02 (≈ 4%) of the paper's 0.44–0.57; a range
that overlaps it is *partly*."""
FALL_TOL = 0.001
"""∫CoT falling with A: each A's mean relative ∫CoT at most 0.001 above the previous A's (the
paper's successive means fall by 0.0018–0.0032; smaller rises are within the gait protocol's
last-digit sensitivity, docs/protocol.md §3)."""
REL_TOL = 0.005
"""Relative ∫CoT at the largest A: within 0.005 of the paper's mean (about 2 of its std; its three
datasets lie within 0.004 of it). Lower than 1 but farther is *partly*."""
CORE_RANGE = (0.8, 1.5)
"""The speed range common to the three published ∫CoT ranges: the size of a relative ∫CoT
depends on the range, so sizes are compared only when ours covers it."""
DELTA_THRESHOLD = 0.005
"""Fig 12's threshold: a parameter "moves ∫CoT" when its mean Δ|∫CoT| exceeds 0.5%."""
MATCH_TOL = 0.006
"""Circuits 1&2 "as good as" all 56: their mean relative ∫CoT at most 0.006 above all 56's. The
paper calls the short body's 0.98779 vs 0.98273 (a gap of 0.0051) comparable; 0.006 rounds that
largest gap it accepted up."""
DROP_TOL = 0.01
"""Figs 15 and 17: a muscle's energy (or the HFL's swing stimulation) drops when it is at least
1% lower than with A = 1; shifting a gait's measurement window changes its numbers in the 4th
digit (docs/protocol.md §3), so 1% is well above that."""
R_HIGH, R_PARTLY, R_NEAR_ZERO, R_NEAR_ZERO_PARTLY = 0.94, 0.8, 0.3, 0.5
"""Fig 8: hip and knee R > 0.94 at every speed (the paper's words), > 0.8 *partly*; the ankle
"near 0" taken as |R| ≤ 0.3 (a weak correlation, against hip and knee's > 0.94), ≤ 0.5 *partly*."""
TRACK_RMS_TOL, TRACK_LAG_TOL = 0.01, 0.1
"""Fig 9: RMS error within 0.01 m/s of the paper's (≈ 30%) and best lag within 0.1 s (a tenth of a
stride) for a schedule walked to its end."""


@dataclass(frozen=True)
class Context:
    """What the verdicts need besides the tables: which condition plays the paper's normal one
    (``published`` in the published profile), whether the run has datasets of its own, and the
    condition the figure tables (Figs 8-17) were drawn for."""
    condition: str = "normal"
    has_datasets: bool = True
    figure_condition: str = "normal"
    protocol: str | None = None
    """Why the run's generated gaits are not the paper's protocol (:func:`protocol_note`), or None."""


@dataclass(frozen=True)
class Claim:
    key: str
    figure: str
    claim: str
    paper: str
    check: Callable[[Mapping, Context], tuple]
    gaits: bool = True
    """Whether the claim rests on generated gaits (so on the gait protocol)."""
    table: str | None = None
    """The ∫CoT table the claim reads (Figs 10, 12, 14, 18), for its ``rule`` and for the
    leave-one-target-out check (its ``loo_<table>`` twin: :func:`leave_one_out_verdicts`)."""
    condition: str | None = None
    """The condition of the table's rows the claim reads (Fig 18), None: the figure condition."""


def protocol_note(protocol: Mapping) -> str | None:
    """Why a gait protocol (the fields of reflexlib.modulator.gait.GaitProtocol) is not the paper's, or None."""
    diff = {k: protocol[k] for k, v in PAPER_PROTOCOL.items() if k in protocol and float(protocol[k]) != v}
    if not diff:
        return None
    return "not the paper's gait protocol (" + ", ".join(f"{k} {v:g} vs {PAPER_PROTOCOL[k]:g}"
                                                        for k, v in diff.items()) + ")"


def paper_marks(values: Mapping, keys) -> np.ndarray:
    """The paper's (mean, std) of each key from one of the PAPER_* tables above, NaN where it has
    none: an (n, 2) array, the columns :func:`reflexlib.viz.plots.reference_marks` draws."""
    return np.array([values.get(k, (np.nan, np.nan)) for k in keys], float).reshape(-1, 2)


# ---------------------------------------------------------------- helpers
def mean_std(values) -> tuple[float, float, int]:
    """Mean, std (ddof = 0) and n of the finite values."""
    v = np.asarray([x for x in np.asarray(values, float).ravel() if np.isfinite(x)])
    if not len(v):
        return np.nan, np.nan, 0
    return float(v.mean()), float(v.std(ddof=0)), len(v)


def _ms(values, nd=4, scale=1.0, unit="") -> str:
    m, s, n = mean_std(np.asarray(values, float) * scale)
    if n == 0:
        return "—"
    return f"{m:.{nd}f}{unit}" if n == 1 else f"{m:.{nd}f} ± {s:.{nd}f}{unit}"


def _table(tables: Mapping, name: str, condition: str | None = None):
    """The table's rows (of ``condition`` when it has a condition column), or None."""
    t = tables.get(name)
    if t is None:
        return None
    if condition is not None and "condition" in t.columns:
        t = t[t["condition"] == condition]
    return t if len(t) else None


def _per_dataset(row: pd.Series, prefix: str) -> np.ndarray:
    cols = [c for c in row.index if c.startswith(prefix)]
    return pd.to_numeric(row[cols], errors="coerce").to_numpy(float)


def _missing(name, cond=None) -> tuple:
    return "—", 0, NOT_TESTABLE, f"n = 0: no {name}.csv rows" + (f" for {cond}" if cond else "")


def _speeds(values) -> str:
    return ", ".join(f"{v:g}" for v in values)


# ---------------------------------------------------------------- Fig 6, the datasets
def _datasets(tables, ctx):
    """The normal condition's dataset_summary rows (or None) and why they cannot be tested against
    the paper's numbers, as (verdict, why), or None when they can."""
    if not ctx.has_datasets:
        return None, (NOT_APPLICABLE, "the paper's own modulators: this run has no dataset")
    ds = _table(tables, "dataset_summary", ctx.condition)
    if ds is None:
        return None, _missing("dataset_summary", ctx.condition)[2:]
    if (ds["n_trials"] < 0.99 * PAPER_TRIALS).any():
        return ds, (NOT_TESTABLE, f"datasets of {int(ds['n_trials'].min()):,} trials, the paper's "
                                  f"{PAPER_TRIALS:,}: the number grows with the run")
    return ds, None


def check_samples(tables, ctx):
    ds, bad = _datasets(tables, ctx)
    if ds is None:
        return ("—", 0) + bad
    v, n = ds["n_walking"].to_numpy(float), len(ds)
    ours = _ms(v, 0)
    if bad:
        return (ours, n) + bad
    lo, hi = min(PAPER_SAMPLES), max(PAPER_SAMPLES)
    if all((1 - SAMPLES_TOL) * lo <= x <= (1 + SAMPLES_TOL) * hi for x in v):
        return ours, n, REPRODUCED, f"every dataset within {SAMPLES_TOL:.0%} of {lo:,}–{hi:,}"
    if all(0.5 * lo <= x <= 1.5 * hi for x in v):
        return ours, n, PARTLY, f"within 50% of {lo:,}–{hi:,}, not {SAMPLES_TOL:.0%}"
    return ours, n, NOT_REPRODUCED, f"a dataset more than 50% outside {lo:,}–{hi:,}"


def check_first_target(tables, ctx):
    if not ctx.has_datasets:
        return ("—", 0) + _datasets(tables, ctx)[1]
    wt = _table(tables, "dataset_walking_by_target", ctx.condition)
    if wt is None:
        return _missing("dataset_walking_by_target", ctx.condition)
    first = pd.concat([wt[(wt["chain"] == chain) & np.isclose(wt["target"], v)]
                       for chain, (v, _) in PAPER_FIRST_TARGET.items()])
    if not len(first):
        return "—", 0, NOT_TESTABLE, "no row for the first targets (1.3 up, 1.2 down)"
    ours = f"{_ms(first['walking_fraction'], 1, 100, '%')} over {len(first)} chains"
    n = first["dataset"].nunique()
    if (first["generations"] < PAPER_GENERATIONS).any():
        return (ours, n, NOT_TESTABLE,
                f"{int(first['generations'].min())} generations per target, the paper's {PAPER_GENERATIONS}")
    m = float(first["walking_fraction"].mean())
    pub = [f for _, fr in PAPER_FIRST_TARGET.values() for f in fr]
    lo, hi = min(pub), max(pub)
    if lo - FRACTION_TOL <= m <= hi + FRACTION_TOL:
        return ours, n, REPRODUCED, f"mean over chains within {FRACTION_TOL:.0%} points of {lo:.1%}–{hi:.1%}"
    if lo - 2 * FRACTION_TOL <= m <= hi + 2 * FRACTION_TOL:
        return ours, n, PARTLY, f"mean within {2 * FRACTION_TOL:.0%} points, not {FRACTION_TOL:.0%}"
    return ours, n, NOT_REPRODUCED, f"mean more than {2 * FRACTION_TOL:.0%} points outside {lo:.1%}–{hi:.1%}"


def check_per_target(tables, ctx):
    """Our walking fraction per chain target (mean ± std over the datasets that logged the chain)
    against normal 1's (:data:`PAPER_PER_TARGET`); not testable until every such dataset has
    finished every published target (:data:`PAPER_GENERATIONS` generations)."""
    if not ctx.has_datasets:
        return ("—", 0) + _datasets(tables, ctx)[1]
    wt = _table(tables, "dataset_walking_by_target", ctx.condition)
    if wt is None:
        return _missing("dataset_walking_by_target", ctx.condition)
    wt = wt.assign(key=list(zip(wt["chain"], np.round(wt["target"].astype(float), 3))))
    done = wt[wt["generations"] >= PAPER_GENERATIONS]
    diffs, unfinished = {}, []
    for key, (published, _) in PAPER_PER_TARGET.items():
        logged = wt.loc[wt["chain"] == key[0], "dataset"].unique()
        got = done[done["key"] == key].set_index("dataset")["walking_fraction"].astype(float)
        if not len(logged) or not set(logged) <= set(got.index):
            unfinished.append(f"{key[0]} {key[1]:g}")
        if len(got):
            diffs[key] = (mean_std(got), published)
    if not diffs:
        return "—", 0, NOT_TESTABLE, f"no target finished ({PAPER_GENERATIONS} generations)"
    d = {k: m[0] - p for k, (m, p) in diffs.items()}
    worst = max(d, key=lambda k: abs(d[k]))
    (m, sd, _), p = diffs[worst]
    ours = (f"{len(diffs)} targets: |ours − published| median {100 * np.median(np.abs(list(d.values()))):.1f}, "
            f"max {100 * abs(d[worst]):.1f} points ({worst[0]} {worst[1]:g}: {100 * m:.1f} ± {100 * sd:.1f}% "
            f"vs {100 * p:.1f}%)")
    n = int(done.loc[done["key"].isin(list(diffs)), "dataset"].nunique())
    if unfinished:
        return (ours, n, NOT_TESTABLE,
                f"{len(unfinished)} of {len(PAPER_PER_TARGET)} targets unfinished or missing "
                f"({', '.join(unfinished[:3])}{', …' if len(unfinished) > 3 else ''})")
    within = sum(abs(x) <= TARGET_FRACTION_TOL for x in d.values())
    if within == len(d):
        return ours, n, REPRODUCED, f"every target within {TARGET_FRACTION_TOL:.0%} points of normal 1's"
    if within >= len(d) / 2:
        return ours, n, PARTLY, f"{within} of {len(d)} targets within {TARGET_FRACTION_TOL:.0%} points"
    return ours, n, NOT_REPRODUCED, f"only {within} of {len(d)} targets within {TARGET_FRACTION_TOL:.0%} points"


def check_span(tables, ctx):
    ds, bad = _datasets(tables, ctx)
    if ds is None:
        return ("—", 0) + bad
    ours, n = f"{_ms(ds['speed_min'], 3)} to {_ms(ds['speed_max'], 3)} m/s", len(ds)
    if bad:
        return (ours, n) + bad
    lo, hi = float(ds["speed_min"].mean()), float(ds["speed_max"].mean())
    if abs(lo - np.mean(PAPER_SPEED_MIN)) <= SPAN_TOL and abs(hi - np.mean(PAPER_SPEED_MAX)) <= SPAN_TOL:
        return ours, n, REPRODUCED, f"both ends within {SPAN_TOL} m/s of the published means"
    if (ds["speed_min"] <= min(PAPER_TARGETS)).all() and (ds["speed_max"] >= max(PAPER_TARGETS)).all():
        return ours, n, PARTLY, f"an end more than {SPAN_TOL} m/s off, but every span covers the gait targets 0.75–1.6"
    return ours, n, NOT_REPRODUCED, "an end off and a span that misses part of the gait targets 0.75–1.6"


# ---------------------------------------------------------------- generated gaits (Fig 10 left)
def _gaits(tables, ctx):
    gg = _table(tables, "generated_gaits", ctx.condition)
    if gg is None:
        return None, _missing("generated_gaits", ctx.condition)
    return gg.assign(steady=gg["steady"].astype(bool)), None


def _steady_gaits(tables, ctx):
    """The generated gaits and their steady subset, as ((gaits, steady), None), or (None, the
    claim's row) when there is no table or no steady gait. Both are returned because a claim's
    targets are judged on every gait (:func:`_paper_targets`), its numbers on the steady ones."""
    gg, out = _gaits(tables, ctx)
    if gg is None:
        return None, out
    st = gg[gg.steady]
    if not len(st):
        return None, ("no steady gait", 0, NOT_TESTABLE, "n = 0: no steady gait")
    return (gg, st), None


def _paper_targets(gg) -> str | None:
    """Why the gaits' targets are not the paper's, or None when they are."""
    t = sorted(set(np.round(gg["target"].astype(float), 6)))
    return None if t == list(PAPER_TARGETS) else f"targets {_speeds(t)} m/s, not the paper's 0.75–1.6"


def _per_variant(gg) -> str:
    return "; ".join(f"{v}: {int(g.steady.sum())}/{len(g)}" for v, g in gg.groupby("variant", sort=False))


def check_steady(tables, ctx):
    gg, out = _gaits(tables, ctx)
    if gg is None:
        return out
    n, k = gg["dataset"].nunique(), int(gg.steady.sum())
    ours = f"{k} of {len(gg)} steady ({_per_variant(gg)})"
    why = _paper_targets(gg)
    if why:
        return ours, n, NOT_TESTABLE, why
    if k == len(gg):
        return ours, n, REPRODUCED, "every gait steady (after the protocol's retry)"
    if k >= STEADY_PARTLY * len(gg):
        return ours, n, PARTLY, f"at least {STEADY_PARTLY:.0%} steady, not all"
    return ours, n, NOT_REPRODUCED, f"fewer than {STEADY_PARTLY:.0%} steady"


def check_speed_error(tables, ctx):
    got, out = _steady_gaits(tables, ctx)
    if got is None:
        return out
    _, st = got
    err = (st["speed"] - st["target"]).abs()
    ours = f"speed error median {err.median():.3f}, max {err.max():.3f} m/s"
    n = st["dataset"].nunique()
    if err.max() <= SPEED_TOL:
        return ours, n, REPRODUCED, f"every steady gait within {SPEED_TOL} m/s"
    if err.median() <= SPEED_TOL:
        return ours, n, PARTLY, f"median within {SPEED_TOL} m/s, {int((err > SPEED_TOL).sum())} gaits beyond"
    return ours, n, NOT_REPRODUCED, f"median beyond {SPEED_TOL} m/s"


def check_cot_range(tables, ctx):
    got, out = _steady_gaits(tables, ctx)
    if got is None:
        return out
    gg, st = got
    lo, hi = float(st["cot"].min()), float(st["cot"].max())
    ours, n = f"CoT {lo:.3f}–{hi:.3f}", st["dataset"].nunique()
    why = _paper_targets(gg)
    if why:
        return ours, n, NOT_TESTABLE, why
    if abs(lo - PAPER_COT[0]) <= COT_TOL and abs(hi - PAPER_COT[1]) <= COT_TOL:
        return ours, n, REPRODUCED, f"both ends within {COT_TOL} of 0.44–0.57"
    if lo <= PAPER_COT[1] and hi >= PAPER_COT[0]:
        return ours, n, PARTLY, f"overlaps 0.44–0.57, an end more than {COT_TOL} off"
    return ours, n, NOT_REPRODUCED, "does not overlap 0.44–0.57"


# ---------------------------------------------------------------- ∫CoT (Figs 10-14)
def _ranges(t) -> list:
    """The ∫CoT ranges of a table's fits: per dataset where the table has them (the recorded rule of
    reflexlib.analysis.rule_table), else its one v_min–v_max."""
    cols = [c for c in t.columns if c.startswith("v_min_dataset")]
    pairs = ([(r[c], r[c.replace("v_min", "v_max")]) for _, r in t.iterrows() for c in cols] if cols
             else list(zip(t["v_min"], t["v_max"])))
    return sorted({(float(a), float(b)) for a, b in pairs if np.isfinite(float(a)) and np.isfinite(float(b))})


def _over(t) -> str:
    r = _ranges(t)
    return "∫CoT over " + (", ".join(f"{a:g}–{b:g}" for a, b in r) if r else "no range") + " m/s"


def _range_why(t) -> str | None:
    """Why a relative ∫CoT's size is not comparable (a fit's range narrower than CORE_RANGE), or None."""
    r = _ranges(t)
    if not r:
        return "no ∫CoT range: too few steady gaits"
    lo, hi = max(a for a, _ in r), min(b for _, b in r)
    if lo <= CORE_RANGE[0] + 1e-9 and hi >= CORE_RANGE[1] - 1e-9:
        return None
    return (f"{_over(t)}, narrower than the paper's ranges (all cover "
            f"{CORE_RANGE[0]:g}–{CORE_RANGE[1]:g}): the size of a change depends on the range")


def covering(row: pd.Series, prefix: str) -> np.ndarray:
    """The row's per-dataset values, NaN where that dataset's fit range (``v_min_dataset{d}``,
    ``v_max_dataset{d}``) does not cover CORE_RANGE: a size over a narrower range is not the
    paper's (Fig 12, where a substituted parameter's gaits fall at some targets)."""
    v = _per_dataset(row, prefix)
    sets = [c[len(prefix):] for c in row.index if c.startswith(prefix)]
    if not all(f"v_min_dataset{d}" in row.index for d in sets):
        return v
    lo = np.array([float(row[f"v_min_dataset{d}"]) for d in sets])
    hi = np.array([float(row[f"v_max_dataset{d}"]) for d in sets])
    return np.where((lo <= CORE_RANGE[0] + 1e-9) & (hi >= CORE_RANGE[1] - 1e-9), v, np.nan)


def _figure_table(tables, ctx, name):
    if ctx.figure_condition != ctx.condition:
        return None, ("—", 0, NOT_TESTABLE, f"the figures were drawn for {ctx.figure_condition}")
    t = _table(tables, name)
    return (t, None) if t is not None else (None, _missing(name))


def _rel_by_A(tables, ctx):
    t, out = _figure_table(tables, ctx, "fig10_relative_integrated_cot")
    if t is None:
        return None, out
    rel = {float(r["A"]): _per_dataset(r, "rel_dataset") for _, r in t.sort_values("A").iterrows()}
    return (t, {a: v for a, v in rel.items() if a > 1}), None


def check_falls_with_A(tables, ctx):
    got, out = _rel_by_A(tables, ctx)
    if got is None:
        return out
    t, rel = got
    means = {a: mean_std(v) for a, v in rel.items()}
    means = {a: m for a, m in means.items() if m[2] > 0}
    if not means:
        return "—", 0, NOT_TESTABLE, "n = 0: no relative ∫CoT for any A > 1"
    ours = "; ".join(f"A = {format_A(a)}: {m[0]:.4f}" for a, m in means.items())
    n = max(m[2] for m in means.values())
    seq = [m[0] for m in means.values()]
    span = _over(t) + (f"; only A = 1 and {format_A(next(iter(means)))} run" if len(means) == 1 else "")
    if seq[-1] >= 1:
        return ours, n, NOT_REPRODUCED, f"not lower at the largest A; {span}"
    if all(b <= a + FALL_TOL for a, b in zip([1.0] + seq, seq)):
        return ours, n, REPRODUCED, f"lower than 1 and falling with A (no rise > {FALL_TOL}); {span}"
    return ours, n, PARTLY, f"lower at the largest A, but rising by more than {FALL_TOL} between some A; {span}"


def check_rel_Amax(tables, ctx):
    got, out = _rel_by_A(tables, ctx)
    if got is None:
        return out
    t, rel = got
    if 1e6 not in rel:
        return "—", 0, NOT_TESTABLE, f"A = 1e6 not run (largest A {format_A(max(rel, default=1))})"
    m, _, n = mean_std(rel[1e6])
    ours = _ms(rel[1e6])
    if n == 0:
        return ours, 0, NOT_TESTABLE, "n = 0: no relative ∫CoT at A = 10⁶"
    why = _range_why(t)
    if why:
        return ours, n, NOT_TESTABLE, why
    if abs(m - PAPER_REL_A[1e6][0]) <= REL_TOL:
        return ours, n, REPRODUCED, f"mean within {REL_TOL} of 0.99105"
    if m < 1:
        return ours, n, PARTLY, f"lower than 1, but more than {REL_TOL} from 0.99105"
    return ours, n, NOT_REPRODUCED, "not lower than A = 1"


def substitution_sizes(t: pd.DataFrame) -> tuple[dict, int]:
    """Fig 12's sizes as the verdict takes them: {param: (mean, std, n)} over each parameter's
    values whose fit covers CORE_RANGE (:func:`covering`), n > 0 only, the largest mean first;
    and how many finite values were left out for a narrower range."""
    values = {r["param"]: covering(r, "delta_dataset") for _, r in t.iterrows()}
    narrow = sum(int(np.isfinite(_per_dataset(r, "delta_dataset")).sum() - np.isfinite(values[r["param"]]).sum())
                 for _, r in t.iterrows())
    stats = {p: s for p, s in ((p, mean_std(v)) for p, v in values.items()) if s[2] > 0}
    return {p: stats[p] for p in sorted(stats, key=lambda p: -stats[p][0])}, narrow


def check_top_parameters(tables, ctx):
    t, out = _figure_table(tables, ctx, "fig12_substitution_ranking")
    if t is None:
        return out
    stats, narrow = substitution_sizes(t)
    if not stats:
        return "—", 0, NOT_TESTABLE, (_range_why(t) if narrow else "n = 0: no Δ|∫CoT| for any parameter")
    order = list(stats)
    above = [p for p in order if stats[p][0] > DELTA_THRESHOLD]
    show = (above if above else order)[:5]
    more = len(above) - len(show)
    ours = (("above 0.5%: " if above else "none above 0.5%; top: ")
            + ", ".join(f"{p} {100 * stats[p][0]:.2f}%" for p in show) + (f" and {more} more" if more > 0 else ""))
    n = max(s[2] for s in stats.values())
    why = None if any(c.startswith("v_min_dataset") for c in t.columns) else _range_why(t)
    if why:
        return ours, n, NOT_TESTABLE, why
    hit = [p for p in PAPER_TOP if p in above]
    left = (f"; {narrow} value(s) over a range narrower than {CORE_RANGE[0]:g}–{CORE_RANGE[1]:g} m/s "
            "left out (the parameter's substituted gaits fall there)" if narrow else "")
    if set(above) == set(PAPER_TOP):
        return ours, n, REPRODUCED, f"exactly the paper's three exceed 0.5%{left}"
    if len(hit) >= 2:
        return ours, n, PARTLY, (f"{len(hit)} of the paper's three exceed 0.5%, with {len(above) - len(hit)} "
                                 f"other(s){left}")
    return ours, n, NOT_REPRODUCED, f"{len(hit)} of the paper's three exceed 0.5%{left}"


def circuits_verdict(c12, all56, t) -> tuple:
    """Circuits 1&2 against all 56 (Figs 14, 18), paired over the datasets that have both."""
    both = np.isfinite(c12) & np.isfinite(all56)
    c12, all56 = c12[both], all56[both]
    if not both.any():
        return "—", 0, NOT_TESTABLE, "n = 0: no dataset with the ∫CoT of both (too few steady gaits)"
    ours = f"1&2 {_ms(c12)} vs all {_ms(all56)}"
    n, gap = len(c12), float(c12.mean() - all56.mean())
    span = _over(t)
    if c12.mean() >= 1:
        return ours, n, NOT_REPRODUCED, f"circuits 1&2 do not lower ∫CoT; {span}"
    if gap <= MATCH_TOL:
        return ours, n, REPRODUCED, f"1&2 − all = {gap:+.4f} ≤ {MATCH_TOL}; {span}"
    return ours, n, PARTLY, f"1&2 lower ∫CoT, but by {gap:.4f} less than all 56 (> {MATCH_TOL}); {span}"


def check_circuits(name):
    """Fig 14 from table ``name``: the script's way (fig14_circuits, the published numbers') or
    the text's (fig14_circuits_text: gaits missing their target by more than max_miss left out)."""
    def check(tables, ctx):
        t, out = _figure_table(tables, ctx, name)
        if t is None:
            return out
        by = {r["variant"]: _per_dataset(r, "rel_dataset") for _, r in t.iterrows()}
        if "circuits12" not in by or "all" not in by:
            return "—", 0, NOT_TESTABLE, "no circuits12 or all row"
        return circuits_verdict(by["circuits12"], by["all"], t)
    return check


def check_robustness(cond):
    def check(tables, ctx):
        if not ctx.has_datasets:
            return "—", 0, NOT_APPLICABLE, "the paper's own modulators: only normal dataset 1's are published"
        t = _table(tables, "fig18_robustness", cond)
        if t is None:
            return "—", 0, NOT_TESTABLE, f"not yet run: no {cond} rows in fig18_robustness.csv"
        by = {r["key"]: _per_dataset(r, "rel_dataset") for _, r in t.iterrows()}
        return circuits_verdict(by.get("circuits12", np.array([])), by.get("all", np.array([])), t)
    return check


# ---------------------------------------------------------------- Figs 8, 9 and 15-17
# The figures draw the first dataset's runs (docs/protocol.md §4); the tables hold every dataset's
# (column ``dataset``; a table without it is one dataset's), so these verdicts rest on n = datasets.
def _by_dataset(t):
    """{dataset: rows} of a figure-run table."""
    if "dataset" not in t.columns:
        return {1: t}
    return {int(d): g for d, g in t.groupby("dataset", sort=True)}


def _each(values: dict, fmt) -> str:
    """The per-dataset values, e.g. "dataset 1 -9.9%, 2 -3.1%, 3 -5.0%"."""
    return "dataset " + ", ".join(f"{d} {fmt(v)}" for d, v in values.items())


def check_energy(tables, ctx):
    """The mean change over datasets of HFL, GLU and HAM's energy with circuits 1&2 (Fig 15)."""
    t, out = _figure_table(tables, ctx, "fig15_muscle_energy")
    if t is None:
        return out
    change = {}
    for d, g in _by_dataset(t).items():
        e = g.set_index("muscle")
        if {"HFL", "GLU", "HAM"} <= set(e.index) and not e.loc[["HFL", "GLU", "HAM"], "A1"].isna().any():
            change[d] = {m: float(e.loc[m, "circuits12_minus_A1"] / e.loc[m, "A1"]) for m in ("HFL", "GLU", "HAM")}
    if not change:
        return "—", 0, NOT_TESTABLE, "no energy of HFL, GLU and HAM"
    mean = {m: float(np.mean([c[m] for c in change.values()])) for m in ("HFL", "GLU", "HAM")}
    ours = "; ".join(f"{m} {_ms([c[m] for c in change.values()], 1, 100, '%')} ("
                     + _each({d: c[m] for d, c in change.items()}, lambda x: f"{100 * x:+.1f}%") + ")"
                     for m in mean)
    v = float(t["v_tar"].iloc[0]) if "v_tar" in t else np.nan
    at = f" (at v_tar = {v:g} m/s{'' if v == 1.0 else ', the paper 1.0'}"
    if "work_factor" in t:
        at += f"; work × {float(t['work_factor'].iloc[0]):g}, start {float(t['start_target'].iloc[0]):g} m/s"
    at += ")"
    n = len(change)
    if all(c <= -DROP_TOL for c in mean.values()):
        return ours, n, REPRODUCED, f"the mean of all three at least {DROP_TOL:.0%} lower{at}"
    if mean["HFL"] <= -DROP_TOL:
        return ours, n, PARTLY, f"the mean of HFL at least {DROP_TOL:.0%} lower, not of GLU and HAM both{at}"
    return ours, n, NOT_REPRODUCED, f"the mean of HFL not {DROP_TOL:.0%} lower{at}"


def check_swing(tables, ctx):
    """The mean change over datasets of the HFL's mean stimulation in swing (Fig 17)."""
    t, out = _figure_table(tables, ctx, "fig17_hfl_swing")
    if t is None:
        return out
    change = {}
    for d, g in _by_dataset(t).items():
        u = g.set_index("variant")["mean_u_HFL_swing"]
        if {"A1", "circuits12"} <= set(u.index) and np.isfinite(u[["A1", "circuits12"]]).all():
            change[d] = float(u["circuits12"] / u["A1"] - 1)
    if not change:
        return "—", 0, NOT_TESTABLE, "no complete swing of A = 1 and circuits 1&2"
    m = float(np.mean(list(change.values())))
    ours = (f"mean u in swing {_ms(list(change.values()), 1, 100, '%')} ("
            + _each(change, lambda x: f"{100 * x:+.1f}%") + ")")
    n = len(change)
    if m <= -DROP_TOL:
        return ours, n, REPRODUCED, f"the mean at least {DROP_TOL:.0%} lower"
    if m < 0:
        return ours, n, PARTLY, f"the mean lower by less than {DROP_TOL:.0%}"
    return ours, n, NOT_REPRODUCED, "the mean not lower"


def _correlation(tables, ctx, variables):
    t, out = _figure_table(tables, ctx, "fig08_correlation")
    if t is None:
        return None, out
    t = t[t["steady"].astype(bool) & t["variable"].isin(variables) & t["R"].notna()]
    if not len(t):
        return None, ("—", 0, NOT_TESTABLE, "n = 0: no steady gait with a complete cycle")
    by = _by_dataset(t)
    speeds = {d: sorted(g["speed"].unique()) for d, g in by.items()}
    odd = {d: v for d, v in speeds.items() if v != list(PAPER_FIG8_SPEEDS)}
    note = ("" if not odd else " (" + "; ".join(f"dataset {d} at {_speeds(v)} m/s" for d, v in odd.items())
            + ", the paper's 0.9, 1.25, 1.6)")
    return (t, by, note), None


def check_hip_knee(tables, ctx):
    got, out = _correlation(tables, ctx, ("hip", "knee"))
    if got is None:
        return out
    t, by, note = got
    lo = t.groupby("variable")["R"].min()
    ours = (", ".join(f"{v} R ≥ {r:.3f}" for v, r in lo.items()) + " ("
            + _each({d: g["R"].min() for d, g in by.items()}, lambda x: f"≥ {x:.3f}") + ")")
    n = len(by)
    if (lo > R_HIGH).all() and len(lo) == 2:
        return ours, n, REPRODUCED, f"R > {R_HIGH} at every speed of every dataset{note}"
    if (lo > R_PARTLY).all():
        return ours, n, PARTLY, f"R > {R_PARTLY}, not > {R_HIGH} everywhere{note}"
    return ours, n, NOT_REPRODUCED, f"R ≤ {R_PARTLY} somewhere{note}"


def check_ankle(tables, ctx):
    got, out = _correlation(tables, ctx, ("ankle",))
    if got is None:
        return out
    t, by, note = got
    worst = float(t["R"].abs().max())
    ours = "ankle R " + _each({d: list(g["R"]) for d, g in by.items()},
                              lambda rs: " ".join(f"{r:+.2f}" for r in rs))
    n = len(by)
    if worst <= R_NEAR_ZERO:
        return ours, n, REPRODUCED, f"|R| ≤ {R_NEAR_ZERO} at every speed of every dataset{note}"
    if worst <= R_NEAR_ZERO_PARTLY:
        return ours, n, PARTLY, f"|R| ≤ {R_NEAR_ZERO_PARTLY}, not ≤ {R_NEAR_ZERO}{note}"
    return ours, n, NOT_REPRODUCED, f"|R| > {R_NEAR_ZERO_PARTLY} somewhere{note}"


def check_grf(tables, ctx):
    got, out = _correlation(tables, ctx, ("grf_z", "grf_x"))
    if got is None:
        return out
    t, by, note = got
    pos = int((t["R"] > 0).sum())
    ours = (f"{pos} of {len(t)} GRF R > 0 (min {t['R'].min():+.2f}; "
            + _each({d: g["R"].min() for d, g in by.items()}, lambda x: f"min {x:+.2f}") + ")")
    n = len(by)
    if pos == len(t):
        return ours, n, REPRODUCED, f"every GRF R positive{note}"
    if pos > len(t) / 2:
        return ours, n, PARTLY, f"most GRF R positive{note}"
    return ours, n, NOT_REPRODUCED, f"most GRF R not positive{note}"


def check_tracking(tables, ctx):
    """Fig 9 for every dataset's modulator: each schedule walked to its end within the tolerance."""
    t, out = _figure_table(tables, ctx, "fig09_tracking")
    if t is None:
        return out
    # the paper's measure (against a 1 s moving average) where the table has it, else the strides'
    rms_col, lag_col, against = (("rms_error_ma1s", "lag_ma1s", "against the 1 s average")
                                 if "rms_error_ma1s" in t else ("rms_error", "lag_s", "of the strides"))
    by = _by_dataset(t)
    parts, good, walked, runs = [], 0, 0, 0
    for d, g in by.items():
        each = []
        for (name, (rms0, lag0)), (_, r) in zip(PAPER_TRACKING.items(), g.sort_values("schedule").iterrows()):
            runs += 1
            if not bool(r["steady"]):
                each.append(f"({name}) {r['status']} at {float(r['walked_s']):.1f} s")
                continue
            walked += 1
            retried = (f" (retry, attempt {int(r['attempts'])})"
                       if "attempts" in r and pd.notna(r["attempts"]) and int(r["attempts"]) > 1 else "")
            each.append(f"({name}) RMS {float(r[rms_col]):.3f} m/s, lag {float(r[lag_col]):.3f} s{retried}")
            good += abs(r[rms_col] - rms0) <= TRACK_RMS_TOL and abs(r[lag_col] - lag0) <= TRACK_LAG_TOL
        parts.append((f"dataset {d}: " if "dataset" in t else "") + "; ".join(each))
    ours, tol = " — ".join(parts), f"RMS ± {TRACK_RMS_TOL} m/s, lag ± {TRACK_LAG_TOL} s {against}"
    n = len(by)
    if good == runs:
        return ours, n, REPRODUCED, f"every schedule of every dataset walked to the end, within {tol}"
    if good:
        return ours, n, PARTLY, f"{good} of {runs} schedules walked to the end within {tol}"
    return ours, n, NOT_REPRODUCED, (f"no schedule within {tol} ({walked} of {runs} walked to the end)"
                                     if walked else f"all {runs} schedules fell")


# ---------------------------------------------------------------- the claims
FIG10, FIG12, FIG14, FIG14_TEXT, FIG18 = ("fig10_relative_integrated_cot", "fig12_substitution_ranking",
                                          "fig14_circuits", "fig14_circuits_text", "fig18_robustness")
LOO_PREFIX = "loo_"
"""The leave-one-target-out twin of a ∫CoT table (reflexlib.analysis.leave_one_out)."""
def _circ(cond):
    (c, cs), (a, s) = PAPER_CIRCUITS[cond]
    return f"1&2 {c:.5f} ± {cs:.5f} vs all {a:.5f} ± {s:.5f}"


def _per_target_paper() -> str:
    parts = []
    for chain in ("down", "up"):
        ts = [t for c, t in PAPER_PER_TARGET if c == chain]
        fr = [PAPER_PER_TARGET[chain, t][0] for t in ts]
        parts.append(f"{100 * min(fr):.1f}–{100 * max(fr):.1f}% {chain} {ts[0]:.1f}→{ts[-1]:.1f}")
    return "normal 1: " + ", ".join(parts)


CLAIMS = (
    Claim("samples", "Fig 6", "walking samples per dataset", "51,053 / 49,171 / 52,822 (n = 3)", check_samples,
          gaits=False),
    Claim("first_target", "Fig 6, S1", "walking fraction of the first target (1.3 up, 1.2 down)",
          "39.3 / 42.9 / 40.7% up, 42.6 / 37.3% down", check_first_target, gaits=False),
    Claim("per_target", "Fig 6, S1", "walking fraction per target (17 targets, both chains)",
          _per_target_paper(), check_per_target, gaits=False),
    Claim("span", "Fig 6", "speed span of the samples", "0.565–1.691, 0.580–1.634, 0.563–1.615 m/s", check_span,
          gaits=False),
    Claim("steady", "Fig 10", "generated gaits steady at every target 0.75–1.6 for every A",
          "all steady (n = 3)", check_steady),
    Claim("speed_error", "Fig 10", "measured speed near the target", "within about 0.04 m/s", check_speed_error),
    Claim("cot_range", "Fig 10", "CoT of the generated gaits", "about 0.44–0.57", check_cot_range),
    Claim("falls_with_A", "Fig 10", "relative ∫CoT falls as A grows",
          "0.99685, 0.99493, 0.99283, 0.99105 at A = 10, 10², 10⁴, 10⁶", check_falls_with_A,
          table=FIG10),
    Claim("rel_A1e6", "Fig 10", "relative ∫CoT at A = 10⁶ (about −1%)", "0.99105 ± 0.00286 (n = 3)", check_rel_Amax,
          table=FIG10),
    Claim("top_parameters", "Figs 11–12", "only G_HFL, l_off_HAM, theta_ref move ∫CoT by > 0.5%",
          "G_HFL 1.12%, l_off_HAM 0.89%, theta_ref 0.71% (n = 3)", check_top_parameters, table=FIG12),
    Claim("circuits", "Fig 14", "circuits 1&2 as good as all 56 (the script's way)", _circ("normal") + " (n = 3)",
          check_circuits(FIG14), table=FIG14),
    Claim("circuits_text", "Fig 14", "circuits 1&2 as good as all 56 (the text's way: gaits off the target "
          "by > 0.05 m/s left out)", _circ("normal") + " (n = 3; the script's)", check_circuits(FIG14_TEXT),
          table=FIG14_TEXT),
    Claim("energy", "Fig 15", "HFL, GLU and HAM spend less energy with circuits 1&2",
          "reduced (1.0 m/s, 30 m)", check_energy),
    Claim("swing", "Fig 17", "HFL stimulation in swing drops with circuits 1&2", "drops", check_swing),
    Claim("hip_knee", "Fig 8", "hip and knee R against human data", "R > 0.94 at 0.9, 1.25, 1.6 m/s", check_hip_knee),
    Claim("ankle", "Fig 8", "ankle R against human data", "near 0", check_ankle),
    Claim("grf", "Fig 8", "GRF R against human data", "positive", check_grf),
    Claim("tracking", "Fig 9", "speed control (a) 0.75→1.6→0.75, (b) 1.2→…→1.3",
          "RMS 0.034 / 0.028 m/s, lag 0.25 / 0.275 s", check_tracking),
    *(Claim(f"robust_{c}", "Fig 18", f"{c.replace('_', ' ')}: circuits 1&2 comparable to all 56",
            _circ(c) + " (n = 2)", check_robustness(c), table=FIG18, condition=c)
      for c in ("short_body", "double_delay", "other_cost")),
)


def leave_one_out_verdicts(claim: Claim, tables: Mapping, ctx: Context) -> pd.DataFrame | None:
    """The claim's verdict with each single target of each dataset left out of every fit (beyond
    the paper; no new simulation): its table replaced by each block of its ``loo_`` twin. One row
    per omission (``omit_dataset``, ``omit_target``, ``ours``, ``verdict``); None without a twin."""
    loo = tables.get(LOO_PREFIX + claim.table) if claim.table else None
    if loo is None or not len(loo):
        return None
    if claim.condition is not None and "condition" in loo.columns:
        loo = loo[loo["condition"] == claim.condition]
    rows = []
    for (d, t), block in loo.groupby(["omit_dataset", "omit_target"], sort=False):
        ours, _, verdict, _ = claim.check({**tables, claim.table: block.drop(columns=["omit_dataset", "omit_target"])},
                                          ctx)
        rows.append(dict(omit_dataset=d, omit_target=float(t), ours=ours, verdict=verdict))
    return pd.DataFrame(rows) if rows else None


def survival(verdict: str, loo: pd.DataFrame | None) -> str:
    """Whether a verdict survives every single omission, as the claims table says it."""
    if loo is None or verdict in (NOT_TESTABLE, NOT_APPLICABLE):
        return "—"
    moved = loo[loo["verdict"] != verdict]
    if not len(moved):
        return f"survives all {len(loo)} omissions"
    return (f"{len(moved)} of {len(loo)} omissions move it: "
            + "; ".join(f"without {r.omit_target:g} of dataset {r.omit_dataset}: {r.verdict}"
                        for r in moved.head(4).itertuples()) + (" …" if len(moved) > 4 else ""))


def verdicts(tables: Mapping[str, pd.DataFrame | None], ctx: Context = Context()) -> pd.DataFrame:
    """One row per claim of :data:`CLAIMS`: figure, claim, paper, ours, n, verdict, why, the
    ∫CoT table's recorded rule (``rule``) and whether the verdict survives leaving out any single
    target (``loo``, :func:`leave_one_out_verdicts`). A claim on generated gaits made with another
    protocol than the paper's is not testable (ours shown)."""
    rows = []
    for c in CLAIMS:
        ours, n, verdict, why = c.check(tables, ctx)
        assert verdict in VERDICTS, verdict
        if c.gaits and ctx.protocol and verdict in (REPRODUCED, PARTLY, NOT_REPRODUCED):
            verdict, why = NOT_TESTABLE, f"{ctx.protocol}; else {verdict}: {why}"
        t = tables.get(c.table) if c.table else None
        rule = str(t["rule"].iloc[0]) if t is not None and "rule" in t.columns and len(t) else ""
        rows.append(dict(key=c.key, figure=c.figure, claim=c.claim, paper=c.paper,
                         ours="—" if ours is None else ours, n=int(n), verdict=verdict, why=why,
                         loo=survival(verdict, leave_one_out_verdicts(c, tables, ctx)), rule=rule))
    return pd.DataFrame(rows)
