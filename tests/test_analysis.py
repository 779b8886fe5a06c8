"""Tests of reflexlib.analysis: CoT curves, ∫CoT, rankings, gait cycles, human data."""
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from reflexlib import analysis as an

HUMAN_XLS = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "schwartz2008_gait.xls"
TARGETS = np.array([0.75, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6])
Q = (0.3, -0.7, 0.85)     # CoT = 0.3 v² − 0.7 v + 0.85: concave up, ≈ 0.44–0.57 over the targets


def gaits(coef=Q, speed_offset=0.0, **extra):
    speed = TARGETS + speed_offset
    return pd.DataFrame({"target": TARGETS, "steady": True, "speed": speed,
                         "cot": np.polyval(coef, speed), **extra})


# ---- CoT curves and ∫CoT ------------------------------------------------------------------------
def test_cot_curve_recovers_quadratic():
    c = an.cot_curve(gaits(speed_offset=-0.01))
    np.testing.assert_allclose(c.coef, Q, rtol=1e-10, atol=1e-12)
    assert c.n == len(TARGETS) and c.excluded == () and c.unsteady == ()
    assert c.speed_range == pytest.approx((0.74, 1.59))
    assert c(1.0) == pytest.approx(np.polyval(Q, 1.0))


def test_cot_curve_drops_unsteady_and_misses():
    g = gaits()
    g.loc[g.target == 0.8, ["steady", "cot"]] = [False, 9.0]     # fell: garbage CoT
    g.loc[g.target == 1.4, ["speed"]] = 1.4 + 0.08                # off target
    g.loc[g.target == 1.4, "cot"] = 5.0
    c = an.cot_curve(g, max_miss=0.05)
    assert c.unsteady == (0.8,) and c.excluded == (1.4,) and c.n == len(TARGETS) - 2
    np.testing.assert_allclose(c.coef, Q, rtol=1e-10, atol=1e-12)
    # without max_miss the outlier stays in and spoils the fit
    c2 = an.cot_curve(g)
    assert c2.excluded == () and c2.n == len(TARGETS) - 1
    assert not np.allclose(c2.coef, Q, atol=1e-3)


def test_cot_curve_needs_three_points():
    g = gaits()
    g["steady"] = [True, True] + [False] * (len(g) - 2)
    with pytest.raises(ValueError):
        an.cot_curve(g)


def test_integrated_cot_is_the_published_sum():
    """sum(CoT(linspace(a, b, n))) · (b − a)/n, as the published scripts compute it."""
    c = an.cot_curve(gaits())
    a, b, n = 0.7, 1.6, 200
    P = np.polyint(Q)
    exact = np.polyval(P, b) - np.polyval(P, a)
    got = an.integrated_cot(c, a, b, n)
    grid = [a + j * (b - a) / (n - 1) for j in range(n)]          # both ends included
    assert got == pytest.approx(sum(np.polyval(Q, v) for v in grid) * (b - a) / n, rel=1e-12)
    # the trapezoid rule on the grid plus both ends' missing half weights, scaled by (n − 1)/n;
    # what is left is the trapezoid's error, (b − a) h² max|Q''| / 12 ≈ 1e-6
    h = (b - a) / (n - 1)
    approx = (exact + h * (np.polyval(Q, a) + np.polyval(Q, b)) / 2) * (n - 1) / n
    assert got == pytest.approx(approx, abs=(b - a) * h**2 * 2 * Q[0] / 12 * 1.01)
    left = sum(np.polyval(Q, a + j * (b - a) / n) for j in range(n)) * (b - a) / n
    assert abs(got - left) > 1e-5      # not the left-endpoint rule


def test_integrated_cot_validates_range():
    c = an.cot_curve(gaits())
    with pytest.raises(ValueError):
        an.integrated_cot(c, 1.6, 0.7)
    with pytest.raises(ValueError):
        an.integrated_cot(c, 1.0, 1.0)


def conditions(keys, coefs, datasets=("d1", "d2", "d3"), key="A"):
    return pd.concat([gaits(coef, speed_offset=0.002 * i, **{key: k, "dataset": d})
                      for k, coef in zip(keys, coefs) for i, d in enumerate(datasets)],
                     ignore_index=True)


def test_relative_identical_conditions_is_one():
    t = conditions([1, 10, 1e6], [Q, Q, Q])
    r = an.relative_integrated_cot(t, baseline=1, v_range=(0.7, 1.6))
    assert (r["mean"] == 1.0).all() and (r["std"] == 0.0).all() and (r["n"] == 3).all()
    assert r.attrs["v_range"] == (0.7, 1.6)
    assert list(r.index) == [1, 10, 1e6] and {"d1", "d2", "d3"} <= set(r.columns)


def test_relative_lower_curve_and_common_range():
    lower = tuple(np.array(Q) * 0.9)
    t = conditions(["base", "low"], [Q, lower])
    r = an.relative_integrated_cot(t, baseline="base", key="A")
    assert r.loc["low", "mean"] == pytest.approx(0.9, rel=1e-9)
    lo, hi = r.attrs["v_range"]        # common range of all curves: largest min, smallest max
    assert lo == pytest.approx(0.75 + 0.004) and hi == pytest.approx(1.6)


def test_substitution_identical_is_zero_and_ranking():
    keys = ["base", "G_HFL", "l_off_HAM", "theta_ref", "G_VAS"]
    coefs = [Q, Q, tuple(np.array(Q) * 0.98), tuple(np.array(Q) * 1.03), Q]
    t = conditions(keys, coefs, key="param")
    r = an.substitution_ranking(t, baseline="base", v_range=(0.7, 1.6))
    assert "base" not in r.index
    assert list(r.index) == ["theta_ref", "l_off_HAM", "G_HFL", "G_VAS"]   # ties: table order
    assert list(r["rank"]) == [1, 2, 3, 4]
    assert r.loc["G_HFL", "mean"] == 0.0 and r.loc["G_VAS", "std"] == 0.0
    assert r.loc["theta_ref", "mean"] == pytest.approx(0.03, rel=1e-9)
    assert r.loc["l_off_HAM", "mean"] == pytest.approx(0.02, rel=1e-9)
    # a given names order decides the ties
    r2 = an.substitution_ranking(t, v_range=(0.7, 1.6),
                                 names=["G_VAS", "theta_ref", "G_HFL", "l_off_HAM"])
    assert list(r2.index) == ["theta_ref", "l_off_HAM", "G_VAS", "G_HFL"]
    # a parameter without data (n = 0: absent here) is not ranked, and comes last
    r3 = an.substitution_ranking(t, v_range=(0.7, 1.6), names=["G_SOL", "G_VAS", "theta_ref"])
    assert list(r3.index) == ["theta_ref", "G_VAS", "G_SOL"]
    assert r3.loc["G_SOL", "n"] == 0 and pd.isna(r3.loc["G_SOL", "rank"])
    assert list(r3["rank"].iloc[:2]) == [1, 2]


