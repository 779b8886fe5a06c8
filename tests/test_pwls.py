"""Tests of the PWLS parameter modulator (docs/protocol.md §2)."""
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from reflexlib.physics.params import BOUNDS, INDEX, N, NAMES
from reflexlib.modulator.pwls import (Modulator, SpanWarning, fit_modulator, fit_record_path, local_mean_cot,
                            outside_span, pwls_weights)

PUBLISHED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "published"


def _dataset(v, cot, rng, deg=3):
    """Synthetic dataset: each parameter a random cubic of v plus noise."""
    v = np.asarray(v, dtype=float)
    coef = rng.normal(size=(N, deg + 1))
    Y = np.stack([np.polyval(c, v) for c in coef], axis=1) + 0.1 * rng.normal(size=(v.size, N))
    df = pd.DataFrame(Y, columns=list(NAMES))
    df["speed"], df["cot"] = v, cot
    return df


def _raw_eval(w, v):
    return sum(w[:, k] * v ** k for k in range(w.shape[1]))


def test_window_rule_matches_explicit_loop():
    cot = np.array([3.0, 1.0, 4.0, 1.0, 5.0, 9.0, 2.0])
    n, M = cot.size, 2
    # hand-computed: i=0 -> 0..1, i=1 -> 0..2, i=2 -> 0..3, i=3 -> 1..4, i=4 -> 2..5,
    # i=5 -> 3..6, i=6 -> 4..6
    hand = [2.0, 8 / 3, 9 / 4, 11 / 4, 19 / 4, 17 / 4, 16 / 3]
    loop = []
    for i in range(n):
        if i < M:
            win = cot[0:i + M]
        elif i >= n - M:
            win = cot[i - M:n]
        else:
            win = cot[i - M:i + M]
        loop.append(win.mean())
    got = local_mean_cot(cot, M)
    np.testing.assert_allclose(got, loop, rtol=1e-15)
    np.testing.assert_allclose(got, hand, rtol=1e-15)
    # the window is 2M samples in the interior (i-M .. i+M-1), not 2M+1
    big = np.random.default_rng(0).uniform(0.3, 1.0, 400)
    M = 125
    ref = [big[max(0, i - M):min(400, i + M)].mean() for i in range(400)]
    np.testing.assert_allclose(local_mean_cot(big, M), ref, rtol=1e-12)


def test_weights():
    cot = np.array([0.5, 1.0, 0.5, 1.0])
    np.testing.assert_array_equal(pwls_weights(cot, 1.0, M=2), np.ones(4))
    beta = pwls_weights(cot, 10.0, M=2)
    cbar = local_mean_cot(cot, 2)
    np.testing.assert_allclose(beta, 10.0 ** ((cbar - cot) / cbar))
    assert beta[0] > 1 > beta[1]
    for bad in (0.5, np.nan, np.inf):
        with pytest.raises(ValueError, match="A must be"):
            pwls_weights(cot, bad)


def test_A1_is_ordinary_least_squares():
    rng = np.random.default_rng(1)
    v = rng.uniform(0.56, 1.69, 600)
    df = _dataset(v, rng.uniform(0.4, 0.8, v.size), rng)
    mod = fit_modulator(df, A=1.0)
    grid = np.linspace(0.6, 1.65, 23)
    ols = np.stack([np.polyval(np.polyfit(v, df[n].to_numpy(), 6), grid) for n in NAMES], axis=1)
    np.testing.assert_allclose(mod(grid), ols, rtol=1e-8, atol=1e-10)
    assert mod.degree == 6 and mod.A == 1.0 and mod.M == 125 and mod.n_samples == 600
    assert mod.speed_range == (v.min(), v.max())


def test_matches_normal_equations_on_well_conditioned_data():
    rng = np.random.default_rng(2)
    v = rng.uniform(0.5, 2.0, 800)
    cot = rng.uniform(0.3, 1.2, v.size)
    df = _dataset(v, cot, rng)
    mod = fit_modulator(df, A=10.0, M=40)
    order = np.argsort(v, kind="mergesort")
    vs, Y = v[order], df[list(NAMES)].to_numpy()[order]
    beta = pwls_weights(cot[order], 10.0, M=40)
    assert beta.min() < 0.9 and beta.max() > 1.5  # the weights really vary
    V = np.vander(vs, 7, increasing=True)
    BV = beta[:, None] * V
    # w = ((B*V)^T (B*V))^-1 (B*V)^T (beta*y), solved rather than inverted: cond((BV)^T BV) ~ 1e11
    w = np.linalg.solve(BV.T @ BV, BV.T @ (beta[:, None] * Y))  # (7, 56)
    grid = np.linspace(0.5, 2.0, 31)
    ref = _raw_eval(w.T, grid[:, None])
    scale = np.abs(ref).max(axis=0)  # per parameter: values cross zero, so rtol alone is too strict
    assert np.all(np.abs(mod(grid) - ref) <= 1e-6 * scale)
    # and it is not OLS
    ols = fit_modulator(df, A=1.0, M=40)
    assert not np.allclose(mod(grid), ols(grid), rtol=1e-3)


