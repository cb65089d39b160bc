"""Reading run folders into one pyarrow table: the table ``scope export`` writes.

The table is built in Rust (the ``scope-table`` crate, which ``scope export`` also uses) and
handed to pyarrow through the Arrow C stream interface: no Python object per row, no copy.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import Union

import pyarrow as pa

from . import _scope

#: The seven columns every table starts with, in order (as ``scope export``).
FIXED_COLUMNS = ["arm", "run", "seed", "generation", "individual", "evaluation", "fitness"]


def load_runs(path: Union[str, os.PathLike]) -> pa.Table:
    """Every evaluation under ``path`` as one pyarrow table: the table ``scope export`` writes.

    ``path`` is a run folder (``scope evolve --out r1``, or one ``run-<i>`` of a tree), an arm
    folder (its ``run-<i>/`` folders) or a run tree ``DIR/<arm>/run-<i>/`` (as ``scope
    compare`` and ``scope experiment run`` write it). A run folder named ``run-<i>`` takes its
    arm from its parent's name; any other run folder is its own arm, run 0.

    Columns ``arm`` (string), ``run`` (uint32), ``seed`` (uint64, null if unknown),
    ``generation``, ``individual``, ``evaluation`` (uint64; the row number within the run if
    the CSV has none), ``fitness`` (float64, the CSV's ``DistanceDifference``), then every
    other column of ``evaluations.csv`` under its name (``csv_``-prefixed if it is one of those
    seven), typed over all runs: bool for ``tipped_over`` (0/1 in the CSV), else int64 if
    every non-empty value is an integer, float64 if every
    one is a number, else string; empty cells are null. One record batch per run.

    Unfinished runs give their rows so far. Unreadable runs are skipped with a
    ``UserWarning`` each (as ``scope export`` warns); a ``ValueError`` only if nothing at all is
    readable or ``path`` is not a folder.
    """
    root = Path(path)
    if not root.is_dir():
        raise ValueError(f"{root}: not a folder")
    table, skipped, notes = _scope._load_runs(os.fspath(root))
    for folder, why in skipped:
        warnings.warn(f"load_runs: skipped {folder}: {why}", UserWarning, stacklevel=2)
    for note in notes:
        warnings.warn(f"load_runs: {note}", UserWarning, stacklevel=2)
    return table
