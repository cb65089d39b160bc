"""scripts/check_headlines.py keeps the README's headline numbers tied to the committed stats
files (issue #33): it passes on the repository, and it fails, naming the number, when a README
number or a stats value changes or a headline disappears. Standard library and pytest only; no
scope binary."""

import importlib.util
import json
import re
import shutil
import subprocess
import sys

from test_scope import ROOT

SCRIPT = ROOT / "scripts" / "check_headlines.py"


def run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True)


def load_module():
    spec = importlib.util.spec_from_file_location("check_headlines", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def replace_once(text, pattern, new):
    """Replace the one match of `pattern` (spaces in it match any whitespace, line breaks too)."""
    rx = re.compile(r"\s+".join(re.escape(w) for w in pattern.split(" ")))
    assert len(rx.findall(text)) == 1, pattern
    return rx.sub(new, text)


def test_the_readme_matches_its_stats_files():
    r = run("--root", str(ROOT))
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout == ""
    assert r.stderr.startswith("ok: ")


def test_an_altered_readme_number_fails_naming_it_and_the_stats_value(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(replace_once((ROOT / "README.md").read_text(),
                                   "one-sided Holm p = 0.0033 across",
                                   "one-sided Holm p = 0.0034 across"))
    r = run("--root", str(ROOT), "--readme", str(readme))
    assert r.returncode == 1
    lines = r.stdout.splitlines()
    assert len(lines) == 1, r.stdout
    # The README text as it now stands, the number it quotes, the stats value and its source.
    assert "SCOPE retains 0.998 against open loop's 0.962" in lines[0]
    assert "is 0.0034" in lines[0] and "give 0.0033" in lines[0]
    assert "docs/push-study/primary.json contrasts[a=scope].p_holm" in lines[0]


def test_a_headline_no_longer_in_the_readme_fails(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(replace_once((ROOT / "README.md").read_text(),
                                   "Median coverage is 32–33% of 15 625 cells",
                                   "Coverage is a third of the cells"))
    r = run("--root", str(ROOT), "--readme", str(readme))
    assert r.returncode == 1
    assert r.stdout.splitlines() == [
        line for line in r.stdout.splitlines() if line.startswith("README.md no longer contains")
    ]
    assert "32–33% of 15 625 cells" in r.stdout and "docs/qd/maps/stats.json" in r.stdout


def test_a_changed_stats_value_fails_naming_the_readme_text(tmp_path):
    # A copy of just the files the table reads, with one p-value changed.
    for rel in run("--sources").stdout.split():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / rel, tmp_path / rel)
    shutil.copy(ROOT / "README.md", tmp_path / "README.md")
    assert run("--root", str(tmp_path)).returncode == 0
    path = tmp_path / "docs/robustness-study/q2/vs-q1.json"
    d = json.loads(path.read_text())
    hit = [c for c in d["contrasts"] if c["a"] == "rand-open-loop" and c["aggregate"] == "R-terrain"]
    assert len(hit) == 1
    hit[0]["p_holm"] = 0.0031
    path.write_text(json.dumps(d))
    r = run("--root", str(tmp_path))
    assert r.returncode == 1
    lines = r.stdout.splitlines()
    assert len(lines) == 1, r.stdout
    assert "(terrain: 0.851 vs Q1's 0.763, one-sided Holm p = 0.0021" in lines[0]
    assert "give 0.0031" in lines[0] and "vs-q1.json" in lines[0]


def test_its_computations_follow_the_committed_ones():
    """The Mann–Whitney p, U, Cliff's δ and Holm it computes for a few README numbers equal
    what scope stats committed for the same samples."""
    m = load_module()
    q5 = json.loads((ROOT / "docs/robustness-study/q5/fitness/stats.json").read_text())
    arm = {x["name"]: x for x in q5["methods"]}
    cmp = q5["comparisons"][0]
    assert (cmp["a"], cmp["b"]) == ("scope", "raw")
    for values, measure in (("final_values", "final_generation"), ("best_values", "best_so_far")):
        a, b = arm["scope"][values], arm["raw"][values]
        mw = cmp[measure]["mann_whitney"]
        assert abs(m.mw_p(a, b, "greater") - mw["p"]) < 1e-12
        assert m.mw_u(a, b) == mw["u"]
        assert abs(m.cliffs(a, b) - cmp[measure]["cliffs_delta"]) < 1e-12
    p = [c["p"] for c in json.loads((ROOT / "docs/robustness-study/q1/primary.json").read_text())["contrasts"]]
    holm = [c["p_holm"] for c in json.loads((ROOT / "docs/robustness-study/q1/primary.json").read_text())["contrasts"]]
    assert all(abs(m.holm(p, i) - h) < 1e-12 for i, h in enumerate(holm))
    # The docs' p-value style and the signed formats.
    assert [m.fmt(v, "p") for v in (0.52696, 0.016859, 0.0032515, 4.5668e-4, 2.718e-7)] == \
        ["0.53", "0.017", "0.0033", "4.6e-4", "2.7e-7"]
    assert m.fmt(-0.41, "s2") == "\u22120.41" and m.fmt(0.33, "s2") == "+0.33"
    assert m.fmt(0.6149789, "floor2") == "0.61" and m.fmt(8.29e-5, "p_up") == "8.3e-5"