def test_fig5_toy_example_bias_toward_efficient_points():
    # Paper Fig 5: 18 speeds x 9 points; the upper four points of each speed are efficient
    # (CoT 0.5), the others not (CoT 1.0). The points of a speed are interleaved in the same order
    # at every speed, so with M = 9 every interior window (2M = 18 samples) holds two whole speed
    # groups and all efficient points get the same beta.
    speeds = np.linspace(0.5, 2.2, 18)
    pattern = np.array([0, 5, 1, 6, 2, 7, 3, 8, 4])
    offsets = np.linspace(-1.0, 1.0, 9)[pattern]
    v = np.repeat(speeds, 9)
    base = lambda x: 1.0 + 0.5 * (x - 1.3) ** 2 - 0.4 * (x - 1.3) ** 3  # noqa: E731
    y = base(v) + np.tile(offsets, 18)
    efficient = np.tile(offsets > 0, 18)
    df = pd.DataFrame({n: y for n in NAMES})
    df["speed"], df["cot"] = v, np.where(efficient, 0.5, 1.0)
    centre = base(speeds) + offsets[offsets > 0].mean()  # of the efficient points
    dist = []
    for A in (1.0, 10.0, 1e2, 1e4, 1e6):
        P = fit_modulator(df, A=A, M=9)(speeds)[:, 0]
        dist.append(np.mean(np.abs(P - centre)))
    # A = 1 passes through the middle of all points (0.625 from the efficient centre); the curve
    # then approaches the efficient points monotonically up to A = 1e2. Beyond, it stays within a
    # few 1e-3 (the cut windows at the two ends weight the efficient points of the end speeds
    # unequally, a bias that does not vanish as A grows).
    assert dist[0] > 0.6 and dist[0] > dist[1] > dist[2], dist
    assert max(dist[2:]) < 0.01 and dist[-1] < 0.01 * dist[0], dist


@pytest.fixture
def published():
    if not (PUBLISHED / "modulator_normal1_A1.csv").is_file():
        pytest.skip(f"published modulator files not found under {PUBLISHED}")
    return PUBLISHED


@pytest.mark.parametrize("name", ["modulator_normal1_A1.csv", "modulator_normal1_A1e6.csv"])
def test_published_csv_read_and_round_trip(published, name, tmp_path):
    mod = Modulator.read_csv(published / name)
    assert mod.degree == 6 and mod.A is None and mod.n_samples is None and mod.speed_range is None
    raw = pd.read_csv(published / name, dtype=str).set_index("parameter").map(float)
    w = raw.loc[list(NAMES), [f"w{k}" for k in range(7)]].to_numpy()
    v = 1.25
    direct = np.array([sum(w[i, k] * v ** k for k in range(7)) for i in range(N)])
    np.testing.assert_allclose(mod(v), direct, rtol=1e-13, atol=1e-15)
    assert mod(v).shape == (N,) and mod(np.array([1.0, v])).shape == (2, N)
    np.testing.assert_array_equal(mod(np.array([1.0, v]))[1], mod(v))
    out = tmp_path / "m.csv"
    mod.to_csv(out)
    back = Modulator.read_csv(out)
    np.testing.assert_array_equal(back.coefficients.to_numpy(), mod.coefficients.to_numpy())
    assert list(pd.read_csv(out).columns) == ["parameter"] + [f"w{k}" for k in range(7)]
    assert out.read_text() == (published / name).read_text()  # same format, same digits
    # raw evaluation leaves the bounds; clip=True clips to BOUNDS
    far = Modulator.read_csv(published / name, clip=True)(3.0)
    assert np.all(far >= BOUNDS[:, 0]) and np.all(far <= BOUNDS[:, 1])


