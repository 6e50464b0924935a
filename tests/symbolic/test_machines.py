"""Every shipped machine through the whole pipeline: derivation -> proof -> generated module ->
runtime, with round trips through the numeric PoE forward kinematics (an independent
implementation), singular directions, and the typed errors of structures outside the class."""

import copy
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import drillrivet
import drillrivet.application.api
from drillrivet.foundation.errors import SingularNormalError, StructureError
from drillrivet.models.machine import load_machine, machine_from_dict
from drillrivet.runtime.fk import forward

NEW = ["xyzac", "xyzbc", "headhead", "headtable"]
SHIPPED = ["seed000"] + NEW


@pytest.fixture(scope="module", params=SHIPPED)
def shipped(request):
    return load_machine(request.param)


@pytest.mark.parametrize("name", NEW)      # seed 000's proof: tests/symbolic/test_derivation.py
def test_proof_has_zero_residuals(name):
    from drillrivet.symbolic.proof import prove
    checks = prove(load_machine(name))
    assert len(checks) == 5 * 2 * 2         # (2 forms x 2 roots + singular) x 2 half-spaces x 2
    assert [c for c in checks if not c.ok] == []


def test_shipped_modules_are_the_committed_ones(shipped):
    from drillrivet.runtime.modules import kinematics
    kin = kinematics(shipped)
    assert kin.module.__name__.startswith("drillrivet.generated.")
    assert kin.module.STRUCTURE == shipped.structure()


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def _check_roundtrip(m, q, tol_mm=1e-9, tol_rad=1e-12):
    pose = forward(m, q)
    sol = drillrivet.solve(pose.point[0], pose.normal[0], m)
    assert not sol.singular
    # every branch reproduces the target through the independent forward kinematics
    for b in sol.branches:
        p2 = forward(m, b.q)
        assert np.abs(p2.point - pose.point).max() < tol_mm * max(1.0, np.abs(pose.point).max() / 1e3)
        assert np.abs(p2.normal - pose.normal).max() < tol_rad * 100
        for c, h in p2.columns.items():
            assert abs(float(h[0]) - b.q[c]) < 1e-9
    # IK(FK(q)) = q: the drawn joint values are one of the branches (rotary modulo 2 pi)
    main = [j for j in m.tool_chain + m.work_chain]
    match = [all(abs(_wrap(b.q[j] - q[j])) < 1e-9 if m.is_rotary(j) else abs(b.q[j] - q[j]) < 1e-6
                 for j in main) for b in sol.branches]
    assert any(match), [(b.branch, {j: (b.q[j], q[j]) for j in main}) for b in sol.branches]
    return sol


@pytest.mark.parametrize("name", SHIPPED)
def test_hypothesis_round_trip_both_branches(name):
    m = load_machine(name)
    main = [j for j in m.tool_chain + m.work_chain]
    seen = set()

    def lim(j):
        lo, hi = m.joints[j].limits
        c, r = (lo + hi) / 2, (hi - lo) / 2 * 0.9
        return st.floats(c - r, c + r, allow_nan=False)

    @settings(max_examples=60, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.too_slow])
    @given(st.fixed_dictionaries({j: lim(j) for j in main}))
    def check(qd):
        q = {j: 0.0 for j in m.joints} | qd
        pose = forward(m, q)
        # stay away from the singular direction (tested below)
        if np.linalg.norm(np.cross(pose.normal[0], drillrivet.application.api.kinematics(m).free_vector)) < 1e-6:
            return
        try:
            sol = _check_roundtrip(m, q)
        except drillrivet.foundation.errors.JointLimitError:
            return              # a dependent axis (seed 000's upper chain, columns) out of limits
        seen.add(sol.branch)
        for b in sol.branches:
            seen.add(("evaluated", b.branch))

    check()
    assert ("evaluated", 1) in seen and ("evaluated", -1) in seen


def test_second_branch_is_chosen_when_it_is_the_feasible_one():
    m = load_machine("xyzac")
    # A = -60 deg: the principal root has A = +60 deg with C + 180; force it out with limits
    tight = m.replace(limits={"A": (-115, 0)})
    q = {"X": 10.0, "Y": -20.0, "Z": -30.0, "A": np.radians(-60), "C": np.radians(25)}
    pose = forward(tight, q)
    sol = drillrivet.solve(pose.point[0], pose.normal[0], tight)
    assert sol.branch == -1 and not sol.branches[0].feasible
    assert sol.axes["A"] == pytest.approx(-60.0, abs=1e-9) and sol.axes["C"] == pytest.approx(25.0, abs=1e-9)
    assert "A = 60 deg outside [-115, 0] deg" in sol.branches[0].reasons


