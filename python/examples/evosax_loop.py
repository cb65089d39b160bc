"""evosax (JAX) driving scope's robot: its ask/tell loop, with scope evaluating on Rust threads.

    pip install ./python "scope-robotics[evosax]" && python python/examples/evosax_loop.py

(evosax's API changes between releases; this follows evosax 0.3: `Strategy(population_size,
solution)`, `init(key, mean, params)`, `ask(key, state, params)`, `tell(key, x, f, state, params)`;
evosax minimises.)
"""
import jax
import jax.numpy as jnp
import numpy as np
from evosax.algorithms import SNES

import scope

cfg = scope.Config.preset("paper").with_overrides({"sim": {"mode": "reset"}})
ev = scope.Evaluator(cfg, jobs=2, seed=1)
x0 = jnp.zeros(cfg.genome_len)
strategy = SNES(population_size=16, solution=x0)
params = strategy.default_params
key = jax.random.key(1)
state = strategy.init(key, x0, params)
for gen in range(50):
    key, k_ask, k_tell = jax.random.split(key, 3)
    x, state = strategy.ask(k_ask, state, params)
    f = ev.evaluate(np.asarray(x, dtype=np.float64))
    state, _ = strategy.tell(k_tell, x, -f, state, params)  # evosax minimises
    print(gen, float(f.max()), float(f.mean()))
