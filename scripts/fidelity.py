#!/usr/bin/env python3
"""The fidelity study's numbers (docs/fidelity.md) from its run tree.

    scripts/fidelity.py runs/fidelity [--arms scope,scope-release] [--at 2000] \\
        [--with docs/fidelity/stage2c/fidelity-stats.json] [--out docs/fidelity/stats-stage1.json] [--md]

Per run (each `ARM/run-i/evaluations.csv`): M, the mean of the children's distances over
generations AT-99..AT (the plan's smoothed final value), and the best so far up to AT. Per arm:
the mean, sd and median of M, the mean and median best so far, the count of runs with M < 8 m,
and R = mean(M) / the authors' mean curve at AT, with the authors' value scaled by 470/490 for
arms measured over the trial window (`sim.window = "trial"`, the default), since their 490-step
windows walk further. R's 95% CI is the percentile bootstrap over runs (10 000 resamples; the
authors' value is held fixed). Every arm and every contrast draws from its own generator, seeded
"32:ARM" or "32:A:B", so a number does not depend on which other arms a stage includes.

The plan's family of 6 contrasts (two-sided Mann-Whitney on M, `scope stats mann-whitney`): each
SCOPE convention arm against `scope`, `raw-sign` and `raw-release` against `raw`. A contrast runs
when both its arms are in the tree. With all 6 present the Holm-adjusted p comes from `scope
stats holm`; before, each row carries the bound min(1, 6p) (Holm's adjusted p never exceeds it).
Each contrast also gets the difference of means with a two-sample percentile-bootstrap 95% CI
(F2's prediction is "no difference", and a null is not equivalence).

Run trees do not outlive a session, so a later stage can take the arms an earlier stage
committed: `--with FILE` adds every arm of FILE (an earlier output of this script, at the same
generation) that the tree's `--arms` do not name, exactly as FILE holds it (per-run M and the
arm's summary, computed by this same code with the arm's own generator).

Statistics come from scope itself (its tests check them against scipy); this script reads the
runs and routes. Stdlib only.
"""
import argparse
import csv
import json
import os
import random
import statistics
import sys
import tempfile
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import contrasts  # noqa: E402  (the scope-stats routing shared with the other studies)

# The authors' 500-run mean curves (SCOPE-reference.md §6), measured in 490-step windows.
AUTHORS = {
    "scope": {2000: 12.48, 3000: 13.33, 5000: 14.24},
    "raw": {2000: 10.19, 3000: 11.05, 5000: 11.88},
}
TRIAL_SCALE = 470 / 490
FAMILY = [
    ("scope-sign", "scope"),
    ("scope-window", "scope"),
    ("scope-history", "scope"),
    ("scope-release", "scope"),
    ("raw-sign", "raw"),
    ("raw-release", "raw"),
]
BELOW_M = 8.0
RESAMPLES = 10_000
SEED = 32


def run_measures(csv_path, at):
    """(M, best so far) of one run's evaluations.csv at generation `at`, or None if the run
    has not reached it."""
    window, best, last = [], float("-inf"), -1
    with open(csv_path, newline="") as f:
        for row in csv.DictReader(f):
            g, d = int(row["Generation"]), float(row["DistanceDifference"])
            last = max(last, g)
            if g <= at:
                best = max(best, d)
                if g > at - 100:
                    window.append(d)
    if last < at:
        return None
    return statistics.fmean(window), best


def arm_info(tree, arm):
    """(method, window) of an arm, from its arm.toml."""
    with open(os.path.join(tree, arm, "arm.toml"), "rb") as f:
        cfg = tomllib.load(f)
    return cfg["run"]["method"], cfg.get("sim", {}).get("window", "trial")


def runs_of(tree, arm):
    """The arm's run folders with an evaluations.csv, in run order."""
    root = os.path.join(tree, arm)
    runs = [d for d in os.listdir(root) if d.startswith("run-")]
    runs.sort(key=lambda d: int(d[4:]))
    return [os.path.join(root, d) for d in runs if os.path.exists(os.path.join(root, d, "evaluations.csv"))]


