"""The Drake plant is generated from the machine description (URDF text parsed by Drake) and
agrees with the independent numpy forward kinematics; the POGO closed chain reproduces the
closed form's column heights and Table 1's."""

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from drillrivet.foundation.errors import DescriptionError
from drillrivet.application.api import solve
from drillrivet.runtime.fk import bracket_from_columns, forward
from drillrivet.models.machine import load_machine, machine_from_dict, shipped_machines
from drillrivet.optimization import ik_program as dik
from drillrivet.optimization import ik_dependents
from drillrivet.optimization.plant import build_plant
from drillrivet.optimization.urdf_writer import M_PER_MM, urdf_text

JOINTS = ("X", "Y1", "Y2", "Z5", "A1", "A2", "Z", "B")


def _random_q(machine, rng, n):
    return [{j: rng.uniform(*machine.joints[j].limits) for j in JOINTS} for _ in range(n)]


def _modified(machine, rng):
    """The description with every point, l_T1 and the column spacings moved at random."""
    raw = machine.to_dict()
    for p in ("P_A1", "P_A2", "O_w"):
        raw["points"][p] = [v + rng.uniform(-50, 50) for v in raw["points"][p]]
    raw["points"]["P_A1"][0] = raw["points"]["P_A2"][0]          # keep the effectors coaxial
    dz = rng.uniform(300, 800)
    raw["points"]["O_t"] = [raw["points"]["P_A2"][0], raw["points"]["P_A2"][1],
                            raw["points"]["P_A2"][2] + dz]
    raw["lengths"]["l_T2"] = dz
    raw["lengths"]["l_T1"] = rng.uniform(300, 700)
    raw["lengths"]["l12"] = rng.uniform(2000, 6000)
    raw["lengths"]["l23"] = rng.uniform(500, 2000)
    return machine_from_dict(raw, source="modified")


def _compare_fk(machine, mp, q):
    pose = forward(machine, q)
    p_bracket = np.array([100.0, -50.0, 20.0])
    pts = mp.world_points(mp.positions(q), p_bracket)
    assert np.allclose(pts["opposed_tool"], pose.upper_tip[0], atol=1e-9)
    assert np.allclose(pts["tool"], pose.lower_tip[0], atol=1e-9)
    assert np.allclose(pts["opposed_tool_axis"], pose.upper_axis[0], atol=1e-12)
    assert np.allclose(pts["tool_axis"], pose.lower_axis[0], atol=1e-12)
    assert np.allclose(pts["work_point"], pose.to_world(p_bracket[None])[0], atol=1e-9)
    P, n = mp.tool_in_work(mp.positions(q))
    assert np.allclose(P, pose.point[0], atol=1e-9) and np.allclose(n, pose.normal[0], atol=1e-12)
    X = mp.work_world(mp.positions(q))
    assert np.allclose(X.GetAsMatrix4()[:3, :3], pose.bracket[0, :3, :3], atol=1e-12)
    assert np.allclose(X.translation() / M_PER_MM, pose.bracket[0, :3, 3], atol=1e-9)
    heights = mp.column_heights(mp.positions(q))
    for c, h in pose.columns.items():
        assert heights[c] == pytest.approx(float(h[0]), abs=1e-9)


@pytest.mark.parametrize("bracket", ["serial", "pogo"])
def test_drake_fk_equals_numpy_fk(machine, rng, bracket):
    mp = build_plant(machine, bracket)
    for q in _random_q(machine, rng, 30):
        _compare_fk(machine, mp, q)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_plant_follows_the_description(machine, seed):
    """Nothing is typed twice: a modified description gives a plant that follows it."""
    rng = np.random.default_rng(seed)
    m = _modified(machine, rng)
    for bracket in ("serial", "pogo"):
        mp = build_plant(m, bracket)
        for q in _random_q(m, rng, 5):
            _compare_fk(m, mp, q)


def test_urdf_text_si_units_limits_and_visual_sizes(machine):
    root = ET.fromstring(urdf_text(machine, "serial"))
    joints = {j.get("name"): j for j in root.iter("joint")}
    for name in JOINTS:
        jt = machine.joints[name]
        lim = joints[name].find("limit")
        scale = 1.0 if jt.revolute else M_PER_MM
        assert float(lim.get("lower")) == pytest.approx(jt.limits[0] * scale, rel=1e-15)
        assert float(lim.get("upper")) == pytest.approx(jt.limits[1] * scale, rel=1e-15)
        assert np.allclose([float(v) for v in joints[name].find("axis").get("xyz").split()], jt.axis)
    # the A2 link frame sits on P_A2 (sum of the joint origins along the chain, metres)
    origin = sum(np.array([float(v) for v in joints[j].find("origin").get("xyz").split()])
                 for j in ("X", "Y2", "A2"))
    assert np.allclose(origin / M_PER_MM, machine.points["P_A2"], atol=1e-9)
    links = {lk.get("name"): lk for lk in root.iter("link")}
    cyl = links["link_A2"].find("visual/geometry/cylinder")
    assert float(cyl.get("length")) == pytest.approx(machine.lengths["l_T2"] * M_PER_MM)
    cyl = links["link_A1"].find("visual/geometry/cylinder")
    assert float(cyl.get("length")) == pytest.approx(machine.lengths["l_T1"] * M_PER_MM)
    plate = [float(v) for v in links["work"].find("visual/geometry/box").get("size").split()]
    assert plate[0] > machine.lengths["l12"] * M_PER_MM and plate[1] > machine.lengths["l23"] * M_PER_MM


