"""reflexlib.report.claims: verdicts from small hand-made tables. The paper's own numbers, put in our
tables' shape, must reproduce every claim (the tolerances accept the paper); broken ones must not."""
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from reflexlib.report import claims
from reflexlib.report.claims import (NOT_APPLICABLE, NOT_REPRODUCED, NOT_TESTABLE, PARTLY, REPRODUCED,
                              Context, mean_std, verdicts)

TARGETS = claims.PAPER_TARGETS


def rel_rows(keycol, values, v_range=(0.7, 1.6), **extra):
    """A relative-∫CoT table: one row per key with its per-dataset columns."""
    rows = []
    for key, per in values.items():
        rows.append({keycol: key, **extra, "v_min": v_range[0], "v_max": v_range[1],
                     **{f"rel_dataset{d + 1}": x for d, x in enumerate(per)}})
    return pd.DataFrame(rows)


#: per-dataset offsets from normal 1's walking fraction (the published logs' datasets: 3 up, 2 down)
OFFSETS = {"up": (-0.03, 0.0, 0.03), "down": (-0.03, 0.03)}


def per_target_rows(shift=0.0):
    """The targets after the first of each chain, normal 1's fraction (+ shift) ± the offsets."""
    first = {c: v for c, (v, _) in claims.PAPER_FIRST_TARGET.items()}
    return pd.DataFrame([dict(condition="normal", dataset=d + 1, chain=c, target=t, generations=300,
                              walking_fraction=f + shift + off)
                         for (c, t), (f, _) in claims.PAPER_PER_TARGET.items() if t != first[c]
                         for d, off in enumerate(OFFSETS[c])])


def paper_tables(v_range=(0.7, 1.6)):
    """The paper's numbers (docs/published_numbers.md) in the shape of our tables."""
    ds = pd.DataFrame({"condition": "normal", "dataset": [1, 2, 3], "n_trials": claims.PAPER_TRIALS,
                       "n_walking": claims.PAPER_SAMPLES, "speed_min": claims.PAPER_SPEED_MIN,
                       "speed_max": claims.PAPER_SPEED_MAX})
    wt = pd.DataFrame({"condition": "normal", "dataset": [1, 2, 3, 1, 2], "generations": 300,
                       "chain": ["up"] * 3 + ["down"] * 2, "target": [1.3] * 3 + [1.2] * 2,
                       "walking_fraction": [0.393, 0.429, 0.407, 0.426, 0.373]})
    wt = pd.concat([wt, per_target_rows()], ignore_index=True)
    gg = pd.DataFrame([dict(condition="normal", dataset=d, variant=f"A={a}", target=t, steady=True,
                            speed=t - 0.035 if t == 0.75 else t + 0.01,
                            cot=0.44 + 0.13 * (t - 0.75) / 0.85)
                       for d in (1, 2, 3) for a in ("1", "1e6") for t in TARGETS])
    fig10 = rel_rows("variant", {"A=1": [1, 1, 1], "A=10": [0.99905, 0.99466, 0.99684],
                                 "A=100": [0.99688, 0.99291, 0.99500],
                                 "A=1e4": [0.99457, 0.98940, 0.99453],
                                 "A=1e6": [0.99357, 0.98706, 0.99253]}, v_range)
    fig10["A"] = [1, 10, 100, 1e4, 1e6]
    deltas = {"G_HFL": [1.26, 1.84, 0.27], "l_off_HAM": [0.49, 0.74, 1.44], "theta_ref": [0.5, 0.9, 0.73],
              "l_off_HFL": [0.36, 0.36, 0.36], "d_SP": [0.28, 0.1, 0.46]}
    fig12 = pd.DataFrame([{"param": p, "v_min": v_range[0], "v_max": v_range[1],
                           **{f"delta_dataset{d + 1}": x / 100 for d, x in enumerate(v)}}
                          for p, v in deltas.items()])
    fig14 = rel_rows("variant", {"circuits12": [0.98426, 0.98626, 0.98826],
                                 "all": [0.99357, 0.98706, 0.99294]}, v_range)
    fig15 = pd.DataFrame({"muscle": ["HFL", "GLU", "HAM", "SOL"], "A1": [907.0, 975.0, 2488.0, 1635.0],
                          "circuits12_minus_A1": [-78.0, -23.0, -97.0, 30.0], "v_tar": 1.0})
    fig17 = pd.DataFrame({"variant": ["A1", "circuits12", "Amax"], "n_swings": 20,
                          "mean_u_HFL_swing": [0.30, 0.25, 0.26]})
    fig8 = pd.DataFrame([dict(speed=v, variable=k, R=r, steady=True)
                         for v in claims.PAPER_FIG8_SPEEDS
                         for k, r in (("grf_z", 0.4), ("grf_x", 0.2), ("hip", 0.96), ("knee", 0.98),
                                      ("ankle", -0.07))])
    fig9 = pd.DataFrame({"schedule": ["A", "B"], "status": "steady", "steady": True, "walked_s": [64.0, 66.0],
                         "rms_error": [0.034, 0.028], "lag_s": [0.25, 0.275]})
    fig18 = pd.concat([rel_rows("key", {"circuits12": [c - cs, c + cs], "all": [a - s, a + s]},
                                condition=cond)
                       for cond, ((c, cs), (a, s)) in claims.PAPER_CIRCUITS.items() if cond != "normal"])
    return {"dataset_summary": ds, "dataset_walking_by_target": wt, "generated_gaits": gg,
            "fig10_relative_integrated_cot": fig10, "fig12_substitution_ranking": fig12,
            "fig14_circuits": fig14, "fig14_circuits_text": fig14.copy(), "fig15_muscle_energy": fig15, "fig17_hfl_swing": fig17,
            "fig08_correlation": fig8, "fig09_tracking": fig9, "fig18_robustness": fig18}


