"""Fuzzing the file readers with hypothesis (issue 12): random bytes and random mutations of
valid CSV, JSON and YAML files; nothing escapes but a DrillrivetError, and what is accepted
is finite."""

import math
from importlib import resources

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drillrivet.foundation.errors import DrillrivetError
from drillrivet.io.files import read_csv_header, read_csv_numbers, read_current, read_json
from drillrivet.models.machine import load_example, load_machine
from drillrivet.models.rig import load_rig

FUZZ = settings(max_examples=150, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


def _data(name):
    return resources.files("drillrivet.models").joinpath("data", name).read_bytes()


VALID = {
    "csv": b"x,y,z,dx,dy,dz\n-3009.117,533.12,522.966,-0.0077771,-0.310949,0.950395\n1,2,3,0,0,1\n",
    "meas": b"a,b,c,d,L1,L2,L3,L4\n0,0,1,10,40,41,42,43\n0.1,0,0.99498743710662,10,40,41,42,43\n",
    "json": b'{"X": -199.387, "Y1": -203.169, "A2": 18.1164, "B": 0.4688}',
    "machine": _data("seed000_gantry.yaml"),
    "rig": _data("seed001_rig.yaml"),
    "example": _data("seed000_example.yaml"),
}


def _reader(kind):
    from drillrivet.calibration.measurements import read_measurements

    return {
        "csv": lambda p: read_csv_numbers(p, ("x", "y", "z", "dx", "dy", "dz")),
        "csv-any": lambda p: read_csv_numbers(p),
        "header": read_csv_header,
        "meas": lambda p: read_measurements(p, 4),
        "json": read_current,
        "json-any": read_json,
        "machine": load_machine,
        "rig": load_rig,
        "example": load_example,
    }[kind]


#: bytes that matter to the formats: separators, quotes, signs, exponents, YAML/JSON syntax,
#: a non-UTF-8 byte, a NUL, a multi-byte character
ALPHABET = list(b"0123456789,.-+eE \n\r\t\"':[]{}#&*!|>%@`") + [0xFF, 0x00, 0xC3]
TOKENS = [b"nan", b"inf", b"1e400", b"1" + b"0" * 400, b"1e200", b"null", b"true", b"~",
          b"!!python/object:os.system", b"&a", b"*a", b"<<: *a", b"\xef\xbb\xbf", b"- ", b"  ",
          b"\\u0000", b"NaN", b"-Infinity", b"0x10", b"1_000", b"\xe9", b'"', b"\n\n"]


@st.composite
def mutated(draw, kind):
    data = bytearray(VALID[kind])
    for _ in range(draw(st.integers(1, 6))):
        op = draw(st.sampled_from(["insert", "delete", "replace", "token", "duplicate"]))
        i = draw(st.integers(0, len(data)))
        if op == "insert":
            data[i:i] = bytes([draw(st.sampled_from(ALPHABET))])
        elif op == "delete" and data:
            j = draw(st.integers(i, min(len(data), i + 40)))
            del data[i:j]
        elif op == "replace" and i < len(data):
            data[i] = draw(st.sampled_from(ALPHABET))
        elif op == "token":
            data[i:i] = draw(st.sampled_from(TOKENS))
        elif op == "duplicate":   # repeat a line elsewhere (duplicate keys, rows, headers)
            lines = bytes(data).split(b"\n")
            k = draw(st.integers(0, len(lines) - 1))
            lines.insert(draw(st.integers(0, len(lines))), lines[k])
            data = bytearray(b"\n".join(lines))
    return bytes(data)


def _check(tmp_path, kind, content):
    f = tmp_path / "f"
    f.write_bytes(content)
    try:
        out = _reader(kind)(str(f))
    except DrillrivetError:
        return None
    # whatever is accepted is finite
    if isinstance(out, tuple) and isinstance(out[0], np.ndarray):
        assert all(np.isfinite(a).all() for a in out if isinstance(a, np.ndarray))
    if isinstance(out, dict):
        assert all(math.isfinite(v) for v in out.values() if isinstance(v, float))
    return out


@pytest.mark.parametrize("kind", ["csv", "csv-any", "header", "meas", "json", "json-any",
                                  "machine", "rig", "example"])
@FUZZ
@given(content=st.binary(max_size=300))
def test_random_bytes(tmp_path, kind, content):
    _check(tmp_path, kind, content)


@pytest.mark.parametrize("kind", ["csv", "meas", "json", "machine", "rig", "example"])
@FUZZ
@given(data=st.data())
def test_mutated_valid_files(tmp_path, kind, data):
    _check(tmp_path, kind if kind != "csv" else "csv", data.draw(mutated(kind)))


def test_valid_files_are_read():
    """The unmutated files are accepted (else the mutation tests would prove nothing)."""
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        for kind in VALID:
            assert _check(Path(d), kind, VALID[kind]) is not None, kind