def percentile_ci(values):
    """The nearest-rank 2.5% and 97.5% percentiles of bootstrap values."""
    v = sorted(values)
    return [v[int(0.025 * (len(v) - 1))], v[int(round(0.975 * (len(v) - 1)))]]


def boot_mean_ci(xs, rng):
    n = len(xs)
    return percentile_ci(statistics.fmean(rng.choices(xs, k=n)) for _ in range(RESAMPLES))


def boot_diff_ci(a, b, rng):
    return percentile_ci(
        statistics.fmean(rng.choices(a, k=len(a))) - statistics.fmean(rng.choices(b, k=len(b)))
        for _ in range(RESAMPLES)
    )


def summarise(tree, arm, at, partial):
    rng = random.Random(f"{SEED}:{arm}")
    method, window = arm_info(tree, arm)
    runs, ms, bests = [], [], []
    for r in runs_of(tree, arm):
        got = run_measures(os.path.join(r, "evaluations.csv"), at)
        if got is None:
            if not partial:
                raise SystemExit(f"{r}: the run has not reached generation {at} (--partial skips such runs)")
            print(f"fidelity: skipping {r} (not at generation {at} yet)", file=sys.stderr)
            continue
        runs.append(r)
        ms.append(got[0])
        bests.append(got[1])
    if not runs:
        raise SystemExit(f"{tree}/{arm}: no run has reached generation {at}")
    if at not in AUTHORS[method]:
        raise SystemExit(f"--at {at}: the authors' curve is tabulated at {sorted(AUTHORS[method])}")
    authors = AUTHORS[method][at] * (TRIAL_SCALE if window == "trial" else 1.0)
    mean = statistics.fmean(ms)
    lo, hi = boot_mean_ci(ms, rng)
    return {
        "method": method,
        "window": window,
        "runs": [os.path.basename(r) for r in runs],
        "M": ms,
        "best": bests,
        "M_mean": mean,
        "M_sd": statistics.stdev(ms) if len(ms) > 1 else 0.0,
        "M_median": statistics.median(ms),
        "best_mean": statistics.fmean(bests),
        "best_median": statistics.median(bests),
        "below_8m": sum(m < BELOW_M for m in ms),
        "authors": authors,
        "authors_scaled": window == "trial",
        "ratio": mean / authors,
        "ratio_ci": [lo / authors, hi / authors],
    }


