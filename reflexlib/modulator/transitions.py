"""Speed transitions: how fast can a modulator P(v) change the walker's speed? (beyond the paper)

The paper changes the target at 0.05 m/s per second (docs/protocol.md §3, Fig 9); people change speed by
1 m/s in under 2 s. This study starts each run from a steady gait at v1 and changes the target to
v2 at a ramp rate from 0.05 m/s² up to an instantaneous step, with one of these ways of applying
P(v) during the change (:data:`STRATEGIES`):

* ``ramp``: the target moves on a linear ramp and all 56 parameters P(target) are re-evaluated
  every control step (the paper's way, without its 0.1 m/s² limiter);
* ``strike``: the same ramp, but the parameters follow it only at heel strikes (either foot;
  stride-synchronised, ``gait.run_gait``'s ``at_strike``);
* ``filter``: the ramp passes through a first-order low-pass filter of time constant
  ``filter_tau`` before P is evaluated (every step);
* ``strike_filter``: the filtered target applied at heel strikes only.

One run (:func:`transition_run`) is a speed-control run (:func:`reflexlib.modulator.gait.speed_control`):
the reference gait walks to ``switch_x``, the generated-gait protocol ramps the target from 1.251
to v1 (0.005 m/s per 10 steps), and v1 is held; the transition starts at a chosen control step
k0 after the switch, from which the target follows the command exactly. The start steps are
``phases`` offsets within one stride: k0 = k_hs + round(i · stride / phases), i = 0 … phases − 1,
where k_hs is the first right heel strike ``lead`` seconds after the switch and ``stride`` the
median right stride, both from a steady run at v1 (:func:`baseline`). The gait is deterministic,
so every run from v1 is the same walk up to its k0.

Measured per run (stride = right heel strike to the next, as in Fig 9; its speed is the mean v_x):

* ``success``: no fall and no stop (docs/objective.md's stop rule) for ``hold`` seconds after the
  target reached v2 (within ``reach_tolerance``; for ``strike`` the speed the parameters were
  evaluated at);
* ``settling_s``: from the start of the change to the mid time of the first stride from which
  every stride speed stays inside v2's *settling band* (NaN if never): v2 ± ``tolerance``,
  widened to the stride speeds the steady gait at v2 itself shows over its baseline, ±
  ``band_margin``. A deliberate widening of the issue's ±0.05 m/s band: the published A = 1
  modulator's own steady gait at 1.6 m/s averages 1.56 m/s and dips to 1.47 m/s for a few
  strides about every 20 (found while building this), so under the plain band it never
  "settles", at any rate. ``settling_strict_s`` is the same with the plain band v2 ± ``tolerance``;
* ``overshoot``: the largest stride speed beyond v2 in the direction of the change (m/s, >= 0);
* ``excess_J``: metabolic energy of the transient's strides (from the one holding the start of
  the change to the first settled one, inclusive) minus what steady walking at each stride's
  speed costs (:func:`steady_power`: the baselines' power, linear in speed between baselines
  ``power_grid`` m/s apart). NaN for a run that does not settle. The baselines' own power
  scatters by about ±1% around any smooth curve, so small values (tens of J) are within noise.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .. import analysis as an
from .gait import GaitProtocol, Schedule, speed_control
from ..io.parallel import process_pool
from ..physics.sim import CONTROL_DT
from ..physics.trial import Setup

__all__ = ["STRATEGIES", "STEP", "TransitionSettings", "baseline", "transition_command", "transition_run",
           "steady_power", "run_study", "summarise", "headline", "RUN_COLUMNS"]

#: The ways of applying P(v) during a change (module docstring).
STRATEGIES = ("ramp", "strike", "filter", "strike_filter")
STEP = "step"                    # the rate of an instantaneous change


def _rate(r) -> float:
    if r == STEP:
        return math.inf
    r = float(r)
    if not r > 0:
        raise ValueError(f"transition rates must be > 0 m/s² or {STEP!r}, got {r}")
    return r


def rate_label(r) -> str:
    return STEP if math.isinf(_rate(r)) else f"{_rate(r):g}"


@dataclass(frozen=True)
class TransitionSettings:
    """The grid and the measures of the study (config.yaml ``transitions:``)."""

    pairs: tuple = ((0.8, 1.2), (1.0, 1.4), (0.8, 1.6))   # each walked v1 → v2 and back
    rates: tuple = (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, STEP)  # m/s²
    strategies: tuple = ("ramp", "strike", "filter")
    phases: int = 5                # start offsets within one stride
    filter_tau: float = 1.0        # s, the first-order filter's time constant
    lead: float = 15.0             # s after the switch before the first start step
    hold: float = 20.0             # s to walk after the target reached v2
    tolerance: float = 0.05        # m/s, settling band around v2
    reach_tolerance: float = 0.01  # m/s, "the target reached v2" (the filter only approaches it)
    baseline_measure: float = 30.0  # s of strides after lead: steady speed, power, speed range
    band_margin: float = 0.01      # m/s beyond the steady gait's own stride speeds (settling band)
    power_grid: float = 0.1        # m/s between the baselines that give steady power P_ss(v)
    both_directions: bool = True

    def __post_init__(self):
        object.__setattr__(self, "pairs", tuple((float(a), float(b)) for a, b in self.pairs))
        object.__setattr__(self, "rates", tuple(STEP if math.isinf(_rate(r)) else _rate(r)
                                                for r in self.rates))
        object.__setattr__(self, "strategies", tuple(self.strategies))
        for a, b in self.pairs:
            if not (a > 0 and b > 0 and a != b):
                raise ValueError(f"transition pairs need two different positive speeds, got {(a, b)}")
        for s in self.strategies:
            if s not in STRATEGIES:
                raise ValueError(f"unknown transition strategy {s!r}; known: {STRATEGIES}")
        if not self.rates or not self.strategies or not self.pairs:
            raise ValueError("transitions need at least one pair, rate and strategy")
        if self.phases < 1:
            raise ValueError(f"transitions.phases must be >= 1, got {self.phases}")
        for name in ("filter_tau", "lead", "hold", "tolerance", "reach_tolerance", "baseline_measure",
                     "power_grid"):
            if not getattr(self, name) > 0:
                raise ValueError(f"transitions.{name} must be > 0, got {getattr(self, name)}")

    @classmethod
    def from_config(cls, section: dict) -> "TransitionSettings":
        """From config.yaml's ``transitions:`` (validated by the schema; ``A`` is the workflow's
        and not a setting of the study)."""
        known = set(cls.__dataclass_fields__)
        extra = set(section) - known - {"A"}
        if extra:
            raise ValueError(f"transitions: unknown keys {sorted(extra)}; known: {sorted(known)}")
        return cls(**{k: (tuple(map(tuple, v)) if k == "pairs" else tuple(v) if isinstance(v, list) else v)
                      for k, v in section.items() if k in known})

    @property
    def transitions(self) -> tuple:
        """(v1, v2) of every run: each pair, and back if ``both_directions``."""
        out = []
        for a, b in self.pairs:
            out.append((a, b))
            if self.both_directions:
                out.append((b, a))
        return tuple(out)

    @property
    def speeds(self) -> tuple:
        """The transitions' speeds and a grid ``power_grid`` apart between them (baselines)."""
        ends = {v for t in self.transitions for v in t}
        lo, hi = min(ends), max(ends)
        n = int(math.floor((hi - lo) / self.power_grid + 1e-9))
        grid = {round(lo + i * self.power_grid, 6) for i in range(n + 1)}
        return tuple(sorted(ends | grid))


