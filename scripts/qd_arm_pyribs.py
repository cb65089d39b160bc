#!/usr/bin/env python3
"""MAP-Elites on the planar-arm repertoire: scope's `scope optimize --algorithm map-elites`
against pyribs (one GridArchive + one IsoLineEmitter, batch 100), same problem and budget.

The problem (Vassiliades & Mouret 2018; pyribs's arm tutorial): D links of length 1/D, joint
angles in [-pi, pi], descriptor = the end effector (x, y) in [-1, 1]^2 on a 100 x 100 grid,
fitness = -Var(theta). Both start from x0 = 0 (while the archive is empty a batch is x0 plus iso
noise) and clip solutions to the bounds; the QD score is counted from -pi^2 (the lowest fitness)
in both.

    pip install ribs numpy
    SCOPE_BIN=target/release/scope python3 scripts/qd_arm_pyribs.py [--dim 10] [--evals 20000] \\
        [--seeds 1-5] [--json docs/optimisers/qd-arm.json]
    # the CVT archive (pyribs's CVTArchive: sklearn k-means, n_init 1, random init, Lloyd):
    ... qd_arm_pyribs.py --archive cvt:1000 --cvt-samples 20000 --json docs/optimisers/qd-arm-cvt.json

Prints one JSON object: per seed and median over the seeds, coverage, QD score and max fitness
of each, their ratios (scope / pyribs), and evaluations per second of each.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

SCOPE = os.environ.get("SCOPE_BIN", "target/release/scope")


def arm(sols):
    """Fitness -Var(theta) and the end effector of each row of `sols`."""
    d = sols.shape[1]
    cum = np.cumsum(sols, axis=1)
    x = np.sum(np.cos(cum), axis=1) / d
    y = np.sum(np.sin(cum), axis=1) / d
    return -np.var(sols, axis=1), np.stack([x, y], axis=1)


def cvt_cells(spec):
    """K of an archive spec `cvt:K`, or None for a grid."""
    return int(spec[4:]) if spec.startswith("cvt:") else None


def pyribs_run(dim, evals, seed, batch=100, spec="100x100", cvt_samples=20000):
    from ribs.archives import CVTArchive, GridArchive
    from ribs.emitters import IsoLineEmitter
    from ribs.schedulers import Scheduler

    k = cvt_cells(spec)
    if k is None:
        archive = GridArchive(
            solution_dim=dim,
            dims=[int(b) for b in spec.split("x")],
            ranges=[(-1, 1), (-1, 1)],
            qd_score_offset=-np.pi**2,
            seed=seed,
        )
    else:
        archive = CVTArchive(
            solution_dim=dim,
            centroids=k,
            samples=cvt_samples,
            ranges=[(-1, 1), (-1, 1)],
            qd_score_offset=-np.pi**2,
            seed=seed,
        )
    emitter = IsoLineEmitter(
        archive,
        x0=np.zeros(dim),
        iso_sigma=0.01,
        line_sigma=0.2,
        bounds=[(-np.pi, np.pi)] * dim,
        batch_size=batch,
        seed=seed,
    )
    scheduler = Scheduler(archive, [emitter])
    t0 = time.perf_counter()
    done = 0
    while done < evals:
        sols = scheduler.ask()
        obj, meas = arm(sols)
        scheduler.tell(obj, meas)
        done += len(sols)
    wall = time.perf_counter() - t0
    s = archive.stats
    return {
        "coverage": float(s.coverage),
        "qd_score": float(s.qd_score),
        "max_fitness": float(s.obj_max),
        "evaluations": done,
        "evals_per_s": done / wall,
    }


def scope_run(dim, evals, seed, batch=100, spec="100x100", cvt_samples=20000):
    cmd = [
        SCOPE, "optimize", "--algorithm", "map-elites", "--function", "arm",
        "--dim", str(dim), "--archive", spec, "--cvt-samples", str(cvt_samples),
        "--emitter", "iso-line",
        "--iso-sigma", "0.01", "--line-sigma", "0.2", "--batch", str(batch),
        "--evals", str(evals), "--seed", str(seed),
    ]
    t0 = time.perf_counter()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    wall = time.perf_counter() - t0
    r = json.loads(out)
    return {
        "coverage": r["coverage"],
        "qd_score": r["qd_score"],
        "max_fitness": r["max_fitness"],
        "evaluations": r["evaluations"],
        "evals_per_s": r["evaluations"] / wall,
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dim", type=int, default=10)
    ap.add_argument("--evals", type=int, default=20000)
    ap.add_argument("--seeds", default="1-5")
    ap.add_argument("--archive", default="100x100", help="AxB (a grid) or cvt:K")
    ap.add_argument("--cvt-samples", type=int, default=20000)
    ap.add_argument("--json")
    a = ap.parse_args()
    lo, _, hi = a.seeds.partition("-")
    seeds = list(range(int(lo), int(hi or lo) + 1))
    runs = {"scope": [], "pyribs": []}
    for s in seeds:
        runs["scope"].append(scope_run(a.dim, a.evals, s, spec=a.archive, cvt_samples=a.cvt_samples))
        runs["pyribs"].append(pyribs_run(a.dim, a.evals, s, spec=a.archive, cvt_samples=a.cvt_samples))
    med = {
        k: {m: statistics.median(r[m] for r in v) for m in v[0]} for k, v in runs.items()
    }
    import ribs

    out = {
        "problem": f"planar arm, {a.dim} links, "
        + (f"{a.archive} grid" if cvt_cells(a.archive) is None
           else f"CVT of {cvt_cells(a.archive)} centroids from {a.cvt_samples} samples")
        + " over [-1,1]^2, iso-line "
        f"(iso 0.01, line 0.2) from x0 = 0, batch 100, {a.evals} evaluations, "
        "QD score offset -pi^2",
        "seeds": seeds,
        "pyribs_version": ribs.__version__,
        "runs": runs,
        "median": med,
        "ratio_scope_over_pyribs": {
            m: med["scope"][m] / med["pyribs"][m]
            for m in ("coverage", "qd_score", "evals_per_s")
        },
    }
    text = json.dumps(out, indent=2)
    print(text)
    if a.json:
        with open(a.json, "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    sys.exit(main())