@pytest.mark.parametrize("name, free", [("xyzac", "C"), ("xyzbc", "C"), ("headhead", "C"), ("headtable", "C")])
def test_singular_direction_keeps_the_free_axis_at_current(name, free):
    m = load_machine(name)
    P = forward(m, {j: 0.0 for j in m.joints}).point[0] + [12.0, -7.0, -30.0]   # zero pose: singular
    for current, expect in ((None, 0.0), ({free: 37.5}, 37.5)):
        sol = drillrivet.solve(P, [0, 0, 1], m, current=current)
        assert sol.singular and sol.free_axis == free
        assert sol.axes[free] == pytest.approx(expect, abs=1e-12)
        assert sol.branches[0].q == sol.branches[1].q
        pose = forward(m, sol.q)                 # and it reaches the target
        assert np.allclose(pose.point[0], P, atol=1e-9) and np.allclose(pose.normal[0], [0, 0, 1], atol=1e-12)
    batch = drillrivet.solve_batch([P, P], [[0, 0, 1], [0, 0.6, 0.8]], m, current={free: 37.5})
    assert batch.singular.tolist() == [True, False]
    assert batch.axes[free][0] == pytest.approx(37.5)


def test_singular_direction_still_checks_limits():
    m = load_machine("xyzac").replace(limits={"C": (10, 20)})
    with pytest.raises(SingularNormalError, match=r"parallel to the C axis \(z\).*C = 0 deg outside \[10, 20\]"):
        drillrivet.solve([0, 0, 0], [0, 0, 1], m)
    assert drillrivet.solve([0, 0, 0], [0, 0, 1], m, current={"C": 15}).axes["C"] == pytest.approx(15)


def _xyzac_dict():
    return copy.deepcopy(load_machine("xyzac").to_dict())


def test_one_revolute_joint_is_a_typed_error():
    d = _xyzac_dict()
    d["joints"].pop("C")
    d["work_chain"] = ["A"]
    with pytest.raises(StructureError, match=r"1 revolute joint \(A\) in the tool and work chains"):
        drillrivet.solve([0, 0, 0], [0, 0, 1], machine_from_dict(d, "four-axis.yaml"))


def test_three_revolute_joints_are_a_typed_error_and_locked_fixes_it():
    d = _xyzac_dict()
    d["joints"]["B"] = {"type": "revolute", "axis": [0, 1, 0], "point": [0, 0, 650], "limits": [-30, 30]}
    d["tool_chain"] = ["X", "Y", "Z", "B"]
    with pytest.raises(StructureError, match=r"3 revolute joints \(B, A, C\).*redundant.*locked"):
        drillrivet.solve([0, 0, 0], [0, 0.6, 0.8], machine_from_dict(d, "six-axis.yaml"))
    d["locked"] = {"B": 0}
    m = machine_from_dict(d, "six-axis.yaml")
    sol = drillrivet.solve([5, 6, 7], [0, 0.6, 0.8], m)
    assert sol.q["B"] == 0.0 and "B" not in sol.axes
    pose = forward(m, sol.q)
    assert np.allclose(pose.point[0], [5, 6, 7], atol=1e-9)


def test_parallel_prismatic_axes_name_what_is_lacking():
    d = _xyzac_dict()
    d["joints"]["Y"]["axis"] = [1, 0, 0]
    with pytest.raises(StructureError, match="prismatic axes X and Y are parallel: the target cannot be "
                                             "reached along y"):
        drillrivet.solve([0, 0, 0], [0, 0.6, 0.8], machine_from_dict(d, "bad.yaml"))


def test_parallel_revolute_axes_are_a_typed_error():
    d = _xyzac_dict()
    d["joints"]["A"]["axis"] = [0, 0, 1]
    with pytest.raises(StructureError, match="revolute axes A and C are parallel"):
        drillrivet.solve([0, 0, 0], [0, 0.6, 0.8], machine_from_dict(d, "bad.yaml"))