def _steps(seconds: float) -> int:
    return int(round(seconds / CONTROL_DT))


def _switch_row(trace: pd.DataFrame, protocol: GaitProtocol) -> int:
    """The loop step j at which x first exceeded switch_x (trace row j holds the state after step
    j, so it is one past the first row beyond switch_x); -1 if never."""
    past = np.flatnonzero(trace["x"].to_numpy() > protocol.switch_x)
    return int(past[0]) + 1 if len(past) else -1


def _strides(trace: pd.DataFrame) -> pd.DataFrame:
    """Right strides: rows a … b (heel strike to heel strike), start/end/mid time, mean speed,
    metabolic energy (J) and duration."""
    cyc = an.gait_cycles(trace, "r")
    t, vx, pw = (trace[c].to_numpy(float) for c in ("time", "vx", "power_total"))
    rows = [dict(a=a, b=b, t_start=t[a], t_end=t[b], t_mid=0.5 * (t[a] + t[b]),
                 speed=vx[a:b].mean(), energy=pw[a:b].sum() * CONTROL_DT, duration=(b - a) * CONTROL_DT)
            for a, b in zip(cyc["start"], cyc["end"]) if b > a]
    return pd.DataFrame(rows, columns=["a", "b", "t_start", "t_end", "t_mid", "speed", "energy",
                                       "duration"])


