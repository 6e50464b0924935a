"""`drillrivet check` on a six-axis robot: the shipped transcription of Hawkins' UR5 closed form
(docs/printed/ur5.yaml) holds against the shipped UR5; wrong variants fail with their diagnosis
and a counterexample that is the FK image of the joint values it names; a robot outside the
classes is refused with derive's message. The transcription is also checked by an oracle written
here (numpy, the DH forward kinematics of models.robot), independent of the checker."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from drillrivet.cli.main import main
from drillrivet.foundation.errors import FormulaError
from drillrivet.models.robot import forward_pose, load_robot
from drillrivet.symbolic.check import check_formulas

ROOT = Path(__file__).resolve().parents[2]
UR5 = ROOT / "docs" / "printed" / "ur5.yaml"
D1, A2, A3, D4, D5, D6 = 89.159, -425.0, -392.25, 109.15, 94.65, 82.3   # UR's published DH (mm)


def hawkins(R, t, s1, s5, s3):
    """Hawkins' closed form, written here with numpy from the paper's equations (one branch)."""
    p05 = t - D6 * R[:, 2]
    th1 = math.atan2(p05[1], p05[0]) + s1 * math.acos(D4 / math.hypot(p05[0], p05[1])) + math.pi / 2
    c1, sn1 = math.cos(th1), math.sin(th1)
    th5 = s5 * math.acos((t[0] * sn1 - t[1] * c1 - D4) / D6)
    s5v = math.sin(th5)
    th6 = math.atan2((-R[0, 1] * sn1 + R[1, 1] * c1) / s5v, (R[0, 0] * sn1 - R[1, 0] * c1) / s5v)
    p04 = p05 + D5 * (math.sin(th6) * R[:, 0] + math.cos(th6) * R[:, 1])
    p14x, p14z = c1 * p04[0] + sn1 * p04[1], p04[2] - D1
    n14 = math.hypot(p14x, p14z)
    th3 = s3 * math.acos((n14**2 - A2**2 - A3**2) / (2 * A2 * A3))
    th2 = math.atan2(-p14z, -p14x) - math.asin(-A3 * math.sin(th3) / n14)
    x4 = math.cos(th5) * (math.cos(th6) * R[:, 0] - math.sin(th6) * R[:, 1]) - s5v * R[:, 2]
    X14x, X14y = c1 * x4[0] + sn1 * x4[1], x4[2]
    c23, s23 = math.cos(th2 + th3), math.sin(th2 + th3)
    th4 = math.atan2(-s23 * X14x + c23 * X14y, c23 * X14x + s23 * X14y)
    return np.array([th1, th2, th3, th4, th5, th6])


def test_the_transcription_reproduces_the_pose_on_every_branch():
    """The oracle: at FK images of random joint values, Hawkins' 8 solutions reproduce the pose
    (the shipped UR5 description's FK) and one of them is the generating joint vector."""
    r = load_robot("ur5")
    rng = np.random.default_rng(7)
    found = 0
    for q in rng.uniform(-np.pi, np.pi, (40, 6)):
        R, t = forward_pose(r, q)
        sols = []
        for s1 in (1, -1):
            for s5 in (1, -1):
                for s3 in (1, -1):
                    try:
                        sol = hawkins(R, t, s1, s5, s3)
                    except ValueError:          # acos/asin of more than 1: no such branch here
                        continue
                    R2, t2 = forward_pose(r, sol)
                    assert np.abs(t2 - t).max() < 1e-9 and np.abs(R2 - R).max() < 1e-12
                    sols.append(sol)
        wrapped = [np.abs((s - q + np.pi) % (2 * np.pi) - np.pi).max() for s in sols]
        found += min(wrapped) < 1e-9
    assert found == 40


@pytest.fixture(scope="module")
def shipped():
    return check_formulas(UR5, samples=1000)


def test_the_shipped_ur5_file_holds_on_the_branches_it_describes(shipped):
    assert shipped.kind == "robot" and shipped.machine == "ur5" and shipped.exit_code == 0
    assert [r.verdict for r in shipped.results] == ["holds"] * 9
    assert all(r.method == "numeric" and r.max_abs_diff <= 1e-9 for r in shipped.results)
    by = {r.formula.id: r for r in shipped.results}
    assert by["theta1 (+)"].branches == ((1, 1, 1), (1, 1, -1), (1, -1, 1), (1, -1, -1))
    assert by["theta3 (+)"].branches == ((1, 1, -1), (1, -1, -1), (-1, 1, -1), (-1, -1, -1))
    assert len(by["theta6"].branches) == 8 and by["theta6"].samples == 1000
    assert by["theta2"].reference.startswith("subproblem 1 -> J2")


def _file(formulas, definitions=None):
    d = yaml.safe_load(UR5.read_text())
    d["formulas"] = formulas
    d["definitions"].update(definitions or {})
    return d


F = {f["id"]: f for f in yaml.safe_load(UR5.read_text())["formulas"]}
VARIANTS = [
    # id, formula, expected verdict, expected diagnosis (prefix)
    ("pi/2 sign", dict(F["theta1 (+)"], printed="atan2(p05y, p05x) + acos(d4/sqrt(p05x^2 + p05y^2)) - pi/2"),
     "fails", "the sign of the printed term -pi/2 is flipped"),
    ("theta6 swapped", dict(F["theta6"], printed="atan2((R00*sin(J1) - R10*cos(J1))/sin(J5), "
                                                 "(-R01*sin(J1) + R11*cos(J1))/sin(J5))"),
     "fails", "atan2's arguments swapped"),
    ("theta2 +asin", dict(F["theta2"], printed="atan2(-p14z, -p14x) + asin(-a3*sin(J3)/sqrt(p14x^2 + p14z^2))"),
     "fails", "the sign of the printed term -asin(a3*sin(J3)/sqrt(p14x**2 + p14z**2)) is flipped"),
    ("theta5 d4 sign", dict(F["theta5 (+)"], printed="acos((tx*sin(J1) - ty*cos(J1) + d4)/d6)"),
     "fails", "undefined at every target"),
    ("theta4 negated", dict(F["theta4"], printed="-atan2(X34y, X34x)"),
     "fails", "the derived value negated"),
    ("theta4 extra", dict(F["theta4"], printed="atan2(X34y, X34x) + sin(J1)/100"),
     "fails", "an extra term: sin(J1)/100"),
    ("elbow sign", dict(F["theta3 (+)"], branch=["both", "both", 1]),
     "fails", "the other branch: holds on branch (+1, +1, -1)"),
    ("elbow both", dict(F["theta3 (+)"], branch="both"),
     "holds on a subset", "on branch (+1, +1, +1): the other branch: holds on branch (+1, +1, -1)"),
    ("FK tz", {"id": "FK tz", "output": "tz", "printed": "d1 + a3*sin(J2+J3) + a2*sin(J2) - d5*(cos(J2+J3)*cos(J4)"
               " - sin(J2+J3)*sin(J4)) - d6*sin(J5)*(cos(J2+J3)*sin(J4) + sin(J2+J3)*cos(J4))"}, "holds", None),
    ("FK tz no d6", {"id": "FK tz no d6", "output": "tz", "printed": "d1 + a3*sin(J2+J3) + a2*sin(J2) - "
                     "d5*(cos(J2+J3)*cos(J4) - sin(J2+J3)*sin(J4))"}, "fails", None),
]


@pytest.fixture(scope="module")
def variants():
    res = check_formulas(_file([dict(f, id=i) for i, f, _, _ in VARIANTS]), samples=1000)
    return {r.formula.id: r for r in res.results}


@pytest.mark.parametrize("case", VARIANTS, ids=[v[0] for v in VARIANTS])
def test_a_wrong_variant_fails_with_its_diagnosis(variants, case):
    fid, _, verdict, diagnosis = case
    r = variants[fid]
    assert r.verdict == verdict, (r.verdict, r.diagnosis)
    if diagnosis:
        assert r.diagnosis.startswith(diagnosis), r.diagnosis
    if verdict != "holds":
        c = r.counterexample
        # the counterexample is a pose that is the FK image of the joint values it names
        q = np.radians([c["joints_deg"][j] for j in ("J1", "J2", "J3", "J4", "J5", "J6")])
        R, t = forward_pose(load_robot("ur5"), q)
        np.testing.assert_allclose(t, c["position"], atol=1e-9)
        np.testing.assert_allclose(R, c["rotation"], atol=1e-12)
        assert c["diff"] is None or abs(c["diff"]) > 1e-9


def test_the_missing_wrist_term_is_bounded_by_d6(variants):
    """tz without its d6 term is wrong by d6 sin(theta5) cos(theta2 + theta3 + theta4 ...) : at most d6."""
    r = variants["FK tz no d6"]
    assert 0.9 * D6 < r.max_abs_diff <= D6 + 1e-9 and r.unit == "mm"


def test_the_standard_dh_reading_of_p14_fails():
    """Read p14 in the standard-DH frame 1 (twist alpha1 applied: the arm's plane is x-y), the
    printed theta3 and theta2 fail almost everywhere: the checker says so, with numbers."""
    d = _file([F["theta3 (+)"], F["theta2"]], {"p14z": "sin(J1)*p04x - cos(J1)*p04y"})
    res = check_formulas(d, samples=1000)
    assert [r.verdict for r in res.results] == ["fails", "fails"] and res.exit_code == 3
    assert all(r.max_abs_diff > 0.1 for r in res.results)


def test_cli_exit_codes_and_json(capsys, tmp_path):
    assert main(["check", str(UR5)]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].startswith("robot: ur5; 1000 targets: FK images")
    assert out.splitlines()[-1] == "9 of 9 formulas hold, 0 fail, 0 hold on a subset"
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(_file([VARIANTS[0][1]])))       # sorted keys: definitions in any order
    assert main(["check", str(bad), "--json"]) == 3
    d = json.loads(capsys.readouterr().out)
    assert d["kind"] == "robot" and d["formulas"][0]["branch"][0] == [1, 1, 1]
    assert d["formulas"][0]["counterexample"]["joints_deg"].keys() == {"J1", "J2", "J3", "J4", "J5", "J6"}


