"""The traced runs that the figures of notebooks 03 and 05 plot (Figs 7-9 and 15-17).

The notebooks only plot: the workflow's rule ``figure_traces`` runs these gaits once
(:func:`figure_runs`), stores each trace as Parquet beside one summary table
(:func:`write_runs`), and the notebooks read them back (:func:`read_runs`), so a plotting tweak
reruns no simulation. The runs of each dataset of the figure condition (the figures draw the
first dataset's, as the protocol's Figs 8, 9 and 15-17; the tables judge every dataset's):

* ``gait_<v>``: the A = 1 modulator's generated gait at each ``figures.fig8_speeds`` v (Figs 7, 8);
* ``speed_control_A``, ``speed_control_B``: Fig 9's schedules, when ``figures.speed_control``
  (with the shifted-window retry of the generated gaits);
* ``fig15_A1``, ``fig15_circuits12``, ``fig15_Amax``: the generated gaits at ``figures.fig15_speed``
  of the A = 1 modulator, of it with circuits 1 and 2 taken from the largest A, and of the
  largest A's (Figs 15-17), started at target ``figures.fig15_start_target`` (the published
  script's 1.21 m/s, not the protocol's 1.251: docs/protocol.md §3), their traces with each muscle's
  shortening work (:func:`shortening_work`) so that Fig 15 can weigh it as the script did.
"""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from ..physics import params as P
from ..physics.energy import WORK_FACTOR
from .live import LiveWalker
from .gait import SPEED_CONTROL_A, SPEED_CONTROL_B, GaitResult, generated_gait, speed_control
from ..physics.model import SENSOR_FORCE, SENSOR_VELOCITY
from ..io.parquet import write_parquet
from ..physics.sim import N_MUSCLES
from ..physics.trace import TRACE_COLUMNS

__all__ = ["run_names", "figure_runs", "write_runs", "read_runs", "shortening_work", "SUMMARY_COLUMNS",
           "WORK_COLUMNS"]

#: The shortening work rate per muscle and leg (W, with the cost's 1.25), in the order of the
#: trace's ``power_*`` columns.
WORK_COLUMNS = [c.replace("power_", "work_", 1) for c in TRACE_COLUMNS
                if c.startswith("power_") and c != "power_total"]

SUMMARY_COLUMNS = ["name", "v_tar", "steady", "speed", "cot", "distance", "steps", "fell_reason",
                   "offset", "attempts"]
SCHEDULES = {"A": SPEED_CONTROL_A, "B": SPEED_CONTROL_B}


def run_names(figures: dict) -> list[str]:
    """The runs' names for the config's ``figures`` section (the rule's outputs follow them)."""
    names = [f"gait_{float(v):g}" for v in figures["fig8_speeds"]]
    if figures["speed_control"]:
        names += [f"speed_control_{k}" for k in SCHEDULES]
    return names + ["fig15_A1", "fig15_circuits12", "fig15_Amax"]


def figure_runs(cond, modulators: dict, figures: dict, *, progress=None) -> dict[str, GaitResult]:
    """Every run of :func:`run_names` with its trace, for condition ``cond``
    (:class:`reflexlib.study.Condition`) and ``modulators`` {A: Modulator} (A = 1 and the largest
    A needed). ``progress(name)`` is called as each run finishes."""
    base, top = modulators[1.0], modulators[cond.A_max]
    kw = dict(setup=cond.setup, protocol=cond.protocol)
    jobs = {f"gait_{float(v):g}": (generated_gait, base, float(v)) for v in figures["fig8_speeds"]}
    if figures["speed_control"]:
        jobs.update({f"speed_control_{k}": (speed_control, base, s) for k, s in SCHEDULES.items()})
    v15 = float(figures["fig15_speed"])
    jobs.update({"fig15_A1": (generated_gait, base, v15),
                 "fig15_circuits12": (generated_gait, base.replace(list(P.CIRCUIT_1 + P.CIRCUIT_2), top), v15),
                 "fig15_Amax": (generated_gait, top, v15)})
    p15 = replace(cond.protocol, start_target=float(figures["fig15_start_target"]))
    out = {}
    for name, (run, mod, arg) in jobs.items():
        if name.startswith("fig15_"):
            g = run(mod, arg, trace=True, setup=cond.setup, protocol=p15)
            work = shortening_work(mod, g, setup=cond.setup, protocol=p15)
            out[name] = replace(g, trace=pd.concat([g.trace, work], axis=1))
        elif run is generated_gait:
            out[name] = run(mod, arg, trace=True, **kw)
        else:   # Fig 9's schedules get the generated gaits' shifted-window retry (gait.speed_control)
            out[name] = run(mod, arg, retry=True, **kw)
        if progress:
            progress(name)
    return out


