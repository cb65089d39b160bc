#!/usr/bin/env python3
"""End-to-end timing and memory of `scope.load_runs` against `scope export` + `pq.read_table`,
on a synthetic run tree of the shape `scope experiment run` writes (evaluations.csv with the
engine's ten columns), measured in the same run, each in a fresh process.

    python scripts/bench-load-runs.py [--rows 200000] [--runs 50] [--scope target/release/scope]

Prints one line per method (seconds, peak RSS above the process's RSS after imports, the
table's own size) and the ratios. Needs the `scope` package and pyarrow installed.
"""

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
import time

CHILD = r"""
import json, os, resource, subprocess, sys, time
import pyarrow as pa, pyarrow.parquet as pq
import scope
def rss_kb():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
how, tree, bin_, tmp = sys.argv[1:5]
before = rss_kb()
t0 = time.perf_counter()
if how == "load_runs":
    t = scope.load_runs(tree)
else:
    out = os.path.join(tmp, "t.parquet")
    subprocess.run([bin_, "export", tree, "--out", out], check=True, capture_output=True)
    t = pq.read_table(out)
dt = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"s": dt, "peak_above_kb": peak - before, "table_bytes": t.nbytes, "rows": t.num_rows}))
"""


def make_tree(root, rows, runs, seed=1):
    rng = random.Random(seed)
    header = ("Generation,Individual,DistanceDifference,evaluation,tipped_over,rate_clamps,"
              "limit_clamps,sim_fault,body_height_min_m,body_height_max_m\n")
    per = rows // runs
    for r in range(runs):
        d = os.path.join(root, f"arm{r % 5}", f"run-{r}")
        os.makedirs(d)
        lines = [header]
        for i in range(per):
            lines.append(f"{i // 2},{i % 2},{rng.gauss(5, 3)!r},{i + 1},{int(rng.random() < 0.05)},"
                         f"{rng.randrange(10000)},{rng.randrange(10000)},,{rng.uniform(0.5, 0.7)!r},"
                         f"{rng.uniform(0.7, 0.9)!r}\n")
        with open(os.path.join(d, "evaluations.csv"), "w") as f:
            f.writelines(lines)
        with open(os.path.join(d, "summary.json"), "w") as f:
            json.dump({"seed": 100 + r}, f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=200_000)
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--scope", default=os.environ.get("SCOPE_BIN", "target/release/scope"))
    ap.add_argument("--repeats", type=int, default=3, help="best of N for the time")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tree = os.path.join(tmp, "tree")
        make_tree(tree, a.rows, a.runs)
        res = {}
        for how in ("export+read_table", "load_runs"):
            best = None
            for _ in range(a.repeats):
                out = subprocess.run([sys.executable, "-c", CHILD, how, tree, a.scope, tmp],
                                     check=True, capture_output=True, text=True)
                m = json.loads(out.stdout)
                if best is None or m["s"] < best["s"]:
                    best = m
            res[how] = best
            print(f"{how:>18}: {best['s']:.3f} s, peak RSS +{best['peak_above_kb'] / 1024:.0f} MiB, "
                  f"table {best['table_bytes'] / 2**20:.1f} MiB, {best['rows']} rows")
        a_, b_ = res["load_runs"], res["export+read_table"]
        print(f"load_runs / (export + read_table): time {a_['s'] / b_['s']:.2f}x; "
              f"load_runs peak RSS / table size {a_['peak_above_kb'] * 1024 / a_['table_bytes']:.2f}x")


if __name__ == "__main__":
    main()
