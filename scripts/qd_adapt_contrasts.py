#!/usr/bin/env python3
"""The gait-map study's recovery tests (docs/qd.md, M2), from the adapt.json files that
scripts/qd_adapt_study.sh writes (OUT/<arm>/run-<i>/<condition>/adapt.json).

Per map (arm, run): the mean over the damage conditions of ITE's best distance, of each
baseline's ((a) the map's best unadapted, (b) as many random elites, (c) the SSGA from scratch
at 100x the trials), and of ITE's trials to its best. The registered family (Holm across all
of it): in every arm, ITE > random (one-sided, Mann-Whitney over maps); and map-open-loop vs
map-scope and map-raw vs map-scope on ITE's per-map mean (two-sided). Numbers come from
`scope stats mann-whitney` and `scope stats holm` (SCOPE_BIN, default target/release/scope).

    python3 scripts/qd_adapt_contrasts.py OUT [--control map-scope] [--md] [--out m2.json]
"""
import argparse
import glob
import json
import os
import statistics
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from contrasts import fmt, holm, mann_whitney  # noqa: E402

MEASURES = ["ite", "map_best", "random", "scratch", "trials_to_best", "trials_used", "ite_over_undamaged"]


def adaptations(out):
    """(arm, run, condition, {measure: value}, adapt.json) of every adaptation under OUT; a
    measure an adaptation does not have (no from-scratch run) is left out."""
    for path in sorted(glob.glob(os.path.join(out, "*", "run-*", "*", "adapt.json"))):
        cond_dir = os.path.dirname(path)
        run_dir = os.path.dirname(cond_dir)
        arm = os.path.basename(os.path.dirname(run_dir))
        run = int(os.path.basename(run_dir).split("-")[1])
        a = json.load(open(path))
        v = {"ite": a["best_distance"], "map_best": a["map_best"]["best_distance"],
             "random": a["random"]["best_distance"], "trials_to_best": a["trials_to_best"]}
        if a.get("scratch"):
            v["scratch"] = a["scratch"]["best_distance"]
        # Secondary: the trials ITE ran, and its best as a share of the map's best undamaged.
        if "trials" in a:
            v["trials_used"] = len(a["trials"])
        if a.get("map_best_undamaged"):
            v["ite_over_undamaged"] = a["best_distance"] / a["map_best_undamaged"]
        yield arm, run, os.path.basename(cond_dir), v, a


def per_map(out):
    """{arm: {run: {measure: mean over conditions}}} and the conditions seen."""
    maps, conds = {}, set()
    for arm, run, cond, v, _ in adaptations(out):
        conds.add(cond)
        row = maps.setdefault(arm, {}).setdefault(run, {m: [] for m in MEASURES})
        for m, x in v.items():
            row[m].append(x)
    means = {
        arm: {run: {m: (statistics.mean(v) if v else None) for m, v in r.items()}
              for run, r in runs.items()}
        for arm, runs in maps.items()
    }
    return means, sorted(conds)