def by_key(v):
    return v.set_index("key")


def test_mean_std_is_ddof0_over_finite_values():
    assert mean_std([1.0, 3.0, np.nan]) == (2.0, 1.0, 2)
    assert mean_std([np.nan])[2] == 0


def test_paper_marks_keep_the_order_of_the_keys_and_mark_nothing_where_the_paper_has_no_number():
    m = claims.paper_marks(claims.PAPER_REL_A, [1e4, 3.0, 10.0])
    assert m.shape == (3, 2)
    assert tuple(m[0]) == claims.PAPER_REL_A[1e4] and tuple(m[2]) == claims.PAPER_REL_A[10.0]
    assert np.isnan(m[1]).all()
    assert claims.paper_marks({}, []).shape == (0, 2)


def test_the_papers_numbers_reproduce_every_claim():
    v = by_key(verdicts(paper_tables()))
    assert len(v) == len(claims.CLAIMS)
    assert (v["verdict"] == REPRODUCED).all(), v.loc[v["verdict"] != REPRODUCED, ["verdict", "why"]]
    assert v.loc["samples", "n"] == 3
    assert v.loc["rel_A1e6", "ours"] == "0.9911 ± 0.0029"        # mean ± np.std over datasets
    assert v.loc["robust_other_cost", "n"] == 2


def test_a_retried_schedule_says_so():
    t = paper_tables()
    t["fig09_tracking"]["attempts"] = [3, 1]
    v = by_key(verdicts(t))
    assert v.loc["tracking", "verdict"] == REPRODUCED
    assert v.loc["tracking", "ours"] == "(a) RMS 0.034 m/s, lag 0.250 s (retry, attempt 3); (b) RMS 0.028 m/s, lag 0.275 s"


