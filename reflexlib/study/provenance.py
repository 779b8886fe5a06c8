"""What a set of results depends on: the manifest of a run (config, commit, date, machine,
package versions, durations), written next to REPORT.md by the workflow's last rule.

The commit recorded is the repository's HEAD **when the manifest is made** (the report rule runs
last, so for a run that began and ended under one commit it is the commit that ran). Beside it,
``code_commit`` is the last commit of HEAD's history that changed a file outside the run outputs
(``results/``): HEAD is often a "study progress" commit that only adds checkpoints, and the code
that ran is the one of ``code_commit``. A run that began under another commit can pass it as
``started_commit`` (when known); the manifest then records both, and whether the earlier one is
in HEAD's history (a commit rewritten since is not).

A tree is called dirty only when tracked files **outside the outputs** differ from HEAD: the
running study's checkpoints are tracked under ``results/normal/chains`` and change constantly, and
a run's own outputs are not code.
"""
from __future__ import annotations

import datetime
import json
import os
import platform
from pathlib import Path

from ..environment import git, package_versions

__all__ = ["manifest", "git_state", "in_history", "OUTPUTS"]

OUTPUTS = ("results",)
"""Top-level folders of run outputs, left out of the dirty check and of ``code_commit``."""


def git_state(repo: str | Path | None = None, outputs=OUTPUTS) -> dict:
    """The commit and cleanliness of the repository that holds ``repo`` (default: this package's
    source, i.e. the checkout the workflow runs from).

    Returns ``commit`` (HEAD now), ``code_commit`` (the last commit in HEAD's history that touched
    a path outside ``outputs``), ``dirty`` (tracked files outside ``outputs`` differ from HEAD,
    staged or not; untracked files do not count) and ``dirty_files`` (those paths). All are None
    outside a git repository."""
    repo = Path(repo) if repo is not None else Path(__file__).resolve().parent
    top = git(repo, "rev-parse", "--show-toplevel")
    if top is None:
        return {"commit": None, "code_commit": None, "dirty": None, "dirty_files": None}
    excl = [f":(top,exclude){o}" for o in outputs]
    head = git(Path(top), "rev-parse", "HEAD")
    code = git(Path(top), "log", "-1", "--format=%H", "HEAD", "--", ":/", *excl)
    status = git(Path(top), "status", "--porcelain", "--untracked-files=no", "--", ":/", *excl)
    files = [line[3:] for line in status.splitlines()] if status else []
    return {"commit": head, "code_commit": code or None,
            "dirty": bool(files) if status is not None else None, "dirty_files": files}


def manifest(config: dict, durations: dict | None = None, repo: str | Path | None = None,
             started_commit: str | None = None) -> dict:
    """What a set of results depends on: config, commit (see the module docstring), date,
    package versions, durations."""
    pkgs = package_versions(("mujoco", "numpy", "numba", "cma", "pandas", "pyarrow", "matplotlib",
                             "snakemake", "papermill", "reflexlib"))
    git = git_state(repo)
    out = {
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        **git,
        "commit_is": "HEAD when this manifest was made (the report rule, the run's last job)",
        "machine": {"platform": platform.platform(), "python": platform.python_version(),
                    "cpus": os.cpu_count()},
        "packages": pkgs,
        "config": json.loads(json.dumps(config, default=str)),
        "durations_s": durations or {},
    }
    if started_commit is not None and started_commit != git["commit"]:
        out["started_commit"] = started_commit
        out["started_commit_in_history"] = in_history(started_commit, repo)
    return out


def in_history(commit: str, repo: str | Path | None = None) -> bool | None:
    """Whether ``commit`` is HEAD or one of its ancestors (None outside a git repository)."""
    repo = Path(repo) if repo is not None else Path(__file__).resolve().parent
    if git(repo, "rev-parse", "--git-dir") is None:
        return None
    return git(repo, "merge-base", "--is-ancestor", commit, "HEAD") is not None
