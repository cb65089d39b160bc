"""EvoTorch driving scope's robot: a `Problem` whose batched evaluation is scope's Evaluator.

    pip install ./python "scope-robotics[evotorch]" && python python/examples/evotorch_problem.py
"""
import numpy as np
import torch
from evotorch import Problem
from evotorch.algorithms import SNES
from evotorch.logging import StdOutLogger

import scope


class MantisWalk(Problem):
    """Maximise the distance a SCOPE policy walks in one reset-mode trial."""

    def __init__(self, jobs: int = 2):
        self.cfg = scope.Config.preset("paper").with_overrides({"sim": {"mode": "reset"}})
        self.ev = scope.Evaluator(self.cfg, jobs=jobs, seed=1)
        super().__init__("max", solution_length=self.cfg.genome_len, initial_bounds=(-1.0, 1.0), dtype=torch.float64)

    def _evaluate_batch(self, solutions):
        x = solutions.values.detach().cpu().numpy().astype(np.float64)
        solutions.set_evals(torch.from_numpy(self.ev.evaluate(x)))


searcher = SNES(MantisWalk(), stdev_init=0.577, popsize=16)
StdOutLogger(searcher)
searcher.run(50)
