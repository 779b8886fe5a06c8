"""Where a run's files are, whatever the working directory (README, "What comes out").

The workflow's paths (``config.yaml``'s ``results``, ``human_data`` and given modulators, a rule's
inputs, a run's ``config.json``) are relative to the repository root, where Snakemake runs. A
notebook opened in a Jupyter started elsewhere (``notebooks/``, ``results/<run>/notebooks/``, any
folder) resolves them against that root: :func:`notebook_run` is the first cell of every
notebook in ``notebooks/``.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["MARKERS", "NotebookRun", "notebook_run", "repo_root", "resolve"]

#: the files that mark a repository root (the workflow's own)
MARKERS = ("Snakefile", "config.yaml")


def _is_root(folder: Path) -> bool:
    return all((folder / m).is_file() for m in MARKERS)


def repo_root(start=None) -> Path:
    """The repository root: the first folder holding :data:`MARKERS` from ``start`` (default: the
    working directory) upwards, else the checkout this package was installed from (an editable
    install), else ``start`` itself."""
    here = Path(start if start is not None else Path.cwd()).resolve()
    for folder in (here, *here.parents):
        if _is_root(folder):
            return folder
    installed = Path(__file__).resolve().parents[2]
    return installed if _is_root(installed) else here


def resolve(path, root=None) -> Path:
    """``path`` as given when absolute, else relative to ``root`` (default: :func:`repo_root`)."""
    p = Path(path).expanduser()
    return p if p.is_absolute() else Path(root if root is not None else repo_root()) / p


@dataclass
class NotebookRun:
    """A notebook's locations: the repository ``root``, the run's ``config`` (its config.json),
    ``results``, ``figures`` and ``tables`` folders, and the rule's named ``inputs`` (absolute)."""
    root: Path
    config: dict
    results: Path
    figures: Path
    tables: Path
    inputs: dict = field(default_factory=dict)

    def path(self, p) -> Path | None:
        """A path of the config (e.g. ``human_data``) against the root; None stays None."""
        return None if p is None else resolve(p, self.root)


def notebook_run(results, config_json, inputs_json="{}", root=None) -> NotebookRun:
    """The papermill parameters of a notebook (``results``, ``config_json``, ``inputs_json``: the
    rule's named inputs, workflow/rules/common.smk ``get_inputs_json``) resolved against ``root``
    (None: :func:`repo_root`); makes the figures and tables folders."""
    root = Path(root).resolve() if root is not None else repo_root()
    config = json.loads(resolve(config_json, root).read_text())
    out = resolve(results, root)
    inputs = {k: (str(resolve(v, root)) if isinstance(v, str) else [str(resolve(x, root)) for x in v])
              for k, v in json.loads(inputs_json).items()}
    run = NotebookRun(root, config, out, out / "figures", out / "tables", inputs)
    for folder in (run.figures, run.tables):
        folder.mkdir(parents=True, exist_ok=True)
    return run