def committed_arms(path, at):
    """The arms of an earlier output of this script, checked to be at generation `at`."""
    try:
        with open(path) as f:
            old = json.load(f)
    except (OSError, ValueError) as e:
        raise SystemExit(f"--with {path}: cannot read it as this script's JSON ({e})")
    if old.get("plan") != "docs/fidelity.md" or not isinstance(old.get("arms"), dict):
        raise SystemExit(f"--with {path}: not an output of scripts/fidelity.py (no 'plan'/'arms')")
    if old.get("generation") != at:
        raise SystemExit(f"--with {path}: measured at generation {old.get('generation')}, not --at {at}")
    return old["arms"]


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tree")
    ap.add_argument("--arms", help="comma-separated arms (default: every arm with runs)")
    ap.add_argument("--at", type=int, default=2000, help="the generation measured (default 2000)")
    ap.add_argument("--out", help="write the JSON here (atomically) instead of stdout")
    ap.add_argument("--md", action="store_true", help="also print markdown tables to stderr")
    ap.add_argument("--with", dest="with_", action="append", default=[], metavar="FILE",
                    help="also take the arms of an earlier stage's committed JSON (repeatable)")
    ap.add_argument("--partial", action="store_true", help="skip runs that have not reached --at (to watch a stage)")
    a = ap.parse_args(argv)
    with open(os.path.join(a.tree, "experiment.toml"), "rb") as f:
        every = tomllib.load(f)["arms"]
    arms = a.arms.split(",") if a.arms else [x for x in every if os.path.isdir(os.path.join(a.tree, x)) and runs_of(a.tree, x)]
    for x in arms:
        if x not in every:
            raise SystemExit(f"--arms: {x!r} is not an arm of {a.tree} (arms: {', '.join(every)})")
    # The committed arms are read (and checked) before any run is, so a wrong file fails first.
    earlier = {}
    for path in a.with_:
        for x, s in committed_arms(path, a.at).items():
            if x in arms or x in earlier:
                raise SystemExit(f"--with {path}: arm {x!r} is also in the tree's --arms or another --with; name it in one place")
            earlier[x] = dict(s, committed=path)
    out = {
        "plan": "docs/fidelity.md",
        "generation": a.at,
        "window": [a.at - 99, a.at],
        "bootstrap": {"resamples": RESAMPLES, "seed": SEED},
        "arms": {x: summarise(a.tree, x, a.at, a.partial) for x in arms},
        "contrasts": [],
    }
    for x, s in earlier.items():
        out["arms"][x] = s
    with tempfile.TemporaryDirectory() as tmp:
        for x, ctrl in FAMILY:
            if x in out["arms"] and ctrl in out["arms"]:
                ax, ac = out["arms"][x]["M"], out["arms"][ctrl]["M"]
                mw = contrasts.mann_whitney(tmp, x, ax, ac, "two-sided")
                out["contrasts"].append({
                    "a": x, "b": ctrl, "alternative": "two-sided",
                    "u": mw["u"], "p": mw["p"], "method": mw["method"],
                    "cliffs_delta": mw["cliffs_delta"],
                    "diff_means": statistics.fmean(ax) - statistics.fmean(ac),
                    "diff_means_ci": boot_diff_ci(ax, ac, random.Random(f"{SEED}:{x}:{ctrl}")),
                })
        rows = out["contrasts"]
        if len(rows) == len(FAMILY):
            out["holm_alpha"] = contrasts.holm(rows)
        else:
            for r in rows:
                r["p_bound"] = min(1.0, len(FAMILY) * r["p"])
    text = json.dumps(out, indent=1) + "\n"
    if a.out:
        tmp = a.out + ".tmp"
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, a.out)
    else:
        sys.stdout.write(text)
    if a.md:
        print(markdown(out), file=sys.stderr)


def markdown(out):
    g = out["generation"]
    lines = [
        f"| arm | runs | M mean (sd) | M median | best so far mean / median | runs M < 8 m | authors' at {g} | R = mean M / authors' [95% CI] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for x, s in out["arms"].items():
        auth = f"{s['authors']:.2f}" + (" (×470/490)" if s["authors_scaled"] else "")
        lines.append(
            f"| {x} | {len(s['M'])} | {s['M_mean']:.2f} ({s['M_sd']:.2f}) | {s['M_median']:.2f} | "
            f"{s['best_mean']:.2f} / {s['best_median']:.2f} | {s['below_8m']} | {auth} | "
            f"{s['ratio']:.3f} [{s['ratio_ci'][0]:.3f}, {s['ratio_ci'][1]:.3f}] |"
        )
    if out["contrasts"]:
        holm = "holm_alpha" in out
        lines += ["", f"| contrast (two-sided) | U | p | {'Holm p' if holm else 'bound 6p'} | Cliff's δ | difference of means [95% CI] (m) |",
                  "|---|---|---|---|---|---|"]
        for r in out["contrasts"]:
            adj = r["p_holm"] if holm else r["p_bound"]
            lo, hi = r["diff_means_ci"]
            lines.append(
                f"| {r['a']} vs {r['b']} | {r['u']:.0f} | {contrasts.fmt(r['p'])} | {contrasts.fmt(adj)} | "
                f"{r['cliffs_delta']:+.2f} | {r['diff_means']:+.2f} [{lo:+.2f}, {hi:+.2f}] |"
            )
    return "\n".join(lines)


if __name__ == "__main__":
    main(sys.argv[1:])
