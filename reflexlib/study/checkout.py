"""A fresh clone of a committed run: file ages from git, so that a run plans only its work not done.

Snakemake reruns a job when an input, or the job's script or notebook, is newer than its outputs
(and, with its records in ``.snakemake/metadata``, when params, the set of inputs or a rule's
code changed). A clone has no records, and every file in it dates from the checkout, in checkout
order: ``workflow/scripts/`` is written after ``results/``, so every script looks newer than the
results it made ("Code has changed since last execution"), and a run's inputs newer than some of
its outputs. :func:`settle_checkout` gives the files of the run (its ``results`` folder) the age
of the run's last commit plus one second (of its products: a study's progress committed in the
folder, or a run in a folder of it, does not make a notebook committed before them older than the
run's figures), and every other committed file (scripts, notebooks,
config files; not the files of other runs beside it, e.g. a study's checkpoints) the age of the
last commit that changed it, so that code committed with its results is older than they are. (A
file of the run is dated by the run, not by itself: a notebook rerun writes again tables with the
same bytes, which git does not commit again.) It does so whatever config the clone is planned
with, so that what a clone plans does not depend on which command ran in it first. (Once a job
has run there, Snakemake's records exist and the files keep their dates; a config that differs
from a run's snapshot is still compared, below, on every run: the snapshot's own job may have no
record, and Snakemake would not see the change.)

A real change still reruns what it should: a file edited after the checkout keeps its new date,
and a script, notebook or config file committed after the run stays newer than it. Snakemake
cannot compare params without its records, so a config that differs from the run's
``config.json`` is compared here, key by key (:func:`config_changes`): the snapshot
``config.json`` is dated to the epoch plus one second, so that it is made again, and with it
every notebook and the report, which pull in what the new config adds (a fresh clone of a run
made with ``profiles/normal.yaml``, planned with ``config.yaml``, goes on to the robustness
conditions); and where a setting of the computation changed (a condition's keys, or the gait
protocol, figures, transitions or start search shared by all), that condition's committed
products (all conditions' for a shared key) are dated likewise, so that they are made again from
their chains. Chain folders and start gaits keep their dates: a chain whose settings differ from
its ``settings.json`` stops the plan (``chain_recorded_settings``), and a chain is never thrown
away by a date. The files of one run are taken as consistent with each other, as
``snakemake --touch`` would.
"""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

from ..environment import git

__all__ = ["commit_times", "config_changes", "settle_checkout", "stale_conditions", "OLD", "PRODUCTS", "PROGRESS"]

#: The date given to a file to be made again: one second after the epoch, not 0, which
#: Snakemake's dates check reads as no date (snakemake/dag.py, ``if output_mintime_``).
OLD = 1
#: A study's progress in a run's folder, as committed while its chains run (glob patterns under
#: the folder): checkpoints, convergence and chain logs, the study's log and plan, the chains'
#: benchmarks. Their commits do not date the run's products (:func:`_run_time`).
PROGRESS = ("*/chains/**", "logs/chain_*", "logs/study.log", "logs/study_plan.json", "benchmarks/chain_*")
#: Config keys only the notebooks and the report read (through ``config.json``): a change of
#: them remakes the snapshot alone.
NOTEBOOK_KEYS = frozenset({"run", "figure_condition", "human_data", "results"})
#: The folders of a condition's products that a changed setting remakes (not its chains, which
#: a changed setting stops instead, nor its start gait).
PRODUCTS = ("datasets/", "modulators/", "gaits/", "figure_runs/", "transitions/")


def _git(root: Path, *args: str) -> str:
    return git(root, *args, check=True)


def commit_times(root) -> dict[str, int]:
    """{tracked path: commit time (s) of the last commit that changed it} of the checkout."""
    times, t = {}, None
    for line in _git(Path(root), "log", "--format=@%ct", "--name-only").splitlines():
        if line.startswith("@"):
            t = int(line[1:])
        elif line:
            times.setdefault(line, t)
    return times


def config_changes(old: dict, new: dict) -> set[str]:
    """The keys in which the validated config ``new`` of a run differs from the config ``old``
    it was made with: top-level keys, and each condition the run uses (``run`` and
    ``figure_condition`` of ``new``) as ``conditions.<name>``. A condition the run does not use
    is no part of it: a change there (another condition's chains in config.yaml) changes none of
    its products."""
    changed = {k for k in set(old) | set(new) if k != "conditions" and old.get(k) != new.get(k)}
    a, b = old.get("conditions", {}), new.get("conditions", {})
    used = set(new.get("run", ())) | {new.get("figure_condition")}
    changed |= {f"conditions.{c}" for c in used if c is not None and a.get(c) != b.get(c)}
    return changed


def stale_conditions(changed: set[str], conditions) -> set[str]:
    """The conditions whose computed products the ``changed`` config keys make stale: a changed
    condition's own, every condition's for a changed shared setting of the computation, none
    for keys only the notebooks read (:data:`NOTEBOOK_KEYS`)."""
    if any(not k.startswith("conditions.") and k not in NOTEBOOK_KEYS for k in changed):
        return set(conditions)
    return {k.split(".", 1)[1] for k in changed if k.startswith("conditions.")}


def _snakemake_ran(root: Path) -> bool:
    meta = root / ".snakemake" / "metadata"
    return meta.is_dir() and any(meta.iterdir())


