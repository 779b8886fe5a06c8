"""Speed tracking (Fig 9; docs/protocol.md §3 "Speed control (Fig 9)"): how closely and how late a
walk's speed follows its scheduled target.

Measured, as the published numbers are, against a centred 1 s moving average of the instantaneous
v_x (:func:`moving_average_tracking`); the stride-averaged speed (:func:`stride_speeds`,
:func:`tracking_lag`) is ours, shown beside it.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .cycles import gait_cycles

__all__ = ["stride_speeds", "tracking_lag", "moving_average_tracking"]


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
