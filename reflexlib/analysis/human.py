"""Human reference data and the comparison of Fig 8 (Schwartz et al. 2008; docs/protocol.md §4 "Fig
8"): the spreadsheet as a tidy table, the paper's cross-correlation R, and the model's joint
coordinates as clinical angles.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

__all__ = [
    "HUMAN_GROUP_SPEEDS", "HUMAN_VARIABLES", "read_human_gait", "cross_correlation",
    "model_to_clinical_angles",
]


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
