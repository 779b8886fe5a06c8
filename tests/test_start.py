"""Start gaits for conditions the paper did not run (reflexlib.search.start): start files, the search on
tiny budgets (found, or stopped with its message), the workflow's start resolution, and the
committed start of the quick profile's body90."""
from pathlib import Path

import numpy as np
import pytest

from reflexlib import cli
from reflexlib.physics import params as P
from reflexlib.physics.fingerprint import physics_fingerprint
from reflexlib.physics.model import Body
from reflexlib.search.start import (StartNotFound, StartSettings, find_start, known_starts, read_start,
                             write_start)
from reflexlib.study import condition
from reflexlib.physics.trial import REFERENCE_VECTORS, SETUPS, Setup, evaluate

ROOT = Path(__file__).resolve().parents[1]
#: noise seeds of the tests' own trials: not the search's (seed, 1, g) nor its check's (seed, 2, i)
TEST_SEEDS = range(100, 105)


def test_start_file_round_trip_and_setup(tmp_path):
    f = tmp_path / "start.csv"
    x = P.START_MEAN + 1e-3 * np.arange(P.N) / 7          # not a printable-in-few-digits vector
    write_start(f, x)
    assert f.read_text().splitlines()[0] == "parameter,value"
    assert np.array_equal(read_start(f), x)                                 # the exact bits
    s = Setup(name="b", body=Body.scaled(0.9), start=str(f))
    assert s.start_file == str(f) and np.array_equal(s.start_mean, x)
    assert np.array_equal(s.reference_gait, x)           # a start file is also the reference gait
    with pytest.raises(ValueError):
        s.start_mean[0] = 1.0                                               # read-only
    for name in SETUPS:                                  # the named starts are untouched
        n = Setup.named(name)
        assert n.start_file is None and np.array_equal(n.reference_gait, REFERENCE_VECTORS[n.start])


def test_a_start_file_of_the_normal_start_computes_the_same_bits(tmp_path):
    f = tmp_path / "normal.csv"
    write_start(f, P.START_MEAN)
    assert physics_fingerprint(Setup(start=str(f))) == physics_fingerprint(Setup())


@pytest.mark.parametrize("text, says", [
    ("parameter,w0,w1\n" + "".join(f"{n},1,2\n" for n in P.NAMES), "modulator CSV"),
    ("parameter,value\n" + "".join(f"{n},1\n" for n in P.NAMES[:-1]), "missing parameter(s): c_v"),
    ("parameter,value\n" + "".join(f"{n},x\n" for n in P.NAMES), "not a number"),
])
def test_bad_start_files_are_named(tmp_path, text, says):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(ValueError, match=str(f)) as e:
        Setup(start=str(f)).start_mean
    assert says in str(e.value)
    with pytest.raises(ValueError, match="does not exist"):
        Setup(start=str(tmp_path / "none.csv")).start_mean
    with pytest.raises(ValueError, match="unknown start vector 'tall'.*parameter CSV"):
        Setup(start="tall")


def tiny(scale, **kw):
    """A search on 2000-step trials (noise from step 1001), 5 checks of which 4 must walk."""
    setup = Setup(name=f"body{scale:g}", body=Body.scaled(scale) if scale != 1 else "normal", T=2000)
    return StartSettings(**{"setup": setup, "target": 1.25, "generations": 2, "popsize": 8, "mu": 4,
                            "checks": 5, "need": 4, **kw})


def walks_out_of_sample(x, setup) -> int:
    return sum(evaluate(x, 1.25, setup=setup, noise_seed=k).walked for k in TEST_SEEDS)


@pytest.mark.parametrize("scale", [0.9, 1.1])
def test_a_tiny_search_walks_or_stops_with_its_message(scale):
    s = tiny(scale)
    try:
        r = find_start(s, stream=None)
    except StartNotFound as e:
        msg = str(e)
        assert f"body{scale:g}" in msg and "within its budget of 2 generations x 8" in msg
        assert "best distance reached was" in msg and "Raise start_search.generations" in msg
    else:
        assert r.noise_free.walked and r.walked >= 4
        assert walks_out_of_sample(r.x, s.setup) >= 4


