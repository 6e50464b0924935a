"""`drillrivet check`: verdicts and each diagnosis class on constructed examples (seed 000's
machine), the JSON shape, the exit codes and the reports."""

import json

import pytest
import yaml

from drillrivet.cli.main import main
from drillrivet.symbolic.check import check_formulas

X_OK = "px*cos(B) + pz*sin(B) + O_w_x - O_t_x"      # Eq. (14) x, which holds

CONSTRUCTED = [
    # id, target, printed, branch, expected verdict, expected diagnosis (substring)
    ("holds", "X", X_OK, 1, "holds", None),
    ("sign", "X", "px*cos(B) - pz*sin(B) + O_w_x - O_t_x", 1, "fails", "the sign of the term pz*sin(B) is flipped"),
    ("swapped", "B", "atan2(dz, -dx)", 1, "fails", "atan2's arguments swapped"),
    ("first negated", "B", "atan2(dx, dz)", 1, "fails", "atan2's first argument negated"),
    ("second negated", "B", "atan2(-dx, -dz)", 1, "fails", "atan2's second argument negated"),
    ("offset", "X", X_OK + " + 12.5", 1, "fails", "a constant offset of +12.5 mm"),
    ("angle offset", "B", "atan2(-dx, dz) + 0.1", 1, "fails", "a constant offset of +0.1 rad"),
    ("other branch", "B", "atan2(dx, -dz)", 1, "fails", "the other branch: holds on branch -1"),
    ("missing", "Y2", "py + O_w_y - P_A2_y - (O_t_y - P_A2_y)*cos(A2)", 1, "fails", "a missing term: 567*sin(A2)"),
    ("extra", "X", X_OK + " + 3*sin(A2)", 1, "fails", "an extra term: 3*sin(A2)"),
    ("fk missing", "tool_point_base.y", "O_t_y + Y2", 1, "fails", "a missing term: -567*sin(A2)"),
    ("fk holds", "tool_axis.x", "-sin(B)*cos(A2)", 1, "holds", None),
    ("undefined", "A2", "atan2(0, 0)", 1, "fails", "undefined at every target"),
    ("branch subset", "A2", "atan2(-dy, sqrt(1 - dy**2))", "both", "holds on a subset", None),
    ("half-space", "B", "atan(-dx/dz)", 1, "holds on a subset", None),
    ("other root", "A2", "atan2(-dy, -sqrt(1 - dy**2))", -1, "holds", None),
]


@pytest.fixture(scope="module")
def results():
    forms = [{"id": i, ("output" if "." in t else "axis"): t, "printed": p, "branch": b}
             for i, t, p, b, _, _ in CONSTRUCTED]
    res = check_formulas({"machine": "seed000", "formulas": forms}, samples=1000)
    return {r.formula.id: r for r in res.results}


@pytest.mark.parametrize("case", CONSTRUCTED, ids=[c[0] for c in CONSTRUCTED])
def test_each_diagnosis_class_on_a_constructed_example(results, case):
    fid, _, _, _, verdict, diagnosis = case
    r = results[fid]
    assert r.verdict == verdict, (r.verdict, r.diagnosis)
    if diagnosis:
        assert r.diagnosis == diagnosis or r.diagnosis.startswith(diagnosis), r.diagnosis
    if verdict == "fails":
        assert r.max_abs_diff is not None and not r.max_abs_diff <= 1e-9
        assert r.counterexample["branch"] in (1, -1)
        assert len(r.counterexample["point"]) == 3


def test_verdict_numbers(results):
    assert results["offset"].max_abs_diff == pytest.approx(12.5, abs=1e-9)
    assert results["angle offset"].max_abs_diff == pytest.approx(0.1, abs=1e-9)
    # the counterexample is one where the formula is wrong by its largest difference
    c = results["missing"].counterexample
    assert abs(c["printed"] - c["derived"]) == pytest.approx(results["missing"].max_abs_diff)
    assert results["holds"].method == "symbolic"
    assert results["fk holds"].method == "symbolic"
    assert results["branch subset"].subset == "branch +1 only"
    assert results["half-space"].subset == "dz > 0 (branch +1)"
    assert results["holds"].example_diff == pytest.approx(0, abs=1e-9)


def _write(tmp_path, formulas, **top):
    f = tmp_path / "printed.yaml"
    f.write_text(yaml.safe_dump({"machine": "seed000", "formulas": formulas, **top}))
    return str(f)


def test_cli_exit_codes_and_json(tmp_path, capsys):
    ok = _write(tmp_path, [{"id": "Eq. 14 x", "axis": "X", "printed": X_OK}])
    assert main(["check", ok]) == 0
    assert "1 of 1 formulas hold" in capsys.readouterr().out
    bad = _write(tmp_path, [{"id": "Eq. 14 x", "axis": "X", "printed": X_OK},
                            {"id": "Eq. 11", "axis": "B", "printed": "atan2(dx, dz)"}])
    assert main(["check", bad, "--json"]) == 3
    doc = json.loads(capsys.readouterr().out)
    f = doc["formulas"]
    assert [x["verdict"] for x in f] == ["holds", "fails"]
    for x in f:
        assert {"id", "axis", "verdict", "max_abs_diff", "counterexample", "diagnosis"} <= set(x)
    assert f[1]["diagnosis"] == "atan2's first argument negated"


