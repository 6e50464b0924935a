"""Strict reading of input files (imports only :mod:`drillrivet.foundation.errors` and its YAML
half, :mod:`drillrivet.io.strict_yaml`).

Every reader of drillrivet goes through these functions, so every file is held to the same
rules and every defect is a :class:`~drillrivet.foundation.errors.InputFileError` naming the file and the
line (and the byte, the key or the field where that is what is wrong):

- text is UTF-8 (a leading byte-order mark is dropped); an undecodable byte names its line
  and its offset in the file;
- YAML is read with safe tags only, and only ``true``/``false`` are booleans (not YAML 1.1's
  ``on``/``off``/``yes``/``no``);
- JSON and YAML mappings must not repeat a key (the last one would silently win); the
  message names the key and the line of its second occurrence;
- JSON has no ``NaN``/``Infinity``; integers too long to parse are refused;
- a number must be finite as a float and within :data:`MAX_ABS` (a 400-digit integer or
  1e200 is refused: no machine reaches it and arithmetic on it overflows);
- a file is a regular file (a device such as ``/dev/zero`` or a directory is refused before
  any byte is read; batch readers may also allow a named pipe) of at most
  :data:`MAX_FILE_BYTES` bytes;
- YAML aliases may not expand to more than :data:`MAX_YAML_NODES` nodes (a 1 KB "billion
  laughs" file is refused while it is composed, before any value is built); YAML's rules are
  :mod:`drillrivet.io.strict_yaml`'s (:func:`load_yaml`, re-exported here: the one reader).

Example
-------
>>> load_json('{"X": 1, "B": 2.5}', "axes.json")
{'X': 1, 'B': 2.5}
>>> try:
...     load_json('{"X": 1,\\n "X": 2}', "axes.json")
... except Exception as exc:
...     print(exc)
axes.json, line 2: duplicate key 'X' (first given at line 1)
>>> number_problem(10 ** 400), number_problem(1e200), number_problem(3.0)
('1e+400 is too large (|value| > 1e+12)', '1e+200 is too large (|value| > 1e+12)', None)
"""

from __future__ import annotations

import json
import math
import os
import re
import stat
from typing import Any

from drillrivet.foundation.errors import InputFileError
from drillrivet.io.strict_yaml import MAX_YAML_NODES, DuplicateKeyError, load_yaml

__all__ = ["MAX_ABS", "MAX_FIELD_CHARS", "MAX_FILE_BYTES", "MAX_YAML_NODES", "read_text",
           "read_bytes", "open_input", "decode", "load_json", "load_yaml", "number_problem",
           "csv_number", "DuplicateKeyError"]

#: the largest magnitude of a number in any input (mm, degrees, mm of noise...): 1e12 mm is
#: 10^6 km; squares and sums of squares of such values stay far from overflow
MAX_ABS = 1e12
#: the longest field of a CSV file (Python's csv module refuses longer ones)
MAX_FIELD_CHARS = 131072
#: the largest description, rig, URDF, JSON or PRINTED file read whole (batch files stream)
MAX_FILE_BYTES = 64 * 1024 * 1024


def _line_of(data, offset: int) -> int:
    """1-based line of a character (str) or byte (bytes) offset."""
    nl = b"\n" if isinstance(data, (bytes, bytearray)) else "\n"
    return data.count(nl, 0, offset) + 1


