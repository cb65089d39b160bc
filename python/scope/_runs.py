"""Reading a run tree into one pyarrow table: the table ``scope export`` writes.

Plain Python over the run folders' files (``evaluations.csv``, ``summary.json``,
``config.toml``), so the extension does not carry Parquet code; the tests check it against
``scope export``'s Parquet output, column for column.
"""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path
from typing import List, Optional, Tuple, Union

import pyarrow as pa

#: The seven columns every table starts with, in order (as ``scope export``).
FIXED_COLUMNS = ["arm", "run", "seed", "generation", "individual", "evaluation", "fitness"]

_EMPTY, _INT, _FLOAT, _TEXT = 0, 1, 2, 3


def _kind(v: str) -> int:
    if v == "":
        return _EMPTY
    try:
        int(v)
        return _INT
    except ValueError:
        pass
    try:
        float(v)
        return _FLOAT
    except ValueError:
        return _TEXT


def _run_seed(d: Path) -> Optional[int]:
    try:
        with open(d / "summary.json") as f:
            s = json.load(f).get("seed")
        if isinstance(s, int) and s >= 0:
            return s
    except (OSError, ValueError):
        pass
    try:
        try:
            import tomllib  # Python >= 3.11
        except ImportError:  # pragma: no cover
            tomllib = None
        if tomllib is not None:
            with open(d / "config.toml", "rb") as f:
                s = tomllib.load(f).get("run", {}).get("seed")
            if isinstance(s, int) and s >= 0:
                return s
    except (OSError, ValueError):
        pass
    return None


def _runs(root: Path) -> List[Tuple[str, int, Path]]:
    out = []
    for arm in sorted(os.listdir(root)):
        adir = root / arm
        if not adir.is_dir():
            continue
        runs = []
        for name in os.listdir(adir):
            if name.startswith("run-") and (adir / name).is_dir():
                try:
                    i = int(name[4:])
                except ValueError:
                    continue
                if 0 <= i < 2**32 and name[4:].isdigit():
                    runs.append((i, adir / name))
        out.extend((arm, i, p) for i, p in sorted(runs))
    return out


def _scan(path: Path):
    """(header, rows) of a run's evaluations.csv up to its last complete line, or why not."""
    try:
        data = (path / "evaluations.csv").read_bytes()
    except OSError as e:
        return f"evaluations.csv unreadable: {e}"
    text = data.decode("utf-8", errors="replace")
    complete = text[: text.rfind("\n") + 1] if "\n" in text else ""
    reader = csv.reader(io.StringIO(text))
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        return "evaluations.csv header unreadable: empty file"
    if len(set(header)) != len(header):
        return "evaluations.csv has a column twice"
    for need in ("Generation", "Individual", "DistanceDifference"):
        if need not in header:
            return f"evaluations.csv has no {need} column"
    rows = []
    n_complete = max(complete.count("\n") - 1, 0)
    for k, r in enumerate(reader):
        r = [v.strip() for v in r]
        ok = len(r) == len(header)
        if ok:
            rec = dict(zip(header, r))
            try:
                for c in ("Generation", "Individual") + (("evaluation",) if "evaluation" in header else ()):
                    if int(rec[c]) < 0 or not rec[c].lstrip("+").isdigit():
                        raise ValueError
                float(rec["DistanceDifference"])
            except ValueError:
                ok = False
        if not ok:
            if k >= n_complete:  # the incomplete last line of a run still writing
                break
            return f"evaluations.csv line {k + 2}: bad row"
        rows.append(r)
    if not rows:
        return "evaluations.csv has no rows yet"
    return header, rows


def load_runs(path: Union[str, os.PathLike]) -> pa.Table:
    """Every evaluation of every run of the tree ``path`` (``DIR/<arm>/run-<i>/``, as ``scope
    compare`` and ``scope experiment run`` write it) as one pyarrow table: the table ``scope
    export`` writes. Columns ``arm`` (string), ``run`` (uint32), ``seed`` (uint64, null if
    unknown), ``generation``, ``individual``, ``evaluation`` (uint64; the row number within the
    run if the CSV has none), ``fitness`` (float64, the CSV's ``DistanceDifference``), then
    every other column of ``evaluations.csv`` under its name (``csv_``-prefixed if it is one
    of those seven), typed over all runs: int64 if every non-empty value is an integer, float64
    if every one is a number, else string; empty cells are null. Unfinished runs give their
    rows so far; unreadable ones are skipped (a ``ValueError`` only if nothing is readable).
    """
    root = Path(path)
    if not root.is_dir():
        raise ValueError(f"{root}: not a folder")
    scanned = []
    skipped = []
    names: List[str] = []
    kinds: List[int] = []
    for arm, run, d in _runs(root):
        s = _scan(d)
        if isinstance(s, str):
            skipped.append((d, s))
            continue
        header, rows = s
        fixed = {"Generation", "Individual", "DistanceDifference", "evaluation"}
        extras = []
        for c, h in enumerate(header):
            if h in fixed:
                continue
            name = f"csv_{h}" if h in FIXED_COLUMNS else h
            k = max((_kind(r[c]) for r in rows), default=_EMPTY)
            if name in names:
                i = names.index(name)
                kinds[i] = max(kinds[i], k)
            else:
                names.append(name)
                kinds.append(k)
            extras.append((c, names.index(name)))
        scanned.append((arm, run, _run_seed(d), header, rows, extras))
    if not scanned:
        why = skipped[0][1] if skipped else "no run-<i> folder under any arm folder"
        raise ValueError(f"{root}: nothing to load ({why})")
    types = [pa.int64() if k == _INT else pa.float64() if k == _FLOAT else pa.string() for k in kinds]
    cols = {n: [] for n in FIXED_COLUMNS}
    extra_cols: List[list] = [[] for _ in names]
    for arm, run, seed, header, rows, extras in scanned:
        g, i, f = header.index("Generation"), header.index("Individual"), header.index("DistanceDifference")
        e = header.index("evaluation") if "evaluation" in header else None
        present = {slot: c for c, slot in extras}
        for k, r in enumerate(rows):
            cols["arm"].append(arm)
            cols["run"].append(run)
            cols["seed"].append(seed)
            cols["generation"].append(int(r[g]))
            cols["individual"].append(int(r[i]))
            cols["evaluation"].append(int(r[e]) if e is not None else k + 1)
            cols["fitness"].append(float(r[f]))
            for slot, t in enumerate(types):
                c = present.get(slot)
                v = r[c] if c is not None else ""
                if v == "":
                    extra_cols[slot].append(None)
                elif t == pa.int64():
                    extra_cols[slot].append(int(v))
                elif t == pa.float64():
                    extra_cols[slot].append(float(v))
                else:
                    extra_cols[slot].append(v)
    fields = [
        pa.field("arm", pa.string(), False),
        pa.field("run", pa.uint32(), False),
        pa.field("seed", pa.uint64(), True),
        pa.field("generation", pa.uint64(), False),
        pa.field("individual", pa.uint64(), False),
        pa.field("evaluation", pa.uint64(), False),
        pa.field("fitness", pa.float64(), False),
    ] + [pa.field(n, t, True) for n, t in zip(names, types)]
    arrays = [pa.array(cols[n], type=fl.type) for n, fl in zip(FIXED_COLUMNS, fields)]
    arrays += [pa.array(v, type=t) for v, t in zip(extra_cols, types)]
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields))