def shortening_work(modulator, gait: GaitResult, *, setup, protocol) -> pd.DataFrame:
    """Each muscle's shortening work rate W_i = 1.25 F_i |min(v_i, 0)| (W; docs/objective.md) at every
    row of a traced generated gait (``gait``, run with ``setup`` and ``protocol`` at its offset),
    as :data:`WORK_COLUMNS`: the gait is run again one control step at a time
    (:class:`reflexlib.modulator.live.LiveWalker`, the loop of ``gait.run_gait``) and each step's muscle
    force and velocity read from the sensors. The replay must be the run: its per-muscle rates
    equal the trace's ``power_*`` columns, bit for bit, or ValueError."""
    trace = gait.trace
    lw = LiveWalker(modulator, setup=setup, speed=gait.v_tar,
                    protocol=replace(protocol, switch_x=protocol.switch_x + gait.offset))
    sim = lw.walker.sim
    work = np.zeros((len(trace), N_MUSCLES))
    rates = np.zeros((len(trace), N_MUSCLES))
    for j in range(len(trace)):
        lw.tick()
        f = np.abs(sim.sensordata[SENSOR_FORCE:SENSOR_FORCE + N_MUSCLES])
        v = sim.sensordata[SENSOR_VELOCITY:SENSOR_VELOCITY + N_MUSCLES]
        work[j] = WORK_FACTOR * f * np.maximum(-v, 0.0)
        rates[j] = sim.rates
    power = trace[[c.replace("work_", "power_", 1) for c in WORK_COLUMNS]].to_numpy(float)
    if not np.array_equal(rates, power):
        raise ValueError("shortening_work: the replay's rates differ from the trace's: not the same run")
    return pd.DataFrame(work, columns=WORK_COLUMNS, index=trace.index)


def write_runs(runs: dict[str, GaitResult], summary) -> list[Path]:
    """Each run's trace as ``<name>.parquet`` beside ``summary`` (a CSV with
    :data:`SUMMARY_COLUMNS`, one row per run). Returns the files written."""
    summary = Path(summary)
    rows, files = [], []
    for name, g in runs.items():
        f = summary.with_name(f"{name}.parquet")
        write_parquet(g.trace, f)
        files.append(f)
        rows.append(dict(name=name, **{k: getattr(g, k) for k in SUMMARY_COLUMNS[1:]}))
    pd.DataFrame(rows, columns=SUMMARY_COLUMNS).to_csv(summary, index=False)
    return files + [summary]


def read_runs(summary) -> dict[str, GaitResult]:
    """The runs :func:`write_runs` stored, as GaitResults with their traces, by name."""
    summary = Path(summary)
    table = pd.read_csv(summary, keep_default_na=False, na_values={c: [""] for c in SUMMARY_COLUMNS
                                                                   if c != "fell_reason"})
    out = {}
    for r in table.to_dict("records"):
        name = r.pop("name")
        reason = r["fell_reason"] or None
        out[name] = GaitResult(
            v_tar=float(r["v_tar"]), steady=bool(r["steady"]), speed=float(r["speed"]),
            cot=float(r["cot"]), distance=float(r["distance"]), steps=int(r["steps"]),
            fell_reason=reason if reason not in (None, "None", "nan") else None,
            trace=pd.read_parquet(summary.with_name(f"{name}.parquet")),
            offset=float(r["offset"]) if not math.isnan(float(r["offset"])) else 0.0,
            attempts=int(r["attempts"]))
    return out
