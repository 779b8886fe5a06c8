"""The command line: bad input is one line and exit status 2 before any work; Ctrl-C is one line."""
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from reflexlib.cli import main

PUBLISHED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "published"
TINY = ["--generations", "1", "--popsize", "3", "--mu", "1", "--steps", "5", "--workers", "1"]


def run(argv, capsys):
    """(exit status, stdout, stderr) of ``reflexlib argv``; argparse's own exits included."""
    try:
        rc = main(argv)
    except SystemExit as e:
        rc = e.code
    out, err = capsys.readouterr()
    return rc, out, err


def modulator_csv():
    p = PUBLISHED / "modulator_normal1_A1.csv"
    if not p.exists():
        pytest.skip(f"the published modulators are not here ({p})")
    return str(p)


def test_library_error_is_one_line(tmp_path, capsys):
    assert run(["chain", "--targets", "1.3", *TINY, "--out", str(tmp_path)], capsys)[0] == 0
    rc, _, err = run(["chain", "--targets", "1.4", *TINY, "--out", str(tmp_path)], capsys)
    assert rc == 2
    # the chain's header, then the error alone (between them the run's "run on" line, when it ran)
    header, line = [x for x in err.splitlines() if not x.startswith("run on ")]
    assert header.startswith("chain custom seed 1")
    assert line.startswith("reflexlib chain: error: ") and "other settings (differing: targets)" in line


def test_walk_refuses_a_modulator_csv(capsys):
    rc, out, err = run(["walk", "--params", modulator_csv()], capsys)
    assert rc == 2 and "modulator CSV" in err and "reflexlib gait" in err and out == ""


def test_walk_reads_a_parameter_csv(tmp_path, capsys):
    from reflexlib.physics import params as P
    f = tmp_path / "p.csv"
    pd.DataFrame({"parameter": P.NAMES, "value": P.REFERENCE_GAIT}).to_csv(f, index=False)
    rc, out, _ = run(["walk", "--params", str(f), "--steps", "20"], capsys)
    assert rc == 0 and "steps=20 " in out
    f.write_text(f.read_text().replace("G_HFL,", "G_HFL_typo,"))
    rc, _, err = run(["walk", "--params", str(f)], capsys)
    assert rc == 2 and "missing parameter(s): G_HFL" in err and "G_HFL_typo" in err


