#!/usr/bin/env python3
"""Generate crates/scope-evo/tests/fixtures/ite_sklearn.json: scikit-learn's Gaussian-process
posterior, the independent reference for scope_evo::Ite (Intelligent Trial and Error, Cully et
al. 2015; crates/scope-evo/tests/ite_reference.rs).

Run locally (CI does not run it; the JSON is committed):

    pip install scikit-learn numpy
    python3 scripts/gen_ite_fixture.py

The GP of Ite: prior mean P(x) = the map's performance, Matern(nu=2.5, length_scale=0.4) with
unit variance, noise variance 0.001 on the diagonal, performances divided by the map's best
prior. sklearn fits the residuals y - P(X) with a zero-mean GP (GaussianProcessRegressor,
alpha = noise, optimizer=None so the kernel stays fixed, normalize_y=False); the posterior mean
is P(x) + that GP's mean and the posterior sd is its sd, both multiplied back by the scale.

Cases: random 6-D descriptors in [0, 1]^6 (like duty factors), a random prior in [0.5, 3], and
t = 1, 3, 8 tried points with random observed performances; plus the UCB choice (kappa = 0.05)
among the untried points.
"""
import importlib.metadata
import json
import os
import platform

import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import Matern

RHO, NOISE, KAPPA = 0.4, 0.001, 0.05
OUT = os.path.join(os.path.dirname(__file__), "..", "crates", "scope-evo", "tests", "fixtures",
                   "ite_sklearn.json")


def case(seed, n, t):
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, 1, size=(n, 6))
    prior = rng.uniform(0.5, 3.0, size=n)
    tried = rng.choice(n, size=t, replace=False)
    observed = rng.uniform(0.0, 3.0, size=t)
    scale = prior.max()
    gp = GaussianProcessRegressor(kernel=Matern(length_scale=RHO, length_scale_bounds="fixed",
                                                nu=2.5),
                                  alpha=NOISE, optimizer=None, normalize_y=False)
    gp.fit(x[tried], (observed - prior[tried]) / scale)
    m, s = gp.predict(x, return_std=True)
    mean = prior + m * scale
    sd = s * scale
    ucb = mean / scale + KAPPA * sd / scale
    ucb[tried] = -np.inf
    return {
        "seed": seed,
        "points": x.tolist(),
        "prior": prior.tolist(),
        "tried": [int(i) for i in tried],
        "observed": observed.tolist(),
        "mean": mean.tolist(),
        "sd": sd.tolist(),
        "next": int(np.argmax(ucb)),
    }


def main():
    cases = [case(1, 40, 1), case(2, 60, 3), case(3, 200, 8)]
    out = {
        "generator": "scripts/gen_ite_fixture.py",
        "sklearn": importlib.metadata.version("scikit-learn"),
        "numpy": np.__version__,
        "python": platform.python_version(),
        "length_scale": RHO,
        "noise": NOISE,
        "kappa": KAPPA,
        "cases": cases,
    }
    with open(OUT, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print("wrote", os.path.normpath(OUT))


if __name__ == "__main__":
    main()