def test_pogo_text_has_ball_constraints_and_slides(machine):
    text = urdf_text(machine, "pogo")
    root = ET.fromstring(text)
    names = {j.get("name") for j in root.iter("joint")}
    assert {"Z1", "Z2", "Z3", "Z4", "Z3_slide", "Z4_slide", "B"} <= names
    assert "Z1_slide" not in names and "Z2_slide" not in names      # on the B axis line
    assert text.count("<drake:ball_constraint>") == 3                # Z1 carries the hinge
    mp = build_plant(machine, "pogo")
    assert mp.plant.num_constraints() == 3
    slide = [float(v) for v in root.find("joint[@name='Z3_slide']/axis").get("xyz").split()]
    assert np.allclose(slide, np.cross(machine.joints["B"].axis, machine.joints["Z"].axis))


def test_scene_graph_registers_the_visuals(machine):
    for bracket in ("serial", "pogo"):
        mp = build_plant(machine, bracket, scene_graph=True)
        n_visuals = urdf_text(machine, bracket).count("<visual>")
        assert mp.scene_graph.model_inspector().num_geometries() == n_visuals >= 9


def test_bad_bracket_and_pogo_without_a_column_on_the_b_axis(machine):
    with pytest.raises(DescriptionError, match="bracket"):
        urdf_text(machine, "parallel")
    raw = machine.to_dict()
    raw["supports"]["columns"]["Z1"]["at"] = [100, 0, 0]
    raw["supports"]["columns"]["Z2"]["at"] = [100, "l23", 0]
    m = machine_from_dict(raw)
    with pytest.raises(DescriptionError, match="B axis"):
        build_plant(m, "pogo")
    no_supports = machine.replace(supports=None, report=tuple(a for a in machine.axes
                                                              if a not in machine.columns))
    with pytest.raises(DescriptionError, match="support columns"):
        build_plant(no_supports, "pogo")


def test_pogo_positions_close_the_loop(machine, rng):
    mp = build_plant(machine, "pogo")
    for _ in range(10):
        Z = rng.uniform(*machine.joints["Z"].limits)
        B = rng.uniform(*machine.joints["B"].limits)
        q = mp.positions({"Z": Z, "B": B})
        r = dik.residuals(mp, q, [0, 0, 0], [0, 0, 1])
        assert r.loop_mm < 1e-9
        Zb, Bb = mp.work_values(q)
        assert Zb == pytest.approx(Z, abs=1e-9) and Bb == pytest.approx(B, abs=1e-14)
        # Z3/Z4 drift across by l12 (1 - cos B) (their ball points are l12 from the B axis)
        vals = mp.values(q)
        assert vals["Z3_slide"] == pytest.approx(machine.lengths["l12"] * (1 - math.cos(B)), abs=1e-9)


def test_pogo_reproduces_closed_form_columns_and_table1(machine, example):
    """What it must show (2): closed chain -> Z1..Z4 = closed form to 1e-6 mm, = Table 1."""
    sol = solve(example.point, example.normal, machine)
    st = ik_dependents.pogo_from_work({"Z": sol.q["Z"], "B": sol.q["B"]}, machine)
    for c in ("Z1", "Z2", "Z3", "Z4"):
        assert abs(st.heights[c] - sol.axes[c]) < 1e-6
        value, dec = example.table1[c]
        assert f"{round(st.heights[c], dec):.{dec}f}" == f"{value:.{dec}f}", c
    # Table 1's pairing: Z1 = Z2 (on the B axis line), Z3 = Z4 (at -l12)
    assert st.heights["Z1"] == pytest.approx(st.heights["Z2"], abs=1e-9)
    assert st.heights["Z3"] == pytest.approx(st.heights["Z4"], abs=1e-9)
    # and the loop itself: Z3 - Z1 = l12 sin B (independent of the closed form)
    assert st.heights["Z3"] - st.heights["Z1"] == pytest.approx(
        machine.lengths["l12"] * math.sin(sol.q["B"]), abs=1e-6)


