#!/usr/bin/env python3
"""Pre-registered contrasts on per-genome robustness aggregates, Holm across them.

Reads the trial tables that `scope evaluate --format csv` writes (one per suite), computes for
every genome (arm, run) its retained distance under each condition exactly as `scope evaluate`
does (the median distance over the condition's trials / the genome's median distance on the
reference condition; a genome without a positive reference distance is left out and counted),
then each named aggregate (the mean retained distance over a set of conditions), and runs
`scope stats mann-whitney` for every contrast on every aggregate, Holm across all of them (one
invocation = one family). Numbers come from scope itself; this script only routes them.

    scripts/robustness_contrasts.py \\
        --table robustness=runs/rq1-eval-robustness/evaluations.csv \\
        --table terrain=runs/rq1-eval-terrain/evaluations.csv \\
        --aggregate 'R-perturb=robustness:*,!latency-1,!noise-0.05' \\
        --aggregate 'R-terrain=terrain:*' \\
        --contrast scope:greater:open-loop --contrast raw:greater:open-loop \\
        [--measure retained|distance] [--md] [--out contrasts.json]

An aggregate is NAME=TABLE:PATTERNS: comma-separated shell patterns (fnmatch) of condition
names; `*` never includes the reference; a pattern starting with `!` removes what it matches.
Each contrast is A:ALT:B, "A is ALT than B" (less, greater or two-sided). `--measure distance`
aggregates the absolute median distance (m) instead of the retained share.
"""
import argparse
import csv
import fnmatch
import json
import statistics
import sys
import tempfile

from contrasts import fmt, holm, mann_whitney


def load(path, reference):
    """{(arm, run): {condition: median distance}} and the table's conditions, in file order."""
    trials, conditions = {}, []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            key = (row["arm"], int(row["run"]))
            c = row["condition"]
            if c not in conditions:
                conditions.append(c)
            trials.setdefault(key, {}).setdefault(c, []).append(float(row["distance_m"]))
    if reference not in conditions:
        sys.exit(f"{path}: no trials of the reference condition {reference!r}")
    return {k: {c: statistics.median(v) for c, v in cs.items()} for k, cs in trials.items()}, conditions


def select(spec, conditions, reference):
    """The conditions an aggregate's patterns name (file order), or exit naming the pattern."""
    chosen = []
    for pat in spec.split(","):
        neg = pat.startswith("!")
        pat = pat[1:] if neg else pat
        hits = [c for c in conditions if fnmatch.fnmatchcase(c, pat) and c != reference]
        if not hits:
            sys.exit(f"pattern {pat!r} matches no condition (conditions: {', '.join(conditions)})")
        if neg:
            chosen = [c for c in chosen if c not in hits]
        else:
            chosen += [c for c in hits if c not in chosen]
    return chosen


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", action="append", required=True, metavar="NAME=CSV")
    ap.add_argument("--aggregate", action="append", required=True, metavar="NAME=TABLE:PATTERNS")
    ap.add_argument("--contrast", action="append", required=True, metavar="A:ALT:B")
    ap.add_argument("--reference", default="flat")
    ap.add_argument("--measure", choices=["retained", "distance"], default="retained")
    ap.add_argument("--md", action="store_true")
    ap.add_argument("--out")
    args = ap.parse_args()

    tables = {}
    for t in args.table:
        name, _, path = t.partition("=")
        if not path:
            sys.exit(f"--table {t!r}: expected NAME=CSV")
        tables[name] = load(path, args.reference)

    values, aggregates, left_out = {}, {}, {}
    for a in args.aggregate:
        name, _, rest = a.partition("=")
        table, _, pats = rest.partition(":")
        if table not in tables or not pats:
            sys.exit(f"--aggregate {a!r}: expected NAME=TABLE:PATTERNS with TABLE one of {', '.join(tables)}")
        genomes, conditions = tables[table]
        conds = select(pats, conditions, args.reference)
        aggregates[name] = {"table": table, "conditions": conds}
        per_arm, out = {}, {}
        for (arm, run), d in sorted(genomes.items()):
            ref = d.get(args.reference)
            if args.measure == "retained" and not (ref is not None and ref > 0):
                out[arm] = out.get(arm, 0) + 1
                continue
            missing = [c for c in conds if c not in d]
            if missing:
                sys.exit(f"{table}: arm {arm} run {run} has no trials under {', '.join(missing)}")
            xs = [d[c] / ref if args.measure == "retained" else d[c] for c in conds]
            per_arm.setdefault(arm, {})[run] = sum(xs) / len(xs)
        values[name], left_out[name] = per_arm, out

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for spec in args.contrast:
            try:
                a, alt, b = spec.split(":")
            except ValueError:
                sys.exit(f"--contrast {spec!r}: expected A:ALT:B")
            for agg, per_arm in values.items():
                for arm in (a, b):
                    if arm not in per_arm:
                        sys.exit(f"--contrast {spec!r}: arm {arm!r} not in the tables (arms: {', '.join(per_arm)})")
                sample = [[v for _, v in sorted(per_arm[arm].items())] for arm in (a, b)]
                r = mann_whitney(tmp, f"{agg}-{a}-{b}", *sample, alt)
                rows.append({"a": a, "alternative": alt, "b": b, "aggregate": agg, **r})
    alpha = holm(rows)
    result = {
        "measure": args.measure,
        "reference": args.reference,
        "aggregates": aggregates,
        "left_out_without_reference": left_out,
        "values": {agg: {arm: [v for _, v in sorted(runs.items())] for arm, runs in per_arm.items()}
                   for agg, per_arm in values.items()},
        "contrasts": rows,
        "alpha": alpha,
    }
    if args.out:
        with open(args.out, "w") as f:
            json.dump(result, f, indent=1)
    if args.md:
        unit = "" if args.measure == "retained" else " (m)"
        print(f"| contrast | aggregate | n | medians{unit} | U | p | Holm p ({len(rows)}) | A12 | median diff [95% CI] |")
        print("|---|---|---|---|---|---|---|---|---|")
        for r in rows:
            rel = "differs from" if r["alternative"] == "two-sided" else r["alternative"] + " than"
            ci = r.get("median_diff_ci95")
            cis = f"{ci['estimate']:+.3f} [{ci['lo']:+.3f}, {ci['hi']:+.3f}]" if ci else "–"
            print(
                f"| {r['a']} {rel} {r['b']} | {r['aggregate']} | {r['n1']}, {r['n2']} "
                f"| {r['median_a']:.3f} vs {r['median_b']:.3f} | {r['u']:g} | {fmt(r['p'])} "
                f"| {fmt(r['p_holm'])}{' *' if r['reject'] else ''} | {r['a12']:.2f} | {cis} |"
            )
    elif not args.out:
        print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