def test_tracking_uses_the_papers_measure_where_the_table_has_it():
    """Against the 1 s moving average (the published numbers' measure), not the strides'."""
    t = paper_tables()
    t["fig09_tracking"]["rms_error"] = [0.09, 0.09]                     # the strides' would fail
    t["fig09_tracking"]["rms_error_ma1s"] = [0.036, 0.030]
    t["fig09_tracking"]["lag_ma1s"] = [0.24, 0.335]
    v = by_key(verdicts(t))
    assert v.loc["tracking", "verdict"] == REPRODUCED, v.loc["tracking", "why"]
    assert v.loc["tracking", "ours"] == "(a) RMS 0.036 m/s, lag 0.240 s; (b) RMS 0.030 m/s, lag 0.335 s"
    assert "against the 1 s average" in v.loc["tracking", "why"]
    t["fig09_tracking"]["rms_error_ma1s"] = [0.054, 0.030]
    assert by_key(verdicts(t)).loc["tracking", "verdict"] == PARTLY


def test_not_reproduced():
    t = paper_tables()
    t["dataset_summary"]["n_walking"] = [10_000, 12_000, 9_000]
    t["generated_gaits"].loc[t["generated_gaits"]["target"] > 1.2, "steady"] = False
    t["fig10_relative_integrated_cot"]["rel_dataset1"] = [1, 1.002, 1.004, 1.006, 1.01]
    t["fig10_relative_integrated_cot"][["rel_dataset2", "rel_dataset3"]] = np.nan
    t["fig14_circuits"].loc[0, ["rel_dataset1", "rel_dataset2", "rel_dataset3"]] = [1.01, 1.0, 1.02]
    t["fig15_muscle_energy"]["circuits12_minus_A1"] = [5.0, -23.0, -97.0, 30.0]
    t["fig17_hfl_swing"]["mean_u_HFL_swing"] = [0.25, 0.30, 0.26]
    t["fig08_correlation"].loc[t["fig08_correlation"]["variable"] == "knee", "R"] = 0.5
    t["fig09_tracking"]["steady"] = False
    v = by_key(verdicts(t))
    for key in ("samples", "steady", "falls_with_A", "rel_A1e6", "circuits", "energy", "swing",
                "hip_knee", "tracking"):
        assert v.loc[key, "verdict"] == NOT_REPRODUCED, key
    assert v.loc["rel_A1e6", "n"] == 1
    assert v.loc["span", "verdict"] == REPRODUCED                 # the others are untouched


def test_partly():
    t = paper_tables()
    t["fig14_circuits"].loc[0, ["rel_dataset1", "rel_dataset2", "rel_dataset3"]] = 0.999   # lower, not as low
    t["fig12_substitution_ranking"].loc[0, ["delta_dataset1", "delta_dataset2", "delta_dataset3"]] = 0.001
    t["fig10_relative_integrated_cot"]["rel_dataset1"] = [1, 0.99, 1.0, 0.97, 0.97]   # rises at 100
    t["fig09_tracking"].loc[0, "steady"] = False
    t["fig15_muscle_energy"]["circuits12_minus_A1"] = [-78.0, 0.0, -97.0, 30.0]
    v = by_key(verdicts(t))
    for key in ("circuits", "top_parameters", "falls_with_A", "rel_A1e6", "tracking", "energy"):
        assert v.loc[key, "verdict"] == PARTLY, key


@pytest.mark.parametrize("has_datasets", [True, False])
def test_missing_tables(has_datasets):
    """No table: nothing testable; in a run of the paper's own modulators (no dataset of ours,
    normal dataset 1 only) the dataset and robustness claims do not apply."""
    v = by_key(verdicts({}, Context(has_datasets=has_datasets)))
    own = ["samples", "first_target", "per_target", "span", "robust_short_body", "robust_double_delay", "robust_other_cost"]
    assert (v.drop(own)["verdict"] == NOT_TESTABLE).all()
    assert (v.loc[own, "verdict"] == (NOT_TESTABLE if has_datasets else NOT_APPLICABLE)).all()
    assert (v["n"] == 0).all()
    if has_datasets:
        assert v.loc["robust_short_body", "why"].startswith("not yet run")