def baseline(modulator, v: float, settings: TransitionSettings, *, setup: Setup | None = None,
             protocol: GaitProtocol | None = None) -> dict:
    """The steady run at ``v`` every transition from ``v`` starts from: walked ``lead`` +
    ``baseline_measure`` s after the switch. Returns ``walks``, the first right heel strike after
    ``lead`` (``k_hs``, control steps after the switch), the median right stride in steps, and
    over the strides after ``lead`` the steady speed (mean), metabolic power, and the settling
    band: v ± ``tolerance`` widened to the range of the stride speeds (``band_lo``, ``band_hi``)."""
    protocol = GaitProtocol() if protocol is None else protocol
    n = _steps(settings.lead + settings.baseline_measure)
    res = speed_control(modulator, np.full(n, float(v)), setup=setup, protocol=protocol)
    out = dict(v=float(v), walks=bool(res.steady), fell_reason=res.fell_reason, k_hs=-1,
               stride_steps=np.nan, speed=np.nan, power=np.nan, n_strides=0,
               band_lo=v - settings.tolerance, band_hi=v + settings.tolerance)
    if not res.steady:
        return out
    tr = res.trace
    js = _switch_row(tr, protocol)
    st = _strides(tr)
    t_lead = (js + _steps(settings.lead)) * CONTROL_DT
    late = st[st.t_start >= t_lead]
    if len(late) < 2:
        out["walks"] = False
        out["fell_reason"] = "too few strides"
        return out
    out.update(k_hs=int(late.a.iloc[0]) - js, stride_steps=float(np.median(late.b - late.a)),
               speed=float(late.speed.mean()),
               power=float(late.energy.sum() / late.duration.sum()), n_strides=len(late),
               band_lo=min(v - settings.tolerance, float(late.speed.min()) - settings.band_margin),
               band_hi=max(v + settings.tolerance, float(late.speed.max()) + settings.band_margin))
    return out


def transition_command(v1: float, v2: float, rate, strategy: str, k0: int,
                       settings: TransitionSettings) -> tuple[np.ndarray, int]:
    """The commanded speed per control step after the switch, and the step it reaches v2 (within
    ``reach_tolerance``): v1 until ``k0``, then the ramp at ``rate`` (a step for "step"),
    filtered for the filter strategies, then v2 for ``hold`` + 2 s."""
    r = _rate(rate)
    hold = _steps(settings.hold + 2.0)
    ramp = Schedule(((k0 * CONTROL_DT, v1), (0.0, v2)), rate=r).samples()
    if not strategy.endswith("filter"):
        return np.concatenate([ramp, np.full(hold, v2)]), max(len(ramp) - 1, k0)
    # y_k = a y_{k-1} + (1 − a) u_k: the exact discretisation of τ y' = u − y, run to the end
    a = math.exp(-CONTROL_DT / settings.filter_tau)
    tail = int(math.ceil(settings.filter_tau * math.log(abs(v2 - v1) / settings.reach_tolerance)
                         / CONTROL_DT)) + 1
    u = np.concatenate([ramp, np.full(tail + hold, v2)])
    y = u.copy()
    for k in range(k0, len(u)):
        y[k] = a * y[k - 1] + (1 - a) * u[k]
    k_reach = k0 + int(np.flatnonzero(np.abs(y[k0:] - v2) <= settings.reach_tolerance)[0])
    return y[:k_reach + hold], k_reach


def transition_run(modulator, v1: float, v2: float, rate, strategy: str, k0: int,
                   settings: TransitionSettings, *, setup: Setup | None = None,
                   protocol: GaitProtocol | None = None, band=None) -> dict:
    """One transition v1 → v2 starting at control step ``k0`` after the switch (module docstring).
    ``band`` is v2's settling band (lo, hi) (:func:`baseline`; default v2 ± ``tolerance``).
    Returns the run's measures and its strides from the one holding the start (a DataFrame under
    ``"strides"``, for :func:`excess_energy`)."""
    if strategy not in STRATEGIES:
        raise ValueError(f"unknown transition strategy {strategy!r}; known: {STRATEGIES}")
    protocol = GaitProtocol() if protocol is None else protocol
    cmd, k_reach = transition_command(v1, v2, rate, strategy, k0, settings)
    res = speed_control(modulator, cmd, setup=setup, protocol=protocol, follow_from=k0,
                        at_strike=strategy.startswith("strike"))
    tr = res.trace
    js = _switch_row(tr, protocol)
    t0 = (js + k0) * CONTROL_DT                     # start of the first step with the new command
    t = tr["time"].to_numpy(float)
    t_end = float(t[-1])
    vp = tr["target"].to_numpy(float)               # the speed the parameters were evaluated at
    at_v2 = np.flatnonzero((t > t0) & (np.abs(vp - v2) <= settings.reach_tolerance))
    t_reach = float(t[at_v2[0]]) - t0 if len(at_v2) else np.nan
    success = bool(res.steady and len(at_v2) and t_end - (t0 + t_reach) >= settings.hold)
    st = _strides(tr)
    st = st[st.t_end > t0].reset_index(drop=True)
    out = dict(v1=float(v1), v2=float(v2), rate=rate_label(rate), strategy=strategy, k0=int(k0),
               success=success, fell_reason=None if res.steady else res.fell_reason,
               walked_s=t_end - t0, reach_s=t_reach, command_reach_s=(k_reach - k0 + 1) * CONTROL_DT,
               settling_s=np.nan, settling_strict_s=np.nan, overshoot=np.nan, strides=st)
    if success and len(st):
        lo, hi = (v2 - settings.tolerance, v2 + settings.tolerance) if band is None else band
        first = _settled(st, lo, hi)
        if first is not None:
            out["settling_s"] = float(st.t_mid.iloc[first]) - t0
            out["strides"] = st.iloc[:first + 1]         # the transient, for excess_energy
        strict = _settled(st, v2 - settings.tolerance, v2 + settings.tolerance)
        if strict is not None:
            out["settling_strict_s"] = float(st.t_mid.iloc[strict]) - t0
        out["overshoot"] = max(0.0, float((math.copysign(1.0, v2 - v1) * (st.speed - v2)).max()))
    if np.isnan(out["settling_s"]):
        out["strides"] = None
    return out


