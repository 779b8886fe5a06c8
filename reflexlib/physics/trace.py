"""The per-step trace of a gait: its columns, in one place (what sim writes, render and analysis read).

A trace (``GaitResult.trace``) has one row per recorded control step and the columns
:data:`TRACE_COLUMNS`: ``time`` (s), ``target`` (the speed the parameters were evaluated at, m/s),
``vx`` (m/s), the full qpos by name (:data:`QPOS_COLUMNS`: ``x``, ``z``, ``torso`` and each leg's
joints), the ground reaction per foot in body weights (``grf_x_r`` …), the stance flags, per
muscle and leg the stimulation ``u_*``, the normalised force ``F_*`` and the metabolic rate
``power_*`` (W, without the basal rate), and ``power_total`` (W, with it). The column indices
below (:data:`COLUMN` and the group starts) are what :func:`reflexlib.physics.sim.write_trace` writes to.
"""
from __future__ import annotations

from .model import LEG_JOINTS
from .muscles import LEGS, MUSCLES

__all__ = ["TRACE_COLUMNS", "QPOS_COLUMNS", "N_TRACE", "COLUMN"]

#: Trace columns that together are the full qpos, in qpos order (for rendering a trace).
QPOS_COLUMNS = ("x", "z", "torso") + tuple(f"{j}_{s}" for s in LEGS for j in LEG_JOINTS)

TRACE_COLUMNS = tuple(
    ["time", "target", "vx"]
    + list(QPOS_COLUMNS)
    + [f"grf_{a}_{s}" for s in LEGS for a in ("x", "z")]   # ground reaction, body weights
    + [f"stance_{s}" for s in LEGS]
    + [f"u_{m}_{s}" for s in LEGS for m in MUSCLES]
    + [f"F_{m}_{s}" for s in LEGS for m in MUSCLES]
    + [f"power_{m}_{s}" for s in LEGS for m in MUSCLES]
    + ["power_total"])
N_TRACE = len(TRACE_COLUMNS)
#: Column index by name.
COLUMN = {c: i for i, c in enumerate(TRACE_COLUMNS)}

# Where each group starts (compiled code writes by these indices).
TIME, TARGET, VX, X, Z, TORSO = (COLUMN[c] for c in ("time", "target", "vx", "x", "z", "torso"))
JOINTS = COLUMN[f"{LEG_JOINTS[0]}_{LEGS[0]}"]            # leg j, joint k at JOINTS + j·len(LEG_JOINTS) + k
GRF = COLUMN[f"grf_x_{LEGS[0]}"]                          # leg j: x at GRF + 2j, z at GRF + 2j + 1
STANCE = COLUMN[f"stance_{LEGS[0]}"]
STIMULATION = COLUMN[f"u_{MUSCLES[0]}_{LEGS[0]}"]         # actuator i at STIMULATION + i
FORCE = COLUMN[f"F_{MUSCLES[0]}_{LEGS[0]}"]
POWER = COLUMN[f"power_{MUSCLES[0]}_{LEGS[0]}"]
POWER_TOTAL = COLUMN["power_total"]