def test_a_small_run_shows_its_numbers_but_is_not_tested_where_sizes_scale():
    t = paper_tables(v_range=(1.1, 1.3))
    t["dataset_summary"]["n_trials"] = 3600
    t["dataset_walking_by_target"]["generations"] = 20
    t["generated_gaits"] = t["generated_gaits"][t["generated_gaits"]["target"].between(1.05, 1.35)]
    v = by_key(verdicts(t))
    for key in ("samples", "first_target", "span", "steady", "cot_range", "rel_A1e6", "top_parameters"):
        assert v.loc[key, "verdict"] == NOT_TESTABLE, key
        assert v.loc[key, "ours"] != "—", key
    for key in ("falls_with_A", "circuits", "speed_error"):        # directions, any range
        assert v.loc[key, "verdict"] == REPRODUCED, key


def test_other_condition_rows_are_ignored():
    t = paper_tables()
    t["dataset_summary"]["condition"] = "other_cost"
    assert by_key(verdicts(t)).loc["samples", "verdict"] == NOT_TESTABLE
    v = by_key(verdicts(paper_tables(), Context(figure_condition="other_cost")))
    assert v.loc["circuits", "verdict"] == NOT_TESTABLE


def test_another_gait_protocol_makes_gait_claims_not_testable():
    assert claims.protocol_note(dict(claims.PAPER_PROTOCOL, seed=3, retries=0)) is None
    note = claims.protocol_note(dict(claims.PAPER_PROTOCOL, measure_from=2.0, measure_to=4.0))
    assert "measure_from 2" in note
    v = by_key(verdicts(paper_tables(), Context(protocol=note)))
    own = ["samples", "first_target", "per_target", "span"]       # not on generated gaits
    assert (v.loc[own, "verdict"] == REPRODUCED).all()
    assert (v.drop(own)["verdict"] == NOT_TESTABLE).all()
    assert v.loc["circuits", "why"].startswith("not the paper's gait protocol")


def test_walking_fraction_per_target():
    """Ours per target (mean over the datasets that logged the chain) against normal 1's: within
    TARGET_FRACTION_TOL at every target, at half of them, at fewer; not testable while a target is
    unfinished or missing, our numbers shown all the same."""
    def per_target(t):
        return by_key(verdicts(t)).loc["per_target"]

    t = paper_tables()
    r = per_target(t)
    assert r["verdict"] == REPRODUCED and r["n"] == 3
    assert r["ours"].startswith("17 targets: |ours − published| median 0.0, max 2.7 points (down 1.2: 39.9 ± 2.6% vs 42.6%)")

    wt = t["dataset_walking_by_target"]
    far = claims.TARGET_FRACTION_TOL + 0.01
    up = (wt["chain"] == "up") & (wt["target"] > 1.3)          # 7 of the 17 targets
    t["dataset_walking_by_target"] = wt.assign(walking_fraction=wt["walking_fraction"] + np.where(up, far, 0))
    assert per_target(t)["verdict"] == PARTLY
    t["dataset_walking_by_target"] = wt.assign(walking_fraction=wt["walking_fraction"] - far)
    assert per_target(t)["verdict"] == NOT_REPRODUCED
    t["dataset_walking_by_target"] = wt.assign(
        walking_fraction=wt["walking_fraction"] + np.where(up, far - 0.02, 0))   # just within
    assert per_target(t)["verdict"] == REPRODUCED

    running = wt.copy()
    running.loc[(running["chain"] == "up") & (running["target"] == 2.0) & (running["dataset"] == 2),
                "generations"] = 150
    r = per_target(dict(t, dataset_walking_by_target=running))
    assert r["verdict"] == NOT_TESTABLE and "1 of 17 targets unfinished or missing (up 2)" in r["why"]
    assert r["ours"].startswith("17 targets")                   # datasets 1 and 3 finished it
    missing = wt[~((wt["chain"] == "down") & (wt["target"] < 0.65))]       # down 0.6, 0.5, 0.4
    r = per_target(dict(t, dataset_walking_by_target=missing))
    assert r["verdict"] == NOT_TESTABLE and r["why"].startswith("3 of 17 targets")
    assert r["ours"].startswith("14 targets")
    r = per_target(dict(t, dataset_walking_by_target=wt.assign(generations=20)))
    assert (r["verdict"], r["ours"]) == (NOT_TESTABLE, "—")