# ---- gait cycles --------------------------------------------------------------------------------
# ---- the recorded rule of Figs 10, 12, 14, 18 (docs/protocol.md §4, "Which points enter a fit") -------
def test_rule_range_is_the_targets_span_on_the_grid_within_cot_range():
    assert an.rule_range([0.75, 0.8, 1.6], (0.7, 1.6)) == (0.7, 1.6)        # the paper's 0.7 for 0.75
    assert an.rule_range([0.8, 0.9, 1.5], (0.7, 1.6)) == (0.8, 1.5)
    assert an.rule_range([0.8, 1.6], (0.9, 1.5)) == (0.9, 1.5)              # cot_range bounds it
    assert all(np.isnan(an.rule_range([], (0.7, 1.6))))


def test_paired_rule_fits_variant_and_base_on_the_same_targets():
    """A target where the base fell is left out of the variant's fit too, and an end the pair does
    not share moves the range: base and variant are never fitted on different points."""
    t = conditions(["base", "low"], [Q, tuple(np.array(Q) * 0.9)], key="variant")
    fell = (t["variant"] == "base") & (t["dataset"] == "d1") & t["target"].isin([0.75, 1.0])
    t.loc[fell, "steady"] = False
    t.loc[fell, ["speed", "cot"]] = np.nan
    pi = an.paired_integrals(t, key="variant", baseline="base", cot_range=(0.7, 1.6)).set_index(["key", "dataset"])
    low = pi.loc[("low", "d1")]
    assert low["n_points"] == 8 and low["dropped"] == "0.75 1"
    assert (low["v_min"], low["v_max"]) == (0.8, 1.6)
    assert low["int"] / low["int_base"] == pytest.approx(0.9, rel=1e-9)
    assert pi.loc[("low", "d2"), "n_points"] == 10 and pi.loc[("low", "d2"), "v_min"] == 0.7
    # the text's rule of Fig 14: a steady gait missing its target leaves the pair too
    t.loc[(t["variant"] == "low") & (t["dataset"] == "d2") & (t["target"] == 1.6), "speed"] = 1.5
    miss = an.paired_integrals(t, key="variant", baseline="base", cot_range=(0.7, 1.6), max_miss=0.05)
    assert miss.set_index(["key", "dataset"]).loc[("low", "d2"), "dropped"] == "1.6"


def test_rule_table_measures_and_records_the_rule():
    keys = ["base", "G_HFL", "theta_ref"]
    t = conditions(keys, [Q, Q, tuple(np.array(Q) * 1.03)], key="variant")
    rel = an.rule_table(t, key="variant", baseline="base", cot_range=(0.7, 1.6))
    assert list(rel["variant"]) == keys and rel["mean"].tolist() == pytest.approx([1, 1, 1.03])
    assert {"rel_dataset" + d for d in ("d1", "d2", "d3")} <= set(rel.columns)
    assert rel["rule"].iloc[0] == an.point_rule() and "paired" in rel["rule"].iloc[0]
    delta = an.ranked(an.rule_table(t, key="variant", baseline="base", cot_range=(0.7, 1.6),
                                    measure="delta", keys=["G_HFL", "theta_ref", "G_SOL"]))
    assert list(delta["variant"]) == ["theta_ref", "G_HFL", "G_SOL"]      # G_SOL: no rows, unranked
    assert delta["mean"].iloc[0] == pytest.approx(0.03) and pd.isna(delta["rank"].iloc[2])


def test_leave_one_out_leaves_each_target_of_each_dataset_out_on_the_full_range():
    t = conditions(["base", "low"], [Q, tuple(np.array(Q) * 0.9)], datasets=("d1", "d2"), key="variant")
    t.loc[(t["variant"] == "low") & (t["dataset"] == "d1") & (t["target"] == 1.6), "cot"] *= 0.5   # one odd gait
    make = lambda **kw: an.rule_table(t, key="variant", baseline="base", cot_range=(0.7, 1.6), **kw)
    loo = an.leave_one_out(t, make, key="variant")
    assert loo.groupby(["omit_dataset", "omit_target"]).ngroups == 2 * len(TARGETS)
    low = loo[loo["variant"] == "low"].set_index(["omit_dataset", "omit_target"])
    assert low.loc[("d1", 1.6), "rel_datasetd1"] == pytest.approx(0.9, rel=1e-9)   # the odd gait left out
    assert low.loc[("d1", 1.6), "v_max_datasetd1"] == 1.6                         # on the full range
    assert low.loc[("d2", 1.6), "rel_datasetd1"] < 0.89                            # d1 keeps it


def synthetic_trace(period=1.1, stance=0.6, dt=0.005, T=12.0):
    t = np.arange(1, int(round(T / dt)) + 1) * dt
    phase = ((t - 0.3) / period) % 1.0            # heel strikes at 0.3 + k·period
    st_r = (phase < stance).astype(float)
    st_r[t < 0.3] = 0.0
    phase_l = (phase + 0.5) % 1.0
    st_l = (phase_l < stance).astype(float)
    return pd.DataFrame({"time": t, "x": 1.2 * t, "stance_r": st_r, "stance_l": st_l,
                         "hip_r": np.sin(2 * np.pi * phase),
                         "u_HFL_r": np.where(st_r > 0, 0.0, 0.5), "u_HFL_l": 0.1,
                         "power_HFL_r": 10.0, "power_HFL_l": 5.0, "power_GLU_r": 2.0,
                         "power_GLU_l": 2.0, "power_total": 19.0})


def test_gait_cycles_count_and_stance_fraction():
    period, dt = 1.1, 0.005
    tr = synthetic_trace(period=period, stance=0.6, dt=dt)
    cyc = an.gait_cycles(tr, "r")
    n_strikes = len(np.arange(0.3, 12.0, period))   # strikes at 0.3, 1.4, ..., < 12
    assert len(cyc) == n_strikes - 1
    np.testing.assert_allclose(cyc["duration"], period, atol=dt + 1e-9)
    np.testing.assert_allclose(cyc["stance_pct"], 60.0, atol=100 * 2 * dt / period)
    assert (cyc["end"].iloc[:-1].to_numpy() == cyc["start"].iloc[1:].to_numpy()).all()
    assert len(an.gait_cycles(tr, "l")) >= len(cyc) - 1


