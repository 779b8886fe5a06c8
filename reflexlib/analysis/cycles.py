"""Gait cycles from per-step traces (Figs 8, 15–17; docs/protocol.md §4): the stance/swing sequence
without contact chatter, heel strike to heel strike, the mean and std over cycles, and the swing
profiles of Fig 17.

Traces are DataFrames with the columns of :data:`reflexlib.physics.trace.TRACE_COLUMNS`; cycle
percentages run 0..100 %; mean ± std over cycles uses ``ddof=0`` (a keyword).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["MIN_PHASE", "stance_phases", "gait_cycles", "cycle_average", "swing_profile"]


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
