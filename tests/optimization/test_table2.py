"""Forward check of seed 000's Table 2 with Drake, and the bounds on the paper's x-offsets."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from drillrivet.cli.main import main
from drillrivet.application.api import solve
from drillrivet.application.crosscheck import table2_methods
from drillrivet.optimization import table2 as t2
from drillrivet.optimization import table2_bounds as tb

METHODS = table2_methods()

DOC = Path(__file__).resolve().parents[2] / "docs" / "table2.md"


@pytest.fixture(scope="module")
def report():
    from drillrivet.application.crosscheck import table2_report

    return table2_report()


def test_drake_fk_of_table1_equals_numpy_fk(report, machine, example):
    t1 = {a: v for a, (v, _) in example.table1.items()}
    ref = tb.numpy_points(machine, example.point, heights={c: t1[c] for c in tb.COLUMNS},
                          axes={a: t1[a] for a in tb.MACHINE_AXES}, methods=METHODS)
    for k in tb.POINTS:
        assert np.allclose(report.drake["table1"][k], ref[k], atol=1e-9), k
    # B of the bracket from Table 1's columns: asin((Z3 - Z1) / l12), independent formula
    B = math.degrees(math.asin((t1["Z3"] - t1["Z1"]) / machine.lengths["l12"]))
    assert report.bracket["table1"]["B_deg"] == pytest.approx(B, abs=1e-10)


def test_closed_form_points_coincide(report, machine, example):
    pts = report.drake["closed_form"]
    assert np.allclose(pts["tool_tip"], pts["rivet_point"], atol=1e-9)
    assert np.allclose(pts["bucking_bar"], pts["rivet_point"], atol=1e-9)
    sol = solve(example.point, example.normal, machine)
    ref = tb.numpy_points(machine, example.point, q=sol.q, methods=METHODS)
    for k in tb.POINTS:
        assert np.allclose(pts[k], ref[k], atol=1e-9)
    # rivet point in world, by hand: x = O_w,x + px cos B + pz sin B, y = py + O_w,y
    B = sol.q["B"]
    P, O_w = example.point, machine.points["O_w"]
    assert pts["rivet_point"][0] == pytest.approx(O_w[0] + P[0] * math.cos(B) + P[2] * math.sin(B), abs=1e-9)
    assert pts["rivet_point"][1] == pytest.approx(O_w[1] + P[1], abs=1e-9)


def test_paper_offsets_and_differences(report):
    po = report.offsets(report.paper)
    assert po["tool_tip-rivet_point"][0] == pytest.approx(0.324, abs=1e-9)
    assert po["bucking_bar-rivet_point"][0] == pytest.approx(-0.176, abs=1e-9)
    assert po["tool_tip-bucking_bar"][0] == pytest.approx(0.5, abs=1e-9)
    d = report.diffs("table1")
    # Drake - paper in x: the tool tip 0.315 short, the bucking bar 0.185 beyond, rivet 0.009
    assert d["tool_tip"][0] == pytest.approx(-0.315, abs=1e-4)
    assert d["bucking_bar"][0] == pytest.approx(0.185, abs=1e-4)
    assert abs(d["rivet_point"][0]) < 0.01
    # y and z agree to a few micrometres
    for k in tb.POINTS:
        assert np.all(np.abs(d[k][1:]) < 0.008)


def test_tool_to_bucking_bar_x_gap_does_not_depend_on_any_axis_value(machine, rng):
    """x(tool tip) - x(bucking bar) = x(P_A1) - x(O_t) for every axis value (Drake FK)."""
    for _ in range(10):
        axes = {"X": rng.uniform(-2000, 2000), "Y1": rng.uniform(-900, 500), "Y2": rng.uniform(-900, 500),
                "Z5": rng.uniform(-700, 200), "A1": rng.uniform(-30, 30), "A2": rng.uniform(-30, 30),
                "Z": rng.uniform(-700, 200), "B": rng.uniform(-4, 4)}
        r = t2.forward_axes(axes, machine)
        gap = r["tool_tip"][0] - r["bucking_bar"][0]
        assert gap == pytest.approx(machine.points["P_A1"][0] - machine.points["O_t"][0], abs=1e-9)


def test_rounding_bounds(report):
    b = report.bounds["table1"].bound
    # the tool tip - bucking bar gap: only P_A1 x and O_t x (2 printed decimals) can move it
    assert b["tool_tip-bucking_bar"][0] == pytest.approx(0.01, abs=1e-9)
    assert report.offsets(report.paper)["tool_tip-bucking_bar"][0] > 40 * b["tool_tip-bucking_bar"][0]
    # O_w x is printed as an integer (2205): +-0.5 on the rivet point's x
    assert b["rivet_point"][0] == pytest.approx(0.5, abs=0.002)
    assert report.bounds["table1_without_O_w_x"].bound["rivet_point"][0] < 0.002
    # Table 1's own rounding moves the offsets by less than a micrometre per printed unit
    vb = report.bounds["table1_values_only"].bound
    assert vb["tool_tip-bucking_bar"][0] < 1e-9
    assert vb["tool_tip-rivet_point"][0] < 0.001


def test_linear_bound_holds_at_random_corners(machine, example):
    """The worst-case linear bound is not beaten by sampled corners of the rounding box."""
    rb = tb.rounding_bound("table1", machine, example, methods=METHODS)
    inputs = tb.printed_inputs()
    names = [k for k in rb.inputs]
    base = tb._quantities(tb._evaluate(machine, example, "table1", methods=METHODS))
    rng = np.random.default_rng(99)
    for _ in range(8):
        s = rng.choice([-1.0, 1.0], size=len(names))
        ch = {n: (inputs[n][0], inputs[n][1], si * inputs[n][2]) for n, si in zip(names, s)}
        got = tb._quantities(tb._evaluate(machine, example, "table1", ch, methods=METHODS))
        for q in base:
            assert np.all(np.abs(got[q] - base[q]) <= rb.bound[q] * (1 + 1e-3) + 1e-9), q


def test_alternatives(report, machine, example):
    c = {x["name"]: x for x in report.candidates}
    t1 = {a: v for a, (v, _) in example.table1.items()}
    as_described = c["as described (Table 1 values)"]
    assert abs(as_described["offsets_x"]["tool_tip-bucking_bar"]) < 1e-9
    printed = c["P_A1 x as printed (630.35)"]
    assert printed["offsets_x"]["tool_tip-bucking_bar"] == pytest.approx(630.35 + 600.35, abs=1e-9)
    # B over the other lever, and B's sign: independent formula for the rivet's world x
    P, O_w = example.point, machine.points["O_w"]
    for name, B in (("other column pairing (lever l23 = 1400 mm)",
                     math.asin((t1["Z3"] - t1["Z1"]) / machine.lengths["l23"])),
                    ("B sign flipped", -math.asin((t1["Z3"] - t1["Z1"]) / machine.lengths["l12"]))):
        x = O_w[0] + P[0] * math.cos(B) + P[2] * math.sin(B)
        assert c[name]["x"]["rivet_point"] == pytest.approx(x, abs=1e-6), name
    # the bracket held at the Z3/Z4 line drifts by l12 (1 - cos B) toward -x
    B = math.asin((t1["Z3"] - t1["Z1"]) / machine.lengths["l12"])
    held = c["bracket held in x at the Z3/Z4 line"]["x"]["rivet_point"]
    assert held - as_described["x"]["rivet_point"] == pytest.approx(
        -machine.lengths["l12"] * (1 - math.cos(B)), abs=2e-4)
    r = report.required
    assert r["x_A1"] == pytest.approx(-600.035, abs=1e-9)
    assert r["x_t"] == pytest.approx(-600.535, abs=1e-9)


def test_cli_fk_table2(capsys):
    assert main(["fk", "--table2", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d["drake"]) == {"table1", "closed_form"}
    assert d["paper_offsets"]["tool_tip-bucking_bar"][0] == pytest.approx(0.5)
    assert main(["fk", "--table2"]) == 0
    assert "rounding bound" in capsys.readouterr().out


def test_cli_fk_axes(tmp_path, capsys, example):
    f = tmp_path / "axes.json"
    f.write_text(json.dumps({a: v for a, (v, _) in example.table1.items()}))
    assert main(["fk", "--axes", str(f), "--point", *map(str, example.point), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["plant"] == "pogo" and len(d["work_point"]) == 3
    ref = t2.forward_axes({a: v for a, (v, _) in example.table1.items()}, point=example.point)
    assert np.allclose(d["tool"], ref["bucking_bar"], atol=1e-9)
    assert np.allclose(d["opposed_tool"], ref["tool_tip"], atol=1e-9)
    assert np.allclose(d["work_point"], ref["rivet_point"], atol=1e-9)
    assert np.allclose(d["target_point"], example.point, atol=0.01)    # Table 1 is rounded
    f.write_text(json.dumps({"X": 1.0}))
    assert main(["fk", "--axes", str(f)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "missing" in err
    f.write_text(json.dumps({"X": 1.0, "Q7": 2.0}))
    assert main(["fk", "--axes", str(f)]) == 1
    assert "Q7" in capsys.readouterr().err


def test_doc_quotes_the_computed_numbers(report):
    text = DOC.read_text().replace("\u2212", "-")   # the doc writes minus signs as U+2212
    r = report.required
    for s in (f"{r['x_A1']:.3f}", f"{r['x_t']:.3f}", "0.500", "0.010",
              f"{report.drake['table1']['rivet_point'][0]:.5f}",
              f"{report.drake['closed_form']['tool_tip'][0]:.5f}"):
        assert s in text, s


def test_cli_fk_any_machine(tmp_path, capsys):
    """``fk --machine NAME``: Drake FK of given axes equals the numeric PoE of the description."""
    from drillrivet.application.api import forward
    from drillrivet.models.machine import load_machine

    m = load_machine("headtable")
    axes = {"X": 120.0, "Y": -80.0, "Z": -200.0, "B": 35.0, "C": 250.0}
    f = tmp_path / "axes.json"
    f.write_text(json.dumps(axes))
    assert main(["fk", "--machine", "headtable", "--axes", str(f), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    pose = forward(m, {k: (np.radians(v) if m.is_rotary(k) else v) for k, v in axes.items()})
    assert np.allclose(d["tool"], pose.tool_point[0], atol=1e-9)
    assert np.allclose(d["target_point"], pose.point[0], atol=1e-9)
    assert np.allclose(d["target_direction"], pose.normal[0], atol=1e-12)
    assert "opposed_tool" not in d and "columns" not in d
    assert main(["fk", "--machine", "headtable", "--table2"]) == 1
    assert "Table 2" in capsys.readouterr().err