def test_cycle_average_of_sinusoid():
    tr = synthetic_trace(dt=0.001)
    avg = an.cycle_average(tr, ["hip_r"], leg="r", n=101)
    assert len(avg) == 101 and avg["pct"].iloc[-1] == 100.0
    np.testing.assert_allclose(avg["hip_r_mean"], np.sin(2 * np.pi * avg["pct"] / 100), atol=0.02)
    assert avg["hip_r_std"].max() < 0.02
    assert avg.attrs["n_cycles"] == len(np.arange(0.3, 12.0, 1.1)) - 1
    assert avg.attrs["stance_pct"] == pytest.approx(60, abs=0.5)


def test_swing_profile_only_swing():
    tr = synthetic_trace()
    sw = an.swing_profile(tr, "u_HFL_r", leg="r", n=100)
    assert len(sw) == 100 and sw.attrs["n_swings"] == 10
    np.testing.assert_allclose(sw["mean"], 0.5)      # no stance sample (u = 0) leaks in
    np.testing.assert_allclose(sw["std"], 0.0)


def test_muscle_energy_constant_power():
    tr = synthetic_trace(dt=0.005, T=10.0)
    e = an.muscle_energy(tr)
    assert e["HFL"] == pytest.approx((10 + 5) * 10.0) and e["GLU"] == pytest.approx(4 * 10.0)
    assert "total" not in e.index
    w = an.muscle_energy(tr, distance_window=(2.4, 6.0))    # x = 1.2 t: t in (2, 5]
    assert w["HFL"] == pytest.approx(15 * 3.0)



def test_muscle_energy_weighs_the_shortening_work():
    """Fig 15 as the published script: the work term without the cost's 1.25 factor."""
    tr = synthetic_trace(dt=0.005, T=10.0).assign(work_HFL_r=2.5, work_HFL_l=0.0, work_GLU_r=0.0,
                                                  work_GLU_l=1.25)
    e = an.muscle_energy(tr, work_factor=1.0)
    assert e["HFL"] == pytest.approx((10 - 0.5 + 5) * 10.0) and e["GLU"] == pytest.approx((4 - 0.25) * 10.0)
    assert an.muscle_energy(tr, work_factor=1.25)["HFL"] == pytest.approx(150.0)
    with pytest.raises(ValueError, match="work_HFL_r"):
        an.muscle_energy(synthetic_trace(), work_factor=1.0)


# ---- human data and comparison ------------------------------------------------------------------
def test_read_human_gait_missing():
    with pytest.raises(FileNotFoundError, match="not found"):
        an.read_human_gait(None)
    with pytest.raises(FileNotFoundError):
        an.read_human_gait("/nonexistent/schwartz.xls")


@pytest.fixture(scope="module")
def human():
    if not HUMAN_XLS.is_file():
        pytest.skip(f"human gait spreadsheet absent at {HUMAN_XLS}")
    pytest.importorskip("xlrd")
    return an.read_human_gait(HUMAN_XLS)


def test_read_human_gait_shape(human):
    assert set(human["variable"]) == {"hip", "knee", "ankle", "grf_x", "grf_z"}
    assert set(an.HUMAN_GROUP_SPEEDS) <= set(human["group"])
    counts = human.groupby(["variable", "group"]).size()
    assert (counts == 51).all() and len(counts) == 5 * 5
    free = human[(human.variable == "hip") & (human.group == "free")]
    np.testing.assert_allclose(free["pct"], np.linspace(0, 100, 51), atol=1e-9)
    assert free["mean"].max() > 20 and free["mean"].min() < 0
    assert (human["lo"] <= human["mean"]).all() and (human["mean"] <= human["hi"]).all()
    knee = human[(human.variable == "knee") & (human.group == "free")]["mean"]
    assert knee.max() > 50
    grf_z = human[(human.variable == "grf_z") & (human.group == "free")]["mean"]
    assert 0.9 < grf_z.max() < 1.5                                  # body weights
    assert 50 < human.attrs["foot_off"]["free"] < 70


def test_cross_correlation():
    x = np.linspace(0, 1, 51)
    y = np.sin(2 * np.pi * x) + 0.3 * x
    assert an.cross_correlation(y, y) == pytest.approx(1.0)
    assert an.cross_correlation(y, -y) == pytest.approx(-1.0)
    assert an.cross_correlation(y, 2 * y + 3) == pytest.approx(1.0)
    x2 = np.linspace(0, 1, 101)     # different sampling of the same curve
    assert an.cross_correlation(y, np.sin(2 * np.pi * x2) + 0.3 * x2) > 0.999
    assert np.isnan(an.cross_correlation(y, np.ones(51)))


def test_model_to_clinical_angles():
    out = an.model_to_clinical_angles(hip=[0.5], knee=[-1.0], ankle=[-0.2])
    np.testing.assert_allclose(out["hip"], [np.degrees(0.5)])
    np.testing.assert_allclose(out["knee"], [np.degrees(1.0)])      # flexion positive
    np.testing.assert_allclose(out["ankle"], [-np.degrees(0.2)])    # plantarflexion negative
    assert set(an.model_to_clinical_angles(knee=0.0)) == {"knee"}


def test_contact_chatter_is_not_a_gait_cycle():
    """Toe scuffs of 1-4 control steps after toe-off join the phase before them."""
    dt, period = 0.005, 1.0
    t = np.arange(0, 5.0, dt)
    phase = (t % period) / period
    stance = (phase < 0.6).astype(int)
    chatter = stance.copy()
    for k in range(5):                          # a 2-step contact 10 ms after each toe-off
        i = int(round((k * period + 0.62) / dt))
        chatter[i:i + 2] = 1
    base = pd.DataFrame({"time": t, "stance_r": stance})
    noisy = pd.DataFrame({"time": t, "stance_r": chatter})
    assert len(an.gait_cycles(noisy, "r", min_phase=0)) > len(an.gait_cycles(base, "r"))
    a, b = an.gait_cycles(noisy, "r"), an.gait_cycles(base, "r")
    pd.testing.assert_frame_equal(a[["start", "end", "duration"]], b[["start", "end", "duration"]])
    # the scuff joins the stance before it: toe-off moves to its end, within min_phase
    assert ((a.toe_off - b.toe_off) * dt).between(0, an.MIN_PHASE).all()


