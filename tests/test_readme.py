"""The README's library example runs as written, from the repository root of a clone, and prints
what its comments say (examples that exist)."""
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NUMBER = re.compile(r"-?\d+(?:\.\d+)?")


def library_blocks(readme: str) -> list[str]:
    """The ```python blocks of the README's section "## The library" (up to the next "## ")."""
    section = readme.split("\n## The library\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"^```python\n(.*?)^```$", section, flags=re.S | re.M)


def printed_claims(code: str) -> list[list[str]]:
    """The numbers of the comment of each ``print(...)`` line, in order."""
    return [NUMBER.findall(line.split("#", 1)[1]) for line in code.splitlines()
            if line.startswith("print(") and "#" in line]


def agrees(claim: str, line: str) -> bool:
    """``claim`` (as written, e.g. "1.2707") is one of the line's numbers to its last digit."""
    digits = len(claim.split(".")[1]) if "." in claim else 0
    return any(abs(float(x) - float(claim)) <= 0.5 * 10 ** -digits + 1e-12
               for x in NUMBER.findall(line))


def test_the_readme_has_a_library_example():
    blocks = library_blocks((ROOT / "README.md").read_text())
    assert blocks and all("results/normal/" not in b for b in blocks)   # the study's, not a clone's


def test_agrees_reads_numbers_to_their_last_digit():
    assert agrees("1.2707", "True 1.2706755565153154 0.51")
    assert not agrees("1.2707", "True 1.2712 0.51") and not agrees("8017", "8018 rows")


@pytest.mark.parametrize("code", library_blocks((ROOT / "README.md").read_text()))
def test_library_example_runs_as_written(code):
    """Run from the repository root (as the README says) with a target outside a modulator's data
    span an error; every number a print's comment gives is printed."""
    prelude = ("import warnings\nfrom reflexlib.modulator.pwls import SpanWarning\n"
               "warnings.simplefilter('error', SpanWarning)\n")
    r = subprocess.run([sys.executable, "-c", prelude + code], cwd=ROOT, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    out = r.stdout.splitlines()
    claims = printed_claims(code)
    assert len(out) == len(claims), (out, claims)
    for line, numbers in zip(out, claims):
        assert "nan" not in line.lower(), line
        for claim in numbers:
            assert agrees(claim, line), f"the README says {claim}, the example printed {line!r}"


def condition_example(readme: str) -> str:
    """The ```yaml block of the README's section "## Changing a condition"."""
    section = readme.split("\n## Changing a condition\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"^```yaml\n(.*?)^```$", section, flags=re.S | re.M)[0]


@pytest.mark.workflow
def test_new_condition_example_adds_to_the_papers(tmp_path):
    """The README's new condition, merged as it says (--configfile), plans its own start search
    and chains beside the normal condition's: it adds a condition, it does not replace them."""
    example = tmp_path / "body90.yaml"
    example.write_text(condition_example((ROOT / "README.md").read_text()))
    r = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--quiet", "rules",
                        "--configfile", str(example), "--config", f"results={tmp_path / 'r'}"],
                       cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    plan = r.stdout + r.stderr
    jobs = dict(re.findall(r"^(\w+)\s+(\d+)$", plan, flags=re.M))
    # 4 searched conditions of the paper (3 + 2 + 2 + 2 datasets) and body90 (1), two chains each
    assert int(jobs["chain"]) == 2 * (3 + 2 + 2 + 2 + 1), plan
    assert int(jobs["start"]) == 1, plan          # body90's start gait, found before its chains


def job_counts(plan: str) -> dict:
    """A dry run's job table: {rule: count} (and "total")."""
    return {k: int(n) for k, n in re.findall(r"^(\w+)\s+(\d+)$", plan, flags=re.M)}


@pytest.mark.workflow
def test_normal_profile_plans_the_normal_condition_alone(tmp_path):
    """profiles/normal.yaml (docs/study.md, "The paper-scale study, across sessions") plans the
    normal condition's 6 chains and 15 modulators to the report (no merge: the fits and the
    notebooks read the chains' parts), and no robustness chain."""
    r = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--quiet", "rules",
                        "--configfile", "profiles/normal.yaml", "--config", f"results={tmp_path / 'r'}"],
                       cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    plan = r.stdout + r.stderr
    jobs = job_counts(plan)
    assert (jobs["chain"], jobs["modulator"]) == (6, 15) and "dataset" not in jobs, plan
    assert jobs["report"] == 1 and "start" not in jobs, plan
    assert "profiles/normal.yaml" in (ROOT / "README.md").read_text()


@pytest.mark.workflow
def test_a_replaced_chain_is_planned_in_its_dataset(tmp_path):
    """docs/study.md, "A chain can lose walking": with the record chains/replaced.json, dataset 1
    merges seed4_down, the lost seed1_down is still run (notebook 01 keeps its record), and a record
    naming a dataset's own seed stops the plan before any job, naming the file."""
    record = tmp_path / "r" / "normal" / "chains" / "replaced.json"
    record.parent.mkdir(parents=True)
    record.write_text(json.dumps({"replaced": [{"dataset": 1, "chain": "down", "seed": 4, "why": "lost"}]}))

    def plan(*targets):
        return subprocess.run([sys.executable, "-m", "snakemake", "-n", "--configfile", "profiles/normal.yaml",
                               "--config", f"results={tmp_path / 'r'}", "--", *targets],
                              cwd=ROOT, capture_output=True, text=True, timeout=600)
    r = plan(str(tmp_path / "r" / "normal" / "datasets" / "seed1.parquet"))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "seed4_down/summary.json" in r.stdout and "seed1_down/summary.json" not in r.stdout
    r = plan()
    assert r.returncode == 0, r.stdout + r.stderr
    jobs = job_counts(r.stdout)
    assert jobs["chain"] == 7 and "dataset" not in jobs, r.stdout
    r = plan("datasets")                          # the merged copies, on request: 3, from 6 chains
    assert r.returncode == 0, r.stdout + r.stderr
    jobs = job_counts(r.stdout)
    assert (jobs["chain"], jobs["dataset"]) == (6, 3), r.stdout
    # docs/study.md's study command: rule chains is the datasets' chains and the lost one (notebook
    # 01 reads its whole record, so the study command finishes it too)
    r = plan("chains")
    assert r.returncode == 0, r.stdout + r.stderr
    jobs = job_counts(r.stdout)
    assert jobs == {"chain": 7, "chains": 1, "total": 8}, r.stdout
    assert "seed1_down/summary.json" in r.stdout and "seed4_down/summary.json" in r.stdout
    record.write_text(json.dumps({"replaced": [{"dataset": 1, "chain": "down", "seed": 2, "why": "lost"}]}))
    r = plan()
    assert r.returncode != 0 and f"{record}: seed1_down -> seed 2" in r.stdout + r.stderr
