#!/usr/bin/env python3
"""Generate crates/scope/tests/fixtures/stats_scipy.json: reference values from scipy/numpy for
the tests of `scope::stats` (tests/stats_scipy.rs).

Run locally (CI does not run it; the JSON is committed):

    pip install scipy numpy
    python3 scripts/gen_stats_fixture.py

Contents:
- "mannwhitneyu": samples x, y (n from 3 to 500, with and without ties), and for each of the three
  alternatives and the methods auto / asymptotic / exact (exact only where scipy's exact code is
  exact in 64-bit integers: C(n1+n2, min) < 2**63), scipy.stats.mannwhitneyu's statistic (U of x)
  and p-value, plus the method scipy's 'auto' picks.
- "describe": numpy mean, std(ddof=1), percentiles 25/50/75 (numpy's default 'linear' method),
  and the 95% Student-t CI of the mean (scipy.stats.t.ppf).
"""
import json
import math
import os

import numpy as np
import scipy
from scipy import stats
from scipy.stats._mannwhitneyu import _mwu_choose_method

OUT = os.path.join(os.path.dirname(__file__), "..", "crates", "scope", "tests", "fixtures",
                   "stats_scipy.json")


def sample(rng, n, kind, shift):
    if kind == "continuous":
        return [round(float(v), 4) for v in rng.normal(shift, 1.0, n)]
    if kind == "ties":
        # Few distinct values: many ties within and across samples.
        return [float(v) for v in rng.integers(0, 6, n) + round(shift)]
    if kind == "halves":
        # Values on a 0.5 grid: ties, and half-integer U when ties cross the samples.
        return [float(v) / 2.0 for v in rng.integers(0, 9, n) + round(2 * shift)]
    if kind == "constant":
        return [3.0] * n
    raise ValueError(kind)


# The (kind, shift) combinations kept for sizes with a sample of 100 or more.
LARGE = {("continuous", 0.8), ("ties", 0.0), ("halves", -1.5)}


def main():
    rng = np.random.default_rng(20250713)
    sizes = [(3, 3), (3, 4), (4, 3), (3, 5), (5, 8), (8, 5), (6, 6), (8, 8), (3, 20), (20, 3),
             (8, 50), (7, 120), (4, 500), (500, 6), (9, 9), (10, 12), (12, 10), (20, 20),
             (30, 25), (50, 60), (100, 80), (200, 150), (500, 500), (500, 3)]
    kinds = ["continuous", "ties", "halves"]
    cases = []
    for (n1, n2) in sizes:
        for kind in kinds:
            for shift in (0.0, 0.8, -1.5):
                if max(n1, n2) >= 100 and (kind, shift) not in LARGE:
                    continue  # keep the fixture small: three cases per large size
                x = sample(rng, n1, kind, shift)
                y = sample(rng, n2, kind, 0.0)
                cases.append((x, y, kind, shift))
    # Degenerate: every value equal (zero variance of U under the tie-corrected null).
    cases.append((sample(rng, 5, "constant", 0), sample(rng, 7, "constant", 0), "constant", 0.0))
    cases.append((sample(rng, 12, "constant", 0), sample(rng, 9, "constant", 0), "constant", 0.0))

    mwu = []
    for (x, y, kind, shift) in cases:
        n1, n2 = len(x), len(y)
        xy = np.concatenate([x, y])
        ties = bool(len(np.unique(xy)) < len(xy))
        exact_ok = math.comb(n1 + n2, min(n1, n2)) < 2**63
        results = []
        for alt in ("greater", "less", "two-sided"):
            methods = ["auto", "asymptotic"] + (["exact"] if exact_ok else [])
            for method in methods:
                res = stats.mannwhitneyu(x, y, alternative=alt, method=method)
                used = method if method != "auto" else _mwu_choose_method(n1, n2, ties)
                results.append({
                    "alternative": alt, "method": method, "method_used": used,
                    "u": float(res.statistic), "p": float(res.pvalue),
                })
        mwu.append({"x": x, "y": y, "kind": kind, "ties": ties, "results": results})

    describe = []
    for n in (2, 3, 4, 5, 10, 11, 101):
        for kind in ("continuous", "ties"):
            x = sample(rng, n, kind, 1.0)
            a = np.asarray(x)
            mean = float(np.mean(a))
            sd = float(np.std(a, ddof=1))
            t = float(stats.t.ppf(0.975, n - 1))
            half = t * sd / math.sqrt(n)
            describe.append({
                "x": x, "mean": mean, "sd": sd,
                "q1": float(np.percentile(a, 25)), "median": float(np.percentile(a, 50)),
                "q3": float(np.percentile(a, 75)),
                "q10": float(np.percentile(a, 10)), "q90": float(np.percentile(a, 90)),
                "t975": t, "ci_lo": mean - half, "ci_hi": mean + half,
            })

    doc = {
        "generator": "scripts/gen_stats_fixture.py",
        "scipy": scipy.__version__, "numpy": np.__version__,
        "mannwhitneyu": mwu, "describe": describe,
    }
    with open(OUT, "w") as f:
        json.dump(doc, f, separators=(",", ":"))
        f.write("\n")
    print(f"wrote {OUT}: {len(mwu)} Mann-Whitney cases, {len(describe)} describe cases")


if __name__ == "__main__":
    main()