def _settled(strides: pd.DataFrame, lo: float, hi: float) -> int | None:
    """Index of the first stride from which every stride speed lies in [lo, hi] (None if the
    last one does not)."""
    v = strides.speed.to_numpy()
    outside = np.flatnonzero((v < lo) | (v > hi))
    first = 0 if not len(outside) else int(outside[-1]) + 1
    return first if first < len(strides) else None


def steady_power(baselines: pd.DataFrame):
    """P_ss(v), W: linear between the walking baselines' (measured speed, power) points, the end
    segments extended beyond them (None without two walking baselines)."""
    b = baselines[baselines.walks.astype(bool)].sort_values("speed")
    if len(b) < 2:
        return None
    v, pw = b.speed.to_numpy(float), b.power.to_numpy(float)

    def p_ss(x):
        x = np.asarray(x, float)
        y = np.interp(x, v, pw)
        lo, hi = x < v[0], x > v[-1]
        y[lo] = pw[0] + (x[lo] - v[0]) * (pw[1] - pw[0]) / (v[1] - v[0])
        y[hi] = pw[-1] + (x[hi] - v[-1]) * (pw[-1] - pw[-2]) / (v[-1] - v[-2])
        return y
    return p_ss


def excess_energy(strides: pd.DataFrame, p_ss) -> float:
    """Σ over strides of (energy − P_ss(stride speed) · duration), J."""
    if p_ss is None or strides is None or len(strides) == 0:
        return np.nan
    return float((strides.energy - p_ss(strides.speed) * strides.duration).sum())


RUN_COLUMNS = ["v1", "v2", "transition", "rate", "rate_value", "strategy", "phase", "k0", "success",
               "fell_reason", "walked_s", "reach_s", "command_reach_s", "settling_s",
               "settling_strict_s", "overshoot", "excess_J"]


def _baseline_job(job):
    modulator, v, settings, setup, protocol = job
    return baseline(modulator, v, settings, setup=setup, protocol=protocol)


def _run_job(job):
    modulator, v1, v2, rate, strategy, k0, settings, setup, protocol, band = job
    return transition_run(modulator, v1, v2, rate, strategy, k0, settings, setup=setup,
                          protocol=protocol, band=band)


def _map(fn, jobs, workers, progress=None):
    out = []
    if workers > 1 and len(jobs) > 1:
        with process_pool(workers) as ex:
            for r in ex.map(fn, jobs, chunksize=1):
                out.append(r)
                if progress:
                    progress(len(out), len(jobs))
    else:
        for j in jobs:
            out.append(fn(j))
            if progress:
                progress(len(out), len(jobs))
    return out


