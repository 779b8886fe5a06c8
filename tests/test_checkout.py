"""How a fresh clone dates a committed run (reflexlib.study.checkout), on a tiny git repository."""
import json
import os
import subprocess
from pathlib import Path

import pytest

from reflexlib.study.checkout import settle_checkout

CONFIG = {"run": ["normal"], "conditions": {"normal": {"seeds": [1]}}}


def commit(repo: Path, when: int, files: dict[str, str]) -> None:
    """Write ``files`` (path: text) and commit them at the time ``when`` (s)."""
    for path, text in files.items():
        (repo / path).parent.mkdir(parents=True, exist_ok=True)
        (repo / path).write_text(text)
    env = {**os.environ, "GIT_AUTHOR_DATE": f"@{when} +0000", "GIT_COMMITTER_DATE": f"@{when} +0000"}
    for args in (["add", *files], ["commit", "-q", "-m", f"at {when}"]):
        subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=repo, env=env,
                       check=True)


@pytest.fixture
def repo(tmp_path):
    """A run committed at 1000 (its config, a figure), a notebook at 2000, then a study's
    progress in the run's folder at 3000 (a chain's checkpoint and log, the study's log) and a
    run in a folder of it at 4000."""
    subprocess.run(["git", "init", "-q", str(tmp_path)], check=True)
    commit(tmp_path, 1000, {"results/config.json": json.dumps(CONFIG), "results/figures/fig.png": "a",
                            "notebooks/05.ipynb": "nb"})
    commit(tmp_path, 2000, {"notebooks/05.ipynb": "nb, edited"})
    commit(tmp_path, 3000, {"results/short_body/chains/seed1_up/checkpoint.pkl": "c",
                            "results/logs/chain_short_body_seed1_up.log": "l", "results/logs/study.log": "s"})
    commit(tmp_path, 4000, {"results/published/config.json": "{}", "results/published/REPORT.md": "r"})
    return tmp_path


def mtime(repo: Path, path: str) -> int:
    return int((repo / path).stat().st_mtime)


def test_a_notebook_committed_after_the_run_stays_newer_than_its_figures_past_the_study_progress(repo):
    """The figure is dated by the run's last commit of products (1000 + 1), not by the chains'
    progress (3000) or the nested run (4000): the notebook (2000) is newer, and Snakemake
    makes the figure again."""
    assert settle_checkout(repo, repo / "results", CONFIG) > 0
    assert mtime(repo, "notebooks/05.ipynb") == 2000
    assert mtime(repo, "results/figures/fig.png") == 1001
    assert mtime(repo, "results/short_body/chains/seed1_up/checkpoint.pkl") == 1001   # one run, one date


def test_a_run_of_nothing_but_progress_is_dated_by_it(tmp_path):
    """A run whose only commits are a study's progress (its config not committed) is dated by them."""
    subprocess.run(["git", "init", "-q", str(tmp_path)], check=True)
    commit(tmp_path, 3000, {"results/logs/study.log": "s"})
    (tmp_path / "results" / "config.json").write_text(json.dumps(CONFIG))
    settle_checkout(tmp_path, tmp_path / "results", CONFIG)
    assert mtime(tmp_path, "results/logs/study.log") == 3001


def test_a_product_committed_after_the_notebook_dates_the_run(repo):
    """A figure made again and committed (5000) after the notebook: the run is up to date."""
    commit(repo, 5000, {"results/figures/fig.png": "b"})
    settle_checkout(repo, repo / "results", CONFIG)
    assert mtime(repo, "results/figures/fig.png") == 5001 > mtime(repo, "notebooks/05.ipynb")
