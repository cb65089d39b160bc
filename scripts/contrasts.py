#!/usr/bin/env python3
"""Pre-registered pairwise contrasts between arms of a `scope report`, Holm across them.

The multi-arm report tests every arm against one control; some plans (docs/ablations.md Q5(b),
Q6) name contrasts between other pairs. This reads the per-run final-generation values from a
report's stats.json, runs `scope stats mann-whitney A B --alternative ALT` for each contrast and
`scope stats holm` across them, and prints one JSON object (and a markdown table with --md).

    scripts/contrasts.py docs/ablations/q6/stats.json \\
        sensor-noise:less:scope sensor-noise-sparse:greater:sensor-noise ...

Several stats.json files may be given (every argument ending in .json); an arm found in more
than one must have the same per-run values in each.

Each contrast is A:ALT:B, "A is ALT than B" (less, greater or two-sided), on the runs'
final-generation values; A:ALT:B:best tests their best-so-far values instead. For gait maps
(a report with a `qd` section), A:ALT:B:qd_score, :coverage and :max_fitness test each run's
final QD score, coverage and best elite. Where both
samples are positive, `scope stats` also gives the bootstrap CI of the ratio of medians. Numbers come from
scope itself (its tests compare them with scipy and statsmodels); this script only routes them.
"""
import json
import os
import subprocess
import sys
import tempfile

SCOPE = os.environ.get("SCOPE_BIN", "target/release/scope")


QD_MEASURES = ("qd_score", "coverage", "max_fitness")


def fmt(p):
    """p to four decimals, or in scientific notation below 1e-3."""
    return f"{p:.4f}" if p >= 1e-3 else f"{p:.1e}"


def mann_whitney(tmp, label, a_values, b_values, alternative):
    """`scope stats mann-whitney` of two samples (written to files named after `label` in the
    directory `tmp`), as the dict it prints."""
    files = []
    for side, vals in (("a", a_values), ("b", b_values)):
        path = os.path.join(tmp, f"{label}-{side}.txt")
        with open(path, "w") as f:
            f.write("\n".join(repr(v) for v in vals) + "\n")
        files.append(path)
    out = subprocess.run(
        [SCOPE, "stats", "mann-whitney", *files, "--alternative", alternative],
        check=True, capture_output=True, text=True,
    ).stdout
    return json.loads(out)


def holm(rows):
    """Adds `p_holm` and `reject` to every row (`scope stats holm` across all of them: one
    family) and returns the level used."""
    out = json.loads(subprocess.run(
        [SCOPE, "stats", "holm", *[str(r["p"]) for r in rows]],
        check=True, capture_output=True, text=True,
    ).stdout)
    for r, ph, rej in zip(rows, out["p_holm"], out["reject"]):
        r["p_holm"], r["reject"] = ph, rej
    return out["alpha"]


def main(argv):
    md = "--md" in argv
    argv = [a for a in argv if a != "--md"]
    files = [a for a in argv if a.endswith(".json")]
    argv = [a for a in argv if not a.endswith(".json")]
    if not files or not argv:
        sys.exit("usage: contrasts.py STATS.json [STATS.json ...] A:ALT:B [A:ALT:B ...] [--md]")
    # Arms may come from several reports; an arm in two of them must have the same runs.
    values, source = {m: {} for m in ("final", "best", *QD_MEASURES)}, {}

    def put(measure, name, v, path, key):
        if name in values[measure] and values[measure][name] != v:
            sys.exit(f"arm {name!r}: {path} and {source[name]} disagree on its {key}")
        values[measure][name] = v
        source[name] = path

    for path in files:
        stats = json.load(open(path))
        for m in stats.get("methods", []):
            for measure, key in (("final", "final_values"), ("best", "best_values")):
                put(measure, m["name"], m[key], path, key)
        # A map report's per-run finals, in the report's MEASURES order.
        for a in (stats.get("qd") or {}).get("arms", []):
            for measure, v in zip(QD_MEASURES, a["final_values"]):
                put(measure, a["name"], v, path, measure)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for spec in argv:
            parts = spec.split(":")
            if len(parts) == 3:
                parts.append("final")
            if len(parts) != 4 or parts[3] not in values:
                sys.exit(f"contrast {spec!r}: expected A:ALT:B or A:ALT:B:MEASURE ({', '.join(values)})")
            a, alt, b, measure = parts
            for arm in (a, b):
                if arm not in values[measure]:
                    sys.exit(f"contrast {spec!r}: arm {arm!r} not in {', '.join(files)} (arms: {', '.join(values[measure])})")
            r = mann_whitney(tmp, f"{a}-{b}-{measure}", values[measure][a], values[measure][b], alt)
            rows.append({"a": a, "alternative": alt, "b": b, "measure": measure, **r})
    alpha = holm(rows)
    # Coverage is a share of the cells: two decimals would hide its differences.
    dec = lambda r: 4 if r["measure"] == "coverage" else 2
    if md:
        print("| contrast | measure | n | medians | U | p | Holm p | Cliff's δ | A12 | ratio of medians [95% CI] |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for r in rows:
            q = r.get("median_ratio_ci95")
            ratio = f"{q['estimate']:.3f} [{q['lo']:.3f}, {q['hi']:.3f}]" if q else "–"
            print(
                f"| {r['a']} {'differs from' if r['alternative'] == 'two-sided' else r['alternative'] + ' than'} {r['b']} "
                f"| {r['measure']} | {r['n1']}, {r['n2']} | {r['median_a']:.{dec(r)}f} vs {r['median_b']:.{dec(r)}f} | {r['u']:g} | {fmt(r['p'])} "
                f"| {fmt(r['p_holm'])}{' *' if r['reject'] else ''} | {r['cliffs_delta']:.2f} | {r['a12']:.2f} | {ratio} |"
            )
    else:
        print(json.dumps({"contrasts": rows, "alpha": alpha}, indent=1))


if __name__ == "__main__":
    main(sys.argv[1:])
