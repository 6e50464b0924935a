"""The printed module is what the proof checks (issues 24, 25): every shipped machine's committed
module equals the proven sympy expressions on random, near-singular and singular inputs, and a
printing mistake -- a shadowed or swapped name, an edited constant -- fails the check."""

from __future__ import annotations

from pathlib import Path

import pytest

import drillrivet
from drillrivet.foundation.errors import PrintedCheckError
from drillrivet.models.machine import load_machine, shipped_machines
from drillrivet.runtime.modules import module_name, seal
from drillrivet.symbolic.derive import derive
from drillrivet.symbolic.printed_check import check_printed

GENERATED = Path(drillrivet.__file__).parent / "generated"


@pytest.fixture(scope="module")
def xyzac():
    d = derive(load_machine("xyzac"))
    return d, (GENERATED / f"{module_name(d.sm.machine)}.py").read_text()


@pytest.mark.parametrize("short", list(shipped_machines()))
def test_committed_module_equals_the_proven_expressions(short):
    m = load_machine(short)
    d = derive(m)
    r = check_printed(d, (GENERATED / f"{module_name(m)}.py").read_text())
    assert r.compared > 300 and r.worst < 1e-6


def reseal(text: str) -> str:
    """An edited module with a fresh hash header (as whoever edited it could write)."""
    return seal(text.split("\n", 1)[1])


def test_a_shadowed_direction_argument_fails_the_check(xyzac):
    """Finding: a joint named dx shadowed the direction argument; the symbolic proof passed.
    The same mistake made by hand in the printed text: the check names the variable."""
    d, text = xyzac
    body_start = text.index("def inverse(")
    i = text.index("\n    h = ", body_start)
    edited = text[:i] + "\n    dx = 0.0" + text[i:]
    with pytest.raises(PrintedCheckError, match="disagrees"):
        check_printed(d, reseal(edited))


def test_an_edited_constant_fails_the_check(xyzac):
    d, text = xyzac
    i = text.index("    X = ", text.index("def inverse("))
    j = text.index("\n", i)
    edited = text[:j] + " + 1e-3" + text[j:]
    with pytest.raises(PrintedCheckError, match="X"):
        check_printed(d, reseal(edited))


def test_inverse_into_is_checked_too(xyzac):
    d, text = xyzac
    i = text.index("def inverse_into(")
    j = text.index("multiply(", i)
    edited = text[:j] + "subtract(" + text[j + len("multiply("):]
    with pytest.raises(PrintedCheckError):
        check_printed(d, reseal(edited))


def test_inverse_into_one_ulp_off_fails_the_check(xyzac):
    """inverse_into must be inverse()'s program, not a close one: X made one ulp larger (what a
    reassociation does to a few of its values) is refused, naming the output."""
    d, text = xyzac
    j = text.index("    # Y = ", text.index("def inverse_into("))
    edited = text[:j] + "    multiply(X, 1.0000000000000002, out=X)\n" + text[j:]
    with pytest.raises(PrintedCheckError, match="inverse_into's X is not inverse\\(\\)'s double"):
        check_printed(d, reseal(edited))


def test_unsealed_text_is_refused(xyzac):
    from drillrivet.foundation.errors import CacheIntegrityError

    d, text = xyzac
    with pytest.raises(CacheIntegrityError):
        check_printed(d, text + "\nX = 1\n")
