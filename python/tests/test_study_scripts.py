"""The study's routing scripts (scripts/robustness_contrasts.py, scripts/contrasts.py) against
hand-computed aggregates and exact Mann–Whitney p-values."""

import csv
import json
import os
import subprocess
import sys
from math import comb
from pathlib import Path

from test_scope import ROOT, scope_bin


def write_table(path: Path, rows):
    """A `scope evaluate --format csv` table with only the columns the script reads."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["arm", "run", "seed", "condition", "trial", "distance_m", "tipped_over"])
        for arm, run, cond, trial, d in rows:
            w.writerow([arm, run, 200 + run, cond, trial, d, "false"])


def run_script(*args):
    env = dict(os.environ, SCOPE_BIN=scope_bin())
    out = subprocess.run(
        [sys.executable, str(ROOT / "scripts/robustness_contrasts.py"), *args],
        check=True, capture_output=True, text=True, env=env,
    )
    return json.loads(out.stdout)


def test_retained_aggregates_and_the_exact_one_sided_p(tmp_path):
    # Arm "closed" keeps 0.9 and 0.7 (+ 0.01 per run) of its flat distance in two trials under
    # "push" (median 0.8 + 0.01 run); arm "open" keeps less. Runs 0-2 of each arm; no ties, so
    # the p-value is the exact one.
    rows = []
    for run in range(3):
        flat_c, flat_o = 10.0 + run, 8.0 + run
        rows += [("closed", run, "flat", 1, flat_c), ("open", run, "flat", 1, flat_o)]
        rows += [("closed", run, "push", t, flat_c * (r + 0.01 * run)) for t, r in ((1, 0.9), (2, 0.7))]
        rows += [("closed", run, "noise", 1, flat_c * 0.5)]
        rows += [("open", run, "push", 1, flat_o * (0.3 + 0.1 * run))]
        rows += [("open", run, "noise", 1, flat_o)]
    table = tmp_path / "t.csv"
    write_table(table, rows)
    r = run_script(
        "--table", f"s={table}",
        "--aggregate", "perturb=s:*,!noise",
        "--aggregate", "all=s:*",
        "--contrast", "closed:greater:open",
    )
    assert r["aggregates"]["perturb"]["conditions"] == ["push"]
    assert r["aggregates"]["all"]["conditions"] == ["push", "noise"]
    closed = r["values"]["perturb"]["closed"]
    assert all(abs(v - w) < 1e-12 for v, w in zip(closed, (0.8, 0.81, 0.82))), closed
    opened = r["values"]["perturb"]["open"]
    assert all(abs(v - w) < 1e-12 for v, w in zip(opened, (0.3, 0.4, 0.5))), opened
    every_closed = r["values"]["all"]["closed"]
    assert all(abs(v - w) < 1e-12 for v, w in zip(every_closed, (0.65, 0.655, 0.66)))
    # Every "closed" value beats every "open" one on `perturb`: the exact one-sided p of
    # Mann-Whitney with n1 = n2 = 3 is 1 / C(6, 3) = 0.05; on `all` (0.65-0.66 against 0.65,
    # 0.7, 0.75) "closed" is the smaller, so p is above 0.5.
    perturb, every = r["contrasts"]
    assert perturb["aggregate"] == "perturb" and abs(perturb["p"] - 1 / comb(6, 3)) < 1e-12
    assert every["p"] > 0.5
    # Holm over the two: min(1, 2 * 0.05) for the smaller.
    assert abs(perturb["p_holm"] - 0.1) < 1e-12


def contrasts(tmp_path, stats, *specs, check=True):
    """scripts/contrasts.py over a stats.json holding `stats`: the completed process."""
    path = tmp_path / "stats.json"
    path.write_text(json.dumps(stats))
    env = dict(os.environ, SCOPE_BIN=scope_bin())
    return subprocess.run(
        [sys.executable, str(ROOT / "scripts/contrasts.py"), str(path), *specs],
        check=check, capture_output=True, text=True, env=env,
    )


def test_contrasts_reads_best_so_far_and_gives_the_ratio_of_medians(tmp_path):
    stats = {"methods": [
        {"name": "a", "final_values": [1.0, 2.0, 3.0], "best_values": [4.0, 6.0, 8.0]},
        {"name": "b", "final_values": [1.0, 2.0, 3.0], "best_values": [2.0, 3.0, 3.5]},
    ]}
    out = contrasts(tmp_path, stats, "a:greater:b:best", "a:two-sided:b").stdout
    best, final = json.loads(out)["contrasts"]
    assert best["measure"] == "best" and final["measure"] == "final"
    assert best["median_ratio_ci95"]["estimate"] == 2.0  # 6 / 3
    assert final["median_ratio_ci95"]["estimate"] == 1.0
    assert abs(best["p"] - 0.05) < 1e-12  # exact, no ties: 1 of the C(6, 3) = 20 splits


def test_contrasts_reads_a_map_reports_qd_finals_in_its_measure_order(tmp_path):
    # Map reports keep each run's final (QD score, coverage, max fitness) under qd.arms; arm
    # "a" is ahead on QD score in all 3 runs (exact one-sided p = 1/20), level on coverage.
    stats = {"qd": {"arms": [
        {"name": "a", "final_values": [[30.0, 40.0, 50.0], [0.1, 0.2, 0.3], [5.0, 6.0, 7.0]]},
        {"name": "b", "final_values": [[10.0, 20.0, 25.0], [0.1, 0.2, 0.3], [1.0, 2.0, 3.0]]},
    ]}}
    out = contrasts(tmp_path, stats, "a:greater:b:qd_score", "a:two-sided:b:coverage").stdout
    qd, cov = json.loads(out)["contrasts"]
    assert (qd["measure"], cov["measure"]) == ("qd_score", "coverage")
    assert (qd["median_a"], qd["median_b"]) == (40.0, 20.0)
    assert abs(qd["p"] - 0.05) < 1e-12
    assert cov["median_a"] == cov["median_b"] == 0.2
    # Equal samples: two-sided p = 1. Holm across the two: 2 x 0.05 for the smaller, 1 for the other.
    assert cov["p"] == 1.0
    assert abs(qd["p_holm"] - 0.1) < 1e-12 and cov["p_holm"] == 1.0
    bad = contrasts(tmp_path, stats, "a:greater:b:volume", check=False)
    assert bad.returncode != 0 and "qd_score" in bad.stderr


def test_qd_adapt_contrasts_average_conditions_per_map_and_test_ite_against_random(tmp_path):
    # Two arms x 3 maps x 2 conditions. ITE's best distance in map r, condition k is
    # 2 + r + k (arm "a") or 1 + r + k (arm "b"); random's is 0.5 + 0.01 r: per-map means are
    # 2.5 + r and 1.5 + r, and ITE beats random in every map (no ties: exact one-sided
    # p = 1/C(6, 3) = 1/20).
    for arm, base in (("a", 2.0), ("b", 1.0)):
        for run in range(3):
            for k, cond in enumerate(("rm-missing", "lm-missing")):
                d = tmp_path / arm / f"run-{run}" / cond
                d.mkdir(parents=True)
                rep = {
                    "best_distance": base + run + k,
                    "trials_to_best": 1 + k,
                    "map_best": {"best_distance": 0.25},
                    "random": {"best_distance": 0.5 + 0.01 * run},
                    "scratch": {"best_distance": 3.0},
                    "stop": "reached" if k == 0 else "max-trials",
                    "trials": [{}] * (1 + k),
                    "map_best_undamaged": 4.0,
                }
                (d / "adapt.json").write_text(json.dumps(rep))
    env = dict(os.environ, SCOPE_BIN=scope_bin())
    out = subprocess.run(
        [sys.executable, str(ROOT / "scripts/qd_adapt_contrasts.py"), str(tmp_path), "--control", "a"],
        check=True, capture_output=True, text=True, env=env,
    )
    r = json.loads(out.stdout)
    assert r["conditions"] == ["lm-missing", "rm-missing"]
    assert [r["per_map"]["a"][str(i)]["ite"] for i in range(3)] == [2.5, 3.5, 4.5]
    assert r["per_map"]["b"]["0"]["trials_to_best"] == 1.5
    assert r["medians_over_maps"]["b"]["ite"] == 2.5
    tests = {t["contrast"]: t for t in r["tests"]}
    ite_rand = tests["a: ITE > random"]
    assert ite_rand["n1"] == 3 and abs(ite_rand["p"] - 1 / comb(6, 3)) < 1e-12
    # Holm across the 3 tests: the smallest p (1/20, two of them) times 3.
    assert abs(ite_rand["p_holm"] - 3 / comb(6, 3)) < 1e-12
    # Secondary: per condition, the median over maps (a, lm-missing, k = 1: 2 + r + 1 over
    # r = 0..2), and the stop reasons counted per arm.
    assert r["per_condition_medians"]["a"]["lm-missing"]["ite"] == 4.0
    assert r["per_condition_medians"]["a"]["rm-missing"]["ite"] == 3.0
    assert r["per_condition_medians"]["b"]["lm-missing"]["random"] == 0.51
    assert r["ite_stops"] == {"a": {"reached": 3, "max-trials": 3}, "b": {"reached": 3, "max-trials": 3}}
    # Secondary: trials ITE ran (1 and 2: mean 1.5), ITE over the undamaged best (a, run 0:
    # 2/4 and 3/4), and ITE against the map's best (every map above it: U = 3 x 3, A12 = 1).
    assert r["per_map"]["a"]["0"]["trials_used"] == 1.5
    assert r["per_map"]["a"]["0"]["ite_over_undamaged"] == 0.625
    sec = {t["contrast"]: t for t in r["secondary_tests"]}
    assert (sec["a: ITE vs map_best"]["u"], sec["a: ITE vs map_best"]["a12"]) == (9.0, 1.0)
    assert sec["b: ITE vs scratch"]["median_b"] == 3.0
    vs = tests["b vs a: ITE"]
    # b's means 1.5, 2.5, 3.5 against a's 2.5, 3.5, 4.5: U = 0 + (0.5) + (1 + 0.5) = 2.
    assert vs["alternative"] == "two-sided" and vs["u"] == 2.0


def test_push_progress_splits_the_displacement_and_a_pair_cancels_the_slide(tmp_path):
    # A genome walks 10 m along u = (-0.6, -0.8) on flat ground. Under "kick-left" it walks 9 m
    # and slides 3 m along +y; under "kick-right" 9 m and 3 m along -y: the pair's mean
    # along-track progress is 9 m whatever the slide. On "mu1-flat" it walks 8 m; "mu1-kick-*"
    # pairs (7 m each way) belong to the mu1- prefix only.
    ux, uy = -0.6, -0.8
    rows = []

    def trial(cond, along, slide_y):
        dx, dy = along * ux, along * uy + slide_y
        rows.append({"arm": "a", "run": "0", "seed": "1", "condition": cond, "trial": "1",
                     "distance_m": str((dx * dx + dy * dy) ** 0.5), "tipped_over": "false",
                     "dx_m": repr(dx), "dy_m": repr(dy)})

    trial("flat", 10.0, 0.0)
    trial("kick-left", 9.0, 3.0)
    trial("kick-right", 9.0, -3.0)
    trial("mu1-flat", 8.0, 0.0)
    trial("mu1-kick-left", 7.0, 5.0)
    trial("mu1-kick-right", 7.0, -5.0)
    table = tmp_path / "e.csv"
    with open(table, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    script = str(ROOT / "scripts/push_progress.py")

    def pairs(prefix):
        out = tmp_path / f"p{prefix}.csv"
        subprocess.run([sys.executable, script, str(table), "--json", str(tmp_path / "r.json"),
                        "--pairs-table", str(out), "--prefix", prefix], check=True, capture_output=True)
        with open(out, newline="") as f:
            return {r["condition"]: float(r["distance_m"]) for r in csv.DictReader(f)}

    p = pairs("")
    assert set(p) == {"flat", "kick"} and abs(p["flat"] - 10.0) < 1e-12 and abs(p["kick"] - 9.0) < 1e-12
    m = pairs("mu1-")
    assert set(m) == {"flat", "kick"} and abs(m["flat"] - 8.0) < 1e-12 and abs(m["kick"] - 7.0) < 1e-12
    r = json.loads((tmp_path / "r.json").read_text())["a"]
    # One side's along-track is 9 m minus the slide's component along u: 3·(-0.8) = -2.4 m.
    assert abs(r["kick-left"]["along"] - (9.0 - 2.4) / 10.0) < 1e-12
    assert abs(r["kick-left"]["across"] - 3.0 * 0.6) < 1e-12
    assert abs(r["kick (pair)"]["pair_along"] - 0.9) < 1e-12


def fidelity_tree(root: Path, arms):
    """A fake fidelity run tree: `arms` maps an arm to (method, window, [per-run (M, best)]).
    Each run logs generation 0 (one genome at `best`) and generations 1801-2000 whose children
    average M over 1901-2000 (and 0 before, which M must not see); one later generation at
    99 m, which neither measure at 2000 may see."""
    names = list(arms)
    (root / "experiment.toml").write_text(f"arms = {json.dumps(names)}\nruns = 3\n")
    for arm, (method, window, runs) in arms.items():
        (root / arm).mkdir()
        sim = f'\n[sim]\nwindow = "{window}"\n' if window != "trial" else ""
        (root / arm / "arm.toml").write_text(f'[run]\nmethod = "{method}"\n{sim}')
        for i, (m, best) in enumerate(runs):
            d = root / arm / f"run-{i}"
            d.mkdir()
            with open(d / "evaluations.csv", "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(["Generation", "Individual", "DistanceDifference"])
                w.writerow([0, 0, best])
                for g in range(1801, 2001):
                    # The two children straddle M (mean M), inside the window only.
                    lo, hi = (m - 0.5, m + 0.5) if g > 1900 else (0.0, 0.0)
                    w.writerow([g, 0, lo])
                    w.writerow([g, 1, hi])
                w.writerow([2001, 0, 99.0])


def fidelity(tree: Path, *args):
    env = dict(os.environ, SCOPE_BIN=scope_bin())
    return subprocess.run(
        [sys.executable, str(ROOT / "scripts/fidelity.py"), str(tree), *args],
        check=True, capture_output=True, text=True, env=env,
    )


def test_fidelity_measures_scaling_and_the_bound_before_the_family_is_complete(tmp_path):
    fidelity_tree(tmp_path, {
        "scope": ("scope", "trial", [(9.0, 12.0), (7.0, 11.0), (11.0, 13.0)]),
        "scope-release": ("scope", "handover", [(12.0, 15.0), (13.0, 16.0), (14.0, 17.0)]),
    })
    r = json.loads(fidelity(tmp_path).stdout)
    s, rel = r["arms"]["scope"], r["arms"]["scope-release"]
    assert all(abs(a - b) < 1e-9 for a, b in zip(s["M"], (9.0, 7.0, 11.0))), s["M"]
    assert s["best"] == [12.0, 11.0, 13.0]  # gen 0's genome is the best; 99 m after 2000 is not
    assert s["below_8m"] == 1 and rel["below_8m"] == 0
    # The trial window's arm is compared with the authors' 12.48 m scaled by 470/490.
    assert abs(s["authors"] - 12.48 * 470 / 490) < 1e-12 and s["authors_scaled"]
    assert rel["authors"] == 12.48 and not rel["authors_scaled"]
    assert abs(rel["ratio"] - 13.0 / 12.48) < 1e-9
    lo, hi = rel["ratio_ci"]
    assert 12.0 / 12.48 - 1e-9 <= lo <= rel["ratio"] <= hi <= 14.0 / 12.48 + 1e-9
    # One contrast of the six: every scope-release M beats every scope M, so the exact
    # two-sided p is 2 / C(6, 3) = 0.1, and before the family is complete the bound is 6p.
    (c,) = r["contrasts"]
    assert (c["a"], c["b"]) == ("scope-release", "scope")
    assert abs(c["p"] - 0.1) < 1e-12 and abs(c["p_bound"] - 0.6) < 1e-12
    assert abs(c["diff_means"] - 4.0) < 1e-9 and c["cliffs_delta"] == 1.0
    # Bootstrapped with a fixed seed: the same numbers twice.
    assert fidelity(tmp_path).stdout == fidelity(tmp_path).stdout


def test_fidelity_holm_over_the_whole_family_and_refuses_unfinished_runs(tmp_path):
    arms = {}
    for k, a in enumerate(["scope", "scope-sign", "scope-window", "scope-history", "scope-release"]):
        arms[a] = ("scope", "trial", [(9.0 + k + 0.1 * i, 12.0 + k) for i in range(3)])
    for k, a in enumerate(["raw", "raw-sign", "raw-release"]):
        arms[a] = ("raw", "trial", [(8.0 + k + 0.1 * i, 10.0) for i in range(3)])
    fidelity_tree(tmp_path, arms)
    r = json.loads(fidelity(tmp_path).stdout)
    assert len(r["contrasts"]) == 6
    for c in r["contrasts"]:
        assert "p_holm" in c and "p_bound" not in c
        assert abs(c["p"] - 0.1) < 1e-12  # each arm's runs all lie above its control's
        assert abs(c["p_holm"] - 0.6) < 1e-12  # six equal p: Holm multiplies each by 6
    # The raw arms are compared with the authors' baseline curve.
    assert abs(r["arms"]["raw"]["authors"] - 10.19 * 470 / 490) < 1e-12
    # A run short of generation 2000 is an error, unless --partial skips it.
    short = tmp_path / "raw" / "run-0" / "evaluations.csv"
    short.write_text("Generation,Individual,DistanceDifference\n0,0,1.0\n")
    failed = subprocess.run(
        [sys.executable, str(ROOT / "scripts/fidelity.py"), str(tmp_path)],
        capture_output=True, text=True, env=dict(os.environ, SCOPE_BIN=scope_bin()),
    )
    assert failed.returncode != 0 and "has not reached generation 2000" in failed.stderr
    r = json.loads(fidelity(tmp_path, "--partial").stdout)
    assert r["arms"]["raw"]["runs"] == ["run-1", "run-2"]


def test_fidelity_with_a_committed_stage_equals_the_whole_tree(tmp_path):
    # Distinct overlaps, so the six p differ and Holm's order matters.
    shift = {"scope": 0.0, "scope-sign": 0.15, "scope-window": 0.45, "scope-history": 1.0,
             "scope-release": -0.25, "raw": 0.0, "raw-sign": 0.05, "raw-release": 0.6}
    arms = {a: ("raw" if a.startswith("raw") else "scope", "handover" if a.endswith("release") else "trial",
                [(9.0 + s + 0.1 * ((3 * i) % 5), 12.0 + s) for i in range(5)])
            for a, s in shift.items()}
    whole, early, late = (tmp_path / n for n in ("whole", "early", "late"))
    for d in (whole, early, late):
        d.mkdir()
    fidelity_tree(whole, arms)
    fidelity_tree(early, {a: v for a, v in arms.items() if not a.startswith("raw")})
    fidelity_tree(late, {a: v for a, v in arms.items() if a.startswith("raw")})
    full = json.loads(fidelity(whole).stdout)
    fidelity(early, "--out", str(tmp_path / "early.json"))
    joined = json.loads(fidelity(late, "--with", str(tmp_path / "early.json")).stdout)
    assert len({c["p"] for c in full["contrasts"]}) > 3
    assert joined["contrasts"] == full["contrasts"]
    for a, s in full["arms"].items():
        got = dict(joined["arms"][a])
        assert got.pop("committed", None) == (None if a.startswith("raw") else str(tmp_path / "early.json"))
        assert got == s
    # An arm in both places, or a file measured at another generation, is refused.
    env = dict(os.environ, SCOPE_BIN=scope_bin())
    both = subprocess.run([sys.executable, str(ROOT / "scripts/fidelity.py"), str(whole), "--with",
                           str(tmp_path / "early.json")], capture_output=True, text=True, env=env)
    assert both.returncode != 0 and "also in the tree" in both.stderr
    other = subprocess.run([sys.executable, str(ROOT / "scripts/fidelity.py"), str(late), "--at", "3000",
                            "--with", str(tmp_path / "early.json")], capture_output=True, text=True, env=env)
    assert other.returncode != 0 and "not --at 3000" in other.stderr
