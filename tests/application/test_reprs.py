"""Issue 23: notebook-friendly results -- short reprs and ``_repr_html_`` in user units (mm,
degrees), ``CalibrationResult.to_frame()``, and DataFrame batches with ``branch``, ``singular``
and the input's other columns passed through."""

from __future__ import annotations

import math
import re
from html.parser import HTMLParser

import numpy as np
import pytest
import yaml

import drillrivet
from drillrivet.calibration import calibrate, measure_normal
from drillrivet.calibration.beams import readings
from drillrivet.calibration.example import design_planes, nominal_rig, simulate, true_rig
from drillrivet.foundation.errors import InvalidTargetError
from drillrivet.models.fields import data_file
from drillrivet.models.machine import load_example, load_machine
from drillrivet.models.rig import load_rig, rig_from_dict

pd = pytest.importorskip("pandas")


class _Cells(HTMLParser):
    """The text of every <td> by row, and the caption."""

    def __init__(self):
        super().__init__()
        self.rows, self.caption, self._in, self._buf = [], "", None, ""

    def handle_starttag(self, tag, attrs):
        if tag == "tr":
            self.rows.append([])
        if tag in ("td", "caption"):
            self._in, self._buf = tag, ""

    def handle_endtag(self, tag):
        if tag == "td":
            self.rows[-1].append(self._buf)
        elif tag == "caption":
            self.caption = self._buf
        self._in = None

    def handle_data(self, data):
        if self._in:
            self._buf += data


def cells(html: str) -> _Cells:
    p = _Cells()
    p.feed(html)
    p.rows = [r for r in p.rows if r]
    return p


@pytest.fixture(scope="module")
def example_solution():
    ex = load_example()
    return drillrivet.solve(ex.point, ex.normal)


def test_solution_repr_is_short_and_in_mm_deg(example_solution):
    sol = example_solution
    r = repr(sol)
    assert len(r) < 320 and "\n" not in r and "branches" not in r
    for a, v in sol.axes.items():
        unit = "deg" if a in ("A1", "A2", "B") else "mm"
        assert f"{a}={v:.4f} {unit}" in r
    assert "A2=18.1164 deg" in r and r.endswith("branch +1)")     # Table 1: 18.1164 deg
    c = cells(sol._repr_html_())
    assert [row[0] for row in c.rows] == list(sol.axes)
    for name, value, unit in c.rows:
        assert float(value) == pytest.approx(sol.axes[name], abs=5e-5)
        assert unit == ("deg" if name in ("A1", "A2", "B") else "mm")
    assert "branch +1 (1 of 2 feasible)" in c.caption


def test_machine_repr_gives_the_limits_in_degrees_as_in_the_file():
    """Every axis's limits as written in the description (degrees), not radians."""
    m = load_machine()
    raw = yaml.safe_load(data_file("seed000_gantry.yaml").read_text())
    r = repr(m)
    assert r.startswith("Machine('seed000-gantry': tool chain X, Y2, A2; work chain Z, B; axes ")
    for j, spec in raw["joints"].items():
        if j in m.axes:
            lo, hi = spec["limits"]
            unit = "deg" if spec["type"] == "revolute" else "mm"
            assert f"{j} [{lo:g}, {hi:g}] {unit}" in r, j
    assert "0.610865" not in r and "radian" not in r            # 35 deg is 0.610865 rad
    c = cells(m._repr_html_())
    rows = {row[0]: row for row in c.rows}
    assert rows["A2"][3] == "[-35, 35] deg" and rows["B"][4] == "virtual"
    assert rows["Z1"][1] == "column" and rows["Y1"][4] == "opposed"
    u = cells(load_machine(drillrivet.__path__[0] + "/../tests/data/tabletable.yaml")._repr_html_())
    assert {row[0]: row[3] for row in u.rows}["A"] == "[-100, 100] deg"


def test_normal_measurement_repr_and_html():
    rig = load_rig()
    L = readings(rig.origins, rig.directions, rig.datum_plane[None])[0]
    m = measure_normal(rig, L)
    r = repr(m)
    assert r.startswith("NormalMeasurement(normal=(0.544989, 0.445991, 0.709985), ±0.0079 deg RMS, "
                        "4 of 4 beams, model plane")
    assert f"{m.uncertainty_deg:.4f}" == "0.0079" and len(r) < 250
    c = cells(m._repr_html_())
    assert [row[0] for row in c.rows] == list(rig.names) and all(row[3] == "yes" for row in c.rows)
    for row, p in zip(c.rows, m.points):
        np.testing.assert_allclose([float(v) for v in row[1].strip("()").split(",")], p, atol=5e-5)


