#!/usr/bin/env python3
"""Check the README's headline numbers against the committed stats files they come from.

Every entry of HEADLINES below is one piece of README text with {placeholders}. Each
placeholder names a value read from a committed stats file (a JSON path, or a cell of a
markdown table such as a contrasts.md), optionally computed from several values (Holm, a
ratio, a minimum, a Mann–Whitney U...), and the format the README prints it in. The check
renders every entry and looks for the text in the README, with runs of whitespace collapsed
(line breaks do not matter). It prints one line per mismatch, naming the README text and the
stats value, and exits 1 if there is any:

- if the README holds the same text with other numbers, each number that differs is named
  with the value the stats give, its file and path;
- if the text is no longer in the README at all, that is a mismatch too.

    python3 scripts/check_headlines.py [--root DIR] [--readme FILE] [--list] [--sources]

--root is the repository (default: this script's parent's parent), --readme the README to
check (default ROOT/README.md), --list prints every rendered text with its sources, --sources
the stats files the table reads (one per line, relative to the root). Standard library only.
Issue #33 ("Must hold").
"""

import argparse
import fnmatch
import json
import math
import re
import sys
from pathlib import Path

MINUS = "\u2212"

# ---------------------------------------------------------------------------------------------
# Value specifications


class J:
    """A value (or, with a wildcard, a list of values) at a JSON path of a committed file.

    Path segments are separated by dots: a key, `key[f=v,g=w]` (the one item of the list under
    `key` whose fields equal these values), `[i]` (an index), or a key pattern with `*`, `?` or
    `[...]` (fnmatch; every matching key of a dict, or every item of a list for `*`, giving a
    list)."""

    def __init__(self, file, path):
        self.file, self.path = file, path

    def sources(self):
        return [self.file]

    def describe(self):
        return f"{self.file} {self.path}"


class MD:
    """The k-th number in a cell of a markdown table: the row whose first cells are `row`, the
    column whose header is `col`."""

    def __init__(self, file, row, col, k=0):
        self.file, self.row, self.col, self.k = file, row, col, k

    def sources(self):
        return [self.file]

    def describe(self):
        return f"{self.file} row {' | '.join(self.row)}, column {self.col!r}, number {self.k}"


class Op:
    """A value computed from other specifications (see OPS)."""

    def __init__(self, name, *args, **kw):
        assert name in OPS, name
        self.name, self.args, self.kw = name, args, kw

    def sources(self):
        out = []
        for a in self.args:
            for s in (a if isinstance(a, (list, tuple)) else [a]):
                if hasattr(s, "sources"):
                    out += s.sources()
        return out

    def describe(self):
        inner = []
        for a in self.args:
            if isinstance(a, (list, tuple)):
                inner.append("[" + "; ".join(x.describe() for x in a) + "]")
            elif hasattr(a, "describe"):
                inner.append(a.describe())
            else:
                inner.append(repr(a))
        kw = "".join(f", {k}={v!r}" for k, v in self.kw.items())
        return f"{self.name}({', '.join(inner)}{kw})"


class Const:
    """A number that is not in a stats file (the paper's, say); named so the table says so."""

    def __init__(self, value, what):
        self.value, self.what = value, what

    def sources(self):
        return []

    def describe(self):
        return f"{self.value} ({self.what})"


# ---------------------------------------------------------------------------------------------
# Reading


class Missing(Exception):
    pass


_json_cache = {}


def load_json(root, file):
    key = (root, file)
    if key not in _json_cache:
        try:
            with open(root / file) as f:
                _json_cache[key] = json.load(f)
        except OSError as e:
            raise Missing(f"cannot read {file}: {e.strerror}")
    return _json_cache[key]


def split_path(path):
    """Dots outside brackets separate segments."""
    out, depth, cur = [], 0, ""
    for ch in path:
        if ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        if ch == "." and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    out.append(cur)
    return out


def select(node, seg, where):
    """One path segment: (the node it names, whether it fans out to a list)."""
    m = re.fullmatch(r"([^\[\]]*)\[([^\]]*)\]", seg)
    if m and ("=" in m.group(2) or re.fullmatch(r"-?\d+", m.group(2))):
        key, inner = m.groups()
        if key:
            node = step(node, key, where)
        if not isinstance(node, list):
            raise Missing(f"{where}: [{inner}] needs a list")
        if "=" in inner:
            want = dict(c.split("=", 1) for c in inner.split(","))
            hits = [x for x in node if isinstance(x, dict)
                    and all(str(x.get(k)) == v for k, v in want.items())]
            if len(hits) != 1:
                raise Missing(f"{where}: {len(hits)} items match [{inner}]")
            return hits[0], False
        i = int(inner)
        if not -len(node) <= i < len(node):
            raise Missing(f"{where}: no item [{i}]")
        return node[i], False
    if any(c in seg for c in "*?["):
        if isinstance(node, dict):
            return [v for k, v in node.items() if fnmatch.fnmatchcase(k, seg)], True
        if isinstance(node, list) and seg == "*":
            return list(node), True
        raise Missing(f"{where}: pattern {seg!r} needs a dict")
    return step(node, seg, where), False


def step(node, key, where):
    if isinstance(node, dict) and key in node:
        return node[key]
    raise Missing(f"{where}: no key {key!r}")


def walk(node, segs, where):
    if not segs:
        return node
    nxt, fan = select(node, segs[0], f"{where} at {segs[0]!r}")
    if fan:
        if not nxt:
            raise Missing(f"{where}: nothing matches {segs[0]!r}")
        return [walk(x, segs[1:], where) for x in nxt]
    return walk(nxt, segs[1:], where)


def md_cell(root, spec):
    try:
        lines = (root / spec.file).read_text().splitlines()
    except OSError as e:
        raise Missing(f"cannot read {spec.file}: {e.strerror}")
    header = None
    for line in lines:
        if not line.startswith("|"):
            header = None
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if header is None:
            header = cells
            continue
        if cells[: len(spec.row)] == list(spec.row):
            if spec.col not in header:
                raise Missing(f"{spec.file}: no column {spec.col!r}")
            cell = cells[header.index(spec.col)]
            nums = re.findall(r"[-+\u2212]?\d+(?:\.\d+)?(?:e[-+]?\d+)?", cell)
            if spec.k >= len(nums):
                raise Missing(f"{spec.file}: cell {cell!r} has no number {spec.k}")
            return float(nums[spec.k].replace(MINUS, "-"))
    raise Missing(f"{spec.file}: no row {' | '.join(spec.row)}")