def test_mean_and_std_over_datasets_are_the_published_np_std():
    """docs/published_numbers.md: mean ± np.std (ddof = 0) over datasets; one dataset has no std."""
    t = pd.concat([gaits(Q, A=1, dataset=d) for d in ("d1", "d2", "d3")]
                  + [gaits(tuple(np.array(Q) * f), A=10, dataset=d)
                     for f, d in ((0.9, "d1"), (0.95, "d2"), (1.0, "d3"))], ignore_index=True)
    r = an.relative_integrated_cot(t, baseline=1, v_range=(0.7, 1.6))
    assert r.loc[10, "mean"] == pytest.approx(0.95, rel=1e-9)
    assert r.loc[10, "std"] == pytest.approx(np.std([0.9, 0.95, 1.0]), rel=1e-9)   # not ddof = 1
    one = an.relative_integrated_cot(t[t.dataset == "d1"], baseline=1, v_range=(0.7, 1.6))
    assert one.loc[10, "n"] == 1 and np.isnan(one.loc[10, "std"])


# ---- the dataset tables (reflexlib.report.datasets, notebook 01) ---------------------------------------
def _chain(root, cond, name, gens, steps, seconds, parts=(), injected=None):
    """A fabricated chain folder: convergence.csv of ``gens`` = [(target, generations)] with
    ``steps`` and ``seconds`` per generation, and a part per (target, walking speeds); with
    ``injected``, the log's column of that name: 1 in each target's first generation."""
    out = root / cond / "chains" / name
    (out / "parts").mkdir(parents=True)
    log = pd.DataFrame([dict(target=t, generation=g, best_f=-1.0, mean_f=1.0, walking=0.5, sigma=0.1,
                             steps=steps, seconds=seconds) for t, n in gens for g in range(n)])
    if injected:
        log["injected"] = (log["generation"] == 0).astype(int)
    log.to_csv(out / "convergence.csv", index=False)
    for k, (t, speeds) in enumerate(parts):
        pd.DataFrame({"speed": speeds, "cot": 0.5, "target": t, "chain": name.split("_")[1]}
                     ).to_parquet(out / "parts" / f"{k:02d}_target_{t:.3f}.parquet")


@pytest.fixture
def study(tmp_path):
    """Two normal datasets and one of another condition, λ = 2, a study in progress: normal 1's
    up chain is 2 generations into 1.4, normal 2's down chain 1 into 1.2 (no part yet)."""
    _chain(tmp_path, "normal", "seed1_up", [(1.3, 3), (1.4, 2)], 1000, 10.0, [(1.3, [1.2, 1.25, 1.3, 1.28])])
    _chain(tmp_path, "normal", "seed1_down", [(1.2, 3)], 500, 20.0, [(1.2, [1.1, 1.2])])
    _chain(tmp_path, "normal", "seed2_up", [(1.3, 3)], 3000, 30.0, [(1.3, [1.3])])
    _chain(tmp_path, "normal", "seed2_down", [(1.2, 1)], 100, 10.0)
    _chain(tmp_path, "other_cost", "seed1_up", [(1.3, 3)], 1000, 10.0, [(1.3, [1.3, 1.31])])
    from types import SimpleNamespace
    conds = {"normal": SimpleNamespace(seeds=(1, 2), popsize=2, target_scale=1.0),
             "other_cost": SimpleNamespace(seeds=(1,), popsize=2, target_scale=1.0)}
    return tmp_path, conds


def _tables(root, conds, floors=None, cores=np.nan):
    from reflexlib.report import datasets as dsm
    data = {(c, s): dsm.load_dataset(root, c, s) for c in conds for s in conds[c].seeds}
    conv = {(c, s, d): g for c in conds for s in conds[c].seeds for d in ("up", "down")
            if (g := dsm.load_convergence(root, c, s, d)) is not None}
    return dsm.dataset_tables(conds, list(conds), data, conv, floors, cores)