def test_robot_branch_and_definition_errors(capsys, tmp_path):
    for formula, message in [
        (dict(F["theta6"], branch=[1, 1]), "formula 'theta6': a robot's branch is a list of 3 signs"),
        (dict(F["theta6"], branch=-1), "formula 'theta6': a robot's branch"),
        (dict(F["theta6"], printed="atan2(R01, Q7)"), "unknown symbol 'Q7' (known: target R00, R01, R02, "
                                                       "R10, R11, R12, R20, R21, R22, tx, ty, tz, pi, and"),
        (dict(F["theta6"], axis="J7"), "unknown axis 'J7' (known: J1, J2, J3, J4, J5, J6)"),
        ({"id": "fk", "output": "tx", "printed": "tx + J1"}, "it uses the target symbol(s) tx"),
    ]:
        p = tmp_path / "f.yaml"
        p.write_text(yaml.safe_dump(_file([formula])))
        assert main(["check", str(p)]) == 1
        err = capsys.readouterr().err
        assert err.startswith("drillrivet check: error: ") and message in err, err
    with pytest.raises(FormulaError, match="definitions.tx"):
        check_formulas(_file([F["theta6"]], {"tx": "1"}))
    with pytest.raises(FormulaError, match="printed geometry values are not supported for a robot"):
        check_formulas(_file([dict(F["theta6"], parameters={"d4": 110})]))


