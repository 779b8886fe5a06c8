"""A fresh clone of a committed run: file ages from git, so that an up-to-date run plans no job.

Snakemake reruns a job when an input, or the job's script, is newer than its outputs (and, with
its records in ``.snakemake/metadata``, when params, the set of inputs or a rule's code changed).
A clone has no records, and every file in it dates from the checkout, in checkout order:
``workflow/scripts/`` is written after ``results/``, so every script looks newer than the results
it made, and a run's inputs after some of its outputs. :func:`settle_checkout` gives the files of
the run (its ``results`` folder) the age of the run's last commit plus one second, and every other
committed file (scripts, notebooks, config files; not the files of other runs beside it, e.g. a
study's checkpoints) the age of the last commit that changed it, so
that code committed with its results is older than they are. (A file of the run is dated by the
run, not by itself: a notebook rerun writes again tables with the same bytes, which git does not
commit again.) A real change still reruns what it should: a file edited after the checkout keeps
its new date, a script, notebook or config file committed after the run stays newer than it, and
a config that differs from the run's ``config.json`` leaves every date as it is (Snakemake cannot
compare params without its records) but that file's, which it dates to the epoch plus one
second: the config snapshot is then older than the config files it was made from, so it is made
again, and with it every notebook and the report, which pull in what the new config adds (a
fresh clone of a run made with ``profiles/normal.yaml``, planned with ``config.yaml``, goes on to
the robustness conditions' chains; without this it would find the report up to date and plan
nothing). The files of one run are taken as consistent with each other, as ``snakemake --touch``
would.
"""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

__all__ = ["commit_times", "settle_checkout"]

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


def settle_checkout(root, results, config: dict) -> int:
    """Date every clean committed file of the git checkout ``root``: those of the run (under
    ``results``) by the run's last commit plus one second, the others by their own last commit;
    only while Snakemake has no records in the checkout and only when ``config`` (the run's
    validated config) equals the run's committed ``results/config.json``; when it differs, only
    that ``config.json``, to the epoch plus one second, so that its snapshot is made again.
    Returns the number of files dated (0: nothing to do, or not a checkout)."""
    root = Path(root).resolve()
    run = Path(os.path.relpath(Path(results).resolve(), root)).as_posix()
    cfg = root / run / "config.json"
    if (_snakemake_ran(root) or run.startswith("..") or not cfg.is_file()
            or not (root / ".git").exists()):
        return 0
    try:
        if json.loads(cfg.read_text()) != json.loads(json.dumps(config)):
            # another config: its snapshot (and so every notebook) reruns. One second after the
            # epoch, not 0, which Snakemake's dates check reads as no date (snakemake/dag.py,
            # `if output_mintime_`)
            os.utime(cfg, (1, 1))
            return 1
        tracked = set(_git(root, "ls-files", "-z").split("\0")) - {""}
        dirty = {line[3:] for line in _git(root, "status", "--porcelain", "--untracked-files=no")
                 .splitlines()}
        times = commit_times(root)
        run_time = int(_git(root, "log", "-1", "--format=%ct", "--", run).strip()) + 1
    except (OSError, subprocess.CalledProcessError, ValueError):
        return 0       # no git, or not a readable checkout: Snakemake decides by the dates it sees
    n = 0
    others = run.split("/")[0] + "/"     # the folder of every run: other runs keep their dates
    for path in sorted(tracked - dirty):
        if path.startswith(others) and not path.startswith(run + "/"):
            continue
        f = root / path
        if path in times and f.is_file() and not f.is_symlink():
            t = run_time if path.startswith(run + "/") else times[path]
            os.utime(f, (t, t))
            n += 1
    return n