@pytest.mark.parametrize("argv, says", [
    (["walk", "--steps", "0"], "--steps"),
    (["walk", "--speed", "nan"], "--speed"),
    (["chain", "--targets", *TINY], "--targets"),
    (["gait", "--modulator", "MOD", "--speed", "1.1", "nan"], "--speed"),
    (["gait", "--modulator", "MOD", "--speed", "0"], "--speed"),
])
def test_bad_numbers_stop_before_any_work(argv, says, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = [modulator_csv() if a == "MOD" else a for a in argv]
    rc, out, err = run(argv + (["--out", str(tmp_path / "c")] if argv[0] == "chain" else []), capsys)
    assert rc == 2 and says in err and out == ""
    assert not (tmp_path / "c").exists()


def test_zero_workers_leave_no_folder(tmp_path, capsys):
    rc, _, err = run(["chain", "--targets", "1.3", *TINY, "--workers", "0", "--out", str(tmp_path / "c")],
                     capsys)
    assert rc == 2 and "--workers" in err
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize("speed, note", [("0", True), ("100", True), ("1.25", False)])
def test_walk_says_that_speed_only_sets_the_cost_target(speed, note, capsys):
    rc, out, err = run(["walk", "--speed", speed, "--steps", "20"], capsys)
    assert rc == 0 and "walked=" in out
    assert ("only sets the target v_tar of the cost" in err) == note


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="signals to a process group")
def test_ctrl_c_in_a_chain_is_one_line_and_it_resumes(tmp_path):
    """Ctrl-C (SIGINT to the process group) stops a chain with one line, and it resumes."""
    args = [sys.executable, "-m", "reflexlib", "chain", "--targets", "1.3", "--generations", "400",
            "--popsize", "6", "--mu", "3", "--workers", "2", "--steps", "250", "--out", str(tmp_path)]
    p = subprocess.Popen(args, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
                         start_new_session=True,
                         # a runner started with `cmd &` (nohup, CI) ignores SIGINT, and children
                         # inherit that: give the chain the default Ctrl-C of a terminal
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    # a fresh clone compiles the trial loop first (numba), slow on a loaded machine: wait for the
    # first generation before the Ctrl-C that this test is about
    deadline = time.time() + 900
    while time.time() < deadline and not (tmp_path / "convergence.csv").exists() and p.poll() is None:
        time.sleep(0.05)
    assert (tmp_path / "convergence.csv").exists(), "no generation finished: " + (
        p.stderr.read() if p.poll() is not None else "still none after 900 s")
    os.killpg(p.pid, signal.SIGINT)              # what Ctrl-C in a terminal does
    err = p.communicate(timeout=60)[1]
    lines = [x for x in err.splitlines() if not x.startswith(("target ", "run on "))]
    assert p.returncode == 130, err
    assert "Traceback" not in err and len(lines) == 2, lines      # the header and one line
    assert sum(x.startswith("run on ") for x in err.splitlines()) == 1   # and where it ran
    assert "interrupted" in lines[-1] and "resume" in lines[-1]
    done = len(pd.read_csv(tmp_path / "convergence.csv"))
    # the same chain resumes where it stopped (stopped again after one more generation)
    from reflexlib.search import ChainSettings, run_chain
    from reflexlib.physics.trial import Setup
    s = ChainSettings(targets=(1.3,), generations=400, popsize=6, mu=3, seed=1, setup=Setup(T=250))
    log = _Stop()
    with pytest.raises(KeyboardInterrupt):
        run_chain(s, tmp_path, workers=1, stream=log)
    assert f"resumed at target 0 (1.300 m/s), generation {done}" in log.lines


class _Stop:
    def __init__(self):
        self.lines = []

    def write(self, s):
        self.lines.append(s)
        if s.startswith("target "):
            raise KeyboardInterrupt

    def flush(self):
        pass


def test_gait_says_why_it_failed_and_warns_outside_the_span(tmp_path, capsys):
    """A modulator that sets every parameter to 0 falls soon after the switch at every attempt:
    the line says how (as walk does); its data span 1.1-1.3 m/s makes 1.0 m/s warn in one line."""
    from reflexlib.modulator.pwls import Modulator
    f = tmp_path / "zero.csv"
    Modulator(np.zeros((56, 1)), speed_range=(1.1, 1.3)).to_csv(f)
    rc, out, err = run(["gait", "--modulator", str(f), "--speed", "1.0"], capsys)
    assert rc == 0
    header, warning = err.splitlines()
    assert "fitted on data of 1.100-1.300 m/s" in header
    assert warning.startswith("reflexlib gait: warning: target 1 m/s is outside the speed span "
                              "1.100-1.300 m/s")
    line, = out.splitlines()
    assert "steady=False" in line and "attempts=21" in line
    assert re.search(r"fell=(contact|pelvis_low|unstable) \(.+, at t = \d+\.\d\d s\)", line), line


def test_walk_and_gait_say_a_fall_the_same_way(capsys):
    rc, out, _ = run(["walk", "--params", "start", "--steps", "20"], capsys)
    assert rc == 0 and " fell=None [" in out
    from reflexlib.cli import _fell
    assert _fell("stopped", 800) == ("fell=stopped (it stopped: |mean v_x| below 0.05 m/s over 3.5 s, "
                                     "at t = 4.00 s)")


@pytest.mark.parametrize("body, name", [("normal", "reflex_biped"), ("short", "short"),
                                        ("0.9", "scaled0.9")])
def test_model_takes_a_name_or_a_scale(body, name, capsys):
    rc, out, err = run(["model", "--body", body], capsys)
    assert rc == 0 and err == "" and out.startswith("<mujoco model=") and name in out.splitlines()[0]


def test_model_scale_scales_the_body(capsys):
    normal, scaled = (run(["model", "--body", b], capsys)[1] for b in ("normal", "0.9"))
    from reflexlib.physics.model import Body, mjcf
    assert scaled == mjcf(Body.scaled(0.9)) and scaled != normal


@pytest.mark.parametrize("body, says", [("tall", "must be one of normal, short or a scale"),
                                        ("5", "Body.scale must be in [0.3, 2.0]"),
                                        ("nan", "Body.scale must be in [0.3, 2.0]")])
def test_model_bad_body_is_one_line(body, says, capsys):
    rc, out, err = run(["model", "--body", body], capsys)
    assert rc == 2 and out == "" and len(err.splitlines()) == 1
    assert err.startswith("reflexlib model: error: --body") and says in err