def _efficiency_benchmark():
    """benchmarks/study_efficiency.py as a module."""
    import importlib.util
    spec = importlib.util.spec_from_file_location(
        "study_efficiency", Path(__file__).resolve().parents[1] / "benchmarks" / "study_efficiency.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    return bench


def test_physics_floor_efficiency_formula():
    from reflexlib.report.datasets import physics_floor_efficiency as eff
    assert eff(6500, 1e-3, 48.0, 2) == pytest.approx(6.5 / 96)
    assert np.isnan(eff(6500, np.nan, 48.0, 2)) and np.isnan(eff(6500, 1e-3, 0.0, 2))


def test_dataset_timing_and_efficiency_on_a_chain_folder(study):
    """Chain-seconds 110 / 100 / 30 of 240, the longest chain (normal 2 up) 90 s: 2-core wall
    equivalents 41.25 / 37.5 / 11.25 s (the chains shared the cores side by side: each held them
    for its seconds, whatever its trials cost); efficiency = steps × c_step / (wall equivalent ×
    cores)."""
    root, conds = study
    m = _efficiency_benchmark().efficiency(root, 1e-3, 2)                      # what --json writes, c_step given
    assert m["wall_s"] == 90.0 and m["efficiency"] == pytest.approx(18.6 / 180)
    s = _tables(root, conds, {"": m["c_step_s"]}, m["cores"])[0].set_index(["condition", "dataset"])   # no chain.log: CPU ""
    assert s["n_trials"].tolist() == [16, 8, 6]
    assert s["control_steps"].tolist() == [6500, 9100, 3000]
    assert s["chain_seconds"].tolist() == [110.0, 100.0, 30.0]
    assert s.loc[("normal", 1), "trials_per_chain_second"] == pytest.approx(16 / 110)
    assert s["wall_equivalent_s"].tolist() == pytest.approx([41.25, 37.5, 11.25])
    assert s["trials_per_wall_second"].tolist() == pytest.approx([16 / 41.25, 8 / 37.5, 6 / 11.25])
    assert s["efficiency"].tolist() == pytest.approx([6.5 / 82.5, 9.1 / 75, 3.0 / 22.5])
    assert s["c_step_us"].tolist() == pytest.approx([1000.0] * 3)
    assert s["efficiency_known"].tolist() == [1.0] * 3
    # the datasets' efficiencies, weighted by their wall shares, are the study's
    assert (s["efficiency"] * s["wall_equivalent_s"]).sum() / m["wall_s"] == pytest.approx(m["efficiency"])
    # walking fraction over the finished targets' trials: normal 1 has 6 samples in 12 trials
    assert s.loc[("normal", 1), ["n_walking", "walking_fraction", "targets_finished"]].tolist() == [6, 0.5, 2]
    none = _tables(root, conds)[0]                           # no measurement: not measured
    assert none["efficiency"].isna().all() and none["c_step_us"].isna().all()
    assert none["wall_equivalent_s"].tolist() == pytest.approx([41.25, 37.5, 11.25])


def test_search_step_cost_runs_the_next_generation_of_each_unfinished_chain(tmp_path):
    """The trials are the chain's next ones: asked of the checkpointed CMA-ES (whose generator
    is saved with it, so every call gives the same), with the chain's target, setup and noise
    seeds; the checkpoint is left as it was, and a finished chain gives none."""
    import pickle
    from reflexlib.physics import params as P
    from reflexlib.search import ChainSettings, noise_seed, ask_in_bounds, new_strategy
    from reflexlib.search.sampler import _es_seed
    from reflexlib.physics.trial import Setup, evaluate
    bench = _efficiency_benchmark()
    s = ChainSettings(targets=(1.3, 1.4), generations=3, popsize=6, mu=3, seed=4, chain="up",
                      setup=Setup(T=250, noise_start=100))
    es = new_strategy(s.setup.start_mean, s, _es_seed(s, 0))
    for chain, complete in (("up", False), ("down", True)):
        ck = tmp_path / "normal" / "chains" / f"seed4_{chain}" / "checkpoint.pkl"
        ck.parent.mkdir(parents=True)
        ck.write_bytes(pickle.dumps(dict(settings=s.identity(), k=1, gen=2, es=es, complete=complete)))
    before = (tmp_path / "normal/chains/seed4_up/checkpoint.pkl").read_bytes()
    jobs = bench.search_generations(tmp_path, 3)
    assert [j[0] for j in jobs] == ["normal/chains/seed4_up"] * 3
    assert all(j[2] == 1.4 and j[3] == s.setup for j in jobs)
    assert [j[4].entropy for j in jobs] == [noise_seed(4, 1.4, 2, i).entropy for i in range(3)]
    X = np.array([j[1] for j in jobs])
    assert ((X >= P.BOUNDS[:, 0]) & (X <= P.BOUNDS[:, 1])).all() and len(np.unique(X, axis=0)) == 3
    assert np.array_equal(X, [j[1] for j in bench.search_generations(tmp_path, 3)])
    assert np.array_equal(X, ask_in_bounds(es)[0][:3])      # the generation the chain would ask
    assert (tmp_path / "normal/chains/seed4_up/checkpoint.pkl").read_bytes() == before
    m = bench.search_step_cost(tmp_path, 2, 3)
    steps = sum(evaluate(x, v, setup=u, noise_seed=n).steps for _, x, v, u, n in jobs[:2])
    assert (m["search_trials"], m["search_steps"]) == (2, steps)
    lo, hi = m["search_over_floor_range"]
    assert 0 < lo <= m["search_over_floor"] <= hi and m["floor_step_s"] > 0 and m["c_search_step_s"] > 0
    (tmp_path / "normal/chains/seed4_up/checkpoint.pkl").unlink()
    with pytest.raises(SystemExit, match="no unfinished chain"):
        bench.search_generations(tmp_path, 3)


def test_window_floor_sampled_with_the_study_stopped(study):
    """--floor-samples: the floor is timed K times within the window with the study's process
    group stopped, the pauses are left out of the wall, and the group runs again afterwards."""
    import subprocess
    root, _ = study
    bench = _efficiency_benchmark()
    with pytest.raises(SystemExit, match="--pause-pgid"):
        bench.window_efficiency(root, 1e-3, 2, 1.0, floor_samples=2)
    study_proc = subprocess.Popen(["sleep", "60"], start_new_session=True)
    try:
        m = bench.window_efficiency(root, 1e-3, 2, 2.0, pgid=study_proc.pid, floor_samples=2)
        state = Path(f"/proc/{study_proc.pid}/stat").read_text().split()[2]
    finally:
        study_proc.kill()
    assert len(m["floor_samples_s"]) == 2 and m["c_step_s"] == pytest.approx(np.median(m["floor_samples_s"]))
    assert 1e-5 < m["c_step_s"] < 1e-2 and m["stopped_s"] > 0
    assert m["wall_s"] == pytest.approx(2.0, abs=0.3)          # the window without its pauses
    assert m["window_steps"] and set(m["window_steps"].values()) == {0} and m["efficiency"] == 0
    assert state != "T"                                           # continued after the last sample


def test_the_measurements_are_read_from_the_results_folder_and_give_a_floor_per_cpu(study):
    """Every benchmarks/study_efficiency*.json, in name order; per CPU the median of its floors
    (a measurement naming no CPU gives none)."""
    from reflexlib.report import datasets as dsm
    root, _ = study
    assert dsm.read_measurements(root) == [] and dsm.floors_by_cpu([]) == {}
    folder = (root / dsm.EFFICIENCY_JSON).parent
    folder.mkdir(parents=True)
    for name, c, cpu in (("study_efficiency_2026-12-16T1835_xeon", 3e-4, "Xeon"),
                         ("study_efficiency_2026-12-16T2112_xeon", 1e-4, "Xeon"),
                         ("study_efficiency_2026-12-17T1545_epyc", 2e-4, "EPYC"),
                         ("study_efficiency", 5e-4, "Xeon"), ("study_efficiency_old", 9e-4, None)):
        (folder / f"{name}.json").write_text(json.dumps({"c_step_s": c, "cores": 2, "measured": {"cpu": cpu}}))
    (folder / "other.json").write_text('{"c_step_s": 1.0}')
    ms = dsm.read_measurements(root)
    assert [m["c_step_s"] for m in ms] == [5e-4, 3e-4, 1e-4, 2e-4, 9e-4]
    assert dsm.floors_by_cpu(ms) == {"Xeon": pytest.approx(3e-4), "EPYC": pytest.approx(2e-4)}


_SETTINGS = "120 trials: ChainSettings(targets=(1.3, 1.4), generations=3, popsize=2)"


def _log(*runs):
    """A chain.log of runs, each (machine line or None, resumed (v, gen) or None, progress lines)."""
    lines = []
    for machine, resumed, progress in runs:
        lines.append(_SETTINGS)
        if machine:
            lines.append(f"run on vm: {machine}, 2 CPUs, numpy's OpenBLAS Haswell kernels")
        if resumed == "complete":
            lines.append("chain already complete: writing its dataset again from parts")
        elif resumed:
            lines.append(f"resumed at target {int(resumed[0] > 1.3)} ({resumed[0]:.3f} m/s), generation {resumed[1]}")
        lines += [f"target {v:.2f} gen {g + 1:3d}/3 best f -1.0" for v, g in progress]
    return "\n".join(lines) + "\n"


def test_each_generation_gets_the_cpu_of_the_run_that_computed_it(study):
    """Runs are read from their boundaries: run 1 from row 0, each later one from the row its
    'resumed at' line names (progress lines lost in between change nothing); a run's 'run on'
    line names its CPU, else the condition's machines.json, else none; a finished chain written
    again computes no row."""
    from reflexlib.report import datasets as dsm
    root, _ = study
    conv = pd.read_csv(root / "normal/chains/seed1_up/convergence.csv")        # 1.3 × 3, 1.4 × 2
    text = _log((None, None, [(1.3, 0)]),                      # run 1: rows 0-1 (one line lost)
                (None, (1.3, 2), [(1.3, 2), (1.4, 0)]),        # run 2: rows 2-3, CPU from the record
                ("AMD EPYC", (1.4, 1), []),                    # run 3: row 4, its lines all lost
                ("AMD EPYC", "complete", []))                  # run 4: none
    runs = dsm.chain_runs(text, conv, {"runs": {"2": "Xeon", "3": "ignored: the line says"}})
    assert [(r["run"], r["cpu"], r["first_row"]) for r in runs] == [
        (1, None, 0), (2, "Xeon", 2), (3, "AMD EPYC", 4), (4, "AMD EPYC", 5)]
    (root / "normal/chains/seed1_up/chain.log").write_text(text)
    (root / "normal/chains" / dsm.MACHINES_JSON).write_text('{"runs": {"2": "Xeon"}}')
    got = dsm.load_convergence(root, "normal", 1, "up")
    assert got["run"].tolist() == [1, 1, 2, 2, 3]
    assert got["cpu"].fillna("").tolist() == ["", "", "Xeon", "Xeon", "AMD EPYC"]
    assert "cpu" not in dsm.load_convergence(root, "normal", 1, "down")      # no chain.log


def test_efficiency_per_machine_with_its_own_floor(study):
    """Normal 1 up ran 2 generations on an unrecorded CPU, 2 on a Xeon, 1 on an EPYC (10 s,
    1000 steps each; the other chains on no recorded CPU): per machine its wall is the longest
    chain's seconds there and the dataset's share of the chain-seconds there; the efficiency counts the
    machines with a floor only, efficiency_known is their share of the wall."""
    root, conds = study
    conv = pd.read_csv(root / "normal/chains/seed1_up/convergence.csv")
    (root / "normal/chains/seed1_up/chain.log").write_text(
        _log((None, None, []), ("Xeon", (1.3, 2), []), ("EPYC", (1.4, 1), [])))
    s, _, by = _tables(root, conds, {"Xeon": 2e-3, "EPYC": 1e-3}, 2)
    s, by = s.set_index(["condition", "dataset"]), by.set_index(["condition", "dataset", "cpu"])
    # chain-seconds on no recorded CPU: normal 1 20 + 60, normal 2 90 + 10, other 30 = 210; that
    # wall is the longest chain's there: normal 2 up, 90 s; on each CPU only normal 1 up
    assert by.loc[("normal", 1, "not recorded"), "wall_equivalent_s"] == pytest.approx(80 / 210 * 90)
    assert by.loc[("normal", 1, "Xeon"), ["generations", "control_steps", "wall_equivalent_s"]].tolist() == [2, 2000, 20.0]
    assert by.loc[("normal", 1, "Xeon"), "efficiency"] == pytest.approx(2000 * 2e-3 / (20 * 2))
    assert by.loc[("normal", 1, "EPYC"), "efficiency"] == pytest.approx(1000 * 1e-3 / (10 * 2))
    assert np.isnan(by.loc[("normal", 1, "not recorded"), "efficiency"])
    r = s.loc[("normal", 1)]
    assert r["wall_equivalent_s"] == pytest.approx(80 / 210 * 90 + 30)
    assert r["efficiency"] == pytest.approx((2000 * 2e-3 + 1000 * 1e-3) / (30 * 2))
    assert r["c_step_us"] == pytest.approx((2000 * 2e-3 + 1000 * 1e-3) / 3000 * 1e6)
    assert r["efficiency_known"] == pytest.approx(30 / (80 / 210 * 90 + 30))
    assert s.loc[("normal", 2), "efficiency_known"] == 0 and np.isnan(s.loc[("normal", 2), "efficiency"])
    assert len(conv) == 5


def test_walking_by_target_beside_the_published_chain_of_its_condition(study, tmp_path):
    """With the published search logs each dataset's target sits beside the published chain of
    the same condition, number and direction (other cost too, which has no constants here)."""
    from reflexlib.report import datasets as dsm
    root, conds = study
    logs = tmp_path / "search_targets.csv"
    pd.DataFrame([("normal", 1, "up", 1.3, 0.5, 1.2), ("normal", 2, "up", 1.3, 0.25, 1.25),
                  ("other_cost", 1, "up", 1.3, 0.4025, 1.2366)],
                 columns=["condition", "dataset", "chain", "target", "walking_fraction",
                          "speed_median"]).to_csv(logs, index=False)
    published = dsm.published_by_target(logs)
    assert published["other_cost", 1, "up", 1.3] == (0.4025, 1.2366)
    assert dsm.published_by_target(tmp_path / "absent.csv") == {} == dsm.published_by_target(None)
    data = {(c, s): dsm.load_dataset(root, c, s) for c in conds for s in conds[c].seeds}
    conv = {(c, s, d): g for c in conds for s in conds[c].seeds for d in ("up", "down")
            if (g := dsm.load_convergence(root, c, s, d)) is not None}
    w = dsm.dataset_tables(conds, list(conds), data, conv, published=published)[1]
    w = w.set_index(["condition", "dataset", "chain", "target"])
    assert w.loc[("normal", 1, "up", 1.3), "published_walking_fraction"] == 0.5
    assert w.loc[("normal", 2, "up", 1.3), "published_walking_fraction"] == 0.25
    assert w.loc[("other_cost", 1, "up", 1.3), "published_speed_median"] == 1.2366
    assert pd.isna(w.loc[("normal", 1, "down", 1.2), "published_walking_fraction"])  # not in the logs
    assert w.loc[("other_cost", 1, "up", 1.3), "published_target"] == 1.3


def test_a_scaled_condition_is_set_beside_the_published_chain_at_its_logged_target(study, tmp_path):
    """A condition searching at target_scale × its config's targets (the short body, 0.8) is
    compared with the published log of target / target_scale: here 1.3 / 0.5 = 2.6."""
    from reflexlib.report import datasets as dsm
    root, conds = study
    conds["other_cost"].target_scale = 0.5
    logs = tmp_path / "search_targets.csv"
    pd.DataFrame([("other_cost", 1, "up", 1.3, 0.9, 1.0), ("other_cost", 1, "up", 2.6, 0.4, 1.2)],
                 columns=["condition", "dataset", "chain", "target", "walking_fraction",
                          "speed_median"]).to_csv(logs, index=False)
    data = {(c, s): dsm.load_dataset(root, c, s) for c in conds for s in conds[c].seeds}
    conv = {(c, s, d): g for c in conds for s in conds[c].seeds for d in ("up", "down")
            if (g := dsm.load_convergence(root, c, s, d)) is not None}
    w = dsm.dataset_tables(conds, list(conds), data, conv, published=dsm.published_by_target(logs))[1]
    r = w.set_index(["condition", "dataset", "chain", "target"]).loc[("other_cost", 1, "up", 1.3)]
    assert (r["published_target"], r["published_walking_fraction"], r["published_speed_median"]) == (2.6, 0.4, 1.2)


def test_walking_by_target_beside_the_published_normal_1(study):
    from reflexlib.report.claims import PAPER_PER_TARGET
    root, conds = study
    w = _tables(root, conds)[1].set_index(["condition", "dataset", "chain", "target"])
    r = w.loc[("normal", 1, "up", 1.3)]
    assert (r["n_walking"], r["walking_fraction"], r["speed_median"]) == (4, 4 / 6, pytest.approx(1.265))
    assert (r["published_walking_fraction"], r["published_speed_median"]) == PAPER_PER_TARGET["up", 1.3]
    assert w.loc[("normal", 1, "down", 1.2), "published_walking_fraction"] == 0.426
    running = w.loc[("normal", 1, "up", 1.4)]                # unfinished: its samples are in the checkpoint
    assert pd.isna(running["n_walking"]) and pd.isna(running["walking_fraction"])
    assert running["published_walking_fraction"] == 0.662
    other = w.loc[("other_cost", 1, "up", 1.3)]              # the published numbers are normal 1's
    assert other["n_walking"] == 2
    assert pd.isna(other["published_walking_fraction"]) and pd.isna(other["published_speed_median"])


def test_walking_fractions_leave_the_injected_start_mean_out(tmp_path):
    """The injected start mean (§1) is neither a sample nor a counted trial: with λ = 2 and one
    injected trial in the first of 3 generations, 4 samples are 4 of 5 counted trials, as the
    published logs count them; the log's walking fractions (0.5 each) count 2.5 walkers."""
    from types import SimpleNamespace
    _chain(tmp_path, "normal", "seed1_up", [(1.3, 3)], 1000, 10.0, [(1.3, [1.2, 1.25, 1.3, 1.28])],
           injected=True)
    _chain(tmp_path, "normal", "seed1_down", [(1.2, 3)], 1000, 10.0, [(1.2, [1.2])])
    s, w, _ = _tables(tmp_path, {"normal": SimpleNamespace(seeds=(1,), popsize=2, target_scale=1.0)})
    w = w.set_index(["chain", "target"])
    assert w.loc[("up", 1.3), "walking_fraction"] == pytest.approx(4 / 5)
    assert w.loc[("down", 1.2), "walking_fraction"] == pytest.approx(1 / 6)
    assert s["n_trials"].tolist() == [12]
    assert s["walking_fraction"].tolist() == pytest.approx([5 / 11])
    assert s["n_walking_log"].tolist() == pytest.approx([2.5 + 3.0])


def test_a_replaced_chain_is_in_no_dataset_and_its_seconds_stay_in_the_study(tmp_path):
    """Dataset 1's down chain replaced by seed 4's (chains/replaced.json): the dataset merges
    seed1_up and seed4_down, the lost seed1_down is in no dataset, its log is the record per target
    (:func:`replaced_table`), and its seconds count in the study's wall."""
    import json
    from reflexlib.report import datasets as dsm
    from reflexlib.study import check_replaced, read_replaced, replaced_path
    from types import SimpleNamespace
    _chain(tmp_path, "normal", "seed1_up", [(1.3, 2)], 1000, 10.0, [(1.3, [1.3, 1.31])])
    _chain(tmp_path, "normal", "seed1_down", [(1.2, 2), (1.1, 2)], 500, 50.0, [(1.2, [1.2]), (1.1, [])])
    _chain(tmp_path, "normal", "seed4_down", [(1.2, 2)], 500, 20.0, [(1.2, [1.15, 1.18, 1.2])])
    (tmp_path / "normal" / "chains" / "replaced.json").write_text(json.dumps(
        {"replaced": [{"dataset": 1, "chain": "down", "seed": 4, "why": "lost walking at 1.1"}]}))
    rep = check_replaced(read_replaced(replaced_path(tmp_path, "normal")), (1,))
    cond = SimpleNamespace(seeds=(1,), popsize=2, replaced=rep, target_scale=1.0,
                           chain_folders=lambda s: {"up": "seed1_up", "down": "seed4_down"})
    data = {("normal", 1): dsm.load_dataset(tmp_path, "normal", 1, cond.chain_folders(1))}
    assert sorted(data["normal", 1][0]["speed"]) == [1.15, 1.18, 1.2, 1.3, 1.31]
    conv = {("normal", 1, "up"): dsm.load_convergence(tmp_path, "normal", 1, "up"),
            ("normal", 1, "down"): dsm.load_convergence(tmp_path, "normal", 4, "down"),
            ("normal", 1, dsm.replaced_key("down")): dsm.load_convergence(tmp_path, "normal", 1, "down")}
    s, w, _ = dsm.dataset_tables({"normal": cond}, ["normal"], data, conv)
    assert s["n_trials"].tolist() == [8] and s["n_walking"].tolist() == [5]
    assert sorted(w["chain"]) == ["down", "up"]                    # the lost chain is in no dataset
    # the study's wall is its longest chain, the lost one (200 s): dataset 1 holds 60 of 260 s of it
    assert s["wall_equivalent_s"].tolist() == pytest.approx([60 / 260 * 200])
    t = dsm.replaced_table({"normal": cond}, ["normal"], conv)
    assert t["target"].tolist() == [1.2, 1.1] and t["replaced_by"].tolist() == ["seed4_down"] * 2
    assert t["walking_fraction"].tolist() == [0.5, 0.5] and t["n_trials"].tolist() == [4, 4]
    assert (t["lost_chain"] == "seed1_down").all() and (t["why"] == "lost walking at 1.1").all()


def _normal_config(results, seeds):
    from reflexlib.study import validate_config
    return validate_config({"results": str(results), "run": ["normal"], "conditions": {"normal": {"seeds": seeds}}})


@pytest.mark.parametrize("entry, names", [
    ({"dataset": 2, "chain": "down", "seed": 4, "why": "x"}, "dataset 2 is not one of the seeds"),
    ({"dataset": 1, "chain": "down", "seed": 3, "why": "x"}, "seed 3 is already a dataset's"),
    ({"dataset": 1, "chain": "sideways", "seed": 4, "why": "x"}, "chain must be up or down"),
    ({"dataset": 1, "chain": "down", "seed": 4}, "not a record of replaced chains"),
])
def test_a_bad_record_of_replaced_chains_names_its_file(tmp_path, entry, names):
    import json
    from reflexlib.study import load_condition
    cfg = _normal_config(tmp_path, seeds=[1, 3])
    path = tmp_path / "normal" / "chains" / "replaced.json"
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps({"replaced": [entry]}))
    with pytest.raises(ValueError, match=names) as e:
        load_condition(cfg, "normal")
    assert str(path) in str(e.value)
    assert load_condition(cfg, "normal", results=tmp_path / "other").replaced == ()   # no record: none


