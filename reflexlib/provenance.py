"""What a set of results depends on: the manifest of a run (config, commit, date, machine,
package versions, durations), written next to REPORT.md by the workflow's last rule."""
from __future__ import annotations

import datetime
import json
import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path

__all__ = ["manifest"]


def _git(*args) -> str | None:
    try:
        return subprocess.run(["git", *args], capture_output=True, text=True, check=True,
                              cwd=Path(__file__).resolve().parent).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def manifest(config: dict, durations: dict | None = None) -> dict:
    """What a set of results depends on: config, commit, date, package versions, durations."""
    pkgs = {}
    for name in ("mujoco", "numpy", "numba", "cma", "pandas", "pyarrow", "matplotlib", "snakemake",
                 "papermill", "reflexlib"):
        try:
            pkgs[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pkgs[name] = None
    status = _git("status", "--porcelain", "--untracked-files=no")
    return {
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "commit": _git("rev-parse", "HEAD"),
        "dirty": bool(status) if status is not None else None,
        "machine": {"platform": platform.platform(), "python": platform.python_version(),
                    "cpus": os.cpu_count()},
        "packages": pkgs,
        "config": json.loads(json.dumps(config, default=str)),
        "durations_s": durations or {},
    }
