"""The Markdown report of a run: ``REPORT.md`` (a verdict for every claim of the paper, then each
figure beside the paper's claim and our number), ``tables/claims.csv`` (the verdicts,
:mod:`reflexlib.report.claims`) and ``manifest.json`` (:mod:`reflexlib.study.provenance`), from the
run's tables and figures (the workflow's rule report, ``workflow/scripts/report.py``).
"""
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd

from .. import analysis
from ..study import condition
from ..study.provenance import manifest
from . import claims, robustness

__all__ = ["write_report"]


def write_report(config: dict, results, *, report, claims_csv, manifest_json,
                 started_commit: str | None = None) -> None:
    """Write ``report`` (REPORT.md), ``claims_csv`` and ``manifest_json`` of the run in ``results``
    made with the validated ``config``. When the report is made alone for an earlier run (its
    tables and figures made under another commit), ``started_commit`` names that commit."""
    R = Path(results)
    T, F = R / "tables", R / "figures"


    def table(name):
        """A table of the run; its lists of targets (``targets_*``, ``dropped_*``: space-separated) as text."""
        p = T / name
        if not p.exists():
            return None
        t = pd.read_csv(p)
        for c in t.columns:
            if c.startswith(("targets_dataset", "dropped_dataset")):
                t[c] = t[c].map(lambda x: "" if pd.isna(x) else f"{x:g}" if isinstance(x, float) else str(x))
        return t


    def fmt(x, nd=3):
        try:
            return f"{float(x):.{nd}f}"
        except (TypeError, ValueError):
            return str(x)


    def md(df: pd.DataFrame, nd=4, cols=None) -> str:
        if df is None or df.empty:
            return "_(no rows)_\n"
        if cols is not None:
            df = df[[c for c in cols if c in df.columns]]
        df = df.loc[:, df.notna().any()]            # columns with no value say nothing
        cols = list(df.columns)
        out = ["| " + " | ".join(map(str, cols)) + " |", "|" + "---|" * len(cols)]
        for _, r in df.iterrows():
            out.append("| " + " | ".join((fmt(r[c], nd) if isinstance(r[c], float) else str(r[c])).replace("|", "\\|")
                                         for c in cols) + " |")
        return "\n".join(out) + "\n"


    def fig(name, caption):
        p = F / f"{name}.png"
        rel = p.relative_to(R)
        return f"![{caption}]({rel.as_posix()})\n" if p.exists() else f"_({name} was not drawn)_\n"


    durations = {}
    for b in sorted((R / "benchmarks").glob("*.tsv")):
        d = pd.read_csv(b, sep="\t")
        durations[b.stem] = float(d["s"].iloc[-1])
    man = manifest(config, durations, started_commit=started_commit)
    Path(manifest_json).write_text(json.dumps(man, indent=1))


    def provenance_line(man) -> str:
        """The commit that ran (HEAD when this report was made), the last commit that changed code,
        and whether tracked files outside results/ differ from it (reflexlib.study.provenance)."""
        if man["commit"] is None:
            return f"- commit unknown (not a git checkout), {man['date']}"
        code = ("" if man["code_commit"] in (None, man["commit"])
                else f"; its code is that of `{man['code_commit'][:12]}` (later commits change only results/)")
        if man["dirty"]:
            files = man["dirty_files"]
            state = (f"**dirty**: {len(files)} tracked file(s) outside results/ differ from it "
                     f"({', '.join(f'`{f}`' for f in files[:5])}{', …' if len(files) > 5 else ''})")
        else:
            state = "clean (no tracked file outside results/ differs)"
        earlier = ""
        if man.get("started_commit"):
            earlier = (f"; the tables and figures were made earlier under `{man['started_commit'][:12]}`"
                       + ("" if man["started_commit_in_history"] else " (not in this history: rewritten since)"))
        return (f"- commit `{man['commit']}` (HEAD when this report was made{code}); tree {state}{earlier}; "
                f"{man['date']}")


    s = ["# Reproduction report\n",
         "Koseki, Hayashibe & Owaki (2024), PLOS Comput Biol 20(1): e1011771, reproduced by `reflexlib`.\n",
         f"- results: `{R}`; conditions run: {', '.join(config['run'])}",
         provenance_line(man),
         f"- MuJoCo {man['packages']['mujoco']}, {man['machine']['cpus']} CPUs; measured job time (sum of "
         f"Snakemake benchmarks): {sum(durations.values()) / 60:.1f} min over {len(durations)} timed jobs; "
         "see `manifest.json`\n"]

    # The verdicts (reflexlib.report.claims): the condition that plays the paper's normal one
    run = config["run"]
    NORMAL = "normal" if "normal" in run else config["figure_condition"]
    HAS_DATASETS = condition(config, NORMAL).modulators is None
    TABLES = {p.stem: pd.read_csv(p) for p in sorted(T.glob("*.csv")) if p.name != "claims.csv"}
    CTX = claims.Context(NORMAL, HAS_DATASETS, config["figure_condition"],
                         claims.protocol_note(asdict(condition(config, NORMAL).protocol)))
    verdicts = claims.verdicts(TABLES, CTX)
    verdicts.to_csv(claims_csv, index=False)
    counts = verdicts["verdict"].value_counts()
    s += ["## Verdicts\n",
          f"Each claim of the paper for the normal condition (here `{NORMAL}`"
          + ("" if HAS_DATASETS else ": the paper's own modulators of normal dataset 1, so n = 1 and no dataset")
          + "), the paper's number (`docs/published_numbers.md`), ours (mean ± std over datasets, `np.std` "
          "ddof = 0; n = datasets, the figure runs of Figs 8, 9, 15 and 17 too: every dataset's "
          "modulator runs them, the figures show the first's) and a verdict. The "
          "tolerances are named and justified in `reflexlib/report/claims.py`, fixed before our numbers; the "
          "table is also `tables/claims.csv`. "
          + ", ".join(f"{counts.get(v, 0)} {v}" for v in claims.VERDICTS if counts.get(v, 0)) + ".\n",
          "Which gaits enter a ∫CoT fit (Figs 10, 12, 14, 18) is one recorded rule, the tables' and "
          "`claims.csv`'s `rule` column (`reflexlib.analysis.POINT_RULE`; docs/protocol.md §4): "
          f"*{analysis.point_rule()}*. No gait is left out for missing its target (the published Fig 10 "
          "and 12 scripts fit every gait); Fig 14 is given both ways, the script's (compared with the "
          "published numbers) and the text's (gaits missing the target by more than 0.05 m/s left out "
          "too). Beyond the paper, `loo`: whether the verdict survives leaving out any single target of "
          "any dataset (every fit of that dataset refitted without it, on its range; no new "
          "simulation).\n",
          md(verdicts.rename(columns={"figure": "fig"}),
             cols=["fig", "claim", "paper", "ours", "n", "verdict", "why", "loo"]), ""]

    def fit_cols() -> list:
        """The per-dataset columns of a ∫CoT table that record its rule's fits: range and targets left out."""
        sets = [int(d) for d in (condition(config, config["figure_condition"]).seeds)]
        return [c for d in sets for c in (f"v_min_dataset{d}", f"v_max_dataset{d}", f"dropped_dataset{d}")]


    ds = table("dataset_summary.csv")
    #: the dataset table's columns in the report: its samples, then its time
    DS_SAMPLES = ["condition", "dataset", "n_trials", "n_walking", "walking_fraction", "speed_min",
                  "speed_max", "cot_median", "targets_finished"]
    DS_TIMING = ["condition", "dataset", "n_trials", "control_steps", "chain_seconds",
                 "trials_per_chain_second", "wall_equivalent_s", "trials_per_wall_second", "c_step_us",
                 "efficiency", "efficiency_known"]


    def per_target_table(wt) -> pd.DataFrame | None:
        """Chain target × dataset walking fractions of the normal condition, with the published one."""
        if wt is None or wt.empty or NORMAL not in set(wt["condition"]):
            return None
        wt = wt[wt["condition"] == NORMAL]
        out = wt.set_index(["chain", "target", "dataset"])["walking_fraction"].unstack("dataset")
        out.columns = [f"dataset {c}" for c in out.columns]
        if "published_walking_fraction" in wt:          # (tables of notebook 01 with the published columns)
            out["published"] = wt.groupby(["chain", "target"])["published_walking_fraction"].first()
        return out.reset_index()


    def span_warnings(summary) -> list:
        """A line per dataset whose gait targets or ∫CoT range lie outside its samples' speeds: the
        modulator extrapolates there, and the tables have NaN or unsteady rows."""
        out = []
        for _, r in (summary.iterrows() if summary is not None else []):
            if r["condition"] not in config["run"]:
                continue
            c = condition(config, r["condition"])
            lo, hi = float(r["speed_min"]), float(r["speed_max"])
            outside = [v for v in c.gait_targets if not lo <= v <= hi]
            cot_out = not (lo <= c.cot_range[0] and c.cot_range[1] <= hi)
            if outside or cot_out:
                what = []
                if outside:
                    what.append("gait targets " + ", ".join(f"{v:g}" for v in outside))
                if cot_out:
                    what.append(f"the ∫CoT range {c.cot_range[0]:g}–{c.cot_range[1]:g}")
                out.append(f"- **warning**: {r['condition']} dataset {int(r['dataset'])} spans "
                           f"{lo:.3f}–{hi:.3f} m/s; {' and '.join(what)} lie outside it: the modulator "
                           "extrapolates there (expect NaN or unsteady rows in the tables below)")
        return out


    def replaced_lines(rep) -> list:
        """The chains that lost walking and what stands in for them (the record
        chains/replaced.json), with the lost chain's walking fraction per target: a replacement is
        chosen after seeing the loss."""
        if rep is None or rep.empty:
            return []
        out = ["Chains replaced (their record `<condition>/chains/replaced.json`; "
               "`tables/dataset_replaced_chains.csv`). Each "
               "lost walking: a whole target passed without a walking trial, and nothing in the "
               "protocol brings walking back. The replacement, a chain of the same settings and "
               "another seed, was chosen after seeing the loss; the lost chain stays in git, in no "
               "dataset, and its seconds count in the study's wall.\n"]
        for (c, d, name, by), g in rep.groupby(["condition", "dataset", "lost_chain", "replaced_by"], sort=False):
            frac = ", ".join(f"{t:g}: {f:.1%}" for t, f in zip(g["target"], g["walking_fraction"]))
            out.append(f"- {c} dataset {d}: {name} replaced by {by} ({g['why'].iloc[0]}); the lost "
                       f"chain's walking fraction per target {frac}")
        return out + [""]


    warn = span_warnings(ds)
    if warn:
        s += ["## Warnings\n", *warn, ""]
    s += ["## Fig 6 — the datasets\n",
          "Paper: about half of the 102,000 trials walk (about 50,000 samples per dataset); samples span "
          "about 0.56–1.69 m/s; CoT over speed is concave-up.\n", fig("fig06_dataset", "Fig 6"),
          fig("figS1_convergence", "S1")]
    if HAS_DATASETS:
        s += ["Samples (`tables/dataset_summary.csv`; walking fraction of the counted trials of the "
              "finished targets):\n", md(ds, cols=DS_SAMPLES),
              "Time (measured, not extrapolated): control steps and seconds of both "
              "chains; per machine (CPU), the 2-core wall equivalent is the dataset's share of the "
              "study's trials there × the study's wall there (its longest chain), summed; efficiency = "
              "Σ control steps × that CPU's bare step cost (median of `benchmarks/study_efficiency*.json`) "
              "/ (wall equivalent × cores), over the machines with a measured cost "
              "(`efficiency_known`: their share of the wall; `tables/dataset_efficiency_by_machine.csv`).\n",
              md(ds, cols=DS_TIMING),
              "Walking fraction per target, ours per dataset beside the published normal 1 "
              "(`tables/dataset_walking_by_target.csv`):\n", fig("fig06_walking_by_target", "per target"),
              md(per_target_table(table("dataset_walking_by_target.csv")))]
        s += replaced_lines(table("dataset_replaced_chains.csv"))
    else:
        s += ["_Not applicable: this run analyses the paper's own modulators and has no dataset._\n"]

    gg = table("generated_gaits.csv")
    s += ["## Generated gaits (Fig 10 left, protocol §3)\n",
          "Paper: steady at every target 0.75–1.6 m/s for every A, measured speed within about 0.04 m/s "
          "of the target, CoT about 0.44–0.57.\n"]
    if gg is not None and not gg.empty:
        steady = gg[gg.steady.astype(bool)]
        s.append(f"Ours: {len(steady)} of {len(gg)} gaits steady; |speed − target| median "
                 f"{fmt((steady.speed - steady.target).abs().median())} m/s, max "
                 f"{fmt((steady.speed - steady.target).abs().max())}; CoT {fmt(steady.cot.min())}–"
                 f"{fmt(steady.cot.max())}.\n")
        if "attempts" in gg.columns:    # the published protocol's retry with a shifted window (§3)
            retried = gg[gg.attempts > 1]
            gp = config.get("gait_protocol", {})
            w = gp.get("offset_range", 2.0)
            s.append(f"Retry with a shifted window (up to {gp.get('retries', 20)} re-runs, offset "
                     f"r ~ U(−{w:g}, {w:g}) m): {len(retried[retried.steady.astype(bool)])} gaits needed one "
                     f"and walked, {len(retried[~retried.steady.astype(bool)])} fell at every attempt; the other "
                     f"{len(gg) - len(retried)} walked at r = 0.\n")
            s.append(md(retried, cols=["condition", "dataset", "variant", "target", "steady", "attempts", "offset",
                                       "speed", "cot"]))
    s += [fig("fig10_cot", "Fig 10"), "### Relative ∫CoT against A (Fig 10 right)\n",
          "Paper: ∫CoT falls as A grows, about −1% at A = 10⁶ (n = 3).\n",
          md(table("fig10_relative_integrated_cot.csv"), cols=["variant", "mean", "std", "n", *fit_cols()])]

    s += ["## Figs 11–12 — single-parameter substitution\n",
          "Paper: three parameters move ∫CoT by more than 0.5%: G_HFL, l_off_HAM and theta_ref.\n",
          fig("fig11_substitution", "Fig 11")]
    rk = table("fig12_substitution_ranking.csv")
    if rk is not None and (rk["n"] == 0).any():     # a parameter with no ∫CoT has no rank
        s.append(f"{int((rk['n'] == 0).sum())} of {len(rk)} parameters have n = 0 (no ∫CoT: too few steady "
                 "gaits) and are not ranked.\n")
        rk = rk[rk["n"] > 0]
    s.append(md(rk.head(10) if rk is not None else None, cols=["param", "rank", "mean", "std", "n", "circuit",
                                                              *[c for c in fit_cols() if c.startswith("v_")]]))

    s += ["## Fig 14 — reflex circuits\n",
          "Paper: substituting circuits 1 and 2 together does as well as all 56 parameters.\n",
          fig("fig14_circuits", "Fig 14"),
          "The script's way (`tables/fig14_circuits.csv`; compared with the published numbers):\n",
          md(table("fig14_circuits.csv"), cols=["label", "mean", "std", "n", *fit_cols()]),
          "The text's way (`tables/fig14_circuits_text.csv`: gaits missing their target by more than "
          "0.05 m/s left out too, with their baseline's):\n",
          md(table("fig14_circuits_text.csv"), cols=["label", "mean", "std", "n", *fit_cols()])]

    s += ["## Figs 15–17 — muscle energy, activation, HFL in swing\n",
          "Paper: with circuits 1&2 substituted the HFL spends less energy, and its swing-phase "
          "stimulation drops.\n", fig("fig15_muscle_energy", "Fig 15"),
          "Per dataset (the figure: the first dataset's), as the published script measured it: the "
          "run starts at target `figures.fig15_start_target`, the shortening work weighed by "
          "`figures.fig15_work_factor` (`work_factor`, `start_target` columns):\n",
          md(table("fig15_muscle_energy.csv"), cols=["dataset", "muscle", "A1", "circuits12", "Amax",
                                                     "circuits12_minus_A1", "Amax_minus_A1", "work_factor",
                                                     "start_target"]),
          fig("fig16_activation", "Fig 16"), fig("fig17_hfl_swing", "Fig 17"), md(table("fig17_hfl_swing.csv"))]

    s += ["## Fig 7–9 — the gait, against humans, and speed control\n",
          "Paper: R > 0.94 for hip and knee, near 0 for the ankle, GRF R positive; speed control tracks "
          "with about 0.03 m/s RMS error and 0.25 s lag.\n",
          fig("fig07_snapshots", "Fig 7"), fig("fig08_gait_cycle", "Fig 8"), md(table("fig08_correlation.csv")),
          fig("fig09_speed_control", "Fig 9"), md(table("fig09_tracking.csv"))]

    def robustness_lines() -> list:
        """Fig 18's conditions: their settings, where they depart from the published script and
        why, and their datasets beside the published (reflexlib.report.robustness)."""
        conds = {n: condition(config, n) for n in run}
        robust = {n: c for n, c in conds.items() if n != NORMAL and c.modulators is None}
        if not robust:
            return []
        def shown(df):
            """Numbers as read: fractions (``first_*``) in per cent, their gaps in percentage
            points, speeds to the mm/s, the rest %g."""
            def one(c, x):
                if not isinstance(x, (float, int)) or isinstance(x, bool) or not np.isfinite(x):
                    return x
                if "first" in c:
                    return f"{100 * x:.1f}%"
                if "gap" in c:
                    return f"{100 * x:.1f}"
                return f"{x:.3f}" if "speed" in c else f"{x:g}"
            return pd.DataFrame({c: [one(c, x) for x in df[c]] for c in df.columns})

        out = ["What each condition sets (`reflexlib.report.robustness.SETTING_COLUMNS`; delays in "
               "control steps of SIMBICON, hip, knee and ankle circuits):\n",
               md(shown(robustness.settings_table({n: c for n, c in conds.items() if c.modulators is None})))]
        deps = robustness.departures(robust)
        if deps:
            out.append("Where a condition departs from the published script, and the evidence:\n")
            out += [f"- {d.condition.replace('_', ' ')}: {d.setting} = {v:g}, the script's {d.script:g}: "
                    f"{d.why} ({d.doc})" for d, v in deps]
            out.append("")
        beside = robustness.datasets_beside_published(ds, table("dataset_walking_by_target.csv"), robust)
        if len(beside):
            out += ["Their datasets beside the published (`docs/published_numbers.md`; walking fractions of "
                    "the first targets and the per-target gaps |ours − published| in percentage points, from "
                    "the published search logs, `dataset_walking_by_target.csv`):\n",
                    md(shown(beside))]
            out += [f"- {r.condition.replace('_', ' ')}: first targets walk {r.ours:.1%} (mean of {r.chains} "
                    f"chains), the published {r.published:.1%} ({r.published_chains}): "
                    f"{100 * r.gap:+.1f} points" for r in robustness.first_target_gaps(beside).itertuples()
                    if np.isfinite(r.gap)]
            out.append("")
        return out


    s += ["## Fig 18 — robustness\n",
          "Paper: under a shorter body, doubled delays and other cost weights, circuits 1&2 again do "
          "about as well as all 56. The paper's two other-cost datasets are not independent: they share "
          "one down chain, identical in the published search logs (docs/protocol.md, \"Fig 18\"); ours "
          "have a down chain each. In the figure the paper's values are the dashed lines (mean) and hatched "
          "bands (± std) over our bars.\n", fig("fig18_robustness", "Fig 18"),
          md(table("fig18_robustness.csv"),
             cols=["condition", "key", "mean", "std", "n", "v_min", "v_max", "steady_gaits"])]
    s += robustness_lines()

    def loo_lines() -> list:
        """Beyond the paper: each ∫CoT claim's verdict with each single target of each dataset left out."""
        out = []
        for c in claims.CLAIMS:
            loo = claims.leave_one_out_verdicts(c, TABLES, CTX)
            if loo is None:
                continue
            v = verdicts.set_index("key").loc[c.key, "verdict"]
            moved = loo[loo["verdict"] != v]
            out.append(f"- {c.figure}, {c.claim}: **{v}**; " + (
                f"every one of the {len(loo)} omissions keeps it" if not len(moved) else
                f"{len(moved)} of {len(loo)} omissions move it: " + "; ".join(
                    f"without {r.omit_target:g} m/s of dataset {r.omit_dataset}: {r.verdict} ({r.ours})"
                    for r in moved.itertuples())))
        return out


    lines = loo_lines()
    if lines:
        s += ["## Beyond the paper — does a verdict rest on one gait? (leave one target out)\n",
              "Each ∫CoT table made again without one target of one dataset (every fit of that dataset "
              "refitted without it, each on the range it had; no new simulation: `tables/loo_*.csv`), and "
              "the claim judged on it:\n", *lines, ""]


    def chain_facts(bt) -> list:
        """Measured lines on the chains' samples: per dataset the largest rise of the CoT median from
        one down target to the next slower one, how far the up chain's speed median still moves over
        its last four targets (beside the published chain's of the same number) and its fastest sample."""
        rows = []
        for k, g in bt.groupby("dataset"):
            down = g[g["chain"] == "down"].sort_values("target", ascending=False)
            rise = down["cot_median"].diff()
            i = rise.idxmax()
            up = g[g["chain"] == "up"].sort_values("target").tail(4)
            gain = float(up["speed_median"].iloc[-1] - up["speed_median"].iloc[0])
            pub = (float(up["published_speed_median"].iloc[-1] - up["published_speed_median"].iloc[0])
                   if "published_speed_median" in up and up["published_speed_median"].notna().all() else np.nan)
            before = down.index[down.index.get_loc(i) - 1]
            rows.append(f"dataset {k}: CoT median rises most from down {down.loc[before, 'target']:g} "
                        f"to {down.loc[i, 'target']:g} m/s, by {rise[i]:+.3f} ({down.loc[before, 'cot_median']:.3f} → "
                        f"{down.loc[i, 'cot_median']:.3f}); the up chain's speed median moves {gain:+.3f} m/s over its "
                        f"targets {up['target'].iloc[0]:g}–{up['target'].iloc[-1]:g}"
                        + (f" (the published chain of the same number: {pub:+.3f})" if np.isfinite(pub) else "")
                        + f"; its fastest sample {g['speed_max'].max():.3f} m/s")
        return ["Measured on the samples (`tables/samples_by_target.csv`):\n", *[f"- {r}" for r in rows]]


    def swap_lines() -> list:
        """Beyond the paper: which chain makes the chain_swaps dataset's modulator fall (rule chain_swaps)."""
        g, bt, bs = table("chain_swaps.csv"), table("samples_by_target.csv"), table("samples_by_speed.csv")
        if g is None or bt is None:
            return []
        d = int(g["dataset"].iloc[0])
        own = g["combo"].iloc[0]
        piv = g.pivot_table(index="target", columns="combo", values="steady", aggfunc="first").astype(bool)
        piv = piv[list(pd.unique(g["combo"]))]
        speeds = g.pivot_table(index="target", columns="combo", values="speed", aggfunc="first")[piv.columns]
        cell = piv.map(lambda b: "walks" if b else "falls") + speeds.map(lambda v: f" {v:.3f}" if pd.notna(v) else "")
        falls = list(piv.index[~piv[own]])
        up_own, down_own = own.split(" + ")
        verdict = []
        for t in falls:
            new_down = [c for c in piv.columns if c.startswith(up_own) and c != own and piv.loc[t, c]]
            new_up = [c for c in piv.columns if c.endswith(down_own) and c != own and piv.loc[t, c]]
            n_down = sum(c.startswith(up_own) and c != own for c in piv.columns)
            n_up = sum(c.endswith(down_own) and c != own for c in piv.columns)
            whose = ("its down chain's doing" if len(new_down) == n_down and len(new_up) < n_up else
                     "its up chain's doing" if len(new_up) == n_up and len(new_down) < n_down else
                     "neither chain's alone")
            verdict.append(f"{t:g} m/s walks again with another down chain in {len(new_down)} of {n_down} refits, "
                           f"with another up chain in {len(new_up)} of {n_up}: {whose} "
                           f"({down_own if 'down' in whose else up_own})")
        steady = {c: f"{int(piv[c].sum())}/{len(piv)}" for c in piv.columns}
        mine = bt[bt["dataset"] == d]
        others = bt[bt["dataset"] != d].groupby(["chain", "target"])[["cot_median", "speed_median", "n"]].mean()
        cmp = mine.set_index(["chain", "target"])[["n", "speed_median", "cot_median", "spread", "jump"]
                                                  + [c for c in ("published_n", "published_speed_median") if c in mine]]
        cmp = cmp.join(others.add_prefix("others_")).reset_index()
        for c in ("n", "published_n", "others_n"):
            if c in cmp:
                cmp[c] = cmp[c].round().astype("Int64")
        facts = chain_facts(bt)
        out = [f"The A = 1 modulator of dataset {d} ({own}) refitted from other chains (`tables/chain_swaps.csv`; "
               "the same fit and gait protocol, no new search). Steady gaits per refit: "
               + ", ".join(f"{c} {v}" for c, v in steady.items()) + ". Where its own falls: "
               + ("; ".join(verdict) if verdict else "nowhere") + ". The fit, the gait protocol and the "
               "search settings are the same for every dataset: a chain's samples are what its search "
               "found, so a chain named here makes a weaker dataset, not a defect.\n",
               md(cell.reset_index()), *facts, "",
               "Its samples per chain target beside the other datasets' means (`others_*`) and the "
               "published chains' logs of the same dataset number (`published_*`; `tables/samples_by_target.csv`: "
               "`spread` = median std of the 56 parameters, `jump` = RMS move of their mean from the "
               "previous target, both as fractions of the search box):\n", md(cmp)]
        if bs is not None:
            out += ["Samples per 0.05 m/s speed bin, per dataset (`tables/samples_by_speed.csv`; `sources`: the "
                    "chain targets holding at least 10% of the bin):\n",
                    md(pd.concat({f"{v} d{k}": bs[bs["dataset"] == k].set_index("v_lo")[v]
                                  .astype("Int64" if v == "n" else float)
                                  for v in ("n", "cot_median") for k in sorted(bs["dataset"].unique())},
                                 axis=1).reset_index()),
                    md(bs[bs["dataset"] == d],
                       cols=["v_lo", "v_hi", "n", "targets", "sources", "cot_median", "spread"])]
        return out


    lines = swap_lines()
    if lines:
        s += [f"## Beyond the paper — why dataset {int(table('chain_swaps.csv')['dataset'].iloc[0])}'s "
              "modulator walks worst\n", *lines, ""]

    hl_path = T / "transitions_headline.csv"
    hl = (pd.read_csv(hl_path, dtype={"fastest_rate": str, "fastest_rate_all_slower": str})
          if hl_path.exists() else None)
    s += ["## Beyond the paper — how fast can the modulator change speed? (notebook 07)\n",
          "The paper ramps the target at 0.05 m/s² (about 20 s for 1 m/s); humans change speed by 1 m/s in "
          "under 2 s. From a steady gait at v1, the target goes to v2 at each rate, with each way of "
          "applying P(v), from several start phases within a stride (`reflexlib.modulator.transitions`). Fastest "
          "rate at which every transition succeeds, per strategy:\n"]


    def rate_text(r):
        rate = r["fastest_rate"] if isinstance(r["fastest_rate"], str) else "none"
        if rate == "none":
            return rate
        return (f"{rate}{'' if rate == 'step' else ' m/s²'} (settling there {fmt(r['settling_median_s'], 1)} s "
                f"median, {fmt(r['settling_max_s'], 1)} s max)")


    if hl is not None and not hl.empty:
        for (a, strategy), d in hl.groupby(["A", "strategy"], sort=False):
            parts = [("from every start phase" if r["min_fraction"] >= 1 else
                      f"from at least {r['min_fraction']:.0%} of them") + ": " + rate_text(r)
                     for _, r in d.sort_values("min_fraction", ascending=False).iterrows()]
            s.append(f"- {strategy}{'' if hl.A.nunique() == 1 else f' (A = {a:g})'}: " + "; ".join(parts)
                     + f". Runs that succeed per rate: {d['succeeded_by_rate'].iloc[0]}")
        s.append("")
    s += [fig("transitions_success", "transitions: success"), fig("transitions_settling", "transitions: settling"),
          md(hl, cols=["A", "strategy", "min_fraction", "fastest_rate", "fastest_rate_all_slower",
                       "settling_median_s", "settling_max_s", "succeeded_by_rate"])]

    Path(report).write_text("\n".join(s))