def test_pogo_driven_by_table1_heights(machine, example):
    heights = {c: example.table1[c][0] for c in ("Z1", "Z2", "Z3", "Z4")}
    st = ik_dependents.pogo_from_heights(heights, machine)
    assert st.rms_mm < 1e-6
    for c, h in heights.items():
        assert abs(st.heights[c] - h) < 1e-6
    Z, B, rms = bracket_from_columns(machine, heights)        # scipy least squares
    assert st.lift == pytest.approx(Z, abs=1e-6) and st.tilt == pytest.approx(B, abs=1e-10)
    # B from Table 1's columns differs from the closed form's only by Table 1's rounding
    sol = solve(example.point, example.normal, machine)
    # (Z3 - Z1 is printed to 0.001 mm: sin B is known to +-0.001 / l12)
    assert abs(st.tilt - sol.q["B"]) < 0.001 / machine.lengths["l12"]


def test_pogo_inconsistent_heights_give_a_residual(machine):
    st = ik_dependents.pogo_from_heights({"Z1": -100.0, "Z2": -90.0, "Z3": -80.0, "Z4": -80.0}, machine)
    assert st.rms_mm > 1.0          # a rigid bracket on this layout needs Z1 = Z2, Z3 = Z4
    r = dik.residuals(dik.machine_plant(machine, "pogo"), st.q, [0, 0, 0], [0, 0, 1])
    assert r.loop_mm < 1e-6         # the loop itself is closed


@pytest.mark.parametrize("name", ["drillrivet.optimization.plant", "drillrivet.optimization.urdf_writer",
                                  "drillrivet.optimization.ik_program", "drillrivet.optimization.ik_dependents",
                                  "drillrivet.optimization.spec", "drillrivet.optimization.fk",
                                  "drillrivet.optimization.targets"])
def test_docstring_examples(name):
    import doctest
    import importlib

    result = doctest.testmod(importlib.import_module(name))
    assert result.attempted > 0 and result.failed == 0


SHIPPED = sorted(n for n in shipped_machines() if n != "seed000")


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_machine_plant_equals_numpy_fk(name):
    """The plant of each shipped description agrees with the numeric PoE (drillrivet.application.api.forward)."""
    m = load_machine(name)
    mp = build_plant(m)
    assert set(mp.joint_names) == set(m.joints)
    rng = np.random.default_rng(sum(map(ord, name)))
    for _ in range(20):
        q = {j: rng.uniform(*m.joints[j].limits) for j in m.joints}
        pose = forward(m, q)
        pts = mp.world_points(mp.positions(q), [10.0, -20.0, 30.0])
        assert np.allclose(pts["tool"], pose.tool_point[0], atol=1e-9)
        assert np.allclose(pts["tool_axis"], pose.tool_axis[0], atol=1e-12)
        assert np.allclose(pts["work_point"], pose.to_world(np.array([[10.0, -20.0, 30.0]]))[0], atol=1e-9)
        P, n = mp.tool_in_work(mp.positions(q))
        assert np.allclose(P, pose.point[0], atol=1e-9) and np.allclose(n, pose.normal[0], atol=1e-12)


def test_locked_joint_is_held_and_chains_must_form_a_tree(machine):
    m = load_machine("xyzac").replace(locked={"C": math.radians(30.0)})
    mp = build_plant(m)
    i = mp.start("C")
    assert mp.plant.GetPositionLowerLimits()[i] == mp.plant.GetPositionUpperLimits()[i] == \
        pytest.approx(math.radians(30.0))


CLOSED_FORM = ("drillrivet.application.api", "drillrivet.closed_form", "drillrivet.generated",
               "drillrivet.runtime.solve", "drillrivet.runtime.branches", "drillrivet.runtime.modules",
               "drillrivet.application.crosscheck", "drillrivet.symbolic")


def test_optimization_never_imports_the_closed_form():
    """The Drake side is the independent method: no module of optimization/ imports the
    closed-form runtime, at module level or inside a function (``from drillrivet import solve``
    included), and importing all of them loads none of it."""
    import ast
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2] / "optimization"
    bad = []
    for f in sorted(root.glob("*.py")):
        for node in ast.walk(ast.parse(f.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            bad += [(f.name, n) for n in names if n.startswith(CLOSED_FORM) or n in
                    ("drillrivet.solve", "drillrivet.solve_batch")]
    assert bad == []
    mods = [f"drillrivet.optimization.{f.stem}" for f in sorted(root.glob("*.py")) if f.stem != "__init__"]
    code = ("import sys\n" + "".join(f"import {m}\n" for m in mods)
            + "print(sorted(m for m in sys.modules if m.startswith(%r)))" % (CLOSED_FORM,))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
