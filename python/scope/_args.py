"""Checks of the Python layer's arguments, so that a bad one is a ``ValueError`` or
``TypeError`` naming it, its value and what is allowed.

The extension takes unsigned integers (``usize``/``u64``); PyO3 turns a negative one into an
``OverflowError`` that names nothing, and ``json`` says "Out of range float values are not
JSON compliant" of a NaN anywhere in a config override. These checks run first and say which.
"""

from __future__ import annotations

import math
import operator
from typing import Any, Mapping, Optional

U64_MAX = 2**64 - 1


def integer(name: str, value: Any, lo: int = 0, hi: int = U64_MAX, allowed: Optional[str] = None) -> int:
    """``value`` as a Python int in ``lo..=hi``. Anything with ``__index__`` (a numpy integer)
    counts; a bool or a float does not (``seed=1.5`` is a mistake, not a seed)."""
    if isinstance(value, bool) or not hasattr(type(value), "__index__"):
        raise TypeError(f"{name}: an integer, not {type(value).__name__} ({value!r})")
    i = operator.index(value)
    if not lo <= i <= hi:
        raise ValueError(f"{name} = {i}: allowed {allowed or f'{lo} to {hi}'}")
    return i


def seed(name: str, value: Any) -> Optional[int]:
    """A seed: None, or an integer in 0..=2^64-1."""
    if value is None:
        return None
    return integer(name, value, 0, U64_MAX, "0 to 2^64 - 1")


def jobs(value: Any) -> Optional[int]:
    """Threads: a positive integer, or None or -1 for every core (joblib's convention)."""
    if value is None:
        return None
    i = integer("jobs", value, -1, 2**32 - 1, "a positive number of threads, or -1 (or None) for every core")
    if i == 0:
        raise ValueError("jobs = 0: allowed a positive number of threads, or -1 (or None) for every core")
    return None if i == -1 else i


def plain(value: Any, path: str) -> Any:
    """``value`` (a config override) as JSON-ready Python data: numpy scalars become Python
    numbers, tuples lists; a NaN or an infinity, or a value of no TOML type, is an error naming
    its place in the override (``overrides: sim.push.force_n = nan: ...``)."""
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise TypeError(f"overrides: {path + '.' if path else ''}{k!r}: a table's keys are strings")
            out[k] = plain(v, f"{path}.{k}" if path else k)
        return out
    if isinstance(value, (list, tuple)):
        return [plain(v, f"{path}[{i}]") for i, v in enumerate(value)]
    if type(value).__module__ == "numpy" and getattr(value, "ndim", 0) > 0:  # an ndarray: a list
        return plain(value.tolist(), path)
    if isinstance(value, (str, bool)):
        return value
    # numpy scalars (np.float64, np.int32, np.bool_) → the Python number they hold.
    item = getattr(value, "item", None)
    if item is not None and type(value).__module__ == "numpy" and getattr(value, "ndim", None) == 0:
        value = item()
        if isinstance(value, bool):
            return value
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"overrides: {path} = {value}: not a finite number")
        return value
    raise TypeError(f"overrides: {path}: {type(value).__name__} is not a config value (a number, string, bool, list or table)")


def float64(name: str, value: Any) -> Any:
    """``value`` as a float64 numpy array: float64 as it is, float16/float32 and integer arrays
    upcast (exactly for floats and for integers up to 2^53), anything else (bool, complex, strings,
    objects, float128) a ``TypeError`` naming ``name`` and its dtype."""
    import numpy as np

    a = np.asarray(value)
    if a.dtype == np.float64:
        return a
    if a.dtype.kind in "iu" or (a.dtype.kind == "f" and a.dtype.itemsize < 8):
        return a.astype(np.float64)
    raise TypeError(f"{name}: dtype {a.dtype}, need float64 (or a float32/float16/integer array, upcast to float64)")
