"""What a failed Snakemake job wrote: shown by the workflow tests when a run fails."""
from pathlib import Path


def failed_job_logs(cwd, output: str, tail: int = 40) -> str:
    """The last lines of the log of every job a Snakemake run reports failed ("Error in rule ...",
    its "log: <path> (check log file(s) ...)" line), read from ``cwd``: a failing workflow test
    shows why the job failed, not only that it did (a notebook's traceback is in its log)."""
    shown, rule = [], None
    for line in output.splitlines():
        s = line.strip()
        if s.startswith("Error in rule "):
            rule = s[len("Error in rule "):].rstrip(":")
        elif rule and s.startswith("log: "):
            for name in s[len("log: "):].split(" (check log")[0].split(", "):
                path = Path(cwd) / name
                text = path.read_text(errors="replace").splitlines()[-tail:] if path.exists() else ["(no log)"]
                shown.append(f"--- {rule}: {name}, last {tail} lines ---\n" + "\n".join(text))
            rule = None
    return "\n".join(shown)