def test_a_chain_is_replaced_once_by_a_seed_of_its_own(tmp_path):
    import json
    from reflexlib.study import load_condition
    cfg = _normal_config(tmp_path, seeds=[1, 2])
    path = tmp_path / "normal" / "chains" / "replaced.json"
    path.parent.mkdir(parents=True)
    two = [{"dataset": 1, "chain": "down", "seed": s, "why": "x"} for s in (4, 5)]
    path.write_text(json.dumps({"replaced": two}))
    with pytest.raises(ValueError, match="seed1_down is replaced twice"):
        load_condition(cfg, "normal")
    path.write_text(json.dumps({"replaced": [two[0], {**two[0], "chain": "up"}]}))
    with pytest.raises(ValueError, match="seed 4 is already"):
        load_condition(cfg, "normal")


def test_a_condition_takes_its_replaced_chains_as_data(tmp_path):
    """reflexlib.study.condition reads no file: with the record read by its caller (as
    load_condition and workflow/rules/common.smk do) it is the condition load_condition reads
    from the config's results folder; the records passed are checked as the file's are, naming
    the record; none passed, it does not know which chains its datasets merge and says so,
    rather than take the lost chain."""
    import json
    from reflexlib.study import ReplacedChain, condition, load_condition, read_replaced, replaced_path
    cfg = _normal_config(tmp_path, seeds=[1, 2])
    path = replaced_path(cfg["results"], "normal")
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps({"replaced": [{"dataset": 1, "chain": "down", "seed": 4, "why": "x"}]}))
    read = load_condition(cfg, "normal")
    assert read.replaced == (ReplacedChain(1, "down", 4, "x"),) and read.chain_folders(1)["down"] == "seed4_down"
    assert condition(cfg, "normal", replaced=read_replaced(path), record=path) == read
    assert condition(cfg, "normal", replaced=()).replaced == ()
    assert load_condition(cfg, "normal", results=tmp_path / "elsewhere").replaced == ()
    unknown = condition(cfg, "normal")
    assert unknown.seeds == (1, 2) and unknown.chain_settings(1, "up").seed == 1
    for ask in (lambda: unknown.replaced, lambda: unknown.chain_folders(1)):
        with pytest.raises(ValueError, match="^condition normal: its chains that lost walking .*load_condition"):
            ask()
    path.write_text("not json")                 # condition() reads no file: a broken record is not read
    assert condition(cfg, "normal").seeds == (1, 2)
    with pytest.raises(ValueError, match=f"^{path}: not a record of replaced chains"):
        load_condition(cfg, "normal")
    with pytest.raises(ValueError, match=f"^{path}: seed1_down -> seed 2: seed 2 is already"):
        condition(cfg, "normal", replaced=[ReplacedChain(1, "down", 2, "x")], record=path)
    with pytest.raises(ValueError, match="^conditions.normal: replaced chains: seed3_up -> seed 4: dataset 3"):
        condition(cfg, "normal", replaced=[ReplacedChain(3, "up", 4, "x")])