def decode(raw: bytes, path: str) -> str:
    """UTF-8 text of a file's bytes; an undecodable byte names its line and offset."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        bad = raw[exc.start:exc.start + 1]
        raise InputFileError(path, f"not UTF-8 text: byte 0x{bad.hex()} ({exc.reason})",
                             _line_of(raw, exc.start), byte=exc.start) from None
    if text.startswith("\ufeff"):
        text = text[1:]
    if "\x00" in text:
        i = text.index("\x00")
        raise InputFileError(path, "a NUL character: not a text file", _line_of(text, i))
    return text


def open_input(path, *, fifo: bool = False):
    """A binary file object of an input file: a regular file (or, with ``fifo``, a named
    pipe); a device, a directory or a socket is an InputFileError before any byte is read.

    A named pipe that is allowed is opened as ``cat`` opens it (waiting for its writer);
    anything else is opened without blocking (a refused pipe does not hang the open), then
    checked with ``fstat`` on the open descriptor (no race with a rename).
    """
    path = str(path)
    try:
        fifo_now = fifo and stat.S_ISFIFO(os.stat(path).st_mode)
    except OSError:
        fifo_now = False                # open() names the error
    flags = os.O_RDONLY | getattr(os, "O_CLOEXEC", 0) | (0 if fifo_now else getattr(os, "O_NONBLOCK", 0))
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        raise InputFileError(path, f"cannot read: {exc.strerror or exc}") from None
    if fifo and not fifo_now and stat.S_ISFIFO(os.fstat(fd).st_mode):
        os.close(fd)                    # it became a pipe after the stat: open it as a pipe
        return open_input(path, fifo=True)
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise InputFileError(path, "cannot read: it is a directory")
        if not (stat.S_ISREG(mode) or (fifo and stat.S_ISFIFO(mode))):
            kind = "a named pipe" if stat.S_ISFIFO(mode) else "a device, a socket or another special file"
            raise InputFileError(path, f"not a regular file ({kind})")
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_bytes(path, *, max_bytes: int | None = None) -> bytes:
    """The bytes of a regular file of at most ``max_bytes`` (default :data:`MAX_FILE_BYTES`);
    any OS error, a special file or a larger file is an InputFileError naming the path."""
    path = str(path)
    limit = MAX_FILE_BYTES if max_bytes is None else int(max_bytes)
    with open_input(path) as fh:
        try:
            raw = fh.read(limit + 1)
        except OSError as exc:
            raise InputFileError(path, f"cannot read: {exc.strerror or exc}") from None
    if len(raw) > limit:
        raise InputFileError(path, f"the file is larger than {limit} bytes")
    return raw


def read_text(path) -> str:
    """The UTF-8 text of a regular file (:func:`read_bytes`); any OS error, a special file,
    a file over the size bound or an undecodable byte is an InputFileError."""
    path = str(path)
    return decode(read_bytes(path), path)


def number_problem(value: Any) -> str | None:
    """Why ``value`` (already parsed) is not a usable number, or None when it is one.

    bool is not a number; ints beyond a float's range, non-finite floats and magnitudes
    above :data:`MAX_ABS` are refused.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return f"expected a number, got {_short(value)}"
    try:
        f = float(value)
    except OverflowError:
        return f"1e+{len(str(abs(value))) - 1} is too large (|value| > {MAX_ABS:g})"
    if not math.isfinite(f):
        return f"expected a finite number, got {f!r}"
    if abs(f) > MAX_ABS:
        return f"{f:g} is too large (|value| > {MAX_ABS:g})"
    return None




def csv_number(text: str, name: str, path: str, line: int) -> float:
    """One CSV field as a float by the rules of every CSV reader of drillrivet: a number
    (Python's ``float`` syntax), finite, within :data:`MAX_ABS`; else an InputFileError
    naming the field and the line.

    >>> csv_number(" 1.5", "x", "in.csv", 2)
    1.5
    >>> try:
    ...     csv_number("1e200", "x", "in.csv", 2)
    ... except Exception as exc:
    ...     print(exc)
    in.csv, line 2: field 'x' is too large: 1e+200 (|value| > 1e+12)
    """
    try:
        v = float(text)
    except ValueError:
        raise InputFileError(path, f"field {name!r} is not a number: {_clip(text.strip())!r}",
                             line, field=name) from None
    if not math.isfinite(v):
        raise InputFileError(path, f"field {name!r} is not finite: {_clip(text.strip())!r}",
                             line, field=name)
    if abs(v) > MAX_ABS:
        raise InputFileError(path, f"field {name!r} is too large: {v:g} (|value| > {MAX_ABS:g})",
                             line, field=name)
    return v


def _clip(s: str, n: int = 80) -> str:
    return s if len(s) <= n else s[:n - 3] + "..."


def _short(value: Any, n: int = 60) -> str:
    r = repr(value)
    return r if len(r) <= n else r[:n - 3] + "..."


# --- JSON --------------------------------------------------------------------------------