def per_condition(out):
    """Secondary (docs/qd.md): {arm: {condition: {measure: median over maps}}}, and how often
    ITE stopped for each reason ({arm: {stop: count}})."""
    cells, stops = {}, {}
    for arm, _, cond, v, a in adaptations(out):
        c = cells.setdefault(arm, {}).setdefault(cond, {m: [] for m in MEASURES})
        for m, x in v.items():
            c[m].append(x)
        stop = a["stop"] if isinstance(a["stop"], str) else json.dumps(a["stop"], sort_keys=True)
        stops.setdefault(arm, {}).setdefault(stop, 0)
        stops[arm][stop] += 1
    med = {arm: {cond: {m: (statistics.median(v) if v else None) for m, v in c.items()}
                 for cond, c in sorted(conds.items())} for arm, conds in sorted(cells.items())}
    return med, stops


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--control", default="map-scope")
    ap.add_argument("--md", action="store_true")
    ap.add_argument("--out", dest="json_out")
    a = ap.parse_args(argv)
    means, conds = per_map(a.out)
    if a.control not in means:
        sys.exit(f"--control {a.control}: no such arm in {a.out} (found {', '.join(means)})")
    col = lambda arm, m: [r[m] for _, r in sorted(means[arm].items()) if r[m] is not None]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for arm in sorted(means):
            r = mann_whitney(tmp, f"{arm}-ite-random", col(arm, "ite"), col(arm, "random"), "greater")
            rows.append({"contrast": f"{arm}: ITE > random", "alternative": "greater", **r})
        for arm in sorted(means):
            if arm == a.control:
                continue
            r = mann_whitney(tmp, f"{arm}-vs-control", col(arm, "ite"), col(a.control, "ite"), "two-sided")
            rows.append({"contrast": f"{arm} vs {a.control}: ITE", "alternative": "two-sided", **r})
        alpha = holm(rows)
        # Secondary (not in the family, unadjusted): ITE against (a) and (c), two-sided.
        secondary = []
        for arm in sorted(means):
            for base in ("map_best", "scratch"):
                pairs = [(r["ite"], r[base]) for _, r in sorted(means[arm].items())
                         if r["ite"] is not None and r[base] is not None]
                if len(pairs) < 2:
                    continue
                r = mann_whitney(tmp, f"{arm}-ite-{base}", [p[0] for p in pairs],
                                 [p[1] for p in pairs], "two-sided")
                secondary.append({"contrast": f"{arm}: ITE vs {base}", "alternative": "two-sided", **r})
    summary = {
        arm: {m: statistics.median(col(arm, m)) if col(arm, m) else None for m in MEASURES}
        | {"maps": len(means[arm])}
        for arm in sorted(means)
    }
    by_cond, stops = per_condition(a.out)
    result = {"conditions": conds, "alpha": alpha, "medians_over_maps": summary,
              "per_map": means, "tests": rows, "secondary_tests": secondary,
              "per_condition_medians": by_cond,
              "ite_stops": stops}
    if a.json_out:
        with open(a.json_out, "w") as f:
            json.dump(result, f, indent=1)
            f.write("\n")
    if a.md:
        print(f"Conditions ({len(conds)}): {', '.join(conds)}. Per map: the mean over them.\n")
        print("| arm | maps | ITE best (m) | (a) map's best | (b) random | (c) from scratch | ITE trials to best |")
        print("|---|---|---|---|---|---|---|")
        f2 = lambda v: "–" if v is None else f"{v:.2f}"
        for arm, s in summary.items():
            print(f"| {arm} | {s['maps']} | {f2(s['ite'])} | {f2(s['map_best'])} | {f2(s['random'])} | "
                  f"{f2(s['scratch'])} | {f2(s['trials_to_best'])} |")
        print("\n(medians over maps)\n")
        print("| contrast | n | U | p | Holm p | A12 | median diff [95% CI] |")
        print("|---|---|---|---|---|---|---|")
        for r in rows:
            md = r["median_diff_ci95"]
            print(f"| {r['contrast']} | {r['n1']}, {r['n2']} | {r['u']:g} | {fmt(r['p'])} | "
                  f"{fmt(r['p_holm'])}{' *' if r['reject'] else ''} | {r['a12']:.2f} | "
                  f"{md['estimate']:+.3f} [{md['lo']:+.3f}, {md['hi']:+.3f}] |")
        print("\nSecondary (unadjusted, two-sided; medians over maps): ITE against (a) the map's "
              "best unadapted and (c) the SSGA from scratch; the trials ITE ran (mean per map) and "
              "its best as a share of the map's best undamaged distance.\n")
        print("| contrast | medians (m) | U | p | A12 |")
        print("|---|---|---|---|---|")
        for r in secondary:
            print(f"| {r['contrast']} | {r['median_a']:.2f} vs {r['median_b']:.2f} | {r['u']:g} | "
                  f"{fmt(r['p'])} | {r['a12']:.2f} |")
        print("\n| arm | trials ITE ran | ITE ÷ undamaged best |")
        print("|---|---|---|")
        for arm, s_ in summary.items():
            print(f"| {arm} | {f2(s_['trials_used'])} | {f2(s_['ite_over_undamaged'])} |")
        print("\nPer condition (secondary; medians over maps; ITE / (a) map's best / (b) random / "
              "(c) from scratch, m):\n")
        print("| condition | " + " | ".join(by_cond) + " |")
        print("|---|" + "---|" * len(by_cond))
        for cond in conds:
            cells = []
            for arm in by_cond:
                c = by_cond[arm].get(cond)
                cells.append("–" if c is None else " / ".join(
                    f2(c[m]) for m in ("ite", "map_best", "random", "scratch")))
            print(f"| {cond} | " + " | ".join(cells) + " |")
        print("\nWhy ITE stopped (adaptations): " + "; ".join(
            f"{arm}: " + ", ".join(f"{k} {n}" for k, n in sorted(st.items()))
            for arm, st in stops.items()))
    else:
        json.dump(result, sys.stdout, indent=1)
        print()


if __name__ == "__main__":
    main(sys.argv[1:])
