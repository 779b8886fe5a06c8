"""The numbers behind the figures: CoT curves, ∫CoT, substitution rankings, gait cycles, human data.

Pure functions over plain tables; no simulation here (docs/protocol.md §3–§4). Gait results are tables
with columns ``target, steady, speed, cot`` (one row per generated gait) plus key columns such as
``A``, ``param`` or ``dataset``. Per-step traces are DataFrames with the columns of
:data:`reflexlib.physics.trace.TRACE_COLUMNS` (``time``, ``x``, ``stance_r``, ``hip_r``, ``grf_z_r``,
``u_HFL_r``, ``power_HFL_r``, ...).

Conventions (the published scripts', docs/published_numbers.md, unless said otherwise):

* ∫CoT = Σ CoT(v_j)·Δv with v_j = ``np.linspace(v_min, v_max, n)`` (both ends included) and
  Δv = (v_max − v_min)/n, n = 200 (:func:`integrated_cot`, docs/protocol.md §4).
* A relative ∫CoT (Figs 10, 14, 18) is the ratio of the integrals, ∫CoT_A / ∫CoT_1 per dataset.
  (The paper's Fig 10 *bars* are instead the mean of point-wise curve ratios, CoT_A(v)/CoT_1(v)
  over the grid: docs/published_numbers.md gives both; we report the ratio of integrals.)
* mean ± std over datasets uses ``np.std`` (``ddof=0``) as the published scripts do (n = 2–3;
  the std is NaN for a single dataset);
  mean ± std over gait cycles uses ``ddof=0`` too (a description of the cycles seen). Both are
  keywords.
* A (key, dataset) whose curve cannot be fitted (fewer than 3 usable gaits) gives NaN; ``n``
  counts the finite values.
* Cycle percentages run 0..100 %, also for the human data (the spreadsheet's 0–1 is scaled).
* Speed tracking (Fig 9) is measured against a centred 1 s moving average of the instantaneous
  v_x, as the published numbers are (:func:`moving_average_tracking`); the stride-averaged
  speed (:func:`stride_speeds`, :func:`tracking_lag`) is ours, shown beside it.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = [
    "CotCurve", "cot_curve", "integrated_cot", "relative_integrated_cot", "substitution_ranking",
    "stance_phases", "gait_cycles", "cycle_average", "swing_profile", "muscle_energy", "HUMAN_GROUP_SPEEDS",
    "HUMAN_VARIABLES", "read_human_gait", "cross_correlation", "model_to_clinical_angles",
    "paired_integrals", "rule_table", "rule_range", "point_rule", "table_ranges", "leave_one_out", "ranked",
    "POINT_RULE", "RANGE_GRID", "stride_speeds", "tracking_lag", "moving_average_tracking",
]


# ---- CoT curves and ∫CoT (docs/protocol.md §4) -------------------------------------------------------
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


# ---- gait cycles from per-step traces (Figs 8, 15–17) -------------------------------------------
#: Contact or no-contact runs shorter than this (s) are chatter, not a phase (see stance_phases).
MIN_PHASE = 0.05

def stance_phases(trace: pd.DataFrame, leg: str = "r", min_phase: float = MIN_PHASE) -> np.ndarray:
    """The stance (1) / swing (0) sequence of ``leg`` with contact chatter removed.

    Slow gaits scuff the toe right after toe-off: contact flickers for 1–4 control steps, which
    would count as extra heel strikes and split one gait cycle into a stance piece, a few 10-ms
    pieces and a swing piece. Every contact or no-contact run shorter than ``min_phase`` seconds
    (but the last) joins the run before it; ``min_phase=0`` gives the raw contact sequence.
    """
    st = (trace[f"stance_{leg}"].to_numpy() > 0.5).astype(np.int8)
    t = trace["time"].to_numpy(float)
    if min_phase <= 0 or len(t) < 3:
        return st
    k = max(1, int(round(min_phase / float(np.median(np.diff(t))))))
    starts = np.r_[0, np.flatnonzero(np.diff(st)) + 1]
    ends = np.r_[starts[1:], len(st)]
    clean, prev = st.copy(), None
    for a, b in zip(starts, ends):
        if prev is not None and b - a < k and b < len(st):
            clean[a:b] = prev              # too short: the previous phase goes on
        else:
            prev = clean[a]
    return clean


def gait_cycles(trace: pd.DataFrame, leg: str = "r", min_phase: float = MIN_PHASE) -> pd.DataFrame:
    """Gait cycles of one leg: heel strike (stance 0→1) to the next heel strike.

    Phases come from :func:`stance_phases` (contact chatter shorter than ``min_phase`` s removed).
    One row per complete cycle: ``start``/``end`` (positional rows of the two strikes),
    ``t_start``, ``t_end``, ``duration`` (s), ``toe_off`` (first row with stance 1→0 inside the
    cycle) and ``stance_pct``: its time as % of the cycle (NaN without a toe-off).
    """
    st = stance_phases(trace, leg, min_phase)
    t = trace["time"].to_numpy(float)
    d = np.diff(st)
    strikes, offs = np.flatnonzero(d == 1) + 1, np.flatnonzero(d == -1) + 1
    rows = []
    for a, b in zip(strikes[:-1], strikes[1:]):
        off = offs[(offs > a) & (offs < b)]
        o = int(off[0]) if len(off) else -1
        pct = 100 * (t[o] - t[a]) / (t[b] - t[a]) if o >= 0 else np.nan
        rows.append((int(a), int(b), t[a], t[b], t[b] - t[a], o, pct))
    return pd.DataFrame(rows, columns=["start", "end", "t_start", "t_end", "duration", "toe_off",
                                       "stance_pct"])


# ---- speed tracking (Fig 9) -----------------------------------------------------------------------
def stride_speeds(trace: pd.DataFrame, t_start: float, leg: str = "r") -> pd.DataFrame:
    """One row per gait cycle of ``leg`` (:func:`gait_cycles`) that starts at or after
    ``t_start``: ``t_mid`` (the cycle's mid time), ``speed`` (mean v_x over the cycle) and
    ``target`` (mean of the trace's ``target``, the speed the parameters were evaluated at)."""
    cyc = gait_cycles(trace, leg)
    vx, tgt, t = (trace[c].to_numpy(float) for c in ("vx", "target", "time"))
    rows = [dict(t_mid=0.5 * (t[a] + t[b]), speed=vx[a:b].mean(), target=tgt[a:b].mean())
            for a, b in zip(cyc["start"], cyc["end"]) if t[a] >= t_start and b > a]
    return pd.DataFrame(rows, columns=["t_mid", "speed", "target"])


def _best_shift(speed, target, dt, lags):
    """The shift τ (a multiple of the grid step ``dt``, within ``lags``) maximising the Pearson
    correlation between target(t) and speed(t + τ), both on one grid; NaN on the edge of the
    range (no peak) or without variation."""
    m = len(speed)
    best, best_r = np.nan, -np.inf
    for k in range(int(round(lags[0] / dt)), int(round(lags[1] / dt)) + 1):
        if m - abs(k) < 20:                # too little overlap left
            continue
        a, b = (target[:m - k], speed[k:]) if k >= 0 else (target[-k:], speed[:m + k])
        if np.std(a) == 0 or np.std(b) == 0:
            continue
        r = np.corrcoef(a, b)[0, 1]
        if r > best_r:
            best, best_r = k * dt, r
    if np.isfinite(best) and min(abs(best - lags[0]), abs(best - lags[1])) < dt / 2:
        return np.nan
    return best


def tracking_lag(trace: pd.DataFrame, strides: pd.DataFrame, grid: float = 0.05,
                 lags=(-2.0, 10.0)) -> float:
    """How long the stride-averaged speed trails the target (s): the shift maximising their
    correlation, both on a ``grid`` s grid (speed linearly interpolated between stride mid
    times). NaN with fewer than 3 strides or 5 s of them, or without a peak inside ``lags``."""
    if len(strides) < 3 or strides["t_mid"].iloc[-1] - strides["t_mid"].iloc[0] < 5.0:
        return np.nan
    tg = np.arange(strides["t_mid"].iloc[0], strides["t_mid"].iloc[-1], grid)
    sp = np.interp(tg, strides["t_mid"], strides["speed"])
    tt = np.interp(tg, trace["time"], trace["target"])
    return _best_shift(sp, tt, grid, lags)


def moving_average_tracking(trace: pd.DataFrame, t_start: float, window: float = 1.0,
                            lags=(-2.0, 10.0)) -> dict:
    """Fig 9's numbers as the published ones are measured: against a centred ``window``-s moving
    average of the instantaneous v_x, over the trace rows from ``t_start`` on where the average
    is defined. ``rms``: RMS of (average − target) at zero shift, m/s; ``lag``: the shift
    maximising the correlation of the target and the average (s, on the trace's grid);
    ``within_stride_std``: std of (v_x − average), the oscillation within a stride (published
    0.15–0.19 m/s). NaN for all three with less than 5 s of averaged rows."""
    t, vx, tgt = (trace[c].to_numpy(float) for c in ("time", "vx", "target"))
    none = dict(rms=np.nan, lag=np.nan, within_stride_std=np.nan)
    if len(t) < 2:
        return none
    dt = float(np.median(np.diff(t)))
    ma = pd.Series(vx).rolling(max(1, int(round(window / dt))), center=True).mean().to_numpy()
    keep = (t >= t_start) & np.isfinite(ma)
    if keep.sum() < 2 or t[keep][-1] - t[keep][0] < 5.0:
        return none
    vx, tgt, ma = vx[keep], tgt[keep], ma[keep]
    return dict(rms=float(np.sqrt(np.mean((ma - tgt) ** 2))), lag=float(_best_shift(ma, tgt, dt, lags)),
                within_stride_std=float(np.std(vx - ma)))


def _resample(t, y, t0, t1, n):
    return np.interp(np.linspace(t0, t1, n), t, y)


def _average(segments, t, trace, columns, n, ddof, name="pct"):
    out = {name: np.linspace(0, 100, n)}
    for c in columns:
        y = trace[c].to_numpy(float)
        curves = np.array([_resample(t[a:b + 1], y[a:b + 1], t[a], t[b], n) for a, b in segments])
        curves = curves.reshape(len(segments), n)
        out[f"{c}_mean"] = curves.mean(axis=0) if len(curves) else np.full(n, np.nan)
        out[f"{c}_std"] = (curves.std(axis=0, ddof=ddof) if len(curves) > ddof
                           else np.full(n, np.nan))
    return pd.DataFrame(out)


def cycle_average(trace: pd.DataFrame, columns, leg: str = "r", n: int = 101,
                  ddof: int = 0, min_phase: float = MIN_PHASE) -> pd.DataFrame:
    """Mean and std over the gait cycles of ``leg`` (Figs 8, 16): each cycle is linearly resampled
    in time to ``n`` points over 0..100 %. Columns ``pct``, ``<col>_mean``, ``<col>_std``;
    ``attrs["n_cycles"]`` and ``attrs["stance_pct"]`` (mean stance-to-swing moment, %)."""
    columns = [columns] if isinstance(columns, str) else list(columns)
    cyc = gait_cycles(trace, leg, min_phase)
    t = trace["time"].to_numpy(float)
    out = _average(list(zip(cyc["start"], cyc["end"])), t, trace, columns, n, ddof)
    out.attrs.update(n_cycles=len(cyc), stance_pct=float(cyc["stance_pct"].mean()))
    return out


def swing_profile(trace: pd.DataFrame, column: str, leg: str = "r", n: int = 100,
                  ddof: int = 0, min_phase: float = MIN_PHASE) -> pd.DataFrame:
    """``column`` over the swing phases of ``leg`` only (Fig 17: u_HFL in swing): each complete
    swing, from toe-off (the first row with stance 0) to the last row before the next heel
    strike (so every sample is swing), resampled to ``n`` points over 0..100 % of swing and averaged.
    Columns ``pct``, ``mean``,
    ``std``; ``attrs["n_swings"]``. Phases as in :func:`stance_phases`."""
    st = stance_phases(trace, leg, min_phase).astype(int)
    d = np.diff(st)
    offs, strikes = np.flatnonzero(d == -1) + 1, np.flatnonzero(d == 1) + 1
    segs = [(int(o), int(strikes[strikes > o][0]) - 1) for o in offs if (strikes > o + 1).any()]
    out = _average(segs, trace["time"].to_numpy(float), trace, [column], n, ddof)
    out = out.rename(columns={f"{column}_mean": "mean", f"{column}_std": "std"})
    out.attrs["n_swings"] = len(segs)
    return out


def muscle_energy(trace: pd.DataFrame, distance_window=None, work_factor: float | None = None) -> pd.Series:
    """Metabolic energy per muscle, J (Fig 15): Σ power·dt over the rows, both legs summed.

    Each row holds the power of the control step that ends at ``time``, so dt is the backward
    difference of ``time`` (the first row takes the second's). ``distance_window=(x0, x1)`` keeps
    rows with x0 < ``x`` ≤ x1 (the paper's 30 m walk: the 20–50 m measuring window, §3).
    ``work_factor`` weighs the shortening work by that factor instead of the cost's 1.25
    (:data:`reflexlib.physics.energy.WORK_FACTOR`): the published Fig 15 script's per-muscle energy has
    none (1). It needs the trace's ``work_<M>_<leg>`` columns (the work term with the 1.25,
    W; :func:`reflexlib.modulator.figure_runs.shortening_work`); None keeps the power as it is.
    """
    from .physics.energy import WORK_FACTOR
    t = trace["time"].to_numpy(float)
    if len(t) < 2:
        raise ValueError("muscle_energy needs at least two rows")
    dt = np.diff(t, prepend=2 * t[0] - t[1])
    keep = np.ones(len(t), dtype=bool)
    if distance_window is not None:
        x = trace["x"].to_numpy(float)
        keep = (x > distance_window[0]) & (x <= distance_window[1])
    energy = {}
    for c in trace.columns:
        if c.startswith("power_") and c.count("_") == 2:      # power_<M>_<leg>
            m = c.split("_")[1]
            p = trace[c].to_numpy(float)
            if work_factor is not None:
                w = f"work{c[len('power'):]}"
                if w not in trace.columns:
                    raise ValueError(f"work_factor needs the trace's {w} column (figure_runs.shortening_work)")
                p = p - (1 - float(work_factor) / WORK_FACTOR) * trace[w].to_numpy(float)
            e = float(np.sum(p[keep] * dt[keep]))
            energy[m] = energy.get(m, 0.0) + e
    return pd.Series(energy, name="energy_J")


# ---- human reference data (Fig 8; Schwartz et al. 2008) -----------------------------------------
#: The human speed groups compared with the model, m/s for this 0.9 m leg (docs/protocol.md, Fig 8).
HUMAN_GROUP_SPEEDS = {"slow": 0.9, "free": 1.25, "fast": 1.6}
#: canonical name → (sheet, variable in column A); angles in degrees, forces in body weights.
HUMAN_VARIABLES = {
    "hip": ("Joint Rotations", "Hip Flex/Extension"),
    "knee": ("Joint Rotations", "Knee Flex/Extension"),
    "ankle": ("Joint Rotations", "Ankle Dorsi/Plantarflexion"),
    "grf_x": ("Ground Reaction Forces", "Anterior/Posterior"),
    "grf_z": ("Ground Reaction Forces", "Vertical"),
}
_GROUPS = ("very slow", "slow", "free", "fast", "very fast")   # columns C:E, F:H, ..., O:Q


def read_human_gait(path) -> pd.DataFrame:
    """Human gait curves of Schwartz et al. 2008 as a tidy table (Fig 8, docs/protocol.md §4).

    Columns ``variable`` (keys of :data:`HUMAN_VARIABLES`), ``group`` (very slow … very fast),
    ``pct`` (0..100 %), ``lo``, ``mean``, ``hi`` (mean ∓ 1 s.d.; lo = min and hi = max of the two
    s.d. columns, since their labels are swapped in the vertical GRF block). 51 points per variable
    and group. ``attrs["foot_off"]``: ipsilateral foot off per group, % of cycle ("Cycle Events").
    Raises FileNotFoundError when ``path`` is None or missing.
    """
    if path is None or not Path(path).is_file():
        raise FileNotFoundError(f"Schwartz et al. 2008 gait spreadsheet not found: {path!r} "
                                "(configure the path to schwartz2008_gait.xls)")
    import xlrd   # read directly: pandas' xlrd engine is deprecated

    book = xlrd.open_workbook(str(path))
    sheets = {s.name: pd.DataFrame([s.row_values(r) for r in range(s.nrows)])
              for s in book.sheets() if s.nrows}
    parts = []
    for name, (sheet, var) in HUMAN_VARIABLES.items():
        block = sheets[sheet][sheets[sheet][0] == var]
        if len(block) != 51:
            raise ValueError(f"{sheet!r}/{var!r}: expected 51 rows, found {len(block)}")
        pct = 100 * block[1].to_numpy(float)
        for g, group in enumerate(_GROUPS):
            vals = block[[2 + 3 * g, 3 + 3 * g, 4 + 3 * g]].to_numpy(float)
            parts.append(pd.DataFrame({"variable": name, "group": group, "pct": pct,
                                       "lo": vals[:, [0, 2]].min(axis=1), "mean": vals[:, 1],
                                       "hi": vals[:, [0, 2]].max(axis=1)}))
    out = pd.concat(parts, ignore_index=True)
    ev = sheets["Cycle Events"]
    row = ev[ev[0].astype(str).str.startswith("Ipsilateral Foot Off")]
    if len(row):
        out.attrs["foot_off"] = {g: round(100 * float(row.iloc[0, 1 + 2 * i]), 9)
                                 for i, g in enumerate(_GROUPS)}
    return out


def cross_correlation(a, b) -> float:
    """The paper's R (Fig 8): Pearson correlation of two curves over the same cycle.

    Curves of different lengths are linearly resampled to the longer length over 0..1 of the
    cycle first. NaN when either curve is constant.
    """
    a, b = np.asarray(a, dtype=float).ravel(), np.asarray(b, dtype=float).ravel()
    m = max(len(a), len(b))
    if len(a) < 2 or len(b) < 2:
        raise ValueError("cross_correlation needs curves of at least 2 points")
    a, b = (np.interp(np.linspace(0, 1, m), np.linspace(0, 1, len(y)), y) for y in (a, b))
    a, b = a - a.mean(), b - b.mean()
    den = np.sqrt(np.sum(a * a) * np.sum(b * b))
    return float(np.sum(a * b) / den) if den > 0 else float("nan")


def model_to_clinical_angles(hip=None, knee=None, ankle=None) -> dict:
    """Model joint coordinates (rad, MuJoCo qpos) → clinical angles in degrees (Fig 8).

    All three hinges have axis (0, −1, 0), so a positive angle turns the distal segment forward/up:
    * hip: qpos > 0 = thigh forward = flexion → hip flexion = deg(qpos) (relative to the torso/
      pelvis segment; the human pelvic tilt is not removed);
    * knee: qpos ≤ 0, 0 = straight, negative = flexed → knee flexion = −deg(qpos);
    * ankle: qpos > 0 = toes up; qpos = 0 = foot perpendicular to the shank (clinical neutral)
      → dorsiflexion = deg(qpos).
    Returns a dict with the given joints (``hip``, ``knee``, ``ankle``) as float arrays.
    """
    out = {}
    for name, q, sign in (("hip", hip, 1.0), ("knee", knee, -1.0), ("ankle", ankle, 1.0)):
        if q is not None:
            out[name] = sign * np.degrees(np.asarray(q, dtype=float))
    return out


# ---- which gaits enter a fit, and the ∫CoT tables of notebooks 04, 05 and 06 ---------------------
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