def test_a_robot_outside_the_classes_is_refused_with_derives_message(capsys, tmp_path):
    text = (ROOT / "models" / "data" / "ur5_robot.yaml").read_text()
    bent = tmp_path / "bent.yaml"        # a 5 mm offset between axes 5 and 6: no family applies
    bent.write_text(text.replace("{name: J5, d: 94.65, theta: 0, a: 0,", "{name: J5, d: 94.65, theta: 0, a: 5,"))
    printed = tmp_path / "p.yaml"
    printed.write_text(f"machine: {bent}\nformulas:\n  - {{id: t, axis: J1, printed: 'atan2(ty, tx)'}}\n")
    assert main(["derive", str(bent)]) == 1
    derive_err = capsys.readouterr().err
    assert main(["check", str(printed)]) == 1
    check_err = capsys.readouterr().err
    assert "axes 5 and 6 miss each other by 5 mm" in derive_err
    assert check_err.removeprefix("drillrivet check: ") == derive_err.removeprefix("drillrivet derive: ")
    assert main(["check", str(UR5), "--machine", str(bent)]) == 1
    assert capsys.readouterr().err.removeprefix("drillrivet check: ") == derive_err.removeprefix("drillrivet derive: ")


def test_robot_targets_are_fk_images_within_the_limits():
    from drillrivet.symbolic.check_robot import POSE, robot_check_model, sample_robot_targets

    r = load_robot("ur5")
    cm = robot_check_model(r)
    assert robot_check_model(load_robot("ur5")) is cm          # derived once per content
    tg = sample_robot_targets(cm, r, samples=300, seed=5)
    q = np.column_stack([tg.joints[j] for j in r.joints])
    assert q.shape == (300, 6) and np.all(np.abs(q) <= 2 * np.pi * 0.98)
    R, t = forward_pose(r, q)
    np.testing.assert_allclose(t[:, 0], tg.values["tx"])
    np.testing.assert_allclose(R[:, 1, 2], tg.values["R12"])
    assert set(tg.values) == set(POSE) and list(tg.kind) == ["reachable"] * 300
    assert np.array_equal(sample_robot_targets(cm, r, samples=300, seed=5).values["tz"], tg.values["tz"])


