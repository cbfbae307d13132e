"""The one exception type for bad input, and the checks that raise it.

Every message is one line naming the field, the value and what is allowed, e.g.
``vehicle.mass_kg = -3.0 is not allowed: must be > 0``.
"""

import math

import numpy as np


class InputError(ValueError):
    """Bad input: names the field, the value and what is allowed."""

    def __init__(self, field: str, value, allowed: str, *, message: str | None = None):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(message or f"{field} = {_show(value)} is not allowed: {allowed}")

    def __reduce__(self):
        # picklable, so that an error raised in a worker process reaches the caller unchanged
        return (_rebuild, (type(self), self.field, self.value, self.allowed, str(self)))


def _rebuild(cls, field, value, allowed, message):
    return cls(field, value, allowed, message=message)


def _show(value) -> str:
    if isinstance(value, np.ndarray):
        return f"array of shape {value.shape}"
    if isinstance(value, np.generic):
        value = value.item()
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def positive(field: str, value) -> float:
    """Return ``value`` as float if it is finite and > 0, else raise :class:`InputError`."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(field, value, "must be a number > 0") from None
    if not math.isfinite(v) or v <= 0.0:
        raise InputError(field, value, "must be a finite number > 0")
    return v


def in_range(field: str, value, lo: float, hi: float, *, lo_open=False, hi_open=False) -> float:
    """Return ``value`` as float if it lies in the interval, else raise :class:`InputError`."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(field, value, f"must be a number in {_interval(lo, hi, lo_open, hi_open)}") from None
    bad = (not math.isfinite(v) or v < lo or v > hi or (lo_open and v == lo)
           or (hi_open and v == hi))
    if bad:
        raise InputError(field, value, f"must be in {_interval(lo, hi, lo_open, hi_open)}")
    return v


def _interval(lo, hi, lo_open, hi_open) -> str:
    return f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def finite_array(field: str, value, *, ndim: int | None = None, min_len: int = 1) -> np.ndarray:
    """Return ``value`` as a float64 array if every entry is finite, else raise :class:`InputError`."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(field, value, "must be an array of numbers") from None
    if ndim is not None and a.ndim != ndim:
        raise InputError(field, value, f"must be a {ndim}-D array, got {a.ndim}-D")
    if a.size < min_len:
        raise InputError(field, value, f"must hold at least {min_len} value(s)")
    if not np.all(np.isfinite(a)):
        bad = np.flatnonzero(~np.isfinite(a.ravel()))[0]
        raise InputError(f"{field}[{bad}]", a.ravel()[bad], "must be finite (no NaN or infinity)")
    return a


def increasing(field: str, value) -> np.ndarray:
    """Return ``value`` as a 1-D float array if strictly increasing, else raise :class:`InputError`."""
    a = finite_array(field, value, ndim=1)
    if a.size > 1 and not np.all(np.diff(a) > 0):
        i = int(np.flatnonzero(np.diff(a) <= 0)[0])
        raise InputError(f"{field}[{i + 1}]", float(a[i + 1]),
                         f"axis must be strictly increasing (previous value {a[i]:g})")
    return a
