"""The workflow: lint, dry runs of the full study and the cluster profile, bad configs, the smoke
run end to end with every notebook executed."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]


def snakemake(*args, cwd=ROOT, timeout=1800):
    return subprocess.run(SNAKEMAKE + list(args), cwd=cwd, capture_output=True, text=True,
                          timeout=timeout)


def test_lint():
    r = snakemake("--lint")
    assert r.returncode == 0, r.stdout + r.stderr


def job_counts(out: str) -> dict:
    counts, on = {}, False
    for line in out.splitlines():
        if line.startswith("job ") and "count" in line:
            on = True
            continue
        if on:
            parts = line.split()
            if len(parts) == 2 and parts[1].isdigit():
                counts[parts[0]] = int(parts[1])
            elif line.startswith("total"):
                break
    return counts


def test_dry_run_of_the_full_study():
    r = snakemake("-n", "--cores", "2")
    assert r.returncode == 0, r.stderr
    c = job_counts(r.stdout)
    # 3 normal datasets + 2 for each robustness condition, two chains each
    assert c["chain"] == 2 * (3 + 2 + 2 + 2) and c["dataset"] == 9
    # modulators: 5 A for normal and the short body and other cost, 3 for the doubled delays
    assert c["modulator"] == 3 * 5 + 2 * 5 + 2 * 3 + 2 * 5
    # gait families: A, substitution, circuits for normal; the circuits (Fig 18) elsewhere
    assert c["gaits"] == 3 * 3 + 6
    for nb in ("nb_dataset", "nb_pwls", "nb_gaits", "nb_cot", "nb_circuits", "nb_robustness", "report"):
        assert c[nb] == 1


def test_cluster_profile_dry_run():
    pytest.importorskip("snakemake_executor_plugin_slurm")
    r = snakemake("--profile", "profiles/slurm", "-n")
    assert r.returncode == 0, r.stderr


def test_a_new_condition_is_config_alone(tmp_path):
    extra = tmp_path / "extra.yaml"
    extra.write_text("conditions:\n  body90: {body: {scale: 0.9}, seeds: [1], substitution: false}\n"
                     "run: [normal, body90]\n")
    r = snakemake("-n", "--cores", "2", "--configfile", str(extra))
    assert r.returncode == 0, r.stderr
    assert "results/body90/chains/seed1_up/dataset.parquet" in r.stdout
    assert job_counts(r.stdout)["chain"] == 2 * 3 + 2


@pytest.mark.parametrize("text, names", [
    ("conditions:\n  normal:\n    generation: 10\n", "generation"),
    ("conditions:\n  normal:\n    generations: -5\n", "generations"),
    ("conditions:\n  normal:\n    A: [1, 0.5]\n", "'A'"),
    ("run: [normal, tall]\n", "tall"),
    ("workers: 0\n", "workers"),
])
def test_bad_config_fails_before_any_job(tmp_path, text, names):
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    r = snakemake("-n", "--cores", "2", "--configfile", str(bad), "--config", f"results={tmp_path}/out")
    assert r.returncode != 0
    assert names in r.stdout + r.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.workflow
def test_smoke_run_end_to_end(tmp_path):
    """The smoke profile: real (tiny) computation through every rule and notebook."""
    out = tmp_path / "smoke"
    r = snakemake("--cores", "2", "--configfile", "profiles/smoke.yaml", "--config", f"results={out}",
                  timeout=1500)
    assert r.returncode == 0, (r.stdout + r.stderr)[-5000:]
    report = (out / "REPORT.md").read_text()
    assert "Fig 10" in report and "Fig 18" in report
    figures = {p.stem for p in (out / "figures").glob("*.png")}
    for f in ("fig04_modulator", "fig05_pwls_toy", "fig06_dataset", "figS1_convergence",
              "fig07_snapshots", "fig08_gait_cycle", "fig09_speed_control", "fig10_cot",
              "fig11_substitution", "fig14_circuits", "fig15_muscle_energy", "fig16_activation",
              "fig17_hfl_swing", "fig18_robustness", "transitions_success", "transitions_settling"):
        assert f in figures, f
        assert (out / "figures" / f"{f}.png").stat().st_size > 5000
        assert (out / "figures" / f"{f}.pdf").exists()
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        done = json.loads((out / "notebooks" / nb.name).read_text())
        code = [c for c in done["cells"] if c["cell_type"] == "code"]
        assert all(c.get("execution_count") for c in code), nb.name
        errors = [o for c in code for o in c.get("outputs", []) if o.get("output_type") == "error"]
        assert not errors, nb.name
    man = json.loads((out / "manifest.json").read_text())
    assert man["packages"]["mujoco"] == "4.0.1" and man["config"]["run"] == ["normal", "other_cost"]
    assert man["durations_s"]


def test_notebooks_are_stored_without_outputs():
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        d = json.loads(nb.read_text())
        assert d["metadata"]["kernelspec"]["name"] == "python3", nb.name
        assert any("parameters" in c.get("metadata", {}).get("tags", []) for c in d["cells"]), nb.name
        for c in d["cells"]:
            if c["cell_type"] == "code":
                assert not c.get("outputs") and c.get("execution_count") is None, nb.name


def test_given_modulators_skip_the_search(tmp_path):
    """A condition with given modulators (the paper's published ones) has no chains or fits."""
    pub = ROOT.parent / "shared" / "data" / "published"
    if not (pub / "modulator_normal1_A1.csv").exists():
        pytest.skip(f"the published modulators are not here ({pub})")
    r = snakemake("-n", "--cores", "2", "--configfile", "profiles/published.yaml", "--config",
                  f"results={tmp_path}/pub")
    assert r.returncode == 0, r.stderr
    c = job_counts(r.stdout)
    assert "chain" not in c and "dataset" not in c
    assert c["modulator"] == 2 and c["gaits"] == 3
