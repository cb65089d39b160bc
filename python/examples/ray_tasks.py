"""Evaluating genomes as Ray tasks: an Evaluator pickles as its config, jobs and seed, so Ray
ships it to its workers like any argument, and the reset-mode distances equal one process's.
On a cluster, `ray.init(address="auto")` instead of the local start below is the only change.

    pip install ray        # 18 s here (ray 2.61.0, a wheel; 2026-12-22)
    python python/examples/ray_tasks.py
"""

import numpy as np
import ray

import scope


@ray.remote
def evaluate(ev: scope.Evaluator, genomes: np.ndarray) -> np.ndarray:
    return ev.evaluate(genomes)


def main() -> None:
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        cfg = scope.Config.preset("paper").with_overrides({"sim": {"mode": "reset", "trial_steps": 150}})
        ev = scope.Evaluator(cfg, jobs=1, seed=1)  # one thread per Ray worker
        genomes = np.random.default_rng(0).uniform(-1, 1, size=(8, cfg.genome_len))
        ev_ref = ray.put(ev)  # pickled once, shared by every task
        parts = ray.get([evaluate.remote(ev_ref, chunk) for chunk in np.array_split(genomes, 4)])
        pooled = np.concatenate(parts)
        assert np.array_equal(pooled, ev.evaluate(genomes)), "Ray tasks give one process's results"
        print("distances (m):", np.round(pooled, 3))
    finally:
        ray.shutdown()


if __name__ == "__main__":
    main()