def test_robot_model_fields():
    import sympy as sp

    from drillrivet.symbolic.check_robot import dh_geometry, robot_check_model

    r = load_robot("ur5")
    cm = robot_check_model(r)
    g = dh_geometry(r)
    assert g["d1"] == sp.Rational(89159, 1000) and g["a3"] == sp.Rational(-39225, 100)
    assert g["alpha1"] == sp.pi / 2 and g["alpha5"] == -sp.pi / 2 and g["theta3"] == 0
    assert cm.family == "three_parallel" and cm.labels[0] == "shoulder +, wrist +, elbow +"
    assert cm.rotary == frozenset(r.joints) and cm.limits["J4"] == pytest.approx((-2 * math.pi, 2 * math.pi))
    assert set(cm.outputs) == {"R00", "R01", "R02", "R10", "R11", "R12", "R20", "R21", "R22", "tx", "ty", "tz"}
    assert dh_geometry(r.replace(source=None)) == {} and dh_geometry(r.replace(source="/no/such.yaml")) == {}


def test_the_model_cache_is_bounded_at_8():
    from drillrivet.symbolic import check_robot as cr

    r = load_robot("ur5")
    cm = cr.robot_check_model(r)
    saved = dict(cr._MODELS)
    try:
        key = next(k for k, v in cr._MODELS.items() if v is cm)
        cr._MODELS.clear()
        cr._MODELS.update({("dummy", i): None for i in range(7)})
        cr._MODELS[key] = cm
        assert cr.robot_check_model(r) is cm and len(cr._MODELS) == 8      # a hit: nothing evicted
        del cr._MODELS[("dummy", 0)]
        del cr._MODELS[key]
        cr._MODELS[("dummy", 7)] = None
        cr._MODELS[("dummy", 8)] = None                                    # full: the next miss clears
        cm2 = cr.robot_check_model(r)
        assert cm2 is not cm and list(cr._MODELS.values()) == [cm2]
    finally:
        cr._MODELS.clear()
        cr._MODELS.update(saved)


def test_the_symbolic_forward_model_is_forward_pose():
    """Every FK output of the check model (R00 .. R22, tx, ty, tz in the joints) equals the numeric
    forward kinematics of models.robot at random joint values."""
    import sympy as sp

    from drillrivet.symbolic.check_robot import robot_check_model

    r = load_robot("ur5")
    cm = robot_check_model(r)
    q = np.random.default_rng(11).uniform(-np.pi, np.pi, (20, 6))
    R, t = forward_pose(r, q)
    env = {j: q[:, i] for i, j in enumerate(r.joints)}
    for name, e in cm.outputs.items():
        args = sorted(e.free_symbols, key=str)
        v = np.broadcast_to(sp.lambdify(args, e, "numpy")(*[env[str(a)] for a in args]), (20,))
        ref = t[:, "xyz".index(name[1])] if name[0] == "t" else R[:, int(name[1]), int(name[2])]
        np.testing.assert_allclose(v, ref, atol=1e-9, err_msg=name)
