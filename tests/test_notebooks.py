"""The notebooks find their files from any working directory (reflexlib.study.paths).

The workflow's paths are relative to the repository root; a notebook run elsewhere (Jupyter
started in notebooks/ or in a run's notebooks/, papermill from a temporary folder) resolves them
against the root. Notebook 06 runs here on the committed published run's inputs, copied into a
temporary checkout: it must write the committed table again."""
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

import reflexlib
from reflexlib.study.paths import MARKERS, notebook_run, repo_root, resolve

ROOT = Path(__file__).resolve().parents[1]
RUN = "results/published"
#: the inputs of rule nb_robustness for the published profile (workflow/rules/figures.smk)
INPUTS = {"cfg": f"{RUN}/config.json", "gaits": [f"{RUN}/published/gaits/seed1_circuits.csv"]}


@pytest.fixture
def checkout(tmp_path) -> Path:
    """A temporary checkout with the markers of a root and the committed inputs of notebook 06."""
    repo = tmp_path / "repo"
    for m in MARKERS:
        (repo / m).parent.mkdir(parents=True, exist_ok=True)
        (repo / m).write_text("")
    for p in [INPUTS["cfg"], *INPUTS["gaits"]]:
        (repo / p).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / p, repo / p)
    return repo


def test_repo_root_is_found_from_inside_and_from_outside(checkout, tmp_path, monkeypatch):
    inside = checkout / RUN / "notebooks"
    inside.mkdir(parents=True)
    assert repo_root(inside) == checkout
    monkeypatch.chdir(inside)
    assert repo_root() == checkout
    assert resolve(INPUTS["cfg"]) == checkout / INPUTS["cfg"]
    assert resolve(tmp_path) == tmp_path              # an absolute path stays as given
    # outside any checkout: the one the package was installed from (an editable install)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    installed = Path(reflexlib.__file__).resolve().parents[1]
    expect = installed if all((installed / m).is_file() for m in MARKERS) else elsewhere
    assert repo_root(elsewhere) == expect


def test_notebook_run_resolves_the_rule_inputs(checkout, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run = notebook_run(RUN, INPUTS["cfg"], json.dumps(INPUTS), root=checkout)
    assert run.results == checkout / RUN and run.figures.is_dir() and run.tables.is_dir()
    assert run.inputs["gaits"] == [str(checkout / INPUTS["gaits"][0])]
    assert run.config["results"] == RUN
    assert run.path(None) is None and run.path("../shared/x") == checkout / "../shared/x"


@pytest.mark.parametrize("where", ["a temporary folder, root given", "the run's notebooks folder"])
def test_a_notebook_runs_from_another_directory(checkout, tmp_path, where):
    if where.startswith("a temporary"):
        cwd, root = tmp_path / "elsewhere", ["-p", "root", str(checkout)]
    else:
        cwd, root = checkout / RUN / "notebooks", []       # the root is found from here
    cwd.mkdir(parents=True, exist_ok=True)
    out = tmp_path / "06_robustness.ipynb"
    r = subprocess.run([sys.executable, "-m", "papermill", str(ROOT / "notebooks/06_robustness.ipynb"),
                        str(out), "-k", "python3", "-p", "results", RUN, "-p", "config_json", INPUTS["cfg"],
                        "-p", "inputs_json", json.dumps(INPUTS), *root, "--no-progress-bar"],
                       cwd=cwd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert (checkout / RUN / "figures" / "fig18_robustness.png").is_file()
    table = "tables/fig18_robustness.csv"
    pd.testing.assert_frame_equal(pd.read_csv(checkout / RUN / table), pd.read_csv(ROOT / RUN / table))
    shown = _outputs(out)
    assert str(checkout) not in shown and str(tmp_path) not in shown, "a machine path in the outputs"


def _outputs(notebook: Path) -> str:
    """The text of every output of an executed notebook (not its sources or parameters)."""
    cells = json.loads(notebook.read_text())["cells"]
    return json.dumps([c.get("outputs", []) for c in cells if c["cell_type"] == "code"])


COMMITTED = sorted(
    p.relative_to(ROOT).as_posix() for p in ROOT.glob("results/**/notebooks/*.ipynb")
    if subprocess.run(["git", "ls-files", "--error-unmatch", p], cwd=ROOT, capture_output=True).returncode == 0)


@pytest.mark.parametrize("notebook", COMMITTED or ["(none committed)"])
def test_committed_notebooks_show_no_machine_path(notebook):
    """An executed notebook in git is read on other machines: its outputs name files relative to
    the repository, never by the absolute path of the machine that ran it."""
    if notebook == "(none committed)":
        pytest.skip("no executed notebook is committed")
    shown = _outputs(ROOT / notebook)
    assert str(ROOT) not in shown
    assert "PosixPath('/" not in shown, "an absolute path object shown as a cell's result"