PROBE = """
import sys
import drillrivet
from drillrivet.models.machine import load_machine
m = load_machine({path!r})
sol = drillrivet.solve([1, 2, 3], [0, 0.6, 0.8], m)
print(int("sympy" in sys.modules), sol.axes["A"])
"""


def test_first_use_derives_into_the_cache_then_no_sympy(tmp_path):
    d = _xyzac_dict()
    d["name"] = "xyzac-renamed"
    d["points"]["A_renamed"] = d["points"].pop("A_pivot")       # another structure (point name)
    d["joints"]["A"]["point"] = "A_renamed"
    import yaml
    f = tmp_path / "m.yaml"
    f.write_text(yaml.safe_dump(d))
    env = {"DRILLRIVET_CACHE": str(tmp_path / "cache"), "PATH": "/usr/bin:/bin"}
    run = [sys.executable, "-c", PROBE.format(path=str(f))]
    first = subprocess.run(run, capture_output=True, text=True, env=env)
    assert first.returncode == 0, first.stderr
    cached = list((tmp_path / "cache").glob("xyzac_renamed_*.py"))
    assert len(cached) == 1
    second = subprocess.run(run, capture_output=True, text=True, env=env)
    assert second.returncode == 0, second.stderr
    used_sympy_first, a1 = first.stdout.split()
    used_sympy_second, a2 = second.stdout.split()
    assert (used_sympy_first, used_sympy_second) == ("1", "0") and a1 == a2
    # the same answer as the shipped machine (same geometry, renamed point)
    assert float(a1) == pytest.approx(drillrivet.solve([1, 2, 3], [0, 0.6, 0.8], "xyzac").axes["A"], abs=1e-12)