def value(root, spec):
    if isinstance(spec, (int, float)):
        return spec
    if isinstance(spec, Const):
        return spec.value
    if isinstance(spec, J):
        return walk(load_json(root, spec.file), split_path(spec.path), spec.file)
    if isinstance(spec, MD):
        return md_cell(root, spec)
    if isinstance(spec, Op):
        args = [[value(root, x) for x in a] if isinstance(a, (list, tuple)) else value(root, a)
                for a in spec.args]
        return OPS[spec.name](*args, **spec.kw)
    raise TypeError(spec)


# ---------------------------------------------------------------------------------------------
# Computations (the project's conventions: scope stats, i.e. scipy's and statsmodels')


def flat(xs):
    out = []
    for x in xs:
        out += flat(x) if isinstance(x, list) else [x]
    return out


def median(xs):
    xs = sorted(flat(xs))
    n = len(xs)
    return xs[n // 2] if n % 2 else (xs[n // 2 - 1] + xs[n // 2]) / 2


def holm(ps, index):
    ps = flat(ps)
    order = sorted(range(len(ps)), key=lambda i: ps[i])
    adj, run = [0.0] * len(ps), 0.0
    for rank, i in enumerate(order):
        run = max(run, min(1.0, (len(ps) - rank) * ps[i]))
        adj[i] = run
    return adj[index]


def mw_u(a, b):
    """The first sample's U (ties count a half), as scipy's mannwhitneyu."""
    return sum((x > y) + 0.5 * (x == y) for x in a for y in b)


def mw_p(a, b, alternative):
    """Asymptotic Mann–Whitney p with the tie and continuity corrections (scipy's default
    method for samples this size with ties, and scope stats' `asymptotic`)."""
    n1, n2 = len(a), len(b)
    u = mw_u(a, b)
    allv = sorted(a + b)
    n = n1 + n2
    ties, i = 0.0, 0
    while i < n:
        j = i
        while j + 1 < n and allv[j + 1] == allv[i]:
            j += 1
        t = j - i + 1
        ties += t ** 3 - t
        i = j + 1
    mu = n1 * n2 / 2
    sd = math.sqrt(n1 * n2 / 12 * ((n + 1) - ties / (n * (n - 1))))

    def sf(z):
        return 0.5 * math.erfc(z / math.sqrt(2))

    if alternative == "greater":
        return sf((u - mu - 0.5) / sd)
    if alternative == "less":
        return sf((n1 * n2 - u - mu - 0.5) / sd)
    return min(1.0, 2 * sf((max(u, n1 * n2 - u) - mu - 0.5) / sd))


def cliffs(a, b):
    return sum((x > y) - (x < y) for x in a for y in b) / (len(a) * len(b))


OPS = {
    "ratio": lambda a, b: a / b,
    "diff": lambda a, b: a - b,
    "neg": lambda a: -a,
    "abs": lambda a: abs(a),
    "mul": lambda a, k: a * k,
    "min": lambda xs: min(flat(xs)),
    "max": lambda xs: max(flat(xs)),
    "median": median,
    "count": lambda xs: len(flat(xs)),
    "count_true": lambda xs: sum(1 for x in flat(xs) if x is True),
    "holm": lambda ps, index: holm(ps, index),
    "u": lambda a, b: mw_u(flat(a), flat(b)),
    "mw_p": lambda a, b, alternative: mw_p(flat(a), flat(b), alternative),
    "cliffs": lambda a, b: cliffs(flat(a), flat(b)),
    "paired_diff_median": lambda a, b: median([x - y for x, y in zip(flat(a), flat(b))]),
}

# ---------------------------------------------------------------------------------------------
# Formats


def _m(s):
    return s.replace("-", MINUS)


def p_fmt(p, up=False):
    """The docs' p-values: two significant digits; below 0.001 as 4.6e-4. With up, rounded up
    (for "p ≤ x")."""
    if p <= 0:
        return "0"
    e = math.floor(math.log10(p))
    scale = 10 ** (e - 1)
    m = (math.ceil(p / scale - 1e-9) if up else round(p / scale)) * scale
    if m >= 10 ** (e + 1):
        e += 1
    if p < 0.001:
        mant = m / 10 ** e
        return f"{mant:.1f}e-{-e}"
    return f"{m:.{max(0, 1 - e)}f}"


def fmt(v, f):
    if f == "int":
        return str(int(round(v)))
    if f.startswith("floor"):
        d = int(f[5:])
        return _m(f"{math.floor(v * 10 ** d + 1e-9) / 10 ** d:.{d}f}")
    if f.startswith("ceil"):
        d = int(f[4:])
        return _m(f"{math.ceil(v * 10 ** d - 1e-9) / 10 ** d:.{d}f}")
    if f == "p":
        return p_fmt(v)
    if f == "p_up":
        return p_fmt(v, up=True)
    if f.startswith("pct"):
        return _m(f"{100 * v:.{int(f[3:])}f}")
    if f.startswith("s"):
        s = f"{v:+.{int(f[1:])}f}"
        return "+" + s[1:] if s[0] == "+" else MINUS + s[1:]
    if f.startswith("f"):
        return _m(f"{v:.{int(f[1:])}f}")
    raise ValueError(f)


# ---------------------------------------------------------------------------------------------
# The table: README text -> stats values

Q5 = "docs/robustness-study/q5/fitness/stats.json"
FID1 = "docs/fidelity/stage1/fidelity-stats.json"
FID2A = "docs/fidelity/stage2a/fidelity-stats.json"
FID2B = "docs/fidelity/stage2b/fidelity-stats.json"
FID2C = "docs/fidelity/stage2c/fidelity-stats.json"
FID3 = "docs/fidelity/stage3/fidelity-stats.json"
Q5C = "docs/robustness-study/q5/contrasts.md"
GQ = "docs/generality/quadruped/stats.json"
GR = "docs/generality/rough/stats.json"
Q4 = "docs/robustness-study/q4/stats.json"
AQ2 = "docs/ablations/q2/stats.json"
AQ5 = "docs/ablations/q5/stats.json"
DEC = "docs/ablations/decisive/contrasts.json"
Q1P = "docs/robustness-study/q1/primary.json"
Q1F = "docs/robustness-study/q1/fitness/stats.json"
Q1E = "docs/robustness-study/q1/eval-robustness/summary.json"
Q1G = "docs/robustness-study/q1/groups.json"
Q1D = "docs/robustness-study/q1/distance.json"
Q3 = "docs/robustness-study/q3/contrasts.json"
Q2P = "docs/robustness-study/q2/primary.json"
Q2F = "docs/robustness-study/q2/fitness/stats.json"
Q2B = "docs/robustness-study/q2/fitness-best.json"
Q2V = "docs/robustness-study/q2/vs-q1.json"
P6 = "docs/push-study/primary.json"
P6S = "docs/push-study/secondary.json"
P6R = "docs/push-study/progress.json"
P6B = "docs/push-study/q6b/primary.json"
P6BR = "docs/push-study/q6b/progress.json"
M1 = "docs/qd/m1.json"
M2 = "docs/qd/adapt/m2.json"
QDS = "docs/qd/maps/stats.json"

PAPER_EDGE = Const(0.22, "the paper's +22% final-generation edge over raw, README and docs/results.md")


def med(file, arm, measure="final_generation"):
    return J(file, f"methods[name={arm}].{measure}.median")


def mean(file, arm, measure="final_generation"):
    return J(file, f"methods[name={arm}].{measure}.mean")


def con(file, sel, field):
    return J(file, f"contrasts[{sel}].{field}")


def ci(file, sel, key="median_diff_ci95"):
    return [con(file, sel, f"{key}.estimate"), con(file, sel, f"{key}.lo"), con(file, sel, f"{key}.hi")]


def vals(file, arm, measure="final_values"):
    return J(file, f"methods[name={arm}].{measure}")


def qd_map(arm, field):
    return J(M2, f"per_map.{arm}.*.{field}")


def cell(file, arm, condition, field="median_distance_m"):
    return J(file, f"cells[arm={arm},condition={condition}].{field}")


def h(text, **values):
    """One README text; each value is (spec, format)."""
    return (text, values)


Q5_P = [J(Q5, "comparisons[a=scope,b=raw].final_generation.mann_whitney.p"),
        J(Q5, "comparisons[a=scope,b=raw].best_so_far.mann_whitney.p")]
QUAD_P = [J(GQ, "vs_control[arm=quad-raw].p"), J(GR, "vs_control[arm=rough-raw].p")]
AQ5_P = [Op("mw_p", vals(AQ5, "raw"), vals(AQ5, "scope"), alternative="less"),
         Op("mw_p", vals(AQ5, "raw-sep-cmaes"), vals(AQ5, "scope-sep-cmaes"), alternative="less"),
         Op("mw_p", vals(AQ5, "raw-snes"), vals(AQ5, "scope-snes"), alternative="less")]
Q1_SIG = ["a=scope,b=open-loop,aggregate=R-perturb", "a=scope,b=open-loop,aggregate=R-terrain",
          "a=raw,b=open-loop,aggregate=R-perturb", "a=scope-snes,b=open-loop-snes,aggregate=R-perturb",
          "a=scope-snes,b=open-loop-snes,aggregate=R-terrain",
          "a=raw-snes,b=open-loop-snes,aggregate=R-perturb",
          "a=raw-snes,b=open-loop-snes,aggregate=R-terrain"]
Q1_PUSH = ["a=scope,b=open-loop", "a=raw,b=open-loop", "a=scope-snes,b=open-loop-snes",
           "a=raw-snes,b=open-loop-snes"]
# Friction 12 only: progress.json's other frictions are over friction 12's flat, not their own
# (the study's per-friction table is from the pairs tables, whose minimum, 0.969, is higher).
PUSH_KINDS = ["push-* (pair)", "kick-[124] (pair)"]
QD_ARMS = ["map-open-loop", "map-raw", "map-scope"]

HEADLINES = [
    # --- The fidelity study, stage 1 ---------------------------------------------------------
    h("today's SCOPE is {r}× the authors' mean [{lo}, {hi}] (their value scaled to our 470-step "
      "window) and SCOPE under the release's conventions {rr}× [{rlo}, {rhi}] (their window). The "
      "two arms' difference, {d} m [{dlo}, {dhi}], is not significant (two-sided p = {p} "
      "unadjusted)",
      r=(J(FID1, "arms.scope.ratio"), "f3"), lo=(J(FID1, "arms.scope.ratio_ci[0]"), "f3"),
      hi=(J(FID1, "arms.scope.ratio_ci[1]"), "f3"),
      rr=(J(FID1, "arms.scope-release.ratio"), "f3"),
      rlo=(J(FID1, "arms.scope-release.ratio_ci[0]"), "f3"),
      rhi=(J(FID1, "arms.scope-release.ratio_ci[1]"), "f3"),
      d=(J(FID1, "contrasts[a=scope-release,b=scope].diff_means"), "s2"),
      dlo=(J(FID1, "contrasts[a=scope-release,b=scope].diff_means_ci[0]"), "s2"),
      dhi=(J(FID1, "contrasts[a=scope-release,b=scope].diff_means_ci[1]"), "s2"),
      p=(J(FID1, "contrasts[a=scope-release,b=scope].p"), "p")),
    h("The sign convention alone changes SCOPE by {d} m [{lo}, {hi}] (two-sided p = {p} "
      "unadjusted, n = {n} per arm)",
      d=(J(FID2A, "contrasts[a=scope-sign,b=scope].diff_means"), "s2"),
      lo=(J(FID2A, "contrasts[a=scope-sign,b=scope].diff_means_ci[0]"), "s2"),
      hi=(J(FID2A, "contrasts[a=scope-sign,b=scope].diff_means_ci[1]"), "s2"),
      p=(J(FID2A, "contrasts[a=scope-sign,b=scope].p"), "p"),
      n=(Op("count", J(FID2A, "arms.scope-sign.M")), "int")),
    h("The hand-over window alone changes it by {d} m [{lo}, {hi}] (two-sided p = {p} "
      "unadjusted; the bound over the registered family of six, {b}, is not significant), to "
      "{r}× the authors' mean [{rlo}, {rhi}]; the history layout alone by {hd} m [{hlo}, {hhi}] "
      "(two-sided p = {hp} unadjusted).",
      hd=(J(FID2C, "contrasts[a=scope-history,b=scope].diff_means"), "s2"),
      hlo=(J(FID2C, "contrasts[a=scope-history,b=scope].diff_means_ci[0]"), "s2"),
      hhi=(J(FID2C, "contrasts[a=scope-history,b=scope].diff_means_ci[1]"), "s2"),
      hp=(J(FID2C, "contrasts[a=scope-history,b=scope].p"), "p"),
      d=(J(FID2B, "contrasts[a=scope-window,b=scope].diff_means"), "s2"),
      lo=(J(FID2B, "contrasts[a=scope-window,b=scope].diff_means_ci[0]"), "s2"),
      hi=(J(FID2B, "contrasts[a=scope-window,b=scope].diff_means_ci[1]"), "s2"),
      p=(J(FID2B, "contrasts[a=scope-window,b=scope].p"), "p"),
      b=(J(FID2B, "contrasts[a=scope-window,b=scope].p_bound"), "f2"),
      r=(J(FID2B, "arms.scope-window.ratio"), "f3"),
      rlo=(J(FID2B, "arms.scope-window.ratio_ci[0]"), "f3"),
      rhi=(J(FID2B, "arms.scope-window.ratio_ci[1]"), "f3")),
    h("Raw under the release's conventions is {rr}× the authors' baseline (raw-release vs raw "
      "{d} m [{lo}, {hi}]; the sign alone on raw {sd} m [{slo}, {shi}]); after Holm over the "
      "registered six contrasts, none is significant (smallest Holm p {hp}). The registered "
      "decision rule holds (raw-release's {rr} lies inside SCOPE-release's CI), so `paper` and the "
      "defaults are to adopt the three conventions; a weak test (today's raw, {r}, also lies "
      "inside today's SCOPE CI)",
      rr=(J(FID3, "arms.raw-release.ratio"), "f3"), r=(J(FID3, "arms.raw.ratio"), "f3"),
      d=(J(FID3, "contrasts[a=raw-release,b=raw].diff_means"), "s2"),
      lo=(J(FID3, "contrasts[a=raw-release,b=raw].diff_means_ci[0]"), "s2"),
      hi=(J(FID3, "contrasts[a=raw-release,b=raw].diff_means_ci[1]"), "s2"),
      sd=(J(FID3, "contrasts[a=raw-sign,b=raw].diff_means"), "s2"),
      slo=(J(FID3, "contrasts[a=raw-sign,b=raw].diff_means_ci[0]"), "s2"),
      shi=(J(FID3, "contrasts[a=raw-sign,b=raw].diff_means_ci[1]"), "s2"),
      hp=(Op("min", [J(FID3, f"contrasts[a={a},b={b}].p_holm") for a, b in
                     (("scope-sign", "scope"), ("scope-window", "scope"), ("scope-history", "scope"),
                      ("scope-release", "scope"), ("raw-sign", "raw"), ("raw-release", "raw"))]), "f2")),
    # --- Q5, in the reproduction paragraph --------------------------------------------------
    h("no final-generation edge is detected at n = {n} per arm: medians {s} vs {r} m (SCOPE vs "
      "raw), one-sided p = {p}, and the ratio of medians raw / SCOPE, {ra} [{lo}, {hi}], still "
      "includes the paper's {pe} ({pr} / {ps}, the ratio of its means; it gives no medians).",
      n=(J(Q5, "methods[name=scope].final_generation.n"), "int"),
      s=(med(Q5, "scope"), "f2"), r=(med(Q5, "raw"), "f2"), p=(Q5_P[0], "p"),
      ra=(MD(Q5C, ["raw less than scope", "final"], "ratio of medians [95% CI]", 0), "f3"),
      lo=(MD(Q5C, ["raw less than scope", "final"], "ratio of medians [95% CI]", 1), "f3"),
      hi=(MD(Q5C, ["raw less than scope", "final"], "ratio of medians [95% CI]", 2), "f3"),
      pe=(Op("ratio", J(Q5, "paper.baseline_final[0]"), J(Q5, "paper.scope_final[0]")), "f3"),
      pr=(J(Q5, "paper.baseline_final[0]"), "f2"), ps=(J(Q5, "paper.scope_final[0]"), "f2")),
    h("Raw's mean reaches the paper's baseline ({r}×) and our SCOPE's mean stays at {s}× of the "
      "paper's.",
      r=(Op("ratio", mean(Q5, "raw"), J(Q5, "paper.baseline_final[0]")), "f2"),
      s=(Op("ratio", mean(Q5, "scope"), J(Q5, "paper.scope_final[0]")), "f2")),
    h("Best so far still favours SCOPE, {s} vs {r} m (medians), one-sided p = {p} unadjusted "
      "(Holm over Q5's two contrasts {hp}), ratio {ra} [{lo}, {hi}].",
      s=(med(Q5, "scope", "best_so_far"), "f2"), r=(med(Q5, "raw", "best_so_far"), "f2"),
      p=(Q5_P[1], "p"), hp=(Op("holm", Q5_P, index=1), "p"),
      ra=(MD(Q5C, ["raw less than scope", "best"], "ratio of medians [95% CI]", 0), "f3"),
      lo=(MD(Q5C, ["raw less than scope", "best"], "ratio of medians [95% CI]", 1), "f3"),
      hi=(MD(Q5C, ["raw less than scope", "best"], "ratio of medians [95% CI]", 2), "f3")),
    # --- generality: quadruped, Q4, rough ---------------------------------------------------
    h("Final generation {s} vs {r} m (medians), one-sided p = {p} unadjusted (Holm over the two "
      "worlds {hp}), δ = {d}, n = {n} per arm.",
      s=(med(GQ, "quad-scope"), "f2"), r=(med(GQ, "quad-raw"), "f2"), p=(QUAD_P[0], "p"),
      hp=(Op("holm", QUAD_P, index=0), "p"),
      d=(Op("abs", J(GQ, "vs_control[arm=quad-raw].cliffs_delta")), "f2"),
      n=(J(GQ, "methods[name=quad-scope].runs"), "int")),
    h("an open-loop gait's median is {o} m against SCOPE's {s} m, difference {d} m [{lo}, {hi}], "
      "two-sided p = {p} (Holm over Q4's two tests also {hp}), n = {n} per arm: the CI excludes a "
      "SCOPE lead over open loop as large as its lead over raw ({sr} m), but not one of up to {up} m.",
      o=(med(Q4, "quad-open-loop"), "f2"), s=(med(Q4, "quad-scope"), "f2"),
      d=(J(Q4, "comparisons[a=quad-open-loop,b=quad-scope].final_generation.median_diff.estimate"), "s2"),
      lo=(J(Q4, "comparisons[a=quad-open-loop,b=quad-scope].final_generation.median_diff.lo"), "s2"),
      hi=(J(Q4, "comparisons[a=quad-open-loop,b=quad-scope].final_generation.median_diff.hi"), "s2"),
      p=(J(Q4, "vs_control[arm=quad-open-loop].p"), "p"),
      hp=(J(Q4, "vs_control[arm=quad-open-loop].p_holm"), "p"),
      n=(J(Q4, "methods[name=quad-open-loop].runs"), "int"),
      sr=(J(Q4, "comparisons[a=quad-scope,b=quad-raw].final_generation.median_diff.estimate"), "f2"),
      up=(Op("neg", J(Q4, "comparisons[a=quad-open-loop,b=quad-scope].final_generation.median_diff.lo")), "f2")),
    h("One-sided p = {p} (Holm over the two worlds also {hp})",
      p=(QUAD_P[1], "p"), hp=(Op("holm", QUAD_P, index=1), "p")),
    # --- ablation ---------------------------------------------------------------------------
    h("(the screen, {n} runs per arm, one-sided, Holm p ≥ {hp}): difference of medians against "
      "SCOPE {rp} m [{rpl}, {rph}] for a random projection, {ha} [{hal}, {hah}] for Haar, {pc} "
      "[{pcl}, {pch}] for PCA. Every CI still includes SCOPE {lead} m ahead, more than a +22% edge "
      "(the paper's over raw; {edge} m here).",
      n=(J(AQ2, "methods[name=scope].runs"), "int"),
      hp=(Op("min", [J(AQ2, f"vs_control[arm={a}].p_holm") for a in ("random-projection", "haar", "pca")]), "floor2"),
      rp=(J(AQ2, "vs_control[arm=random-projection].median_diff.estimate"), "s2"),
      rpl=(J(AQ2, "vs_control[arm=random-projection].median_diff.lo"), "s2"),
      rph=(J(AQ2, "vs_control[arm=random-projection].median_diff.hi"), "s2"),
      ha=(J(AQ2, "vs_control[arm=haar].median_diff.estimate"), "s2"),
      hal=(J(AQ2, "vs_control[arm=haar].median_diff.lo"), "s2"),
      hah=(J(AQ2, "vs_control[arm=haar].median_diff.hi"), "s2"),
      pc=(J(AQ2, "vs_control[arm=pca].median_diff.estimate"), "s2"),
      pcl=(J(AQ2, "vs_control[arm=pca].median_diff.lo"), "s2"),
      pch=(J(AQ2, "vs_control[arm=pca].median_diff.hi"), "s2"),
      lead=(Op("neg", Op("max", [J(AQ2, f"vs_control[arm={a}].median_diff.lo") for a in ("random-projection", "haar", "pca")])), "floor1"),
      edge=(Op("mul", med(AQ2, "scope"), PAPER_EDGE), "f1")),
    h("SCOPE beats raw with δ ≈ {d1}–{d2} (one-sided, Holm over the three optimisers p = {h1} "
      "and {h2}, {n} runs per arm).",
      d1=(Op("abs", Op("cliffs", vals(AQ5, "raw-sep-cmaes"), vals(AQ5, "scope-sep-cmaes"))), "f1"),
      d2=(Op("abs", Op("cliffs", vals(AQ5, "raw-snes"), vals(AQ5, "scope-snes"))), "f1"),
      h1=(Op("holm", AQ5_P, index=1), "p"), h2=(Op("holm", AQ5_P, index=2), "p"),
      n=(J(AQ5, "methods[name=raw-snes].runs"), "int")),
    h("medians {o} vs {s} m, difference {d} m [{lo}, {hi}], one-sided p = {p} for the registered "
      "\"open loop less\" (Holm {hp}); the CI excludes a SCOPE edge of the paper's +22% ({edge} m).",
      o=(con(DEC, "a=open-loop,b=scope", "median_a"), "f2"),
      s=(con(DEC, "a=open-loop,b=scope", "median_b"), "f2"),
      d=(ci(DEC, "a=open-loop,b=scope")[0], "s2"), lo=(ci(DEC, "a=open-loop,b=scope")[1], "s2"),
      hi=(ci(DEC, "a=open-loop,b=scope")[2], "s2"), p=(con(DEC, "a=open-loop,b=scope", "p"), "p"),
      hp=(con(DEC, "a=open-loop,b=scope", "p_holm"), "f2"),
      edge=(Op("mul", con(DEC, "a=open-loop,b=scope", "median_b"), PAPER_EDGE), "f1")),
    h("3×9: {b} vs {s} m, {d} [{lo}, {hi}], two-sided p = {p} (Holm {hp}).",
      b=(con(DEC, "a=block-3x9,b=scope", "median_a"), "f2"),
      s=(con(DEC, "a=block-3x9,b=scope", "median_b"), "f2"),
      d=(ci(DEC, "a=block-3x9,b=scope")[0], "s2"), lo=(ci(DEC, "a=block-3x9,b=scope")[1], "s2"),
      hi=(ci(DEC, "a=block-3x9,b=scope")[2], "s2"), p=(con(DEC, "a=block-3x9,b=scope", "p"), "p"),
      hp=(con(DEC, "a=block-3x9,b=scope", "p_holm"), "f2")),
    h("The confirmation on new seeds** ({n} runs × {g} generations, Holm across {k} contrasts)",
      n=(J("docs/ablations/decisive/stats.json", "methods[name=scope].runs"), "int"),
      g=(J("docs/ablations/decisive/stats.json", "methods[name=scope].generations[0]"), "int"),
      k=(Op("count", J(DEC, "contrasts.*.p")), "int")),
    h("(medians {s} vs {r} m, one-sided Holm p = {hp}).",
      s=(con(DEC, "a=raw-snes,b=scope-snes", "median_b"), "f2"),
      r=(con(DEC, "a=raw-snes,b=scope-snes", "median_a"), "f2"),
      hp=(con(DEC, "a=raw-snes,b=scope-snes", "p_holm"), "p")),
    # --- robustness: Q1 ---------------------------------------------------------------------
    h("(Q1: {k} of {n} registered one-sided contrasts, Holm p = {lo} to {hi} across the {n2}, by "
      "{d1}–{d2} points).",
      k=(Op("count_true", J(Q1P, "contrasts.*.reject")), "int"),
      n=(Op("count", J(Q1P, "contrasts.*.p")), "int"), n2=(Op("count", J(Q1P, "contrasts.*.p")), "int"),
      lo=(Op("min", J(Q1P, "contrasts.*.p_holm")), "p"),
      hi=(Op("max", [con(Q1P, s, "p_holm") for s in Q1_SIG]), "p"),
      d1=(Op("min", [con(Q1P, s, "median_diff_ci95.estimate") for s in Q1_SIG]), "pct0"),
      d2=(Op("max", [con(Q1P, s, "median_diff_ci95.estimate") for s in Q1_SIG]), "pct0")),
    h("SCOPE's gaits walk {sf} m from rest against {sb} m best so far in evolution (SCOPE under "
      "SNES {nf} of {nb} m), the open-loop gaits {of} of {ob} m ({onf} of {onb} m under SNES; "
      "medians).",
      sf=(cell(Q1E, "scope", "flat"), "f2"), sb=(med(Q1F, "scope", "best_so_far"), "f2"),
      nf=(cell(Q1E, "scope-snes", "flat"), "f2"), nb=(med(Q1F, "scope-snes", "best_so_far"), "f2"),
      of=(cell(Q1E, "open-loop", "flat"), "f2"), ob=(med(Q1F, "open-loop", "best_so_far"), "f2"),
      onf=(cell(Q1E, "open-loop-snes", "flat"), "f2"),
      onb=(med(Q1F, "open-loop-snes", "best_so_far"), "f2")),
    h("After Holm across the {n} condition groups (exploratory) only {k} differ",
      n=(Op("count", J(Q1G, "contrasts.*.p")), "int"),
      k=(Op("count_true", J(Q1G, "contrasts.*.reject")), "int")),
    h("by {d1}–{d2} m (two-sided Holm p ≤ {hp}, exploratory).",
      d1=(Op("neg", Op("max", J(Q1D, "contrasts.*.median_diff_ci95.estimate"))), "f0"),
      d2=(Op("neg", Op("min", J(Q1D, "contrasts.*.median_diff_ci95.estimate"))), "f0"),
      hp=(Op("max", J(Q1D, "contrasts.*.p_holm")), "p_up")),
    h("SCOPE's and raw's medians on the suite are {s} vs {r} (SSGA) and {ss} vs {rs} (SNES)",
      s=(con(Q1P, "a=scope,aggregate=R-perturb", "median_a"), "f3"),
      r=(con(Q1P, "a=raw,aggregate=R-perturb", "median_a"), "f3"),
      ss=(con(Q1P, "a=scope-snes,aggregate=R-perturb", "median_a"), "f3"),
      rs=(con(Q1P, "a=raw-snes,aggregate=R-perturb", "median_a"), "f3")),
    h("every arm's median genome keeps {lo}–{hi} of its distance.",
      lo=(Op("min", [con(Q1G, f"{s},aggregate=pushes", m) for s in Q1_PUSH for m in ("median_a", "median_b")]), "f3"),
      hi=(Op("max", [con(Q1G, f"{s},aggregate=pushes", m) for s in Q1_PUSH for m in ("median_a", "median_b")]), "f3")),
    # --- robustness: Q3 ---------------------------------------------------------------------
    h("(Q3, one-sided Holm p = {hp}): best so far {n} vs {s} m, ratio of medians {r} [{lo}, {hi}]",
      hp=(con(Q3, "a=scope-snes,measure=best", "p_holm"), "p"),
      n=(con(Q3, "a=scope-snes,measure=best", "median_a"), "f2"),
      s=(con(Q3, "a=scope-snes,measure=best", "median_b"), "f2"),
      r=(ci(Q3, "a=scope-snes,measure=best", "median_ratio_ci95")[0], "f2"),
      lo=(ci(Q3, "a=scope-snes,measure=best", "median_ratio_ci95")[1], "f2"),
      hi=(ci(Q3, "a=scope-snes,measure=best", "median_ratio_ci95")[2], "f2")),
    h("the final-generation ratio is {r} [{lo}, {hi}], and re-evaluated from rest (reset mode) "
      "each run's best genome walks {n} vs {s} m (medians).",
      r=(ci(Q3, "a=scope-snes,measure=final", "median_ratio_ci95")[0], "f2"),
      lo=(ci(Q3, "a=scope-snes,measure=final", "median_ratio_ci95")[1], "f2"),
      hi=(ci(Q3, "a=scope-snes,measure=final", "median_ratio_ci95")[2], "f2"),
      n=(cell(Q1E, "scope-snes", "flat"), "f2"), s=(cell(Q1E, "scope", "flat"), "f2")),
    h("({o} vs {s} m final generation, two-sided Holm p = {hp}).",
      o=(con(Q3, "a=open-loop-snes,measure=final", "median_a"), "f2"),
      s=(con(Q3, "a=open-loop-snes,measure=final", "median_b"), "f2"),
      hp=(con(Q3, "a=open-loop-snes,measure=final", "p_holm"), "p")),
    # --- robustness: Q2 ---------------------------------------------------------------------
    h("more than open loop** ({k} registered one-sided contrasts, none significant after Holm)",
      k=(Op("count", J(Q2P, "contrasts.*.p")), "int")),
    h("SCOPE minus open loop {a} [{al}, {ah}] on the suite and {b} [{bl}, {bh}] on the one-way "
      "terrain grid, intervals that exclude Q1's edges under SNES ({q1a}, {q1b}); raw {c} [{cl}, {ch}] "
      "(one-sided p = {cp} unadjusted, Holm {chp}) and {d} [{dl}, {dh}].",
      **{k: (v, "s3") for k, v in zip(("a", "al", "ah"), ci(Q2P, "a=rand-scope,aggregate=R-perturb"))},
      **{k: (v, "s3") for k, v in zip(("b", "bl", "bh"), ci(Q2P, "a=rand-scope,aggregate=R-terrain"))},
      **{k: (v, "s3") for k, v in zip(("c", "cl", "ch"), ci(Q2P, "a=rand-raw,aggregate=R-perturb"))},
      **{k: (v, "s3") for k, v in zip(("d", "dl", "dh"), ci(Q2P, "a=rand-raw,aggregate=R-terrain"))},
      q1a=(con(Q1P, "a=scope-snes,aggregate=R-perturb", "median_diff_ci95.estimate"), "s3"),
      q1b=(con(Q1P, "a=scope-snes,aggregate=R-terrain", "median_diff_ci95.estimate"), "s3"),
      cp=(con(Q2P, "a=rand-raw,aggregate=R-perturb", "p"), "p"),
      chp=(con(Q2P, "a=rand-raw,aggregate=R-perturb", "p_holm"), "p")),
    h("(best so far {o} m vs {s} SCOPE, {r} raw; two-sided Holm p = {hs} and {hr}).",
      o=(med(Q2F, "rand-open-loop", "best_so_far"), "f2"),
      s=(med(Q2F, "rand-scope", "best_so_far"), "f2"), r=(med(Q2F, "rand-raw", "best_so_far"), "f2"),
      hs=(con(Q2B, "a=rand-scope", "p_holm"), "p"), hr=(con(Q2B, "a=rand-raw", "p_holm"), "p")),
    h("(terrain: {a} vs Q1's {b}, one-sided Holm p = {hp}, exploratory).",
      a=(con(Q2V, "a=rand-open-loop,aggregate=R-terrain", "median_a"), "f3"),
      b=(con(Q2V, "a=rand-open-loop,aggregate=R-terrain", "median_b"), "f3"),
      hp=(con(Q2V, "a=rand-open-loop,aggregate=R-terrain", "p_holm"), "p")),
    # --- robustness: Q5 bullet ---------------------------------------------------------------
    h("At the paper's endpoint (Q5, {g} generations, {n} runs each)",
      g=(J(Q5, "methods[name=scope].generations[0]"), "int"),
      n=(J(Q5, "methods[name=raw].runs"), "int")),
    h("(one-sided p = {p}; raw / SCOPE {ra} [{lo}, {hi}], a CI that includes the paper's {pe}); "
      "best so far SCOPE ahead, one-sided p = {pb} unadjusted (Holm over the two rows {hb}).",
      p=(Q5_P[0], "p"),
      ra=(MD(Q5C, ["raw less than scope", "final"], "ratio of medians [95% CI]", 0), "f3"),
      lo=(MD(Q5C, ["raw less than scope", "final"], "ratio of medians [95% CI]", 1), "f3"),
      hi=(MD(Q5C, ["raw less than scope", "final"], "ratio of medians [95% CI]", 2), "f3"),
      pe=(Op("ratio", J(Q5, "paper.baseline_final[0]"), J(Q5, "paper.scope_final[0]")), "f3"),
      pb=(Q5_P[1], "p"), hb=(Op("holm", Q5_P, index=1), "p")),
    # --- push study: Q6 and Q6b ----------------------------------------------------------------
    h("SCOPE retains {s} against open loop's {o} ({d} [{lo}, {hi}], one-sided Holm p = {hp} across "
      "the {n}), SCOPE under SNES {ss} against {os} ({ds} [{dsl}, {dsh}], Holm {hps}); raw is not "
      "found to (Holm {hr} and {hrs}).",
      s=(con(P6, "a=scope", "median_a"), "f3"), o=(con(P6, "a=scope", "median_b"), "f3"),
      d=(ci(P6, "a=scope")[0], "s3"), lo=(ci(P6, "a=scope")[1], "s3"), hi=(ci(P6, "a=scope")[2], "s3"),
      hp=(con(P6, "a=scope", "p_holm"), "p"), n=(Op("count", J(P6, "contrasts.*.p")), "int"),
      ss=(con(P6, "a=scope-snes", "median_a"), "f3"), os=(con(P6, "a=scope-snes", "median_b"), "f3"),
      ds=(ci(P6, "a=scope-snes")[0], "s3"), dsl=(ci(P6, "a=scope-snes")[1], "s3"),
      dsh=(ci(P6, "a=scope-snes")[2], "s3"), hps=(con(P6, "a=scope-snes", "p_holm"), "p"),
      hr=(con(P6, "a=raw", "p_holm"), "p"), hrs=(con(P6, "a=raw-snes", "p_holm"), "p")),
    h("At friction 1 and 0.5 no contrast is significant (secondary, one-sided, smallest Holm p {hp}), and "
      "every arm's median gait keeps ≥ {m} of its progress under all but the 8 m/s kick.",
      hp=(Op("min", J(P6S, "contrasts.*.p_holm")), "f3"),
      m=(Op("min", [J(f, f"*.{k}.pair_along") for f in (P6R, P6BR) for k in PUSH_KINDS]), "floor2")),
    h("show no such edge (SCOPE {s} vs open loop {o}, {d} [{lo}, {hi}]; raw {r}, {dr} [{drl}, "
      "{drh}]; one-sided Holm p = {hp} for both).",
      s=(con(P6B, "a=rand-scope", "median_a"), "f3"), o=(con(P6B, "a=rand-scope", "median_b"), "f3"),
      d=(ci(P6B, "a=rand-scope")[0], "s3"), lo=(ci(P6B, "a=rand-scope")[1], "s3"),
      hi=(ci(P6B, "a=rand-scope")[2], "s3"), r=(con(P6B, "a=rand-raw", "median_a"), "f3"),
      dr=(ci(P6B, "a=rand-raw")[0], "s3"), drl=(ci(P6B, "a=rand-raw")[1], "s3"),
      drh=(ci(P6B, "a=rand-raw")[2], "s3"),
      hp=(Op("max", [con(P6B, "a=rand-scope", "p_holm"), con(P6B, "a=rand-raw", "p_holm")]), "p")),
    h("their open-loop baseline retains more ({b} vs {a}).",
      b=(con(P6B, "a=rand-scope", "median_b"), "f3"), a=(con(P6, "a=scope-snes", "median_b"), "f3")),
    # --- gait maps -------------------------------------------------------------------------------
    h("(n = {n} maps per arm; none of the {k} contrasts significant after Holm)",
      n=(J(QDS, "methods[name=map-scope].runs"), "int"),
      k=(Op("count", J(M1, "contrasts.*.p")), "int")),
    h("Open loop / SCOPE: QD score ratio of medians {q} [{ql}, {qh}], coverage {c} [{cl}, {ch}] "
      "(two-sided). Raw / SCOPE: {rq} [{rql}, {rqh}] and {rc} [{rcl}, {rch}], one-sided p = {p1} "
      "and {p2} unadjusted, Holm {h1} and {h2}. Median coverage is {lo}–{hi}% of 15 625 cells",
      **{k: (v, "f3") for k, v in zip(("q", "ql", "qh"), ci(M1, "a=map-open-loop,measure=qd_score", "median_ratio_ci95"))},
      **{k: (v, "f3") for k, v in zip(("c", "cl", "ch"), ci(M1, "a=map-open-loop,measure=coverage", "median_ratio_ci95"))},
      **{k: (v, "f3") for k, v in zip(("rq", "rql", "rqh"), ci(M1, "a=map-raw,measure=qd_score", "median_ratio_ci95"))},
      **{k: (v, "f3") for k, v in zip(("rc", "rcl", "rch"), ci(M1, "a=map-raw,measure=coverage", "median_ratio_ci95"))},
      p1=(con(M1, "a=map-raw,measure=qd_score", "p"), "p"), p2=(con(M1, "a=map-raw,measure=coverage", "p"), "p"),
      h1=(con(M1, "a=map-raw,measure=qd_score", "p_holm"), "p"),
      h2=(con(M1, "a=map-raw,measure=coverage", "p_holm"), "p"),
      lo=(Op("min", [J(QDS, f"qd.arms[name={a}].final_summary[1].median") for a in QD_ARMS]), "pct0"),
      hi=(Op("max", [J(QDS, f"qd.arms[name={a}].final_summary[1].median") for a in QD_ARMS]), "pct0")),
    h("(one-sided Holm p = {hp} in each arm), in {t1}–{t2} trials, but its first trial is the map's "
      "best elite, which alone beats random elites on most maps (U = {u1}, {u2} and {u3} of 100).",
      hp=(Op("max", [J(M2, f"tests[contrast={a}: ITE > random].p_holm") for a in QD_ARMS]), "p"),
      t1=(Op("min", [J(M2, f"medians_over_maps.{a}.trials_used") for a in QD_ARMS]), "f0"),
      t2=(Op("max", [J(M2, f"medians_over_maps.{a}.trials_used") for a in QD_ARMS]), "f0"),
      u1=(Op("u", qd_map("map-open-loop", "map_best"), qd_map("map-open-loop", "random")), "int"),
      u2=(Op("u", qd_map("map-raw", "map_best"), qd_map("map-raw", "random")), "int"),
      u3=(Op("u", qd_map("map-scope", "map_best"), qd_map("map-scope", "random")), "int")),
    h("medians per map {g1}, {g2} and {g3} m for the open-loop, raw and SCOPE maps (ITE vs the "
      "elite U = {u1}, {u2} and {u3} of 100; two-sided p = {p1}, {p2} and {p3} unadjusted).",
      **{f"g{i}": (Op("paired_diff_median", qd_map(a, "ite"), qd_map(a, "map_best")), "f2")
         for i, a in enumerate(QD_ARMS, 1)},
      **{f"u{i}": (J(M2, f"secondary_tests[contrast={a}: ITE vs map_best].u"), "int")
         for i, a in enumerate(QD_ARMS, 1)},
      **{f"p{i}": (J(M2, f"secondary_tests[contrast={a}: ITE vs map_best].p"), "p")
         for i, a in enumerate(QD_ARMS, 1)}),
    h("(ITE {o} m [{ol}, {oh}] for open loop, {r} m [{rl}, {rh}] for raw; two-sided Holm {ho} and "
      "{hr}).",
      o=(J(M2, "tests[contrast=map-open-loop vs map-scope: ITE].median_diff_ci95.estimate"), "s2"),
      ol=(J(M2, "tests[contrast=map-open-loop vs map-scope: ITE].median_diff_ci95.lo"), "s2"),
      oh=(J(M2, "tests[contrast=map-open-loop vs map-scope: ITE].median_diff_ci95.hi"), "s2"),
      r=(J(M2, "tests[contrast=map-raw vs map-scope: ITE].median_diff_ci95.estimate"), "s2"),
      rl=(J(M2, "tests[contrast=map-raw vs map-scope: ITE].median_diff_ci95.lo"), "s2"),
      rh=(J(M2, "tests[contrast=map-raw vs map-scope: ITE].median_diff_ci95.hi"), "s2"),
      ho=(J(M2, "tests[contrast=map-open-loop vs map-scope: ITE].p_holm"), "p"),
      hr=(J(M2, "tests[contrast=map-raw vs map-scope: ITE].p_holm"), "p")),
    h("({s1}–{s2} m against {i1}–{i2} m; two-sided p = {p1}, {p2} and {p3} unadjusted).",
      s1=(Op("min", [J(M2, f"medians_over_maps.{a}.scratch") for a in QD_ARMS]), "f1"),
      s2=(Op("max", [J(M2, f"medians_over_maps.{a}.scratch") for a in QD_ARMS]), "f1"),
      i1=(Op("min", [J(M2, f"medians_over_maps.{a}.ite") for a in QD_ARMS]), "f1"),
      i2=(Op("max", [J(M2, f"medians_over_maps.{a}.ite") for a in QD_ARMS]), "f1"),
      **{f"p{i}": (J(M2, f"secondary_tests[contrast={a}: ITE vs scratch].p"), "p")
         for i, a in enumerate(QD_ARMS, 1)}),
]


# ---------------------------------------------------------------------------------------------
# The check

NUM = r"([-+\u2212]?\d+(?:\.\d+)?(?:e-\d+)?)"


def normalise(text):
    return re.sub(r"\s+", " ", text)


def placeholders(template):
    return re.findall(r"\{(\w+)\}", template)


def render(template, formatted):
    return template.format(**formatted)


def pattern(template):
    parts = re.split(r"\{\w+\}", template)
    return NUM.join(re.escape(p) for p in parts)


def check(root, readme_text, headlines=HEADLINES, name="README.md"):
    """The mismatch lines (empty if every headline holds); `name` is the README's, for them."""
    text = normalise(readme_text)
    out = []
    for template, specs in headlines:
        template = normalise(template)
        keys = placeholders(template)
        formatted, raw = {}, {}
        try:
            for key in keys:
                spec, f = specs[key]
                raw[key] = value(root, spec)
                formatted[key] = fmt(raw[key], f)
        except Missing as e:
            out.append(f"{name} text {template!r}: its stats value is gone: {e}")
            continue
        rendered = render(template, formatted)
        if rendered in text:
            continue
        m = re.search(pattern(template), text)
        if not m:
            files = sorted({s for key in keys for s in specs[key][0].sources()})
            out.append(f"{name} no longer contains {rendered!r} (the numbers from {', '.join(files)})")
            continue
        found = m.group(0)
        for key, got in zip(keys, m.groups()):
            if got != formatted[key]:
                spec, _ = specs[key]
                out.append(f"{name} {found!r}: {key} is {got}, the stats give "
                           f"{formatted[key]} ({spec.describe()} = {raw[key]!r})")
    return out


def all_sources():
    out = set()
    for _, specs in HEADLINES:
        for spec, _ in specs.values():
            out.update(spec.sources())
    return sorted(out)


def main(argv=None):
    here = Path(__file__).resolve().parent.parent
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", type=Path, default=here)
    ap.add_argument("--readme", type=Path)
    ap.add_argument("--list", action="store_true", help="print every rendered text and its sources")
    ap.add_argument("--sources", action="store_true", help="print the stats files the table reads")
    a = ap.parse_args(argv)
    root = a.root.resolve()
    if a.sources:
        print("\n".join(all_sources()))
        return 0
    if a.list:
        for template, specs in HEADLINES:
            template = normalise(template)
            try:
                formatted = {n: fmt(value(root, specs[n][0]), specs[n][1]) for n in placeholders(template)}
                print(render(template, formatted))
            except Missing as e:
                print(f"{template}  [missing: {e}]")
            for n in placeholders(template):
                print(f"    {n}: {specs[n][0].describe()} ({specs[n][1]})")
        return 0
    readme = a.readme or root / "README.md"
    problems = check(root, readme.read_text(), name=readme.name)
    for line in problems:
        print(line)
    n = sum(len(placeholders(t)) for t, _ in HEADLINES)
    if problems:
        print(f"{len(problems)} mismatch(es) in {readme}", file=sys.stderr)
        return 1
    print(f"ok: {len(HEADLINES)} README texts, {n} numbers, match {len(all_sources())} stats files",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
