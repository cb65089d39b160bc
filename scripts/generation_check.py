#!/usr/bin/env python3
"""Determinism check across studies: a longer rerun's values at generation G against a shorter
study's per-run values.

    scripts/generation_check.py TREE REF_STATS_JSON [--generation 2000]

For each method of REF_STATS_JSON (a `scope report` stats.json whose runs ended at generation
G) and each of its runs, reads TREE/<method>/run-<i>/evaluations.csv of the longer rerun (same
seeds) and compares, exactly, the mean of the generation-G children with the reference's
final-generation value and the best so far up to G with the reference's best so far. Prints one
line per method and one per differing run; exits 1 if any run differs.
"""
import argparse
import csv
import json
import os
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("tree")
    ap.add_argument("ref")
    ap.add_argument("--generation", type=int, default=2000)
    a = ap.parse_args()
    ref = json.load(open(a.ref))
    bad = 0
    for m in ref["methods"]:
        name, rows = m["name"], []
        for i, seed in enumerate(m["seeds"]):
            f = os.path.join(a.tree, name, f"run-{i}", "evaluations.csv")
            if not os.path.exists(f):
                continue
            at, best = [], float("-inf")
            for r in csv.DictReader(open(f)):
                g, v = int(r["Generation"]), float(r["DistanceDifference"])
                if g <= a.generation:
                    best = max(best, v)
                if g == a.generation:
                    at.append(v)
            if at:
                rows.append((i, seed, sum(at) / len(at), m["final_values"][i], best, m["best_values"][i]))
        same = [r for r in rows if r[2] == r[3] and r[4] == r[5]]
        print(f"{name}: {len(same)} of {len(rows)} runs equal the reference at generation "
              f"{a.generation} (final and best so far)")
        for r in rows:
            if r not in same:
                bad += 1
                print(f"  run {r[0]} (seed {r[1]}): final {r[2]!r} vs {r[3]!r}, best {r[4]!r} vs {r[5]!r}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
