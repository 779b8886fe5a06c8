"""benchmarks/chains_core_time.py: the running chains' core time left."""
import importlib.util
import subprocess
import sys
import time
from pathlib import Path

import pytest


@pytest.fixture(scope="module")
def bench():
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "chains_core_time.py"
    spec = importlib.util.spec_from_file_location("chains_core_time", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_core_time_is_cpu_per_trial_times_trials_left(bench):
    a = {"c/chains/seed1_up": dict(pid=7, cpu=100.0, done=1000, total=3000),
         "c/chains/seed2_up": dict(pid=8, cpu=50.0, done=500, total=600),
         "c/chains/seed3_up": dict(pid=9, cpu=0.0, done=0, total=600)}
    b = {"c/chains/seed1_up": dict(pid=7, cpu=460.0, done=2200, total=3000),   # 0.3 core-s a trial
         "c/chains/seed2_up": dict(pid=8, cpu=290.0, done=900, total=600 + 300),
         "c/chains/seed3_up": dict(pid=10, cpu=5.0, done=20, total=600)}       # restarted: no rate
    out = bench.core_time(a, b, seconds=600.0, cores=2)
    rows = {r["chain"]: r for r in out["chains"]}
    assert set(rows) == {"c/chains/seed1_up", "c/chains/seed2_up"}
    assert rows["c/chains/seed1_up"]["core_s_per_trial"] == pytest.approx(0.3)
    assert rows["c/chains/seed1_up"]["core_h_left"] == pytest.approx(800 * 0.3 / 3600, abs=0.005)
    assert rows["c/chains/seed2_up"]["trials_left"] == 0 and rows["c/chains/seed2_up"]["core_h_left"] == 0
    assert out["cores_used"] == pytest.approx((360 + 240) / 600)
    assert out["wall_h_left_on_cores"] == pytest.approx(out["core_h_left"] / 2, abs=0.01)
    # one chain left with work: it has one core of the two, so it ends after its own core-hours
    assert rows["c/chains/seed1_up"]["finish_h_shared"] == out["wall_h_left_shared"] == \
        rows["c/chains/seed1_up"]["core_h_left"] and rows["c/chains/seed2_up"]["finish_h_shared"] == 0


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="reads /proc (Linux)")
def test_a_chain_process_is_found_by_the_log_it_holds_open(bench, tmp_path):
    log = tmp_path / "results" / "short_body" / "chains" / "seed2_up" / "chain.log"
    log.parent.mkdir(parents=True)
    log.write_text("target 1.20 gen  23/300 best f -2000.0 walking  50%   0.3 trials/s ETA 9.0 min (12460/24000)\n"
                   "resumed at target 2 (1.200 m/s), generation 23\n")
    other = tmp_path / "elsewhere" / "chain.log"           # a chain of another results folder
    other.parent.mkdir()
    other.write_text(log.read_text())
    hold = "import sys, time; f = open(sys.argv[1], 'a'); time.sleep(60)"
    procs = [subprocess.Popen([sys.executable, "-c", hold, str(p), "chain.py"]) for p in (log, other)]
    try:
        for _ in range(100):
            found = bench.snapshot(tmp_path / "results")
            if found:
                break
            time.sleep(0.05)
        assert list(found) == ["short_body/chains/seed2_up"]
        assert found["short_body/chains/seed2_up"]["pid"] == procs[0].pid
        assert (found["short_body/chains/seed2_up"]["done"], found["short_body/chains/seed2_up"]["total"]) \
            == (12460, 24000)
    finally:
        for p in procs:
            p.kill()
