"""``reflexlib ARGS`` run in the test's own process: what ``python -m reflexlib ARGS`` prints and
returns (reflexlib.cli.main, as ``reflexlib/__main__.py`` calls it), without a new interpreter's
start and imports (about 1.2 CPU s each). The tests that check the command as a process of its
own (its exit status, what a fresh process sees) run the real one."""
import contextlib
import io
import subprocess


def run_reflexlib(*args) -> subprocess.CompletedProcess:
    """``reflexlib *args`` in this process: its exit status, stdout and stderr, as
    ``subprocess.run(..., capture_output=True, text=True)`` gives them."""
    from reflexlib.cli import main
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in args])
        except SystemExit as e:               # argparse's own exits
            code = e.code
    return subprocess.CompletedProcess(["reflexlib", *map(str, args)], code, out.getvalue(), err.getvalue())
