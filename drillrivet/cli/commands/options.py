"""Argparse value types of the CLI options: the parser refuses a bad value (exit 2, one line
naming the option), before any work starts.

>>> nonneg_int("7"), positive_float("0.01"), probability("1e-3")
(7, 0.01, 0.001)
>>> try:
...     nonneg_int("-1")
... except Exception as exc:
...     print(exc)
must be a non-negative integer, got '-1'
"""

from __future__ import annotations

import argparse
import math

#: the largest magnitude a numeric option accepts (as in input files, see drillrivet.io.strict)
MAX_ABS = 1e12

__all__ = ["nonneg_int", "positive_int", "int_between", "finite_float", "positive_float",
           "nonneg_float", "probability", "MAX_ABS", "MAX_SAMPLES"]

#: the most targets a sampling command (check, crosscheck) draws: its memory and time bound
MAX_SAMPLES = 100_000


def _int(text: str, what: str, lo: int) -> int:
    try:
        v = int(text, 10)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
    if v < lo or v > 2**63 - 1:
        raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
    return v


def nonneg_int(text: str) -> int:
    """An integer >= 0 (a random seed)."""
    return _int(text, "a non-negative integer", 0)


def positive_int(text: str) -> int:
    """An integer >= 1 (a sample count)."""
    return _int(text, "a positive integer", 1)


def int_between(lo: int, hi: int):
    """An argparse type: an integer in [lo, hi]; the message says the bound.

    >>> int_between(1000, 100000)("5000")
    5000
    >>> try:
    ...     int_between(1000, 100000)("100000000")
    ... except Exception as exc:
    ...     print(exc)
    must be at most 100000, got '100000000'
    """
    def parse(text: str) -> int:
        v = _int(text, "a positive integer" if lo == 1 else "an integer", 1 if lo == 1 else -(2**63))
        if v < lo:
            raise argparse.ArgumentTypeError(f"must be at least {lo}, got {text!r}")
        if v > hi:
            raise argparse.ArgumentTypeError(f"must be at most {hi}, got {text!r}")
        return v
    parse.__name__ = f"int_between_{lo}_{hi}"
    return parse


def finite_float(text: str) -> float:
    """A finite number within +-1e12."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    if abs(v) > MAX_ABS:
        raise argparse.ArgumentTypeError(f"is too large: {text!r} (|value| > {MAX_ABS:g})")
    return v


def positive_float(text: str) -> float:
    """A finite number > 0 (a reading noise in mm: 0 would claim perfect readings)."""
    v = finite_float(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return v


def nonneg_float(text: str) -> float:
    """A finite number >= 0."""
    v = finite_float(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return v


def probability(text: str) -> float:
    """A probability strictly between 0 and 1."""
    v = finite_float(text)
    if not 0 < v < 1:
        raise argparse.ArgumentTypeError(f"must be in (0, 1), got {text!r}")
    return v
