"""A fresh clone of a committed run: file ages from git, so that an up-to-date run plans no job.

Snakemake reruns a job when an input, or the job's script, is newer than its outputs (and, with
its records in ``.snakemake/metadata``, when params, the set of inputs or a rule's code changed).
A clone has no records, and every file in it dates from the checkout, in checkout order:
``workflow/scripts/`` is written after ``results/``, so every script looks newer than the results
it made, and a run's inputs after some of its outputs. :func:`settle_checkout` gives each committed
file the age of the last commit that changed it, the files under ``results/`` one second more, so
that code committed with its results is older than they are. A real change still reruns what it
should: a file edited after the checkout keeps its new date, a script or input committed after
the results that used it stays newer than them, and a config that differs from the run's
``config.json`` leaves every date as it is (Snakemake cannot compare params without its records).
"""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

__all__ = ["commit_times", "settle_checkout"]

#: the committed products of runs (dated one second after their commit, see the module's doc)
RESULTS = "results/"


def _git(root: Path, *args: str) -> str:
    return subprocess.run(["git", "-c", "core.quotePath=off", *args], cwd=root, check=True,
                          capture_output=True, text=True).stdout


def commit_times(root) -> dict[str, int]:
    """{tracked path: commit time (s) of the last commit that changed it} of the checkout."""
    times, t = {}, None
    for line in _git(Path(root), "log", "--format=@%ct", "--name-only").splitlines():
        if line.startswith("@"):
            t = int(line[1:])
        elif line:
            times.setdefault(line, t)
    return times


def _snakemake_ran(root: Path) -> bool:
    meta = root / ".snakemake" / "metadata"
    return meta.is_dir() and any(meta.iterdir())


def settle_checkout(root, config_json, config: dict) -> int:
    """Date every clean committed file of the git checkout ``root`` by its last commit (those
    under ``results/`` one second later), once per checkout: only while Snakemake has no records
    in it and only when ``config`` (the run's validated config) equals the run's committed
    ``config_json``. Returns the number of files dated (0: nothing to do, or not a checkout)."""
    root = Path(root).resolve()
    cfg = Path(config_json) if Path(config_json).is_absolute() else root / config_json
    if _snakemake_ran(root) or not cfg.is_file() or not (root / ".git").exists():
        return 0
    try:
        if json.loads(cfg.read_text()) != json.loads(json.dumps(config)):
            return 0
        tracked = set(_git(root, "ls-files", "-z").split("\0")) - {""}
        dirty = {line[3:] for line in _git(root, "status", "--porcelain", "--untracked-files=no")
                 .splitlines()}
        times = commit_times(root)
    except (OSError, subprocess.CalledProcessError, ValueError):
        return 0       # no git, or not a readable checkout: Snakemake decides by the dates it sees
    n = 0
    for path in sorted(tracked - dirty):
        f = root / path
        if path in times and f.is_file() and not f.is_symlink():
            t = times[path] + (1 if path.startswith(RESULTS) else 0)
            os.utime(f, (t, t))
            n += 1
    return n
