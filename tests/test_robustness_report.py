"""reflexlib.report.robustness: Fig 18's conditions beside the published run, from the config and
small hand-made dataset tables."""
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from reflexlib.report import robustness
from reflexlib.report.claims import PAPER_DATASETS
from reflexlib.study import condition, load_config

ROBUST = ("short_body", "double_delay", "other_cost")


def conditions(**override):
    """The default config's robustness conditions, each condition's entries ``override[name]``
    replaced."""
    cfg = load_config("config.yaml")
    for name, entries in override.items():
        cfg["conditions"][name].update(entries)
    return {n: condition(cfg, n) for n in ROBUST}


def test_the_default_config_departs_from_the_script_where_the_docs_say_and_only_there():
    deps = {(d.condition, d.setting): v for d, v in robustness.departures(conditions())}
    assert deps == {("short_body", "target_scale"): 0.8, ("short_body", "gait_start_target"): 1.0008,
                    ("double_delay", "sigma0"): 0.045, ("other_cost", "alpha_t"): 1.0}
    # set back to the script's values, none is left
    back = conditions(short_body={"target_scale": 1.0, "gait_start_target": 1.251}, double_delay={"sigma0": 0.1},
                      other_cost={"cost": {"alpha_c": 2500, "alpha_v": 5, "alpha_t": 0}})
    assert robustness.departures(back) == []
    for d in robustness.DEPARTURES:      # each cites a page the clone has
        assert (Path(__file__).parents[1] / d.doc).exists(), d.doc


def test_the_settings_table_names_what_each_condition_changes():
    t = robustness.settings_table(conditions()).set_index("condition")
    assert list(t.columns) == robustness.SETTING_COLUMNS[1:]
    assert t.loc["short_body", "body"] == "short" and t.loc["double_delay", "body"] == "normal"
    assert t.loc["double_delay", "delays"] == "8 4 2" and t.loc["other_cost", "delays"] == "4 2 1"
    assert t.loc["other_cost", "alpha_c"] == 2500 and t.loc["short_body", "alpha_c"] == 5000
    assert t.loc["short_body", "gait_start_target"] == 1.0008 and t.loc["other_cost", "gait_start_target"] == 1.251


def by_target_rows(name, dataset, targets, ours, published):
    return [dict(condition=name, dataset=dataset, chain=c, target=t, walking_fraction=o,
                 published_walking_fraction=p)
            for (c, t), o, p in zip(targets, ours, published)]


def test_datasets_sit_beside_the_published_dataset_of_their_number():
    conds = conditions()
    summary = pd.DataFrame([
        dict(condition="short_body", dataset=d, n_trials=78_000, n_walking=w, speed_min=0.3, speed_max=1.2)
        for d, w in ((1, 50_000), (2, 49_000), (3, 48_000))]
        + [dict(condition="normal", dataset=1, n_trials=102_000, n_walking=1, speed_min=0.5, speed_max=1.6)])
    first_up, first_down = conds["short_body"].chains["up"][0], conds["short_body"].chains["down"][0]
    second_up = conds["short_body"].chains["up"][1]
    wt = pd.DataFrame(
        by_target_rows("short_body", 1, [("up", first_up), ("up", second_up), ("down", first_down)],
                       [0.70, 0.10, 0.80], [0.72, 0.61, 0.882])
        + by_target_rows("short_body", 2, [("up", first_up), ("down", first_down)], [0.5, 0.6], [0.764, np.nan]))
    t = robustness.datasets_beside_published(summary, wt, conds)
    assert list(t.columns) == robustness.DATASET_COLUMNS
    assert list(t["condition"]) == ["short_body"] * 3            # only the conditions asked for
    one, two, three = (t.iloc[i] for i in range(3))
    paper = PAPER_DATASETS["short_body"]
    assert one.published_walking == paper["samples"][0] and two.published_walking == paper["samples"][1]
    assert (one.published_speed_min, one.published_speed_max) == paper["span"][0]
    assert one.published_trials == 78_000
    assert np.isnan(three.published_walking)                     # the paper has two datasets
    # the first targets are the chains' first, not another target of the chain
    assert (one.first_up, one.published_first_up) == (0.70, 0.72)
    assert (one.first_down, one.published_first_down) == (0.80, 0.882)
    assert one.targets == 3 and one.per_target_gap_max == pytest.approx(0.51)
    assert one.per_target_gap_median == pytest.approx(0.082)
    assert two.targets == 1                                      # a target with no published log is not a gap
    assert np.isnan(three.first_up)                              # no rows: not known
    gaps = robustness.first_target_gaps(t).set_index("condition").loc["short_body"]
    assert gaps.chains == 4 and gaps.published_chains == 3
    assert gaps.ours == pytest.approx((0.70 + 0.80 + 0.5 + 0.6) / 4)
    assert gaps.published == pytest.approx((0.72 + 0.882 + 0.764) / 3)
    assert gaps.gap == pytest.approx(gaps.ours - gaps.published)


def test_no_dataset_tables_give_an_empty_table():
    t = robustness.datasets_beside_published(None, None, conditions())
    assert t.empty and list(t.columns) == robustness.DATASET_COLUMNS
