"""Evaluating genomes in worker processes: an Evaluator is picklable (as its config, jobs and
seed), so `Pool.map(ev.evaluate, chunks)` runs the chunks in other processes and gives the
same reset-mode distances as one process does. (Within one process, `Evaluator(cfg, jobs=J)`
already runs J Rust threads without the GIL; processes are for many machines' worth of
workers, e.g. with Ray or Dask, which pickle the same way.)

    python python/examples/multiprocessing_pool.py
"""

import multiprocessing as mp

import numpy as np

import scope


def main() -> None:
    cfg = scope.Config.preset("paper").with_overrides({"sim": {"mode": "reset", "trial_steps": 150}})
    ev = scope.Evaluator(cfg, jobs=1, seed=1)  # one thread per worker process
    genomes = np.random.default_rng(0).uniform(-1, 1, size=(8, cfg.genome_len))
    # "spawn" starts clean interpreters (no forked threads); each unpickles the evaluator.
    with mp.get_context("spawn").Pool(2) as pool:
        parts = pool.map(ev.evaluate, np.array_split(genomes, 4))
    pooled = np.concatenate(parts)
    assert np.array_equal(pooled, ev.evaluate(genomes)), "a pool gives one process's results"
    print("distances (m):", np.round(pooled, 3))


if __name__ == "__main__":
    main()