def test_derive_command(capsys, tmp_path):
    from drillrivet.cli.main import main
    out = tmp_path / "mod.py"
    assert main(["derive", "headtable", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "one revolute joint in each chain" in text and "20 of 20 residuals simplify to 0" in text
    assert out.read_text() == (__import__("drillrivet.generated.head_table", fromlist=["x"]).__file__
                               and open(__import__("drillrivet.generated.head_table", fromlist=["x"]).__file__).read())


def test_derive_command_reports_a_structure_error(capsys, tmp_path):
    import yaml
    from drillrivet.cli.main import main
    d = _xyzac_dict()
    d["joints"].pop("C")
    d["work_chain"] = ["A"]
    f = tmp_path / "four.yaml"
    f.write_text(yaml.safe_dump(d))
    assert main(["derive", str(f)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "1 revolute joint (A)" in err and "four.yaml" in err


def test_proof_detects_a_wrong_formula():
    """Negative control: a derivation with one formula off by 1 mm does not prove."""
    import sympy as sp
    from drillrivet.symbolic.derive import derive
    from drillrivet.symbolic.proof import prove
    d = derive(load_machine("headhead"))
    d.assignments = [(v, e + 1 if str(v) == "Y" else e) for v, e in d.assignments]
    d.algebraic = [(v, e + 1 if str(v) == "Y" else e) for v, e in d.algebraic]
    bad = [c for c in prove(derivation=d) if not c.ok]
    assert {c.form for c in bad} == {"trigonometric", "algebraic"}
    assert all(c.name == "FK(IK) point - P" for c in bad)
    assert any(sp.simplify(sum(abs(e) for e in c.residual)) != 0 for c in bad)


def _cli(capsys, *argv):
    from drillrivet.cli.main import main
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_cli_ik_any_machine_json_all_branches_current(capsys, tmp_path):
    import json
    m = load_machine("headtable")
    q = {"X": 40.0, "Y": -30.0, "Z": -100.0, "B": np.radians(-35.0), "C": np.radians(120.0)}
    pose = forward(m, q)
    P, O = pose.point[0], pose.normal[0]
    args = ["ik", "--machine", "headtable", "--point", *(repr(float(v)) for v in P), "--normal", *(repr(float(v)) for v in O)]
    rc, out, _ = _cli(capsys, *args, "--json")
    d = json.loads(out)
    assert rc == 0 and list(d) == ["X", "Y", "Z", "B", "C"]
    sol = drillrivet.solve(P, O, "headtable")
    assert d == pytest.approx(sol.axes, abs=1e-12)
    rc, out, _ = _cli(capsys, *args, "--json", "--all-branches")
    b = json.loads(out)
    assert [x["branch"] for x in b] == [1, -1] and all(x["feasible"] for x in b)
    # --current near the drawn pose picks the branch that reproduces it (B = -35 deg)
    cur = tmp_path / "cur.json"
    cur.write_text(json.dumps({"B": -30.0, "C": 100.0}))
    rc, out, _ = _cli(capsys, *args, "--json", "--current", str(cur))
    d = json.loads(out)
    assert d["B"] == pytest.approx(-35.0, abs=1e-9) and d["C"] == pytest.approx(120.0, abs=1e-9)
    rc, out, _ = _cli(capsys, *args, "--all-branches")
    assert "machine: head-table" in out and "branches:" in out and "target (work frame)" in out


def test_cli_ik_singular_note_and_json_key(capsys, tmp_path):
    import json
    P = forward(load_machine("xyzac"), {j: 0.0 for j in "XYZAC"}).point[0] + [5.0, 5.0, -20.0]
    args = ["ik", "--machine", "xyzac", "--point", *(repr(float(v)) for v in P), "--normal", "0", "0", "1"]
    rc, out, _ = _cli(capsys, *args)
    assert rc == 0 and "note: singular direction" in out and "C kept at 0 deg" in out
    cur = tmp_path / "cur.json"
    cur.write_text(json.dumps({"C": 12.5}))
    rc, out, _ = _cli(capsys, *args, "--json", "--current", str(cur))
    d = json.loads(out)
    assert d["singular"] is True and d["C"] == 12.5 and d["A"] == pytest.approx(0.0, abs=1e-12)


def test_cli_batch_columns_are_the_machines_axes(capsys, tmp_path):
    m = load_machine("xyzbc")
    rng = np.random.default_rng(3)
    from drillrivet.application.workspace import sample_targets
    P, O, _ = sample_targets(m, 20, rng)
    fin, fout = tmp_path / "in.csv", tmp_path / "out.csv"
    fin.write_text("x,y,z,dx,dy,dz\n" + "".join(",".join(repr(float(v)) for v in [*p, *o]) + "\n" for p, o in zip(P, O)))
    rc, _, err = _cli(capsys, "ik", "--machine", "xyzbc", "--batch", str(fin), "--out", str(fout))
    assert rc == 0 and "solved 20 targets" in err
    lines = fout.read_text().splitlines()
    assert lines[0] == "X,Y,Z,B,C" and len(lines) == 21
    got = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    ref = drillrivet.solve_batch(P, O, m).as_array()
    assert np.array_equal(got, ref)
    single = np.array([[drillrivet.solve(p, o, m).axes[a] for a in m.axes] for p, o in zip(P, O)])
    assert np.allclose(got, single, atol=1e-9)


def test_machine_by_name_or_unknown(capsys):
    rc, _, err = _cli(capsys, "ik", "--machine", "nosuch", "--point", "0", "0", "0", "--normal", "0", "0", "1")
    assert rc == 1 and "nosuch" in err and err.count("\n") == 1


NUTATING = Path(__file__).parents[1] / "data" / "nutating_table.yaml"


def test_tilted_axes_unreachable_directions_are_typed_errors(tmp_path):
    """A nutating (45 deg) B axis reaches only directions with O_z >= 0: the rest is a typed
    error, never a NaN; reachable ones solve and the independent FK reproduces them."""
    from drillrivet.foundation.errors import InvalidTargetError
    m = load_machine(NUTATING)
    for O in ([0.05, 0.0, -0.99874922], [0, 0, -1]):
        with pytest.raises(InvalidTargetError, match="cannot be reached"):
            drillrivet.solve([0, 0, 0], O, m)
    with pytest.raises(InvalidTargetError, match="target 1: direction"):
        drillrivet.solve_batch([[0, 0, 0]] * 2, [[0, 0.6, 0.8], [0, 0, -1]], m)
    sol = drillrivet.solve([5, 6, 7], [0.3, -0.2, 0.932738], m)
    pose = forward(m, sol.q)
    assert np.allclose(pose.point[0], [5, 6, 7], atol=1e-9)
    assert drillrivet.solve([5, 6, 7], [0, 0, 1], m).singular
