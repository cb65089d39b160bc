"""Speed of `scope.Evaluator.evaluate` (docs/python.md, "Speed"), measured in one run against
the CLI's own control loop: N random genomes (uniform in [-1, 1], generation-0-like) in reset
mode at jobs=1 and jobs=2, and `scope simulate --genome G --mode reset --trials N` (the bare
loop of the CLI, one process, one genome) for the same number of trials.

    python python/bench/bench_evaluate.py [N]     # default 1000; prints one JSON object
"""
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import scope

ROOT = Path(__file__).resolve().parents[2]
BEST = ROOT / "docs/results/default-physics/best-scope.json"
n = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
cfg, best = scope.load_genome(BEST)
cfg = cfg.with_overrides({"sim": {"mode": "reset"}})
g = np.random.default_rng(1).uniform(-1, 1, size=(n, cfg.genome_len))
out = {"trials": n}
for jobs in (1, 2):
    ev = scope.Evaluator(cfg, jobs=jobs)
    t0 = time.perf_counter()
    ev.evaluate(g)
    out[f"evaluate_jobs{jobs}_s"] = time.perf_counter() - t0
# The same genome n times through Python, for a like-for-like comparison with the CLI loop.
ev = scope.Evaluator(cfg, jobs=1)
t0 = time.perf_counter()
ev.evaluate(np.repeat(best[None, :], n, axis=0))
out["evaluate_best_jobs1_s"] = time.perf_counter() - t0
bin_ = os.environ.get("SCOPE_BIN", str(ROOT / "target/release/scope"))
t0 = time.perf_counter()
subprocess.run([bin_, "simulate", "--genome", str(BEST), "--mode", "reset", "--trials", str(n)], check=True, capture_output=True)
out["cli_simulate_best_s"] = time.perf_counter() - t0
out["per_trial_ms_python_best"] = 1000 * out["evaluate_best_jobs1_s"] / n
out["per_trial_ms_cli_best"] = 1000 * out["cli_simulate_best_s"] / n
out["python_vs_cli"] = out["evaluate_best_jobs1_s"] / out["cli_simulate_best_s"]
out["speedup_jobs2"] = out["evaluate_jobs1_s"] / out["evaluate_jobs2_s"]
print(json.dumps(out, indent=1))

# The Gymnasium environment's step: single and vector (N = 16), against the CLI loop's cost per
# control step (a trial of the same genome above: `per_trial_ms_cli_best` / 470).
import gymnasium as gym  # noqa: E402

env = gym.make("scope/Mantis-v0")
env.reset(seed=1)
acts = np.random.default_rng(2).uniform(-1, 1, size=(4700, 54))
t0 = time.perf_counter()
for a in acts:
    _, _, te, tr, _ = env.step(a)
    if te or tr:
        env.reset()
single = 4700 / (time.perf_counter() - t0)
vec = gym.make_vec("scope/Mantis-v0", num_envs=16, vectorization_mode="vector_entry_point")
vec.reset(seed=1)
va = np.random.default_rng(3).uniform(-1, 1, size=(470, 16, 54))
t0 = time.perf_counter()
for a in va:
    vec.step(a)
vector = 470 * 16 / (time.perf_counter() - t0)
cli_steps = 470 / (out["per_trial_ms_cli_best"] / 1000)
env_out = {
    "env_steps_per_s_single": single,
    "env_steps_per_s_vector16": vector,
    "cli_control_steps_per_s": cli_steps,
    "single_vs_cli": single / cli_steps,
    "vector16_vs_cli": vector / cli_steps,
}
print(json.dumps(env_out, indent=1))
