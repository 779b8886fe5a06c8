"""What moved the ∫CoT verdicts of the normal condition when the analysis took the published scripts'
conventions (docs/measurements.md, "The normal claims before and after the published conventions").

    python benchmarks/claims_before_after.py [--results results]

No simulation: the committed gaits of the normal condition (``<results>/normal/gaits/seed*_*.csv``)
fitted four ways, the two conventions that changed crossed:

- the points of a fit: each variant on its own steady gaits, integrated over one fixed range (the
  condition's ``cot_range``), as before; or the recorded rule (:func:`reflexlib.analysis.rule_table`:
  a variant and its baseline on the targets where both walk steadily, over their span), as now;
- the speed-miss exclusion: gaits missing their target by more than 0.05 m/s left out (as before,
  everywhere), or none (as now; Fig 14's text way keeps it).

It prints, per way, Fig 10's relative ∫CoT per A (per dataset at A = 10⁶), Fig 14's circuits 1&2
against all 56, and Fig 12's parameters above 0.5% (a value over a range narrower than 0.8–1.5 m/s
left out under the rule, as the verdict does). The first way gives the numbers of the analysis
before the change, the last those of ``<results>/tables`` now.
"""
import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from reflexlib import analysis as an

COT_RANGE, MISS, CORE, THRESHOLD = (0.7, 1.6), 0.05, (0.8, 1.5), 0.005
PAPER_TOP = ("G_HFL", "l_off_HAM", "theta_ref")


def load(results: Path, family: str) -> pd.DataFrame:
    files = sorted((results / "normal" / "gaits").glob(f"seed*_{family}.csv"))
    if not files:
        raise SystemExit(f"no {family} gaits under {results}/normal/gaits")
    return pd.concat([pd.read_csv(f) for f in files], ignore_index=True)


def before(table, baseline, miss, measure):
    """Each variant's curve through its own steady gaits, on the one fixed range (the old fit)."""
    f = an.relative_integrated_cot if measure == "relative" else an.substitution_ranking
    t = f(table, baseline=baseline, key="variant", v_range=COT_RANGE, max_miss=miss)
    return t[sorted(pd.unique(table["dataset"]))]


def rule(table, baseline, miss, measure):
    """The recorded rule; for Fig 12 a value over a range narrower than CORE left out."""
    t = an.rule_table(table, key="variant", baseline=baseline, cot_range=COT_RANGE, measure=measure,
                      max_miss=miss)
    sets = sorted(pd.unique(table["dataset"]))
    col = "rel" if measure == "relative" else "delta"
    v = t.set_index("variant")[[f"{col}_dataset{d}" for d in sets]].astype(float)
    v.columns = sets
    if measure == "delta":
        for d in sets:
            lo = t[f"v_min_dataset{d}"].astype(float).to_numpy()
            hi = t[f"v_max_dataset{d}"].astype(float).to_numpy()
            v.loc[~((lo <= CORE[0] + 1e-9) & (hi >= CORE[1] - 1e-9)), d] = np.nan
    return v


WAYS = {"own points, fixed range, exclusion (before)": (before, MISS),
        "own points, fixed range, no exclusion": (before, None),
        "rule (paired, span), exclusion": (rule, MISS),
        "rule (paired, span), no exclusion (now)": (rule, None)}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--results", type=Path, default=Path("results"))
    a = p.parse_args(argv)
    A, S, C = (load(a.results, f) for f in ("A", "substitution", "circuits"))
    fmt = lambda v: " ".join(f"{x:.4f}" for x in v)
    for way, (fit, miss) in WAYS.items():
        print(f"== {way}")
        rel = fit(A, "A=1", miss, "relative")
        print(f"  Fig 10 mean at A = 10, 10², 10⁴, 10⁶: "
              f"{fmt(rel.mean(axis=1).loc[['A=10', 'A=100', 'A=1e4', 'A=1e6']])}; "
              f"A = 10⁶ per dataset {fmt(rel.loc['A=1e6'])}")
        c = fit(C, "base", miss, "relative")
        gap = c.loc["circuits12"].mean() - c.loc["all"].mean()
        print(f"  Fig 14 1&2 {c.loc['circuits12'].mean():.4f} vs all {c.loc['all'].mean():.4f} "
              f"(gap {gap:+.4f}); per dataset 1&2 {fmt(c.loc['circuits12'])}, all {fmt(c.loc['all'])}")
        d = fit(S, "base", miss, "delta")
        mean = d.mean(axis=1, skipna=True).dropna().sort_values(ascending=False)
        above = mean[mean > THRESHOLD]
        print(f"  Fig 12 {len(above)} above 0.5%; the paper's three above: "
              f"{[q for q in PAPER_TOP if q in above.index]}; top "
              + ", ".join(f"{q} {100 * x:.2f}%" for q, x in above.head(5).items())
              + "; " + ", ".join(f"{q} {100 * mean.get(q, np.nan):.2f}%" for q in PAPER_TOP)
              + "; per dataset above: " + " ".join(str(int((d[k] > THRESHOLD).sum())) for k in d.columns))


if __name__ == "__main__":
    main()