def _tracking_trace(lag=0.3, amp=0.2, period=1.0, dt=0.005, T=40.0):
    """A walker whose v_x trails a ramped target by ``lag`` s, with a within-stride oscillation of
    ``period`` s (strides: stance_r on for the first 60% of each period)."""
    t = np.arange(0, T, dt)
    target = np.interp(t, [0, 10, 20, 30, T], [1.0, 1.0, 1.5, 1.5, 1.2])
    vx = np.interp(t - lag, t, target) + amp * np.sin(2 * np.pi * t / period)
    stance = ((t % period) < 0.6 * period).astype(float)
    return pd.DataFrame({"time": t, "vx": vx, "target": target, "stance_r": stance})


def test_moving_average_tracking_measures_lag_and_oscillation():
    tr = _tracking_trace()
    m = an.moving_average_tracking(tr, t_start=2.0)
    assert m["lag"] == pytest.approx(0.3, abs=0.006)              # one grid step
    assert m["within_stride_std"] == pytest.approx(0.2 / np.sqrt(2), rel=0.02)
    # the error is the lag on the ramps: 0.05 m/s² × 0.3 s over 10 + ~10 s of 37 s, and 0 elsewhere
    assert 0.005 < m["rms"] < 0.015
    assert an.moving_average_tracking(_tracking_trace(lag=0.0), 2.0)["rms"] < 0.002
    assert np.isnan(an.moving_average_tracking(tr, t_start=36.0)["rms"])    # under 5 s left


def test_stride_speeds_and_their_lag():
    tr = _tracking_trace(lag=0.5, amp=0.1)
    st = an.stride_speeds(tr, t_start=2.0)
    assert len(st) == 37 and (np.diff(st["t_mid"]) == pytest.approx(1.0))
    assert an.tracking_lag(tr, st) == pytest.approx(0.5, abs=0.051)
    assert np.isnan(an.tracking_lag(tr, st.iloc[:3]))                   # less than 5 s of strides