def test_coefficients_table_and_reorder():
    rng = np.random.default_rng(3)
    w = rng.normal(size=(N, 4))
    mod = Modulator(w)
    tab = mod.coefficients
    assert tab.index.name == "parameter" and list(tab.columns) == ["w0", "w1", "w2", "w3"]
    shuffled = tab.iloc[rng.permutation(N)]
    np.testing.assert_array_equal(Modulator.from_coefficients(shuffled).coefficients, tab)
    as_col = shuffled.reset_index()[["w2", "parameter", "w0", "w3", "w1"]]
    np.testing.assert_array_equal(Modulator.from_coefficients(as_col).coefficients, tab)
    np.testing.assert_allclose(mod(0.7), _raw_eval(w, 0.7), rtol=1e-14)
    assert repr(mod).startswith("Modulator(degree=3")


def test_bad_coefficient_tables():
    tab = Modulator(np.ones((N, 7))).coefficients
    with pytest.raises(ValueError, match="missing parameter.*G_HFL"):
        Modulator.from_coefficients(tab.drop(index="G_HFL"))
    extra = pd.concat([tab, tab.iloc[[0]].rename(index={"p_SOL": "G_BOGUS"})])
    with pytest.raises(ValueError, match="unknown parameter.*G_BOGUS"):
        Modulator.from_coefficients(extra)
    with pytest.raises(ValueError, match="contiguous"):
        Modulator.from_coefficients(tab.drop(columns="w3"))
    with pytest.raises(ValueError, match="w0..wD"):
        Modulator.from_coefficients(tab.assign(note=1.0))


def test_replace():
    rng = np.random.default_rng(4)
    a, b = Modulator(rng.normal(size=(N, 7))), Modulator(rng.normal(size=(N, 7)))
    np.testing.assert_array_equal(a.replace(NAMES, a).coefficients, a.coefficients)
    np.testing.assert_array_equal(a.replace(["G_HFL"], a.replace(NAMES, a)).coefficients,
                                  a.coefficients)
    r = a.replace(["G_HFL"], b)
    i = INDEX["G_HFL"]
    got, wa, wb = r.coefficients.to_numpy(), a.coefficients.to_numpy(), b.coefficients.to_numpy()
    np.testing.assert_array_equal(got[i], wb[i])
    np.testing.assert_array_equal(np.delete(got, i, 0), np.delete(wa, i, 0))
    assert r(1.1)[i] == b(1.1)[i]
    # different degrees: zero padding, same functions
    low = Modulator(rng.normal(size=(N, 3)))
    r2 = a.replace("G_HFL", low)
    assert r2.degree == 6
    np.testing.assert_allclose(r2(1.3)[i], low(1.3)[i], rtol=1e-14)
    r3 = low.replace("G_HFL", a)
    assert r3.degree == 6
    np.testing.assert_allclose(r3(0.9)[INDEX["p_SOL"]], low(0.9)[INDEX["p_SOL"]], rtol=1e-14)
    with pytest.raises(ValueError, match="unknown parameter.*G_NOPE"):
        a.replace(["G_HFL", "G_NOPE"], b)


def test_bad_inputs():
    rng = np.random.default_rng(6)
    v = rng.uniform(0.6, 1.6, 300)
    df = _dataset(v, rng.uniform(0.4, 0.8, v.size), rng)
    with pytest.raises(ValueError, match="empty"):
        fit_modulator(df.iloc[:0], A=1.0)
    with pytest.raises(ValueError, match="at least 7 samples"):
        fit_modulator(df.iloc[:6], A=1.0)
    with pytest.raises(ValueError, match="missing 2 column.*G_HFL.*cot"):
        fit_modulator(df.drop(columns=["G_HFL", "cot"]), A=1.0)
    for A in (0.99, np.nan):
        with pytest.raises(ValueError, match="A must be"):
            fit_modulator(df, A=A)
    with pytest.raises(ValueError, match="degree"):
        fit_modulator(df, A=1.0, degree=-1)
    dirty = df.copy()
    dirty.loc[[3, 50, 51], "G_HFL"] = np.nan
    dirty.loc[7, "speed"] = np.inf
    dirty.loc[9, "cot"] = np.nan
    with pytest.warns(UserWarning, match="dropped 5 of 300 rows"):
        got = fit_modulator(dirty, A=100.0)
    clean = fit_modulator(df.drop(index=[3, 50, 51, 7, 9]), A=100.0)
    np.testing.assert_array_equal(got.coefficients, clean.coefficients)
    assert got.n_samples == 295


