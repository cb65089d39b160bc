#!/usr/bin/env python3
"""Progress along a gait's own direction under pushes, from `scope evaluate`'s table.

The fitness (`distance_m`) is the length of the body's ground-plane displacement, so a push adds
its own slide to it: on low friction a kick along the way a gait walks can double the distance.
This script splits each trial's displacement (`dx_m`, `dy_m`, written since 2026-12-21) along and
across the direction the same genome walks in the reference condition (`flat`):

    u = d_ref / |d_ref|,   along = d · u,   across = d × u   (d = (dx, dy)),
    retained_along = along / |d_ref|.

For conditions named `NAME-left` / `NAME-right` (the push sweep's opposite pairs) it also gives the
pair's mean `along`, in which a push's own slide cancels to first order whichever way the gait
walks (a slide s adds s·u to one and −s·u to the other).

    python3 scripts/push_progress.py DIR/evaluations.csv [--reference flat] [--json OUT.json]
        [--pairs-table OUT.csv [--prefix mu1-]]

Prints one markdown table per arm: per condition, the medians over runs of the distance
retained, the along-track progress retained and |across| in metres (and the pair means).
Reads CSV, or Parquet when pyarrow is installed.

`--pairs-table` writes, for scripts/robustness_contrasts.py, a table of per-genome along-track
progress in metres: condition `flat` = the along-track progress under `PREFIXflat` (for no
prefix, |d_ref|), and one condition per pair NAME (`PREFIXNAME-left` and `-right`) = the pair's
mean along-track progress; its "retained distance" is then a pair's progress over the flat
progress at the same friction, the direction u always that of the unprefixed reference.
"""
import argparse
import csv
import json
import math
import statistics
import sys
from collections import defaultdict


def read_rows(path):
    if path.endswith(".parquet"):
        import pyarrow.parquet as pq

        return pq.read_table(path).to_pylist()
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def genomes(rows, reference="flat"):
    """Per (arm, run), in table order: (seed, {condition: [(distance, dx, dy)]}, u, |d_ref|),
    with u the unit direction of the mean displacement under `reference` ((0, 0) if it is 0)."""
    if rows and ("dx_m" not in rows[0] or "dy_m" not in rows[0]):
        sys.exit("push_progress.py: the table has no dx_m, dy_m (written by scope evaluate since 2026-12-21)")
    per = defaultdict(lambda: defaultdict(list))
    seeds = {}
    for r in rows:
        key = (r["arm"], int(r["run"]))
        seeds[key] = r["seed"]
        per[key][r["condition"]].append((float(r["distance_m"]), float(r["dx_m"]), float(r["dy_m"])))
    out = {}
    for (arm, run), conds in per.items():
        if reference not in conds:
            sys.exit(f"push_progress.py: {arm} run {run}: no trial of the reference condition {reference!r}")
        rx = statistics.fmean(t[1] for t in conds[reference])
        ry = statistics.fmean(t[2] for t in conds[reference])
        norm = math.hypot(rx, ry)
        u = (rx / norm, ry / norm) if norm > 0 else (0.0, 0.0)
        out[(arm, run)] = (seeds[(arm, run)], conds, u, norm)
    return out


def median_along(trials, u):
    """The median over trials of the displacement's component along u, m."""
    return statistics.median(dx * u[0] + dy * u[1] for _, dx, dy in trials)


def analyse(rows, reference="flat"):
    """{arm: {condition: {"distance": med, "along": med, "across": med, "pair_along": med?}}}:
    per (arm, run) the trial medians, then the medians over runs."""
    order = list(dict.fromkeys(r["condition"] for r in rows))
    runs = defaultdict(lambda: defaultdict(lambda: defaultdict(list)))  # arm -> cond -> key -> [v]
    for (arm, _run), (_seed, conds, (ux, uy), norm) in genomes(rows, reference).items():
        if norm == 0.0:
            continue  # a genome that does not move has no direction
        along_of = {}
        for c, trials in conds.items():
            along = median_along(trials, (ux, uy)) / norm
            across = statistics.median(abs(-dx * uy + dy * ux) for _, dx, dy in trials)
            dist = statistics.median(d for d, _, _ in trials) / norm
            along_of[c] = along
            runs[arm][c]["distance"].append(dist)
            runs[arm][c]["along"].append(along)
            runs[arm][c]["across"].append(across)
        for c in conds:
            if c.endswith("-left") and c[: -len("left")] + "right" in conds:
                pair = c[: -len("-left")]
                runs[arm][pair + " (pair)"]["pair_along"].append(
                    (along_of[c] + along_of[pair + "-right"]) / 2
                )
    out = {}
    for arm, conds in runs.items():
        keys = [c for c in order if c in conds] + [c for c in conds if c not in order]
        out[arm] = {
            c: {k: statistics.median(v) for k, v in conds[c].items()} | {"runs": max(map(len, conds[c].values()))}
            for c in keys
        }
    return out


def pairs_rows(rows, reference="flat", prefix=""):
    """The `--pairs-table` rows: (arm, run, seed, condition, trial, distance_m)."""
    out = []
    for (arm, run), (seed, conds, u, norm) in genomes(rows, reference).items():
        if prefix + "flat" not in conds:
            sys.exit(f"push_progress.py: {arm} run {run}: no {prefix + 'flat'!r} trial")
        base = norm if prefix == "" else median_along(conds[prefix + "flat"], u)
        out.append((arm, run, seed, "flat", 1, base))
        # Other frictions' conditions carry another prefix (a `PREFIXflat` names each).
        others = [c[: -len("flat")] for c in conds if c.endswith("flat") and c[: -len("flat")] not in ("", prefix)]
        for c in conds:
            if not (c.startswith(prefix) and c.endswith("-left")) or any(c.startswith(o) for o in others):
                continue
            name = c[len(prefix): -len("-left")]
            right = prefix + name + "-right"
            if right in conds:
                pair = (median_along(conds[c], u) + median_along(conds[right], u)) / 2
                out.append((arm, run, seed, name, 1, pair))
    return out


def markdown(result):
    lines = []
    for arm, conds in result.items():
        lines += [
            f"### {arm}",
            "",
            "| condition | runs | distance retained | along-track retained | across-track (m) |",
            "|---|---:|---:|---:|---:|",
        ]
        for c, v in conds.items():
            if "pair_along" in v:
                lines.append(f"| {c} | {v['runs']} | | {v['pair_along']:.3f} | |")
            else:
                lines.append(
                    f"| {c} | {v['runs']} | {v['distance']:.3f} | {v['along']:.3f} | {v['across']:.2f} |"
                )
        lines.append("")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("table", help="evaluations.csv or evaluations.parquet of scope evaluate")
    ap.add_argument("--reference", default="flat", help="the condition that sets each genome's direction")
    ap.add_argument("--json", help="also write the numbers here")
    ap.add_argument("--pairs-table", help="write the per-genome pair table for robustness_contrasts.py")
    ap.add_argument("--prefix", default="", help="with --pairs-table: the conditions' prefix (mu1-)")
    a = ap.parse_args()
    rows = read_rows(a.table)
    if a.pairs_table:
        with open(a.pairs_table, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["arm", "run", "seed", "condition", "trial", "distance_m"])
            w.writerows(pairs_rows(rows, a.reference, a.prefix))
    result = analyse(rows, a.reference)
    print(markdown(result))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(result, f, indent=1, sort_keys=True)


if __name__ == "__main__":
    main()
