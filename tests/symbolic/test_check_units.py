"""The checker's modules one by one, fast: a hand-built CheckModel (an A/C table with the tool
point at X, Y, Z: no derivation), the printed file's validation, the reports of hand-built
results. Each number is computed here independently (numpy, by hand)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import sympy as sp

from drillrivet.foundation.errors import FormulaError, InputFileError
from drillrivet.symbolic.check_diagnosis import compared, diagnose
from drillrivet.symbolic.check_eval import (BoundFormula, all_close, angle_diff, branch_text, env_at, fmt_expr,
                                            numeric, parse_definitions, robot_branches, wrap)
from drillrivet.symbolic.check_model import CheckModel
from drillrivet.symbolic.check_parse import TARGET
from drillrivet.symbolic.check_printed import Formula, load_printed, resolve_machine
from drillrivet.symbolic.check_proof import symbolic_holds
from drillrivet.symbolic.check_render import as_json, html_report, markdown, md_cell, rows, text_table
from drillrivet.symbolic.check_targets import sample_targets
from drillrivet.symbolic.check_verdicts import CheckResult, FormulaResult, check_one

S = sp.Symbol("s", real=True)
X, Y, Z, A, C = (sp.Symbol(n, real=True) for n in "XYZAC")
px, py, pz, dx, dy, dz = (sp.Symbol(n, real=True) for n in TARGET)


def toy(offset: float = 0.0) -> CheckModel:
    """O = (sin C sin A, cos C sin A, cos A), tool point (X + offset, Y, Z); root s: the sign of sin A."""
    asg = [("A", sp.atan2(S * sp.sqrt(dx**2 + dy**2), dz)), ("C", sp.atan2(S * dx, S * dy)),
           ("X", px - sp.Symbol("off", real=True)), ("Y", py), ("Z", pz)]
    geom = {"off": sp.nsimplify(offset)}
    asg = [(n, e.xreplace({sp.Symbol("off", real=True): geom["off"]})) for n, e in asg]
    outputs = {"tool_axis.x": sp.sin(C) * sp.sin(A), "tool_axis.y": sp.cos(C) * sp.sin(A),
               "tool_axis.z": sp.cos(A), "tool_point.x": X + geom["off"], "tool_point.y": Y,
               "tool_point.z": Z}
    syms = {k: sp.Symbol(k, real=True) for k in (*TARGET, "A", "C", "X", "Y", "Z", "off")}
    lim = {"A": (-math.pi, math.pi), "C": (-math.pi, math.pi), "X": (-500.0, 500.0), "Y": (-400.0, 400.0),
           "Z": (-300.0, 300.0)}
    cm = CheckModel(name="toy", assignments=asg, axes=("A", "C", "X", "Y", "Z"), rotary=frozenset("AC"),
                    independent=("A", "C", "X", "Y", "Z"), outputs=outputs, dependent={}, geometry=geom,
                    limits=lim, example=None, symbols=syms, root_sign=S)
    cm.builder = lambda values: toy(values.get("off", offset))
    return cm


@pytest.fixture(scope="module")
def model():
    return toy(2.5)


@pytest.fixture(scope="module")
def targets(model):
    return sample_targets(model, samples=200, seed=3)


def run(model, targets, printed, axis=None, output=None, branches=(1,), symbolic=True):
    f = Formula(id="F", printed=printed, axis=axis, output=output, branches=branches)
    return check_one(BoundFormula(f, model), targets, {}, symbolic)


# -- eval -----------------------------------------------------------------------------------
def test_branch_text_wrap_and_differences():
    assert branch_text(1) == "+1" and branch_text(-1) == "-1" and branch_text((1, -1, 1)) == "(+1, -1, +1)"
    np.testing.assert_allclose(wrap(np.array([0.0, 3 * np.pi, -3.5 * np.pi, 2 * np.pi + 0.25])),
                               [0.0, -np.pi, 0.5 * np.pi, 0.25], atol=1e-12)
    np.testing.assert_allclose(angle_diff(np.array([0.1]), np.array([0.1 + 2 * np.pi]), True), [0.0], atol=1e-12)
    np.testing.assert_allclose(angle_diff(np.array([0.1]), np.array([0.1 + 2 * np.pi]), False), [-2 * np.pi])
    assert all_close([1.0, 2.0], [1.0, 2.0 + 1e-10], False, 1e-9)
    assert not all_close([1.0, 2.0], [1.0, 2.0 + 1e-8], False, 1e-9)
    assert not all_close([np.nan], [np.nan], False, 1.0)
    assert all_close([np.pi - 1e-12], [-np.pi + 1e-12], True, 1e-9)
    assert not all_close([np.pi - 1e-12], [-np.pi + 1e-12], False, 1e-9)


def test_fmt_expr_shows_rationals_as_decimals():
    x = sp.Symbol("x")
    assert fmt_expr(2 * x + 3) == "2*x + 3"
    assert fmt_expr(sp.Rational(5, 2) * x + sp.Rational(1, 4)) == "2.5*x + 0.25"
    assert fmt_expr(sp.Rational(7, 2) + 2 * x) == "2*x + 3.5"


def test_robot_branches_expand_and_refuse():
    assert robot_branches((1,), 3, "F") == ((1, 1, 1),)
    every = robot_branches((1, -1), 3, "F")
    assert len(every) == 8 and set(every) == {(a, b, c) for a in (1, -1) for b in (1, -1) for c in (1, -1)}
    assert robot_branches(((1, "both", -1),), 3, "F") == ((1, 1, -1), (1, -1, -1))
    assert robot_branches(((-1, -1, -1),), 3, "F") == ((-1, -1, -1),)
    with pytest.raises(FormulaError, match=r"formula 'F': a robot's branch is a list of 3 signs"):
        robot_branches(((1, 1),), 3, "F")
    with pytest.raises(FormulaError, match="a robot's branch"):
        robot_branches((-1,), 3, "F")


def test_definitions_are_substituted_in_order_and_may_not_shadow(model):
    d = parse_definitions({"r": "sqrt(dx^2 + dy^2)", "t": "atan2(r, dz)"}, model.symbols)
    assert d["t"] == sp.atan2(sp.sqrt(dx**2 + dy**2), dz)
    with pytest.raises(FormulaError, match=r"formula 'definitions.dx': the name is already"):
        parse_definitions({"dx": "1"}, model.symbols)
    with pytest.raises(FormulaError, match="definitions.sin"):
        parse_definitions({"sin": "1"}, model.symbols)
    with pytest.raises(FormulaError, match="definitions.pi"):
        parse_definitions({"pi": "3"}, model.symbols)
    assert parse_definitions({"a1": "later + 1", "later": "dx"}, model.symbols)["a1"] == dx + 1
    with pytest.raises(FormulaError, match=r"formula 'definitions': the definitions a1, b1 refer to each other"):
        parse_definitions({"a1": "b1", "b1": "a1 + 1"}, model.symbols)
    with pytest.raises(FormulaError, match="formula 'definitions.a1': unknown symbol 'zz'"):
        parse_definitions({"a1": "zz"}, model.symbols)
    with pytest.raises(FormulaError, match="definitions.a1': syntax error"):
        parse_definitions({"a1": "(1"}, model.symbols)
    b = BoundFormula(Formula(id="F", printed="t", axis="A"), model, d)
    assert b.expr == sp.atan2(sp.sqrt(dx**2 + dy**2), dz)
    assert [str(s) for s, _ in b.terms] == ["t"]


def test_bound_formula_refusals(model):
    with pytest.raises(FormulaError, match="unknown axis 'Q'"):
        BoundFormula(Formula(id="F", printed="1", axis="Q"), model)
    with pytest.raises(FormulaError, match="unknown output 'tool_point.w'"):
        BoundFormula(Formula(id="F", printed="1", output="tool_point.w"), model)
    with pytest.raises(FormulaError, match="the formula for A uses A itself"):
        BoundFormula(Formula(id="F", printed="A + 1", axis="A"), model)
    with pytest.raises(FormulaError, match=r"it uses the target symbol\(s\) px"):
        BoundFormula(Formula(id="F", printed="px + X", output="tool_point.x"), model)
    with pytest.raises(FormulaError, match="a machine's branch is 1, -1 or 'both'"):
        BoundFormula(Formula(id="F", printed="px", axis="X", branches=((1, 1, 1),)), model)


def test_numeric_derivation_and_forward_model(model):
    num = numeric(model)
    assert numeric(model) is num
    t = {"px": np.array([10.0]), "py": np.array([-4.0]), "pz": np.array([7.0]),
         "dx": np.array([0.6]), "dy": np.array([0.0]), "dz": np.array([0.8])}
    up, down = num.derived(t, 1), num.derived(t, -1)
    assert up["A"][0] == pytest.approx(math.atan2(0.6, 0.8)) and down["A"][0] == pytest.approx(-math.atan2(0.6, 0.8))
    assert up["C"][0] == pytest.approx(math.pi / 2) and down["C"][0] == pytest.approx(-math.pi / 2)
    assert up["X"][0] == pytest.approx(7.5)
    for k, v in (("tool_axis.x", 0.6), ("tool_axis.z", 0.8), ("tool_point.x", 10.0)):
        assert num.output(k, up)[0] == pytest.approx(v, abs=1e-12)
        assert num.output(k, down)[0] == pytest.approx(v, abs=1e-12)


# -- targets --------------------------------------------------------------------------------
def test_sample_targets_reachable_then_sphere(model, targets):
    n = 200
    assert len(targets) == 2 * n and list(targets.kind).count("reachable") == n
    reach = targets.kind == "reachable"
    # every reachable target is FK of joint values within the limits (branch +1 by hand)
    v = targets.values
    A_ = np.arctan2(np.hypot(v["dx"], v["dy"]), v["dz"])
    assert np.all(A_[reach] <= math.pi) and np.all(np.abs(v["px"][reach] - 2.5) <= 500)
    assert np.all(np.abs(v["py"][reach]) <= 400 * 0.98 + 1e-9)
    np.testing.assert_allclose(v["dx"] ** 2 + v["dy"] ** 2 + v["dz"] ** 2, 1.0, atol=1e-12)
    # the sphere's normals cover both half-spaces of dz, the reachable box's points +- 100 mm
    assert (v["dz"][~reach] < 0).sum() > 50 and (v["dz"][~reach] > 0).sum() > 50
    assert v["px"][~reach].max() <= v["px"][reach].max() + 100
    # no target near the singular direction (dz = +-1, where C is undefined)
    assert np.hypot(v["dx"], v["dy"]).min() > 1e-4
    again = sample_targets(model, samples=200, seed=3)
    np.testing.assert_array_equal(again.values["px"], v["px"])


def test_too_narrow_limits_are_a_typed_error():
    cm = toy()
    cm.limits["A"] = (-2.0, -1.0)       # FK images with sin A < 0: branch +1 never within the limits
    with pytest.raises(FormulaError, match="drawn poses were reachable"):
        sample_targets(cm, samples=50, seed=0)


# -- verdicts, proof, diagnosis ----------------------------------------------------------------
def test_holds_symbolic_and_numeric(model, targets):
    r = run(model, targets, "px - 2.5", axis="X")
    assert (r.verdict, r.method, r.unit) == ("holds", "symbolic", "mm")
    assert r.max_abs_diff <= 1e-12 and r.samples == 200
    r = run(model, targets, "px - 2.5", axis="X", symbolic=False)
    assert r.method == "numeric"
    r = run(model, targets, "sin(C)*sin(A)", output="tool_axis.x")
    assert (r.verdict, r.method, r.unit) == ("holds", "symbolic", "1")
    r = run(model, targets, "atan2(dx, dy)", axis="C")
    assert r.verdict == "holds"


def test_symbolic_proof_direct(model):
    ok = BoundFormula(Formula(id="F", printed="px - 5/2", axis="X", branches=(1, -1)), model)
    assert symbolic_holds(ok)
    bad = BoundFormula(Formula(id="F", printed="px - 2", axis="X"), model)
    assert not symbolic_holds(bad)
    angle = BoundFormula(Formula(id="F", printed="atan2(dx, dy) + 2*pi", axis="C"), model)
    assert symbolic_holds(angle)
    off = BoundFormula(Formula(id="F", printed="atan2(dx, dy) + pi", axis="C"), model)
    assert not symbolic_holds(off)
    fk = BoundFormula(Formula(id="F", printed="X + 5/2", output="tool_point.x"), model)
    assert symbolic_holds(fk)
    fk_bad = BoundFormula(Formula(id="F", printed="X", output="tool_point.x"), model)
    assert not symbolic_holds(fk_bad)


def test_fails_with_offset_counterexample_and_reference(model, targets):
    r = run(model, targets, "px", axis="X")
    assert r.verdict == "fails" and r.diagnosis == "a constant offset of +2.5 mm"
    assert r.max_abs_diff == pytest.approx(2.5, abs=1e-12)
    c = r.counterexample
    assert c["branch"] == 1 and c["kind"] == "reachable"
    assert c["printed"] - c["derived"] == pytest.approx(2.5) and c["diff"] == pytest.approx(2.5)
    assert c["point"][0] == pytest.approx(c["printed"])
    assert r.reference == "px - 2.5"
    r = run(model, targets, "atan2(dx, dy) - 0.25", axis="C")
    assert r.diagnosis == "a constant offset of -0.25 rad (-14.3239 deg)" and r.unit == "rad"


def test_branch_and_half_space_subsets(model, targets):
    r = run(model, targets, "atan2(sqrt(dx^2 + dy^2), dz)", axis="A", branches=(1, -1))
    assert (r.verdict, r.subset) == ("holds on a subset", "branch +1 only")
    assert r.diagnosis == "on branch -1: the other branch: holds on branch +1"
    assert r.counterexample["branch"] == -1
    r = run(model, targets, "atan(sqrt(dx^2 + dy^2)/dz)", axis="A")
    assert (r.verdict, r.subset) == ("holds on a subset", "dz > 0 (branch +1)")
    assert r.diagnosis == "fails where dz < 0" and r.counterexample["normal"][2] < 0


def test_diagnosis_classes_on_the_toy(model, targets):
    cases = {
        "atan2(dy, dx)": "atan2's arguments swapped",
        "atan2(-dx, dy)": "atan2's first argument negated",
        "atan2(dx, -dy)": "atan2's second argument negated",
        "atan2(-dx, -dy)": "the other branch: holds on branch -1",
        "atan2(-dy, dx)": "atan2's arguments swapped and the first negated",
        "atan2(dy, -dx)": "atan2's arguments swapped and the second negated",
        "atan2(dx, dy*dy)": "atan2's first argument agrees",
        "atan2(dx, dy) + sqrt(-1 - dx^2)": "undefined at every target",
    }
    for printed, expected in cases.items():
        r = run(model, targets, printed, axis="C")
        assert r.verdict == "fails" and r.diagnosis.startswith(expected), (printed, r.diagnosis)
    r = run(model, targets, "-px + 2*px - 5", axis="X")
    assert r.diagnosis == "a constant offset of -2.5 mm"
    r = run(model, targets, "sqrt(px - 10)", axis="X")
    assert r.diagnosis.startswith("undefined (not real) at ") and "of 400 targets" in r.diagnosis
    r = run(model, targets, "-px - 2.5", axis="X")
    assert r.diagnosis == "the sign of the term px is flipped"
    r = run(model, targets, "-px + 2.5", axis="X")
    assert r.diagnosis == "the signs of the terms -2.5 and px are flipped"
    r = run(model, targets, "-2.5", axis="X")
    assert r.diagnosis == "a missing term: px"
    r = run(model, targets, "px - 2.5 + py", axis="X")
    assert r.diagnosis == "an extra term: py"
    r = run(model, targets, "px - 2.5 + py*pz", axis="X")
    assert r.diagnosis == "an extra term: py*pz"
    r = run(model, targets, "-px - 2.5 + py", axis="X")
    assert r.diagnosis == "terms differ: missing px; extra -px + py"


def test_compared_and_diagnose_direct(model, targets):
    b = BoundFormula(Formula(id="F", printed="atan2(dy, dx)", axis="C"), model)
    env = env_at(targets, numeric(model), 1, {})
    pe, te = compared(b, 1, env)
    assert pe == sp.atan2(dy, dx) and te == sp.atan2(dx, dy)
    r = {"P": b.printed(env, len(targets)), "T": env["C"], "env": env}
    assert diagnose(b, targets, r, 1, {}) == "atan2's arguments swapped"


# -- the printed file --------------------------------------------------------------------------
GOOD = {"machine": "seed000", "formulas": [{"id": "B", "axis": "B", "printed": "atan2(-dx, dz)"}]}


def _with(**kw):
    d = {**GOOD, **kw}
    return d


def test_load_printed_shape_and_defaults(tmp_path):
    spec = load_printed(GOOD)
    assert spec["machine"] == "seed000" and spec["source"] is None and spec["definitions"] == {}
    f = spec["formulas"][0]
    assert (f.id, f.axis, f.output, f.branches, f.parameters, f.target) == ("B", "B", None, (1,), (), "B")
    p = tmp_path / "p.yaml"
    p.write_text("machine: seed000\nbranch: both\nparameters: {L: 3}\ntitle: T\n"
                 "definitions: {r: 'dx + 1'}\nformulas:\n"
                 "  - {id: a, axis: B, printed: 'r', branch: -1, parameters: {M: 2}, text: t, note: n, erratum: e}\n"
                 "  - {id: b, output: tool_axis.x, printed: 1}\n"
                 "text_errata:\n  - {where: w, printed: p, corrected: c}\n")
    spec = load_printed(p)
    a, b = spec["formulas"]
    assert spec["source"] == str(p) and spec["base"] == tmp_path and spec["title"] == "T"
    assert (a.branches, a.parameters, a.text, a.note, a.erratum) == ((-1,), (("L", 3.0), ("M", 2.0)), "t", "n", "e")
    assert (b.branches, b.parameters, b.output, b.axis) == ((1, -1), (("L", 3.0),), "tool_axis.x", None)
    assert spec["definitions"] == {"r": "dx + 1"} and spec["text_errata"][0]["corrected"] == "c"
    assert load_printed(_with(branch=[1, "both", -1]))["formulas"][0].branches == ((1, "both", -1),)


@pytest.mark.parametrize("data, error, message", [
    ([1, 2], InputFileError, "expected a mapping with 'machine' and 'formulas'"),
    (_with(colour=1), InputFileError, "unknown keys ['colour']"),
    (_with(title=3), InputFileError, "'title' must be a string, got int"),
    (_with(source=[1]), InputFileError, "'source' must be a string, got a list"),
    (_with(machine={"a": 1}), InputFileError, "'machine' must be a machine name or a file, got a mapping"),
    (_with(formulas=[]), InputFileError, "'formulas' must be a non-empty list"),
    (_with(formulas="x"), InputFileError, "'formulas' must be a non-empty list"),
    (_with(branch=2), FormulaError, "branch must be 1, -1 or 'both', got 2"),
    (_with(branch=True), FormulaError, "branch must be 1, -1 or 'both', got True"),
    (_with(branch=[1, 2]), FormulaError, "a branch list holds signs 1, -1 or 'both', got [1, 2]"),
    (_with(branch=[]), FormulaError, "a branch list holds signs"),
    (_with(branch=[True, 1, 1]), FormulaError, "a branch list holds signs"),
    (_with(parameters=[1]), FormulaError, "parameters: expected a mapping"),
    (_with(parameters={"L": "x"}), FormulaError, "parameters.L: expected a finite number, got 'x'"),
    (_with(parameters={"L": float("inf")}), FormulaError, "parameters.L: expected a finite number"),
    (_with(parameters={"L": False}), FormulaError, "parameters.L: expected a finite number, got False"),
    (_with(formulas=[3]), InputFileError, "formula 1: expected a mapping"),
    (_with(formulas=[{"axis": "B", "printed": "1"}]), FormulaError, "formula '#1': missing 'id'"),
    (_with(formulas=[{"id": "a", "axis": "B", "printed": "1"}, {"id": "a", "axis": "B", "printed": "1"}]),
     FormulaError, "formula 'a': duplicate id"),
    (_with(formulas=[{"id": "a", "axis": "B", "printed": "1", "x": 1}]), FormulaError, "unknown keys ['x']"),
    (_with(formulas=[{"id": "a", "axis": "B", "output": "tool_axis.x", "printed": "1"}]), FormulaError,
     "give exactly one of 'axis'"),
    (_with(formulas=[{"id": "a", "printed": "1"}]), FormulaError, "give exactly one of 'axis'"),
    (_with(formulas=[{"id": "a", "axis": "B"}]), FormulaError, "formula 'a': missing 'printed'"),
    (_with(formulas=[{"id": "a", "axis": "B", "printed": "1", "note": 2}]), FormulaError,
     "'note' must be a string, got int"),
    (_with(formulas=[{"id": "a", "axis": "B", "printed": "1", "branch": "all"}]), FormulaError,
     "formula 'a': branch must be"),
    (_with(definitions=[1]), InputFileError, "'definitions' must be a mapping"),
    (_with(definitions={"1x": "1"}), FormulaError, "formula 'definitions.1x': a definition's name"),
    (_with(definitions={"x": [1]}), FormulaError, "formula 'definitions.x': expected a formula, got a list"),
    (_with(definitions={"x": True}), FormulaError, "expected a formula, got a boolean"),
    (_with(text_errata=[{"where": "w"}]), InputFileError, "text_errata: a list of {where, printed, corrected}"),
    (_with(text_errata={"where": "w"}), InputFileError, "text_errata: a list of"),
])
def test_load_printed_refusals(data, error, message):
    with pytest.raises(error) as exc:
        load_printed(data)
    assert message in str(exc.value)
    assert type(exc.value) is error


def test_resolve_machine_names_paths_and_robots(tmp_path):
    from drillrivet.models.machine import default_machine
    from drillrivet.models.robot import Robot

    assert resolve_machine(None).name == default_machine().name
    assert resolve_machine("seed000").name == default_machine().name
    assert resolve_machine("xyzac").name == "xyzac-table-table"
    r = resolve_machine("ur5")
    assert isinstance(r, Robot) and r.name == "ur5"
    from drillrivet.models.fields import data_file
    (tmp_path / "m.yaml").write_text(data_file("xyzac_machine.yaml").read_text())
    (tmp_path / "r.yaml").write_text(data_file("ur5_robot.yaml").read_text())
    assert resolve_machine("m.yaml", tmp_path).name == "xyzac-table-table"
    assert isinstance(resolve_machine("r.yaml", tmp_path), Robot)
    assert isinstance(resolve_machine(tmp_path / "r.yaml"), Robot)
    with pytest.raises(InputFileError, match=r"no such machine \(a shipped name: seed000.*ur5"):
        resolve_machine("nope.yaml", tmp_path)
    with pytest.raises(InputFileError, match="expected a machine name or path, got 3"):
        resolve_machine(3)


# -- reports --------------------------------------------------------------------------------
def _result(kind="machine") -> CheckResult:
    f1 = Formula(id="Eq. 1", printed="a|b", axis="B", text="B = a|b", erratum="E1")
    f2 = Formula(id="Eq. 2", printed="X + 1", output="tool_point.x")
    f3 = Formula(id="Eq. 3", printed="A", axis="A", branches=(1, -1))
    cex = {"point": [1.0, 2.0, 3.0], "normal": [0.0, 0.6, 0.8], "branch": -1, "kind": "reachable",
           "printed": 1.0, "derived": 0.5, "diff": 0.5}
    if kind == "robot":
        cex = {"position": [1.0, 2.0, 3.0], "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "branch": [1, -1, 1],
               "kind": "reachable", "printed": 1.0, "derived": 0.5, "diff": 0.5,
               "joints_deg": {"J1": 10.0, "J2": -20.0}}
    r1 = FormulaResult(f1, "fails", 0.5, cex, "atan2's arguments swapped", unit="rad", example=(0.1, 0.2),
                       reference="atan2(dx, dz)")
    r2 = FormulaResult(f2, "holds", 1e-12, method="numeric", unit="mm", example=(float("nan"), 3.0))
    r3 = FormulaResult(f3, "holds on a subset", 2.0, subset="branch +1 only", unit="mm", reference="px")
    r4 = FormulaResult(f2, "holds", 0.0, method="symbolic", unit="1", example=(0.25, 0.5))
    return CheckResult("toy", [r1, r2, r3, r4], [{"where": "p. 3", "printed": "x|y", "corrected": "z"}],
                       "file.yaml", "Title", 1000, True, kind)


def test_rows_and_text_table():
    res = _result()
    r = rows(res)
    assert [x["verdict"] for x in r] == ["fails", "holds (numeric)", "holds on a subset: branch +1 only",
                                         "holds (symbolic)"]
    assert r[0]["max |diff|"] == "0.5 rad (28.65 deg)" and r[1]["max |diff|"] == "<= 1e-09"
    assert r[2]["max |diff|"] == "2 mm" and r[3]["max |diff|"] == "0"
    assert r[0]["counterexample"] == "P = (1.000, 2.000, 3.000), O = (0.0000, 0.6000, 0.8000), branch -1"
    assert r[0]["example (printed / derived)"] == "5.7296 / 11.4592 deg"
    assert r[1]["example (printed / derived)"] == "undefined / 3.000 mm"
    assert r[3]["example (printed / derived)"] == "0.250000 / 0.500000"
    assert r[2]["example (printed / derived)"] == "" and r[2]["counterexample"] == ""
    text = text_table(res)
    lines = text.splitlines()
    assert lines[0] == "machine: toy; 1000 reachable targets + 1000 over the sphere of normals + the example"
    assert lines[-1] == "2 of 4 formulas hold, 1 fail, 1 hold on a subset" and text.endswith("\n")
    assert "diagnosis: atan2's arguments swapped" in lines[2]
    assert lines[1].startswith("Eq. 1") and lines[1].split()[-3:] == ["rad", "(28.65", "deg)"]
    res.has_example = False
    assert text_table(res).splitlines()[0].endswith("over the sphere of normals")


def test_robot_rows_and_header():
    res = _result("robot")
    assert rows(res)[0]["counterexample"] == ("t = (1.000, 2.000, 3.000) mm, FK of q = (10.0000, -20.0000) deg, "
                                             "branch (+1, -1, +1)")
    assert text_table(res).splitlines()[0] == ("robot: toy; 1000 targets: FK images of random joint values "
                                               "within the limits, every branch exact")
    assert res.as_dict()["kind"] == "robot" and "kind" not in _result().as_dict()


def test_markdown_html_json():
    res = _result()
    assert md_cell("a|b\nc") == "a\\|b c"
    md = markdown(res)
    assert md.startswith("# Title\n") and md.endswith("\n")
    assert "| 1 | Eq. 1 | B | B = a\\|b<br>`a\\|b` | fails |" in md
    assert "| Eq. 1 | E1 | `atan2(dx, dz)` |" in md and "| Eq. 3 |  | `px` |" in md
    assert "| p. 3 | x\\|y | z |" in md
    assert "Eq. 2 |  |" not in md.split("Corrections")[1]
    assert markdown(res, title="Other", preamble="Pre.").startswith("# Other\n\nPre.\n")
    res.title = None
    assert markdown(res).startswith("# Printed formulas checked against the derivation\n")
    h = html_report(res, title="<T>")
    assert h.startswith("<!DOCTYPE html>") and "<title>&lt;T&gt;</title>" in h and h.endswith("</html>\n")
    assert '<tr style="background:#fbe3e3">' in h and '<tr style="background:#e6f4e6">' in h
    assert '<tr style="background:#fff5d6">' in h
    assert "B = a|b<br><code>a|b</code>" in h and "<td>x|y</td><td>z</td>" in h
    assert "<p>machine: toy</p>" in h
    assert as_json(res).startswith('{\n  "machine": "toy",\n  "source": "file.yaml",')     # indented by 2
    d = json.loads(as_json(res))
    assert d["machine"] == "toy" and d["source"] == "file.yaml" and len(d["formulas"]) == 4
    f0 = d["formulas"][0]
    assert f0["axis"] == "B" and f0["verdict"] == "fails" and f0["branch"] == [1] and f0["example"] == [0.1, 0.2]
    assert d["formulas"][1]["output"] == "tool_point.x" and d["formulas"][1]["example"] == [None, 3.0]
    assert d["formulas"][2]["branch"] == [1, -1]
    res.results[0].max_abs_diff = float("inf")
    assert json.loads(as_json(res))["formulas"][0]["max_abs_diff"] is None
    assert CheckResult("m", [res.results[1]]).exit_code == 0 and res.exit_code == 3


# -- the model of a machine (seed 000's derivation, cached) -------------------------------------
def test_check_model_of_seed000():
    from drillrivet.models.machine import default_machine, load_example
    from drillrivet.symbolic.check_model import check_model

    m = default_machine()
    cm = check_model()
    assert cm.name == m.name and cm.kind == "machine" and cm.branches == (1, -1) and cm.target_names == TARGET
    assert cm.rotary == frozenset({"A1", "A2", "B"}) and "h" not in cm.axes
    assert cm.independent == ("X", "Y2", "A2", "Z", "B")
    assert {"Z1", "A1", "Y1"} <= set(cm.dependent)
    for k, p in m.points.items():
        assert [float(cm.geometry[f"{k}_{c}"]) for c in "xyz"] == pytest.approx(list(p), abs=0)
    assert cm.limits["B"] == pytest.approx((-math.radians(5), math.radians(5)))
    assert {"tool_point.x", "tool_axis_base.z", "opposed_point_base.y"} <= set(cm.outputs)
    ex = load_example()
    np.testing.assert_allclose(cm.example[0], ex.point)
    assert np.linalg.norm(cm.example[1]) == pytest.approx(1.0, abs=1e-15)
    assert cm.sign_subs(-1) == {S: -1}
    assert CheckModel.sign_subs(toy(), 1) == {S: 1}
    k = sorted(cm.geometry)[0]
    cm2 = cm.with_parameters({k: 100})
    assert cm2.geometry[k] == 100 and cm2 is check_model(None, {k: 100})
    assert cm2.with_parameters({}).geometry[k] == 100          # the builder keeps earlier overrides
    assert cm.geometry[k] != 100 and cm.with_parameters({}) is cm
    with pytest.raises(FormulaError, match=r"formula 'parameters': unknown geometry name 'nope' \(known: "):
        check_model(None, {"nope": 1.0})
    xyzac = check_model(resolve_machine("xyzac"))
    assert xyzac.example is None and "opposed_point_base.x" not in xyzac.outputs


def test_sign_subs_of_a_robot_model():
    s = sp.symbols("sg1 sg2 sg3", real=True)
    cm = toy()
    cm.root_sign = tuple(s)
    assert cm.sign_subs((1, -1, 1)) == {s[0]: 1, s[1]: -1, s[2]: 1}


def test_the_example_target_and_the_reachable_only_subset():
    cm = toy(2.5)
    cm.example = (np.array([10.0, 20.0, 30.0]), np.array([0.6, 0.0, 0.8]))
    tg = sample_targets(cm, samples=100, seed=1)
    assert len(tg) == 201 and tg.kind[-1] == "example" and tg.values["px"][-1] == 10.0
    r = run(cm, tg, "px", axis="X")
    assert r.example == (10.0, 7.5) and r.example_diff == pytest.approx(2.5)
    # holds where px <= 502.5 (every reachable target), not beyond (some of the sphere's points)
    r = run(cm, tg, "px - 2.5 + Abs(px - 502.5) - (502.5 - px)", axis="X")
    assert (r.verdict, r.subset) == ("holds on a subset", "the reachable targets only")
    assert r.diagnosis == "fails for normals outside the reachable workspace"
    assert r.counterexample["kind"] == "sphere" and r.counterexample["point"][0] > 502.5
    assert r.max_abs_diff == pytest.approx(2 * (tg.values["px"].max() - 502.5))


def test_an_undefined_counterexample_has_no_numbers(model, targets):
    r = run(model, targets, "sqrt(-1 - px^2)", axis="X")
    c = r.counterexample
    assert c["printed"] is None and c["diff"] is None and c["derived"] is not None
    assert c["kind"] == "reachable" and math.isnan(r.max_abs_diff)


@pytest.mark.parametrize("body, message", [
    ("machine: seed000\ncolour: 1\nformulas: [{id: a, axis: B, printed: '1'}]\n", "unknown keys ['colour']"),
    ("title: 3\nformulas: [{id: a, axis: B, printed: '1'}]\n", "'title' must be a string"),
    ("machine: [1]\nformulas: [{id: a, axis: B, printed: '1'}]\n", "'machine' must be a machine name"),
    ("formulas: []\n", "'formulas' must be a non-empty list"),
    ("formulas: [3]\n", "formula 1: expected a mapping"),
    ("definitions: [1]\nformulas: [{id: a, axis: B, printed: '1'}]\n", "'definitions' must be a mapping"),
    ("text_errata: [{where: w}]\nformulas: [{id: a, axis: B, printed: '1'}]\n", "text_errata: a list of"),
    ("- 1\n", "expected a mapping with 'machine' and 'formulas'"),
    ("formulas: [{id: a, axis: B, printed: '1'}, {id: a, axis: B, printed: '1'}]\n", "formula 'a': duplicate id"),
    ("formulas: [{id: a, printed: '1'}]\n", "formula 'a': give exactly one of"),
    ("definitions: {1x: '1'}\nformulas: [{id: a, axis: B, printed: '1'}]\n", "formula 'definitions.1x'"),
])
def test_a_file_error_names_the_file(tmp_path, body, message):
    p = tmp_path / "printed.yaml"
    p.write_text(body)
    with pytest.raises((InputFileError, FormulaError)) as exc:
        load_printed(p)
    assert str(exc.value).startswith(f"{p}: ") and message in str(exc.value), str(exc.value)


def test_proof_details_unit_normal_dependents_and_the_size_bound(model, targets):
    # the unit normal: dz = +-sqrt(1 - dx^2 - dy^2) is what makes this difference 0
    r = run(model, targets, "px - 2.5 + dx^2 + dy^2 + dz^2 - 1", axis="X")
    assert (r.verdict, r.method) == ("holds", "symbolic")
    # an FK formula through a dependent axis (W = X): substituted before the proof
    cm = toy(2.5)
    cm.symbols["W"] = sp.Symbol("W", real=True)
    cm.dependent = {"W": X}
    assert symbolic_holds(BoundFormula(Formula(id="F", printed="W + 5/2", output="tool_point.x"), cm))
    # a difference of more than MAX_OPS operations is not simplified: numeric, though it is 0
    mono = [f"dx^{i}*dy^{j}*dz^{k}" for i in range(1, 8) for j in range(1, 6) for k in range(1, 6)]
    parts = {f"b{j}": " + ".join(mono[j::4]) for j in range(4)}
    f = Formula(id="F", printed="px - 2.5 + (sin(px)^2 + cos(px)^2 - 1)*(b0 + b1 + b2 + b3)", axis="X")
    b = BoundFormula(f, model, parse_definitions(parts, model.symbols))
    assert sp.count_ops(b.expr) > 600
    r = check_one(b, targets, {}, True)
    assert (r.verdict, r.method) == ("holds", "numeric")


def test_targets_are_where_the_derivation_reproduces_them():
    """A derivation that is wrong for dz < 0 (|dz| for dz): no target with dz < 0 is kept."""
    cm = toy()
    cm.assignments = [(n, e.xreplace({dz: sp.Abs(dz)}) if n == "A" else e) for n, e in cm.assignments]
    tg = sample_targets(cm, samples=100, seed=2)
    assert tg.values["dz"].min() > 0