def per_dataset(t, *frames):
    """The figure-run tables of datasets 1-3: each dataset's copy of a one-dataset table."""
    return pd.concat([t.assign(dataset=d) for d, t in zip((1, 2, 3), frames)], ignore_index=True)


def test_figure_runs_are_judged_over_every_dataset():
    """Figs 8, 9, 15 and 17 at n = datasets: every dataset's modulator runs them."""
    t = paper_tables()
    f15, f9, f8 = t["fig15_muscle_energy"], t["fig09_tracking"], t["fig08_correlation"]
    hfl_up = f15.assign(circuits12_minus_A1=[40.0, -23.0, -97.0, 30.0])       # HFL rises in dataset 3
    t["fig15_muscle_energy"] = per_dataset(f15, f15, f15, hfl_up)
    fell = f9.assign(steady=False, status="fell (contact)", walked_s=5.0)
    t["fig09_tracking"] = per_dataset(f9, f9, fell, fell)
    low = f8.assign(R=np.where(f8["variable"] == "hip", 0.9, f8["R"]))
    t["fig08_correlation"] = per_dataset(f8, f8, f8, low)
    v = by_key(verdicts(t))
    assert (v.loc[["energy", "tracking", "hip_knee", "ankle", "grf"], "n"] == 3).all()
    # HFL: -8.6%, -8.6%, +4.4%: the mean is -4.3%, still at least 1% lower; GLU and HAM too
    assert v.loc["energy", "verdict"] == REPRODUCED and "dataset 1 -8.6%, 2 -8.6%, 3 +4.4%" in v.loc["energy", "ours"]
    assert v.loc["tracking", "verdict"] == PARTLY and "2 of 6 schedules" in v.loc["tracking", "why"]
    assert v.loc["tracking", "ours"].startswith("dataset 1: (a) RMS 0.034 m/s")
    assert v.loc["hip_knee", "verdict"] == PARTLY and "dataset 1 ≥ 0.960, 2 ≥ 0.960, 3 ≥ 0.900" in v.loc["hip_knee", "ours"]
    t["fig09_tracking"] = per_dataset(f9, fell, fell, fell)
    assert by_key(verdicts(t)).loc["tracking", "why"] == "all 6 schedules fell"


def test_fig14_both_ways_and_the_rule_recorded():
    t = paper_tables()
    t["fig14_circuits"]["rule"] = "the script's points"
    text = t["fig14_circuits_text"]
    text.loc[text["variant"] == "circuits12", ["rel_dataset1", "rel_dataset2", "rel_dataset3"]] = 0.999
    v = by_key(verdicts(t))
    assert (v.loc["circuits", "verdict"], v.loc["circuits_text", "verdict"]) == (REPRODUCED, PARTLY)
    assert v.loc["circuits", "rule"] == "the script's points" and v.loc["samples", "rule"] == ""