def test_html_escapes_names():
    rig = rig_from_dict({"name": "r", "reading_sigma": 0.01, "beams": [
        {"name": f"<b{i}>", "origin": o, "direction": [0, 0, -1]}
        for i, o in enumerate([[0, 0, 0], [10, 0, 0], [0, 10, 0]])]})
    h = measure_normal(rig, [5.0, 5.0, 5.0])._repr_html_()
    assert "<b0>" not in h and "&lt;b0&gt;" in h


@pytest.fixture(scope="module")
def calibration():
    truth, nominal, P = true_rig(), nominal_rig(), design_planes()
    return calibrate(P, simulate(truth, P, noise=0.01, seed=2), nominal)


def test_calibration_to_frame(calibration):
    res = calibration
    df = res.to_frame()
    assert list(df.index) == list(res.names) and df.index.name == "beam"
    np.testing.assert_array_equal(df[["x_mm", "y_mm", "z_mm"]].to_numpy(), res.origins)
    np.testing.assert_array_equal(df[["ux", "uy", "uz"]].to_numpy(), res.directions)
    for i in range(len(res.names)):
        C = res.covariances[i]
        np.testing.assert_allclose(df[["std_x_mm", "std_y_mm", "std_z_mm"]].to_numpy()[i],
                                   np.sqrt(np.diag(C)[:3]), rtol=1e-14)
        np.testing.assert_allclose(df[["std_tilt1_deg", "std_tilt2_deg"]].to_numpy()[i],
                                   np.degrees(np.sqrt(np.diag(C)[3:])), rtol=1e-14)
    assert df["rank"].tolist() == [5, 5, 5, 5]


def test_calibration_repr_and_html(calibration):
    res = calibration
    r = repr(res)
    assert r.startswith(f"CalibrationResult(4 beams, 11 poses, RMS residual {res.rms:.4g} mm, "
                        f"sigma 0.01 mm (nominal")
    assert f"estimated {res.sigma_estimate.value:.4g} mm from 24 dof (not adopted)" in r
    assert "goodness of fit passed" in r and len(r) < 300
    c = cells(res._repr_html_())
    assert [row[0] for row in c.rows] == list(res.names)
    std = res.std_mm_deg
    for i, row in enumerate(c.rows):
        np.testing.assert_allclose([float(v) for v in row[4].strip("()").split(",")], std[i, 3:],
                                   atol=5e-5)


def test_dataframe_batch_has_branch_singular_and_passes_columns_through():
    ex = load_example()
    P = np.array([ex.point, ex.point, ex.point])
    O = np.array([ex.normal, [0, 0, 2.0], [0, 1.0, 0]])               # ok, bad norm, singular
    df = pd.DataFrame({"rivet": ["R1", "R2", "R3"], "x": P[:, 0], "y": P[:, 1], "z": P[:, 2],
                       "dx": O[:, 0], "dy": O[:, 1], "dz": O[:, 2], "skin": [1.2, 1.6, 2.0]},
                      index=pd.Index([10, 11, 12], name="row"))
    out = drillrivet.solve_batch(df, errors="mask")
    ref = drillrivet.solve_batch(P, O, errors="mask")
    m = load_machine()
    assert list(out.columns) == ["rivet", "skin", *m.axes, "branch", "singular", "status"]
    assert out.index.equals(df.index)
    assert out["rivet"].tolist() == ["R1", "R2", "R3"] and out["skin"].tolist() == [1.2, 1.6, 2.0]
    assert out["branch"].tolist() == np.asarray(ref.branch).tolist()
    assert out["singular"].tolist() == np.asarray(ref.singular).tolist()
    assert out["branch"].iloc[0] == 1 and out["status"].iloc[0] == "ok"
    for a in m.axes:
        assert np.array_equal(out[a].to_numpy(), ref.axes[a], equal_nan=True)
    with pytest.raises(InvalidTargetError, match="column 'branch' is also an output column"):
        drillrivet.solve_batch(df.assign(branch=0), errors="mask")


def test_adjustment_repr_is_short():
    from drillrivet.application.adjust import adjust, simulate_readings

    rig, ex = load_rig(), load_example()
    cur = drillrivet.solve(ex.point, ex.normal).axes
    L = simulate_readings(rig, cur, ex.point, ex.normal)
    a = adjust(rig, L, ex.point, cur)
    r = repr(a)
    assert r.startswith("Adjustment(X=") and "(mm, deg), branch +1, normal ±0.0079 deg)" in r
    assert re.search(r"A2=18\.1164±\S+", r)