class _StrictDecoder(json.JSONDecoder):
    """A JSONDecoder whose objects refuse repeated keys (with the key's line)."""

    def __init__(self):
        super().__init__(parse_constant=self._constant, object_pairs_hook=None, strict=True)
        original = self.parse_object

        def parse_object(s_and_end, strict, scan_once, object_hook, object_pairs_hook, memo=None):
            s, start = s_and_end
            pairs, end = original(s_and_end, strict, scan_once, object_hook, list, memo)
            out = {}
            for k, v in pairs:
                if k in out:
                    first, second = self._key_lines(s, start, end, k)
                    raise DuplicateKeyError(k, second, first)
                out[k] = v
            return out, end

        self.parse_object = parse_object
        self.scan_once = json.scanner.py_make_scanner(self)

    @staticmethod
    def _constant(name: str):
        raise ValueError(f"{name} is not a number JSON allows")

    @staticmethod
    def _key_lines(s: str, start: int, end: int, key: str) -> tuple[int | None, int]:
        """(line of the first, line of the second occurrence of a key in an object)."""
        pat = re.compile(re.escape(json.dumps(key)) + r"\s*:")
        hits = [m.start() for m in pat.finditer(s, start, end)]
        if len(hits) > 1:
            return _line_of(s, hits[0]), _line_of(s, hits[1])
        return None, _line_of(s, start)


def load_json(text: str, path: str) -> Any:
    """Parse JSON strictly (see the module); errors are InputFileError with the line."""
    try:
        return _StrictDecoder().decode(text)
    except DuplicateKeyError as exc:
        raise InputFileError(path, str(exc), exc.line, field=str(exc.key)) from None
    except json.JSONDecodeError as exc:
        raise InputFileError(path, f"not valid JSON: {exc.msg}", exc.lineno) from None
    except RecursionError:
        raise InputFileError(path, "not valid JSON: nested too deeply") from None
    except ValueError as exc:   # NaN/Infinity, an integer longer than Python parses
        raise InputFileError(path, f"not valid JSON: {exc}") from None


# --- YAML --------------------------------------------------------------------------------
# --- arrays and DataFrames -----------------------------------------------------------------

def _dtype_kind(dtype) -> str | None:
    """Why a column's dtype is not numbers (None: integer or floating point)."""
    kind = getattr(dtype, "kind", None)
    name = str(dtype)
    if kind in ("i", "u", "f") and not hasattr(dtype, "na_value"):
        return None
    if kind == "b" or "bool" in name.lower():
        return f"bool ({name})"
    if kind == "c" or "complex" in name:
        return f"complex ({name})"
    if kind in ("U", "S", "O", "T") or "str" in name.lower() or "object" in name:
        return f"str or object ({name}): numeral strings are not numbers"
    if kind in ("i", "u", "f"):
        return None          # a pandas nullable numeric dtype: its missing entries are checked
    return name


def frame_columns(df, names) -> None:
    """Refuse a DataFrame whose columns ``names`` are not plain numbers: a name given twice,
    a boolean, complex, string or object column (by dtype: ``"1.5"`` is not a number),
    missing entries (``pd.NA``, a nullable dtype's mask). Raises InvalidTargetError naming
    the column (as for a missing column); the values (finite, within bounds) are the solver's
    to check."""
    from drillrivet.foundation.errors import InvalidTargetError

    cols = list(getattr(df, "columns", []))
    for c in names:
        if cols.count(c) > 1:
            raise InvalidTargetError(f"DataFrame column {c!r} is given twice")
    for c in names:
        if c not in cols:
            continue
        col = df[c]
        why = _dtype_kind(col.dtype)
        if why is not None:
            raise InvalidTargetError(f"DataFrame column {c!r} is not numeric: dtype {why}")
        if hasattr(col.dtype, "na_value"):
            na = col.isna().to_numpy()
            if na.any():
                raise InvalidTargetError(f"DataFrame column {c!r} has a missing entry (row "
                                         f"{int(na.argmax())}); expected numbers")


def plain_array(value, argument: str) -> None:
    """Refuse a numpy masked array (its masked entries would be used as numbers)."""
    from drillrivet.foundation.errors import ArgumentError

    if type(value).__module__.startswith("numpy.ma") or hasattr(value, "mask") and hasattr(value, "filled"):
        raise ArgumentError(argument, "a masked array: its masked entries would be used as numbers; "
                            "pass value.filled(...) or drop the masked rows")


def flag(value, option: str) -> bool:
    """A boolean keyword option: True or False (numpy's bool too); anything else (``'no'``,
    1, None) is an OptionError, since ``'no'`` would be truthy."""
    from drillrivet.foundation.errors import OptionError

    if isinstance(value, bool) or type(value).__name__ == "bool_":
        return bool(value)
    raise OptionError(option, f"must be True or False, got {_short(value)}")
