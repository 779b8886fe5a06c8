"""Metabolic energy per muscle from a per-step trace (Fig 15; docs/objective.md "Energy").
"""
from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["muscle_energy"]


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
    from ..physics.energy import WORK_FACTOR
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
