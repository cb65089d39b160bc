#!/usr/bin/env python3
"""Writes a run tree of random genomes (generation-0-like: every gene uniform in [-1, 1]) for
`scope evaluate --tree`: DIR/<arm>/run-<i>/best.json, each a copy of a template genome file
(its config, method and encoder state) with random genes.

    scripts/random_genomes.py --template docs/results/default-physics/best-scope.json \
        --arm scope --runs 100 --seed 1 --out runs/random

Deterministic for a seed (Python's Mersenne Twister).
"""
import argparse
import json
import os
import random

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--template", required=True)
p.add_argument("--arm", required=True)
p.add_argument("--runs", type=int, default=100)
p.add_argument("--seed", type=int, default=1)
p.add_argument("--out", required=True)
a = p.parse_args()
with open(a.template) as f:
    t = json.load(f)
rng = random.Random(a.seed)
for i in range(a.runs):
    g = dict(t)
    g["genome"] = [rng.uniform(-1.0, 1.0) for _ in t["genome"]]
    g["fitness"] = 0.0
    g["generation"] = 0
    d = os.path.join(a.out, a.arm, f"run-{i:03d}")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "best.json"), "w") as f:
        json.dump(g, f)