def _run_time(root: Path, run: str, tracked) -> int:
    """The time of the run's last commit of its products: not of a study's progress in it
    (:data:`PROGRESS`), nor of another run in a folder of it (one with its own ``config.json``),
    which commit while a notebook or script committed after the run stays newer than the run's
    figures. A run that has committed nothing else is dated by those commits."""
    nested = {p[:-len("/config.json")] for p in tracked
              if p.startswith(run + "/") and p.endswith("/config.json") and p != f"{run}/config.json"}
    excluded = [f":(exclude,glob){run}/{g}" for g in PROGRESS] + [f":(exclude){d}" for d in sorted(nested)]
    t = _git(root, "log", "-1", "--format=%ct", "--", run, *excluded).strip()
    return int(t or _git(root, "log", "-1", "--format=%ct", "--", run).strip())


def _dates(root: Path, run: str) -> dict[str, int]:
    """{clean committed file: its date}: the run's files (under ``run``) the run's last commit
    plus one second, the others their own last commit; other runs' files beside it left out."""
    tracked = set(_git(root, "ls-files", "-z").split("\0")) - {""}
    dirty = {line[3:] for line in _git(root, "status", "--porcelain", "--untracked-files=no")
             .splitlines()}
    times = commit_times(root)
    run_time = _run_time(root, run, tracked) + 1
    others = run.split("/")[0] + "/"     # the folder of every run: other runs keep their dates
    out = {}
    for path in tracked - dirty:
        if path.startswith(others) and not path.startswith(run + "/"):
            continue
        if path in times:
            out[path] = run_time if path.startswith(run + "/") else times[path]
    return out


def _remade(paths, run: str, conditions: set[str]) -> set[str]:
    """The run's committed products of ``conditions`` to be made again (not their chains)."""
    out = set()
    for c in conditions:
        folder = f"{run}/{c}/"
        out |= {p for p in paths if p.startswith(folder) and p[len(folder):].startswith(PRODUCTS)}
    return out


def _date_stale(root: Path, run: str, cfg: Path, config: dict) -> int | None:
    """Once Snakemake has run in the checkout (its records there, the files dated): where
    ``config`` differs from the run's snapshot ``cfg``, date the snapshot and the committed
    products of the conditions whose settings changed to :data:`OLD`, as on the first run, and
    return the number of files dated. The snapshot's job may have no record here (another run's
    job ran first), and Snakemake would not see the change; once the snapshot is made again with
    ``config``, nothing differs and no file is dated (0). None: ``config`` equals a snapshot still
    dated :data:`OLD` (by a run with another config that made nothing, a dry run), whose run's
    files are then to be dated as in a fresh clone again."""
    try:
        committed = json.loads(cfg.read_text())
        changed = config_changes(committed, json.loads(json.dumps(config)))
        if not changed:
            return None if cfg.stat().st_mtime == OLD else 0
        tracked = set(_git(root, "ls-files", "-z", "--", run).split("\0")) - {""}
    except (OSError, subprocess.CalledProcessError, ValueError):
        return 0
    conditions = set(committed.get("conditions", {})) | set(config.get("conditions", {}))
    n = 0
    for path in sorted(_remade(tracked, run, stale_conditions(changed, conditions)) | {f"{run}/config.json"}):
        f = root / path
        if f.is_file() and not f.is_symlink():
            os.utime(f, (OLD, OLD))
            n += 1
    return n


def settle_checkout(root, results, config: dict, configfiles=()) -> int:
    """Date every clean committed file of the git checkout ``root``: those of the run (under
    ``results``) by the run's last commit plus one second, the others by their own last commit;
    only while Snakemake has no records in the checkout. Where ``config`` (the run's validated
    config) differs from the run's committed ``results/config.json``, that snapshot and the
    products of the conditions whose settings changed (:func:`stale_conditions`) are dated to
    :data:`OLD` instead, so that they are made again; where it does not, the committed config
    files it was read from (``configfiles``, the snapshot's inputs) are dated no later than the
    run: a config file committed after the run with the same settings for it (another
    condition's changed) does not make its snapshot again, as Snakemake's records, comparing
    contents, would not. Returns the number of files dated (0: nothing to do, or not a
    checkout). Once Snakemake has run there, only a config that differs from the snapshot dates
    files (:func:`_date_stale`), and one equal to a snapshot that was so dated dates the checkout
    as above again."""
    root = Path(root).resolve()
    run = Path(os.path.relpath(Path(results).resolve(), root)).as_posix()
    cfg = root / run / "config.json"
    if run.startswith("..") or not cfg.is_file() or not (root / ".git").exists():
        return 0
    if _snakemake_ran(root) and (n := _date_stale(root, run, cfg, config)) is not None:
        return n
    try:
        committed = json.loads(cfg.read_text())
        dates = _dates(root, run)
    except (OSError, subprocess.CalledProcessError, ValueError):
        return 0       # no git, or not a readable checkout: Snakemake decides by the dates it sees
    changed = config_changes(committed, json.loads(json.dumps(config)))
    if changed:
        conditions = set(committed.get("conditions", {})) | set(config.get("conditions", {}))
        remade = _remade(dates, run, stale_conditions(changed, conditions))
        dates.update({p: OLD for p in remade | {f"{run}/config.json"}})
    elif f"{run}/config.json" in dates:
        for f in configfiles:
            path = Path(os.path.relpath(Path(f).resolve(), root)).as_posix()
            if path in dates:
                dates[path] = min(dates[path], dates[f"{run}/config.json"])
    n = 0
    for path, t in sorted(dates.items()):
        f = root / path
        if f.is_file() and not f.is_symlink():
            os.utime(f, (t, t))
            n += 1
    return n