@pytest.mark.parametrize("formula, message", [
    ({"id": "Eq. 7", "axis": "X", "printed": "px + zeta"}, "formula 'Eq. 7': unknown symbol 'zeta'"),
    ({"id": "Eq. 8", "axis": "W", "printed": "px"}, "formula 'Eq. 8': unknown axis 'W'"),
    ({"id": "Eq. 9", "axis": "X", "printed": "px +* 2"}, "formula 'Eq. 9': syntax error"),
    ({"id": "Eq. 10", "output": "tool_tip.q", "printed": "X"}, "formula 'Eq. 10': unknown output"),
    ({"id": "Eq. 11", "axis": "X", "printed": "X + 1"}, "formula 'Eq. 11': the formula for X uses X"),
    ({"id": "Eq. 12", "axis": "X", "printed": "__import__('os')"}, "formula 'Eq. 12': function '__import__'"),
])
def test_cli_bad_input_names_the_formula(tmp_path, capsys, formula, message):
    out = tmp_path / "r.md"
    assert main(["check", _write(tmp_path, [formula]), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not out.exists()


def test_reports(tmp_path, capsys):
    p = _write(tmp_path, [{"id": "Eq. 11", "axis": "B", "printed": "atan2(dx, dz)", "text": "B = atan2(dx, dz)"}],
               text_errata=[{"where": "title", "printed": "Kalan", "corrected": "Kahan"}])
    md, page = tmp_path / "r.md", tmp_path / "r.html"
    assert main(["check", p, "--out", str(md)]) == 3
    assert main(["check", p, "--out", str(page)]) == 3
    text = md.read_text()
    assert "| 1 | Eq. 11 | B |" in text and "atan2's first argument negated" in text and "Kahan" in text
    assert page.read_text().startswith("<!DOCTYPE html>") and "fails" in page.read_text()
    assert main(["check", p, "--out", str(tmp_path / "r.txt")]) == 1


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=12, deadline=None)
@given(axis=st.sampled_from(["X", "Y2", "Z", "Z3", "Y1", "Z5"]),
       c=st.floats(-2000, 2000).filter(lambda v: abs(v) > 1e-3))
def test_a_derived_formula_plus_a_constant_is_diagnosed_as_that_offset(axis, c):
    """Law: printed = derived + c  =>  fails, max |diff| = |c|, diagnosis 'a constant offset of c'."""
    from drillrivet.symbolic.check_model import check_model

    derived = dict(check_model().assignments)[axis]
    res = check_formulas({"machine": "seed000", "formulas": [
        {"id": "law", "axis": axis, "printed": f"{derived} + ({c!r})"}]}, samples=1000, symbolic=False)
    r = res.results[0]
    assert r.verdict == "fails"
    assert r.max_abs_diff == pytest.approx(abs(c), rel=1e-9, abs=1e-8)
    head, value, unit = r.diagnosis.rsplit(" ", 2)
    assert head == "a constant offset of" and unit == "mm"
    assert float(value) == pytest.approx(c, rel=1e-8, abs=1e-6)


def test_cli_machine_option_overrides_the_file(tmp_path, capsys):
    from pathlib import Path
    desc = Path(__file__).resolve().parents[2] / "models" / "data" / "seed000_gantry.yaml"
    p = _write(tmp_path, [{"id": "Eq. 14 x", "axis": "X", "printed": X_OK}], machine="no-such-machine")
    assert main(["check", p]) == 1
    assert "no-such-machine" in capsys.readouterr().err
    assert main(["check", p, "--machine", str(desc)]) == 0


def test_a_second_shipped_machine_xyzac(capsys):
    """docs/printed/xyzac.yaml: the table-table machine's hand-written closed form holds (every
    angle, position and FK formula), and the typical errors get their diagnosis."""
    from pathlib import Path
    printed = Path(__file__).resolve().parents[2] / "docs" / "printed" / "xyzac.yaml"
    assert main(["check", str(printed), "--json"]) == 3
    doc = json.loads(capsys.readouterr().out)
    assert doc["machine"] == "xyzac-table-table"
    v = {f["id"]: f for f in doc["formulas"]}
    right = [k for k in v if not k.startswith("error")]
    assert len(right) == 15 and all(v[k]["verdict"] == "holds" for k in right)
    assert v["error: C = atan2(dy, dx)"]["diagnosis"] == "atan2's arguments swapped"
    assert v["error: A = acos(dz) for both roots"]["subset"] == "branch +1 only"
    assert v["error: C = atan(dx/dy)"]["subset"] == "dy > 0 (branch +1)"
    assert v["error: Z about the machine origin (A pivot dropped)"]["diagnosis"] == "a constant offset of -150 mm"
    assert v["error: Y with the sign of the tilt term flipped"]["diagnosis"].startswith("the signs of the terms")


def test_a_head_head_machine():
    """docs/printed/headhead.yaml: both rotary axes in the tool chain, no work chain."""
    from pathlib import Path
    res = check_formulas(Path(__file__).resolve().parents[2] / "docs" / "printed" / "headhead.yaml")
    v = {r.formula.id: r for r in res.results}
    assert all(r.verdict == "holds" for k, r in v.items() if not k.startswith("error")), \
        [(k, r.verdict, r.diagnosis) for k, r in v.items() if r.verdict != "holds"]
    assert v["error: Z with the head length's sign flipped"].diagnosis == "the sign of the term 180*cos(A) is flipped"
    assert v["error: C = atan2(dx, dy)"].diagnosis == "atan2's first argument negated"