def test_leave_one_target_out_says_which_omission_moves_a_verdict():
    t = paper_tables()
    fig14 = t["fig14_circuits"]
    loo = pd.concat([fig14.assign(omit_dataset=d, omit_target=x) for d in (1, 2, 3) for x in (0.8, 1.6)],
                    ignore_index=True)
    odd = (loo["omit_dataset"] == 1) & (loo["omit_target"] == 1.6) & (loo["variant"] == "circuits12")
    loo.loc[odd, ["rel_dataset1", "rel_dataset2", "rel_dataset3"]] = 1.001      # without it, no gain
    t["loo_fig14_circuits"] = loo
    t["loo_fig14_circuits_text"] = loo.assign(**{c: loo[c].where(~odd, 0.98)       # there a gain
                                                 for c in ("rel_dataset1", "rel_dataset2", "rel_dataset3")})
    v = by_key(verdicts(t))
    assert v.loc["circuits", "loo"] == ("1 of 6 omissions move it: without 1.6 of dataset 1: not reproduced")
    assert v.loc["circuits_text", "loo"] == "survives all 6 omissions"
    assert v.loc["samples", "loo"] == "—"                        # no ∫CoT table
    one = claims.leave_one_out_verdicts(claims.CLAIMS[[c.key for c in claims.CLAIMS].index("circuits")], t, Context())
    assert list(one.columns) == ["omit_dataset", "omit_target", "ours", "verdict"] and len(one) == 6


def test_a_parameter_whose_fits_miss_the_core_range_is_left_out_there():
    """Fig 12 by the recorded rule: a substitution whose gaits fall at the slow targets of one
    dataset has a narrower range there; that value is not the paper's size and is left out."""
    t = paper_tables()
    f12 = t["fig12_substitution_ranking"]
    for d in (1, 2, 3):
        f12[f"v_min_dataset{d}"], f12[f"v_max_dataset{d}"] = 0.7, 1.6
    f12.loc[f12["param"] == "d_SP", ["delta_dataset2", "v_min_dataset2"]] = [0.05, 1.1]   # 5% over 1.1-1.6
    v = by_key(verdicts(t))
    assert v.loc["top_parameters", "verdict"] == REPRODUCED
    assert "1 value(s) over a range narrower than 0.8–1.5 m/s left out" in v.loc["top_parameters", "why"]


def _doc_section(title: str) -> str:
    """The text of one section of docs/published_numbers.md (its heading starts with ``title``)."""
    text = (Path(__file__).resolve().parents[1] / "docs/published_numbers.md").read_text()
    part = text.split("\n## " + title, 1)[1]
    return part.split("\n## ", 1)[0]


def _mean_std(cell: str, scale: float = 1.0) -> tuple:
    m, s = (float(x.strip().rstrip("%")) * scale for x in cell.split("±"))
    return m, s


def _table_rows(section: str) -> list[list[str]]:
    """The body rows of the first Markdown table of ``section``, as lists of cells."""
    rows = [ln for ln in section.splitlines() if ln.startswith("|")]
    return [[c.strip() for c in ln.strip("|").split("|")] for ln in rows[2:]]


def test_the_papers_numbers_drawn_beside_ours_are_those_of_the_docs():
    """The paper's numbers that the figures mark over our bars and the verdicts compare with
    (Figs 10, 12, 14 and 18) are those of docs/published_numbers.md, value for value."""
    powers = {"10": 10.0, "10²": 100.0, "10⁴": 1e4, "10⁶": 1e6}
    fig10 = {powers[r[0]]: _mean_std(r[1]) for r in _table_rows(_doc_section("Fig 10"))}
    assert fig10 == claims.PAPER_REL_A
    fig12 = {r[0]: _mean_std(r[1], 0.01) for r in _table_rows(_doc_section("Fig 12"))
             if "±" in r[1]}
    assert set(fig12) == set(claims.PAPER_SUBSTITUTION)
    for p, (m, s) in claims.PAPER_SUBSTITUTION.items():
        assert fig12[p] == pytest.approx((m, s), abs=1e-12), p
    assert set(claims.PAPER_TOP) == {"G_HFL", "l_off_HAM", "theta_ref"}
    names = {"normal": "normal", "short body": "short_body", "doubled delay": "double_delay",
             "other cost": "other_cost"}
    keys = ("circuit1", "circuit2", "circuits12", "all")
    fig14 = {names[r[0].split(" (")[0]]: dict(zip(keys, map(_mean_std, r[1:])))
             for r in _table_rows(_doc_section("Fig 14 and Fig 18"))}
    assert fig14 == claims.PAPER_VARIANTS