# ---- bad modulator CSVs name the file, line, parameter and column --------------------------------

def _good_csv(tmp_path, degree=6):
    rng = np.random.default_rng(5)
    m = Modulator(rng.normal(size=(N, degree + 1)))
    f = tmp_path / "mod.csv"
    m.to_csv(f)
    return f


def _lines(f):
    return f.read_text().splitlines()


@pytest.mark.parametrize("damage, says", [
    (lambda L: L[:5] + [L[5].replace(L[5].split(",")[3], "abc")] + L[6:],
     r"mod\.csv: line 6 \(parameter \w+\), column w2 is 'abc', not a number"),
    (lambda L: [],
     r"mod\.csv: empty file"),
    (lambda L: L[:20] + [L[20][: len(L[20]) // 2].rsplit(",", 1)[0]],
     r"mod\.csv: line 21 \(parameter \w+\), column w\d is empty"),
    (lambda L: L[:3] + [L[1]] + L[4:],
     r"duplicated parameter\(s\): p_SOL; missing parameter\(s\): " + NAMES[2]),
    (lambda L: L + [L[1]],
     r"duplicated parameter\(s\): p_SOL"),
    (lambda L: [",".join(x.split(",")[:3]) for x in L],
     r"mod\.csv: a degree-6 modulator has columns w0\.\.w6, this table has 2"),
])
def test_bad_modulator_csv_is_named(tmp_path, damage, says):
    f = _good_csv(tmp_path)
    f.write_text("\n".join(damage(_lines(f))) + "\n")
    with pytest.raises(ValueError, match=says):
        Modulator.read_csv(f, degree=6)


def test_binary_modulator_csv_is_named(tmp_path):
    f = tmp_path / "mod.csv"
    f.write_bytes(bytes(range(256)) * 8)
    with pytest.raises(ValueError, match=r"mod\.csv: not a text CSV"):
        Modulator.read_csv(f)


def test_good_modulator_csv_reads_back_bit_identical(tmp_path):
    f = _good_csv(tmp_path, degree=3)
    m = Modulator.read_csv(f, degree=3)
    assert m.degree == 3
    f2 = tmp_path / "again.csv"
    m.to_csv(f2)
    assert f2.read_bytes() == f.read_bytes()


# ---- the speed span of a modulator's data: the fit's record beside the CSV ----------------------

QUICK = Path(__file__).resolve().parents[1] / "results" / "quick"


def test_fit_record_round_trip_keeps_the_span(tmp_path):
    rng = np.random.default_rng(11)
    v = rng.uniform(0.8, 1.4, 400)
    fit = fit_modulator(_dataset(v, 0.5 + 0.1 * rng.random(400), rng), 100.0, degree=4, M=50)
    assert fit.speed_range == (v.min(), v.max()) and fit.n_samples == 400
    f = tmp_path / "seed1_A100.csv"
    fit.to_csv(f)
    assert fit_record_path(f) == tmp_path / "seed1_A100.fit.json" and fit_record_path(f).is_file()
    assert list(pd.read_csv(f).columns) == ["parameter"] + [f"w{k}" for k in range(5)]
    back = Modulator.read_csv(f)
    assert (back.A, back.M, back.n_samples, back.speed_range) == (100.0, 50, 400, fit.speed_range)
    assert Modulator.read_csv(f, speed_range=(1.0, 1.1)).speed_range == (1.0, 1.1)  # keyword wins
    fit_record_path(f).unlink()                 # a CSV without its record: span unknown
    assert Modulator.read_csv(f).speed_range is None and Modulator.read_csv(f).A is None


def test_a_span_reaching_below_zero_is_read_back(tmp_path):
    """A walking sample may drift backwards (a trial shorter than the stop rule's window cannot
    stop): the record of a fit whose slowest sample has a negative mean speed reads back."""
    rng = np.random.default_rng(12)
    v = np.concatenate(([-0.04], rng.uniform(0.6, 1.1, 199)))
    fit = fit_modulator(_dataset(v, 0.5 + 0.1 * rng.random(200), rng), 1.0, degree=2, M=10)
    f = tmp_path / "seed1_A1.csv"
    fit.to_csv(f)
    assert Modulator.read_csv(f).speed_range == fit.speed_range == (-0.04, v.max())


def test_a_modulator_without_metadata_writes_an_empty_record(tmp_path):
    f = tmp_path / "m.csv"
    Modulator(np.ones((N, 2)), speed_range=(1.0, 1.2)).to_csv(f)
    Modulator(np.ones((N, 2))).to_csv(f)        # overwritten: the old span must not survive
    assert Modulator.read_csv(f).speed_range is None


@pytest.mark.parametrize("record, says", [
    ("{not json", r"m\.fit\.json: not a readable modulator fit record"),
    ('{"degree": 3, "speed_range": [1.0, 1.2]}', r"m\.fit\.json: .*degree-3 modulator.*degree 1"),
    ('{"speed_range": [1.3, 1.2]}', r"m\.fit\.json: .*speed_range must be two finite speeds"),
    ('[1, 2]', r"m\.fit\.json: .*JSON object"),
])
def test_bad_fit_record_is_named(tmp_path, record, says):
    f = tmp_path / "m.csv"
    Modulator(np.ones((N, 2))).to_csv(f)
    fit_record_path(f).write_text(record)
    with pytest.raises(ValueError, match=says):
        Modulator.read_csv(f)


def test_outside_span():
    assert outside_span(None, 5.0) is None and outside_span((1.0, 1.2), 1.2) is None
    msg = outside_span((1.125, 1.367), 1.0)
    assert "target 1 m/s" in msg and "1.125-1.367 m/s" in msg


def test_replace_keeps_a_shared_span():
    a, b = Modulator(np.ones((N, 2)), speed_range=(1, 2)), Modulator(np.zeros((N, 2)), speed_range=(1, 2))
    assert a.replace("G_HFL", b).speed_range == (1.0, 2.0)
    assert a.replace("G_HFL", Modulator(np.zeros((N, 2)))).speed_range is None


def test_committed_quick_modulators_know_their_span():
    csvs = sorted(QUICK.glob("*/modulators/*.csv"))
    assert csvs
    for f in csvs:
        m = Modulator.read_csv(f)
        lo, hi = m.speed_range
        assert 0.3 < lo < hi < 2.0 and m.A is not None, f


def test_generated_gait_warns_outside_the_span():
    """The quick modulator at 1.0 m/s (its data: 1.151-1.368 m/s) warns, naming span and target;
    inside the span, or with the span unknown, it does not (a 5-step protocol: only the warning
    is tested here)."""
    from reflexlib.modulator.gait import GaitProtocol, generated_gait
    mod = Modulator.read_csv(QUICK / "normal" / "modulators" / "seed1_A1.csv")
    short = GaitProtocol(retries=0, max_steps=5)
    with pytest.warns(SpanWarning, match=r"generated_gait: target 1 m/s .* 1\.151-1\.368 m/s"):
        generated_gait(mod, 1.0, protocol=short)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SpanWarning)
        generated_gait(mod, 1.25, protocol=short)
        mod.speed_range = None
        generated_gait(mod, 1.0, protocol=short)


def test_speed_control_and_gait_sweep_warn_outside_the_span():
    """speed_control warns for a schedule's extreme commands outside the span, gait_sweep once per
    span for each target outside it (here, as errors, before anything is simulated); within the
    span neither warns (a 1-step switch and 5-step gaits)."""
    from reflexlib.modulator.gait import GaitProtocol, gait_sweep, speed_control
    mod = Modulator.read_csv(QUICK / "normal" / "modulators" / "seed1_A1.csv")
    short = GaitProtocol(retries=0, max_steps=5, switch_x=1e-4, measure_from=1e-4, measure_to=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SpanWarning)
        with pytest.raises(SpanWarning, match=r"speed_control: target 1\.4 m/s .* 1\.151-1\.368"):
            speed_control(mod, [1.2, 1.4], protocol=short)
        with pytest.raises(SpanWarning, match=r"gait_sweep: target 1\.1 m/s"):
            gait_sweep({"a": mod, "b": mod.replace(["G_HFL"], mod)}, [1.2, 1.1], protocol=short)
        speed_control(mod, [1.2, 1.3], protocol=short)
        gait_sweep({"a": mod}, [1.2], protocol=short)
    with pytest.warns(SpanWarning) as seen:
        gait_sweep({"a": mod, "b": mod.replace(["G_HFL"], mod)}, [1.0, 1.2, 1.5], protocol=short)
    assert [str(w.message).split(" m/s")[0] for w in seen] == ["gait_sweep: target 1",
                                                               "gait_sweep: target 1.5"]