def run_study(modulator, settings: TransitionSettings, *, setup: Setup | None = None,
              protocol: GaitProtocol | None = None, workers: int = 1,
              progress=None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every transition × rate × strategy × start phase of ``settings`` with ``modulator``.
    Returns (baselines, runs): one row per speed, one row per run (:data:`RUN_COLUMNS`). Runs
    from a speed whose baseline does not walk are listed as failed ("no start gait")."""
    setup = Setup() if setup is None else setup
    protocol = GaitProtocol() if protocol is None else protocol
    bl = _map(_baseline_job, [(modulator, v, settings, setup, protocol) for v in settings.speeds],
              workers)
    baselines = pd.DataFrame(bl)
    by_v = {b["v"]: b for b in bl}
    jobs, rows = [], []
    for v1, v2 in settings.transitions:
        b = by_v[v1]
        for rate in settings.rates:
            for strategy in settings.strategies:
                for i in range(settings.phases):
                    key = dict(v1=v1, v2=v2, rate=rate_label(rate), strategy=strategy, phase=i)
                    if not b["walks"]:
                        rows.append(dict(key, k0=-1, success=False, fell_reason="no start gait"))
                        continue
                    k0 = b["k_hs"] + int(round(i * b["stride_steps"] / settings.phases))
                    band = (by_v[v2]["band_lo"], by_v[v2]["band_hi"])
                    jobs.append((key, (modulator, v1, v2, rate, strategy, k0, settings, setup,
                                       protocol, band)))
    p_ss = steady_power(baselines)
    for (key, _), r in zip(jobs, _map(_run_job, [j for _, j in jobs], workers, progress)):
        st = r.pop("strides")
        rows.append(dict(r, phase=key["phase"], excess_J=excess_energy(st, p_ss) if r["success"] else np.nan))
    runs = pd.DataFrame(rows)
    runs["transition"] = [f"{a:g}→{b:g}" for a, b in zip(runs.v1, runs.v2)]
    runs["rate_value"] = [_rate(r) for r in runs.rate]
    runs = runs.reindex(columns=RUN_COLUMNS)
    order = {t: i for i, t in enumerate(settings.transitions)}
    runs["_o"] = [order[(a, b)] for a, b in zip(runs.v1, runs.v2)]
    runs = runs.sort_values(["strategy", "_o", "rate_value", "phase"], kind="stable").drop(columns="_o")
    return baselines, runs.reset_index(drop=True)


def summarise(runs: pd.DataFrame) -> pd.DataFrame:
    """Per transition × rate × strategy: phases run and succeeded, settling time (median and max
    over the phases that succeeded), largest overshoot, mean excess energy."""
    g = runs.groupby(["strategy", "transition", "v1", "v2", "rate", "rate_value"], sort=False)
    out = g.agg(phases=("success", "size"), succeeded=("success", "sum"),
                settling_median_s=("settling_s", "median"), settling_max_s=("settling_s", "max"),
                overshoot_max=("overshoot", "max"), excess_mean_J=("excess_J", "mean")).reset_index()
    out["all_succeed"] = out.succeeded == out.phases
    # a run that succeeded but never settled makes the transition's settling time unknown (inf)
    unsettled = g.apply(lambda d: bool((d.success & d.settling_s.isna()).any()), include_groups=False)
    out.loc[unsettled.to_numpy(), "settling_max_s"] = np.inf
    return out


def headline(summary: pd.DataFrame, min_fraction: float = 1.0) -> pd.DataFrame:
    """Per strategy: the fastest rate at which every transition succeeds (from at least
    ``min_fraction`` of its start phases; 1 = from every one), the fastest up to which every
    slower rate does too, at the former rate the settling time (median and max over transitions
    and the phases that succeeded), and how many runs succeeded at each rate."""
    if not 0 < min_fraction <= 1:
        raise ValueError(f"min_fraction must be in (0, 1], got {min_fraction}")
    rows = []
    for strategy, d in summary.groupby("strategy", sort=False):
        good_enough = d.succeeded >= min_fraction * d.phases - 1e-9
        ok = good_enough.groupby(d.rate_value).all().sort_index()
        good = ok[ok].index
        fastest = float(good.max()) if len(good) else np.nan
        bad = ok[~ok].index
        mono = ok.index[ok.index < bad.min()] if len(bad) else ok.index
        fastest_mono = float(mono.max()) if len(mono) else np.nan
        at = d[d.rate_value == fastest]
        rows.append(dict(strategy=strategy,
                         fastest_rate=rate_label(fastest) if not np.isnan(fastest) else None,
                         fastest_rate_value=fastest,
                         fastest_rate_all_slower=rate_label(fastest_mono) if not np.isnan(fastest_mono) else None,
                         settling_max_s=float(at.settling_max_s.max()) if len(at) else np.nan,
                         settling_median_s=float(at.settling_median_s.median()) if len(at) else np.nan,
                         min_fraction=float(min_fraction), transitions=int(d.transition.nunique()),
                         rates=int(len(ok)),
                         succeeded_by_rate=" ".join(
                             f"{rate_label(r)}:{int(g.succeeded.sum())}/{int(g.phases.sum())}"
                             for r, g in d.groupby("rate_value", sort=True))))
    return pd.DataFrame(rows)
