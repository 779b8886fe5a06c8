"""Does the published engine carry a covariance of another scale into the next target?

    pip install cmaes==0.8.2        # CyberAgent's cmaes, the published run's engine (not a dependency)
    python benchmarks/engine_carry_over.py [--generations 300] [--seeds 3] [--noise 1.0]

At a target change the chain keeps the mean and covariance C and resets σ to σ0 (docs/protocol.md §1),
so the first generations of a target sample with spread σ0·C^½: how wide depends on the scale C
has at the end of the last target, which each engine splits from σ in its own way. This runs
pycma with the chain's settings (:func:`reflexlib.search.cma_strategy`: λ = 20, μ = 10, σ0, the
start stds of the normal start mean) and cmaes 0.8.2 the way the published scripts start it
(``CMA(mean, sigma0, cov=diag(stds²))``, λ = 20, μ = λ/2) on one noisy 56-D ellipsoid in the start
stds' units (condition 10³, additive Gaussian noise), and prints, per seed, each engine's σ and
the eigenvalues of C in the units where the start C is the identity, after ``--generations``.
Equal scales mean a reset to σ0 samples equally widely in both engines.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def ellipsoid(n: int, stds, mean, rng):
    a = np.exp(rng.uniform(0, np.log(1e3), n))
    x_star = mean + 0.05 * stds * rng.standard_normal(n)
    return lambda x: float(np.sum(a * ((x - x_star) / stds) ** 2))


def scale(sigma: float, C_units) -> dict:
    ev = np.linalg.eigvalsh(C_units)
    return dict(sigma=float(sigma), C_geomean=float(np.exp(np.mean(np.log(ev)))),
                C_min=float(ev.min()), C_max=float(ev.max()))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--generations", type=int, default=300)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--noise", type=float, default=1.0)
    a = ap.parse_args(argv)
    try:
        import cmaes
    except ImportError:
        sys.exit("needs CyberAgent's cmaes, the published engine: pip install cmaes==0.8.2")
    from reflexlib.search import cma_strategy
    from reflexlib.physics.trial import Setup
    mean = np.asarray(Setup().start_mean, float)
    stds = np.sqrt(0.2 * np.abs(mean))
    sigma0, lam, mu = 0.1, 20, 10
    print(f"cmaes {getattr(cmaes, '__version__', '?')}, 56-D noisy ellipsoid, noise std {a.noise}, "
          f"{a.generations} generations")
    for seed in range(a.seeds):
        f = ellipsoid(len(mean), stds, mean, np.random.default_rng(seed))
        rows = {}
        r = np.random.default_rng(100 + seed)
        es = cma_strategy(mean, stds, sigma0, lam, mu, seed + 1)
        for _ in range(a.generations):
            X = es.ask()
            es.tell(X, [f(x) + a.noise * r.standard_normal() for x in X], check_points=False)
        rows["pycma"] = scale(es.sigma, np.asarray(es.sm.covariance_matrix))
        r = np.random.default_rng(100 + seed)
        opt = cmaes.CMA(mean=mean.copy(), sigma=sigma0, cov=np.diag(stds ** 2), seed=seed + 1,
                        population_size=lam)
        for _ in range(a.generations):
            xs = [opt.ask() for _ in range(lam)]
            opt.tell([(x, f(x) + a.noise * r.standard_normal()) for x in xs])
        rows["cmaes"] = scale(opt._sigma, opt._C / np.outer(stds, stds))
        print(f"seed {seed}: " + " | ".join(
            f"{k} σ {v['sigma']:.4f}, C eigenvalues geometric mean {v['C_geomean']:.3f} "
            f"({v['C_min']:.3f}–{v['C_max']:.2f}), spread at σ0 {sigma0 * np.sqrt(v['C_geomean']):.4f}"
            for k, v in rows.items()))


if __name__ == "__main__":
    main()
