"""pycma driving scope's robot: CMA-ES on SCOPE's 108 genes, reset-mode trials on 2 threads.

    pip install ./python cma && python python/examples/pycma_loop.py
"""
import cma
import numpy as np

import scope

cfg = scope.Config.preset("paper").with_overrides({"sim": {"mode": "reset"}})
ev = scope.Evaluator(cfg, jobs=2, seed=1)
es = cma.CMAEvolutionStrategy(np.zeros(cfg.genome_len), 0.577, {"seed": 1, "maxiter": 50})
while not es.stop():
    X = es.ask()
    f = ev.evaluate(np.array(X))  # metres walked in 15 s, one trial per genome
    es.tell(X, (-f).tolist())  # pycma minimises
    es.disp()
print("best distance", -es.result.fbest, "m")
