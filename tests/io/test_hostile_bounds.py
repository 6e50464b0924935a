"""Issue 24, denial of service and wrong results from small inputs: bounded formula size and
power towers, bounded --samples (said in the message), fk/view option checks. Each test failed
before the fix (or is an issue 25 gap test: it fails on the mutant)."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
import sympy as sp

from drillrivet.cli.main import main
from drillrivet.foundation.errors import FormulaError
from drillrivet.symbolic.check_parse import TARGET, parse_formula

pytestmark = pytest.mark.hostile
SYMS = {n: sp.Symbol(n, real=True) for n in TARGET}


def run(capsys, *argv):
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


# --- formulas ---------------------------------------------------------------------------------

@pytest.mark.parametrize("text", ["((((9**64)**64)**64)**64)**64", "(((px**64)**64)**64)**64",
                                  "2**64**64", "(9**64)**(9**2)"])
def test_power_towers_refused_fast(text):
    t0 = time.process_time()
    with pytest.raises(FormulaError) as e:
        parse_formula(text, SYMS, "tower")
    assert time.process_time() - t0 < 2
    assert "power" in str(e.value)


def test_huge_digit_counts_refused():
    with pytest.raises(FormulaError) as e:
        parse_formula("1" * 3000 + " + px", SYMS, "digits")
    assert "digits" in str(e.value) or "too large" in str(e.value)
    with pytest.raises(FormulaError) as e:
        parse_formula("0." + "3" * 3000, SYMS, "digits")
    assert "digits" in str(e.value)


def test_1e999_in_a_formula_refused():
    # Python reads 1e999 as inf: the formula would compare against infinity
    with pytest.raises(FormulaError) as e:
        parse_formula("px + 1e999", SYMS, "inf")
    assert "not finite" in str(e.value)


def test_moderate_powers_still_allowed():
    e = parse_formula("px**2 + (py**2)**3 + 2**10", SYMS)
    assert e == SYMS["px"] ** 2 + SYMS["py"] ** 6 + 1024


# --- --samples bounds -------------------------------------------------------------------------

@pytest.mark.parametrize("argv, option", [
    (["check", "docs/printed/xyzac.yaml", "--samples", "100000000"], "--samples"),
    (["crosscheck", "--samples", "100000000"], "--samples"),
])
def test_samples_bounded_and_the_bound_said(capsys, argv, option):
    t0 = time.monotonic()
    rc, out, err = run(capsys, *argv)
    assert time.monotonic() - t0 < 20
    assert rc == 2 and out == ""
    last = err.strip().splitlines()[-1]
    assert f"argument {option}" in last and "at most" in last


def test_check_samples_below_1000_is_a_parser_refusal(capsys):
    rc, out, err = run(capsys, "check", "docs/printed/xyzac.yaml", "--samples", "10")
    assert rc == 2 and "at least 1000" in err


# --- fk, view options -------------------------------------------------------------------------

@pytest.mark.parametrize("cmd", [["fk", "--axes", "AXES"], ["view", "--out", "OUT", "--normal", "0", "0", "1"]])
@pytest.mark.parametrize("bad", ["nan", "inf", "1e200"])
def test_point_must_be_finite_and_bounded(capsys, tmp_path, cmd, bad):
    axes = tmp_path / "a.json"
    axes.write_text("{}")
    argv = [str(axes) if a == "AXES" else str(tmp_path / "v.html") if a == "OUT" else a for a in cmd]
    rc, out, err = run(capsys, *argv, "--point", bad, "0", "0")
    assert rc == 2 and "argument --point" in err and out == ""
    assert not (tmp_path / "v.html").exists()


def test_view_normal_refused_like_ik(capsys, tmp_path):
    rc_ik, _, err_ik = run(capsys, "ik", "--point", "0", "0", "0", "--normal", "0", "0", "2")
    rc, out, err = run(capsys, "view", "--point", "0", "0", "0", "--normal", "0", "0", "2",
                       "--out", tmp_path / "v.html")
    assert rc_ik == rc == 1
    assert err.split("error: ", 1)[1] == err_ik.split("error: ", 1)[1]
    assert not (tmp_path / "v.html").exists()


def _seed_axes(tmp_path, capsys, **change):
    """Consistent axes of seed 000 at its example (ik's answer): X, Y1, Y2, Z1..Z4, Z5, A1, A2."""
    rc, out, err = run(capsys, "ik", "--json")
    assert rc == 0, err
    axes = {k: v for k, v in json.loads(out).items() if k != "B"}
    axes.update(change)
    p = tmp_path / "a.json"
    p.write_text(json.dumps(axes))
    return p, axes


def test_fk_axes_column_off_the_bracket_fails_naming_it(capsys, tmp_path):
    p, axes = _seed_axes(tmp_path, capsys)
    cols = [k for k in axes if k.startswith("Z") and k[1:].isdigit() and k != "Z5"]
    assert cols, axes
    rc, out, err = run(capsys, "fk", "--axes", p)
    assert rc == 0, err
    bad, _ = _seed_axes(tmp_path, capsys, **{cols[1]: axes[cols[1]] + 50.0})
    rc, out, err = run(capsys, "fk", "--axes", bad)
    assert rc == 1 and out == ""
    # the least-squares pose splits the 50 mm between the column and its partner
    assert f"column {cols[1]} = " in err and "does not fit the rigid bracket" in err and "+25 mm off" in err
    assert "Traceback" not in err