def test_a_search_finds_a_start_for_a_shorter_body():
    """Body 0.9 on 2000-step trials: no known start walks, the search finds one (deterministic)."""
    s = tiny(0.9, generations=3)
    for name, (_, _, x) in known_starts().items():
        assert not evaluate(x, 1.25, setup=s.setup).walked, name
    r = find_start(s, stream=None)
    assert r.generations >= 1 and r.trials > 8
    assert evaluate(r.x, 1.25, setup=s.setup).walked
    assert walks_out_of_sample(r.x, s.setup) >= 4
    assert np.array_equal(find_start(s, stream=None).x, r.x)                 # seeded


def test_a_known_start_that_walks_is_taken_as_it_is():
    r = find_start(tiny(1.0), stream=None)
    assert r.origin == "normal" and r.generations == 0 and np.array_equal(r.x, P.START_MEAN)


def test_no_start_within_the_budget_says_the_best_distance(capsys, tmp_path):
    with pytest.raises(StartNotFound, match=r"best distance reached was \d+\.\d\d m") as e:
        find_start(tiny(1.1, generations=0), stream=None)
    assert "0 trials walked the full 10 s" in str(e.value)
    out = tmp_path / "start.csv"
    code = cli.main(["start", "--body-scale", "1.1", "--generations", "0", "--steps", "500",
                     "--out", str(out)])
    assert code == 1 and not out.exists()
    assert "no start gait found" in capsys.readouterr().err


def config(**conditions):
    from snakemake.utils import validate
    cfg = {"results": "out", "run": list(conditions), "conditions": conditions}
    validate(cfg, str(ROOT / "workflow" / "schemas" / "config.schema.yaml"))
    return cfg


def test_auto_takes_the_papers_start_else_the_search():
    cfg = config(normal={}, other_cost={"cost": {"alpha_c": 2500, "alpha_v": 5, "alpha_t": 0}},
                 short_body={"body": "short"}, double_delay={"delay_factor": 2},
                 body90={"body": {"scale": 0.9}}, triple={"delay_factor": 3},
                 given={"body": {"scale": 0.9}, "start": "short_body"},
                 filed={"body": {"scale": 0.9}, "start": "my/start.csv"},
                 forced={"start": "search"})
    starts = {c: condition(cfg, c).setup.start for c in cfg["run"]}
    assert starts == {"normal": "normal", "other_cost": "normal", "short_body": "short_body",
                      "double_delay": "double_delay", "body90": "out/body90/start.csv",
                      "triple": "out/triple/start.csv", "given": "short_body",
                      "filed": "my/start.csv", "forced": "out/forced/start.csv"}
    searched = {c for c in cfg["run"] if condition(cfg, c).start_search is not None}
    assert searched == {"body90", "triple", "forced"}
    s = condition(cfg, "body90").start_settings()
    assert s.target == 1.25 and s.generations == 200 and (s.checks, s.need) == (10, 8)
    with pytest.raises(ValueError, match="not searched"):
        condition(cfg, "normal").start_settings()


def test_a_target_scale_scales_the_chains_targets_only():
    """target_scale multiplies each chain target (the short body searches at 0.8 × the published
    logs' targets, docs/short_body_target.md); the config's targets and the other settings stay."""
    chains = {"up": [1.3, 1.6], "down": [1.2, 0.4], "step": 0.1}
    cfg = config(plain={"chains": chains}, scaled={"chains": chains, "target_scale": 0.8})
    plain, scaled = condition(cfg, "plain"), condition(cfg, "scaled")
    assert plain.target_scale == 1.0 and plain.chains["up"] == (1.3, 1.4, 1.5, 1.6)
    assert scaled.chains == {"up": (1.04, 1.12, 1.2, 1.28),
                             "down": (0.96, 0.88, 0.8, 0.72, 0.64, 0.56, 0.48, 0.4, 0.32)}
    assert scaled.chain_settings(1, "up").targets == (1.04, 1.12, 1.2, 1.28)
    assert scaled.gait_targets == plain.gait_targets and scaled.sigma0 == plain.sigma0


def test_the_committed_body90_start_walks():
    """The issue's check: results/quick/body90/start.csv walks full noisy trials on a body scaled
    by 0.9 at 1.2 m/s for at least 4 of 5 noise seeds (the tests' own seeds)."""
    x = read_start(ROOT / "results" / "quick" / "body90" / "start.csv")
    setup = Setup(name="body90", body=Body.scaled(0.9))
    walked = [evaluate(x, 1.2, setup=setup, noise_seed=k).walked for k in TEST_SEEDS]
    assert sum(walked) >= 4, walked
