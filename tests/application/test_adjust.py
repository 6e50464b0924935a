"""End-to-end posture adjustment: readings simulated from a known surface give the closed form's
axes for that surface's true normal, within the stated uncertainty."""

import json

import numpy as np
import pytest

from drillrivet import solve
from drillrivet.application.adjust import adjust, sensor_to_bracket, simulate_readings
from drillrivet.cli.main import main
from drillrivet.foundation.errors import DescriptionError, InvalidTargetError
from drillrivet.runtime.fk import forward
from drillrivet.models.machine import AXES
from drillrivet.models.rig import load_rig, rig_from_dict

POINT = np.array([-3009.117, 533.120, 522.966])


@pytest.fixture(scope="module")
def rig():
    return load_rig()


@pytest.fixture(scope="module")
def current(example):
    return solve(example.point, example.normal).axes


def _true_normal(a_deg, b_deg):
    a, b = np.radians([a_deg, b_deg])
    return np.array([-np.sin(b) * np.cos(a), -np.sin(a), np.cos(b) * np.cos(a)])


def test_frames_agree_with_forward_kinematics(machine, rig, current):
    """The sensor frame's tool-tip point and tool axis land where the numeric FK puts them."""
    R, t = sensor_to_bracket(machine, rig, current)
    m = rig.mounting
    q = {j: 0.0 for j in machine.joints}
    q.update({a: current[a] for a in ("X", "Y1", "Y2", "Z5")})
    q.update({a: np.radians(current[a]) for a in ("A1", "A2", "B")})
    q["Z"] = current["Z1"]                       # Z1 stands on the B axis line
    pose = forward(machine, q)
    Rb, pb = pose.bracket[0, :3, :3], pose.bracket[0, :3, 3]
    tip_sensor = m.R.T @ (np.zeros(3) - m.t)     # the tool tip in the sensor frame
    assert np.allclose(R @ tip_sensor + t, Rb.T @ (pose.upper_tip[0] - pb), atol=1e-9)
    axis_sensor = m.R.T @ machine.tool_axes["upper"]
    assert np.allclose(R @ axis_sensor, Rb.T @ pose.upper_axis[0], atol=1e-12)


@pytest.mark.parametrize("a_deg, b_deg", [(18.1164, 0.4688), (15, -1.7), (25, 2.5), (10, -3)])
def test_noise_free_readings_give_the_true_normals_axes(machine, rig, current, a_deg, b_deg):
    n = _true_normal(a_deg, b_deg)
    L = simulate_readings(rig, current, POINT, n)
    adj = adjust(rig, L, POINT, current)
    ref = solve(POINT, n).axes
    for k in AXES:
        assert adj.axes[k] == pytest.approx(ref[k], abs=1e-7), k
    assert np.linalg.norm(adj.normal - n) < 1e-9
    pose = forward(machine, {j: adj.solution.q[j] for j in machine.joints})
    assert np.allclose(pose.point[0], POINT, atol=1e-9) and np.allclose(pose.normal[0], n, atol=1e-9)


def test_noisy_readings_within_the_stated_uncertainty(rig, current):
    n = _true_normal(15, -1.7)
    ref = solve(POINT, n).axes
    rng = np.random.default_rng(42)
    z = []
    for _ in range(150):
        L = simulate_readings(rig, current, POINT, n, noise=rig.reading_sigma, rng=rng)
        adj = adjust(rig, L, POINT, current)
        z.append([(adj.axes[k] - ref[k]) / adj.std[k] for k in ("X", "Y2", "Z1", "Z3", "A2", "B")])
    z = np.array(z)
    assert np.mean(np.abs(z) <= 3) >= 0.98
    assert np.all((z.std(axis=0) > 0.6) & (z.std(axis=0) < 1.4)), z.std(axis=0)
    assert adj.std["A1"] == pytest.approx(adj.std["A2"]) and adj.std["A2"] > 0


def test_bad_inputs(rig, current):
    L = simulate_readings(rig, current, POINT, [0, 0, 1])
    with pytest.raises(InvalidTargetError, match="needs axes Z1"):
        adjust(rig, L, POINT, {k: v for k, v in current.items() if k != "Z1"})
    with pytest.raises(InvalidTargetError, match="rigid bracket"):
        adjust(rig, L, POINT, dict(current, Z4=current["Z4"] + 5))
    bare = rig_from_dict({k: v for k, v in rig.to_dict().items() if k != "mounting"})
    with pytest.raises(DescriptionError, match="mounting"):
        adjust(bare, L, POINT, current)
    with pytest.raises(DescriptionError, match="mounting"):
        adjust((rig.origins, rig.directions), L, POINT, current)


def test_cli_adjust(tmp_path, capsys, rig, current):
    n = _true_normal(10, 1)
    L = simulate_readings(rig, current, POINT, n)
    cf = tmp_path / "cur.json"
    cf.write_text(json.dumps(current))
    args = ["adjust", "--distances", *map(str, L), "--point", *map(str, POINT), "--current", str(cf)]
    assert main(args + ["--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    ref = solve(POINT, n).axes
    assert all(d["axes"][k] == pytest.approx(ref[k], abs=1e-6) for k in AXES)
    assert main(args) == 0 and "1 sigma" in capsys.readouterr().out
    assert main(["adjust", "--distances", "1", "2", "--point", "0", "0", "0", "--current", str(cf)]) == 1
    assert "expected 4 readings" in capsys.readouterr().err


def test_calibrated_rig_file_keeps_the_mounting(tmp_path):
    """`drillrivet calibrate --out` writes a rig that `drillrivet adjust` can use."""
    from drillrivet.calibration import example as ex
    from drillrivet.calibration.measurements import write_measurements

    truth = ex.true_rig()
    planes = ex.design_planes(truth)
    write_measurements(tmp_path / "meas.csv", planes, ex.simulate(truth, planes, noise=0.01, seed=1))
    ex.nominal_rig(truth).dump(tmp_path / "nominal.yaml")
    out = tmp_path / "cal.yaml"
    assert main(["calibrate", str(tmp_path / "meas.csv"), "--rig", str(tmp_path / "nominal.yaml"),
                 "--out", str(out)]) == 0
    cal = load_rig(out)
    assert cal.mounting is not None and np.allclose(cal.mounting.R, truth.mounting.R)
    from drillrivet.calibration import calibrate
    res = calibrate(planes, ex.simulate(truth, planes, noise=0.01, seed=1), ex.nominal_rig(truth))
    assert res.to_rig().mounting is truth.mounting


# --- curved skins, limits, hostile inputs -----------------------------------------------------

from drillrivet.calibration.normal import tool_line
from drillrivet.foundation.errors import JointLimitError, MeasurementError, SurfaceModelError


def _sphere_readings_bracket(rig, machine, current, P, n, R):
    """Readings of the rig at ``current`` on the sphere of radius R (> 0 convex) touching P with
    normal n (bracket frame): each ray's quadratic solved with numpy's roots (written here,
    independently of drillrivet.calibration.surface)."""
    Rm, t = sensor_to_bracket(machine, rig, current)
    c = P - R * n
    out = []
    for o, u in zip(rig.origins @ Rm.T + t, rig.directions @ Rm.T):
        y = o - c
        roots = np.roots([1.0, 2 * u @ y, y @ y - R * R]).real
        out.append(roots[np.argmin(np.abs(roots - (n @ (P - o)) / (n @ u)))])
    return np.array(out)


def test_curved_skin_through_the_pipeline(machine, rig, current):
    """A 1.5 m convex skin through the rivet point: the plane model says the readings fit no
    plane; with the radius given, adjust returns the true normal's axes (the tool axis meets the
    skin at the rivet point at the current axes), with the normal's covariance carried."""
    n = _true_normal(15, -1.7)
    L = _sphere_readings_bracket(rig, machine, current, POINT, n, 1500.0)
    with pytest.raises(SurfaceModelError, match="fit no plane"):
        adjust(rig, L, POINT, current)
    adj = adjust(rig, L, POINT, current, curvature={"radius": 1500.0})
    ref = solve(POINT, n).axes
    assert all(adj.axes[k] == pytest.approx(ref[k], abs=1e-6) for k in AXES)
    assert np.degrees(np.arccos(min(1.0, adj.normal @ n))) < 1e-6
    assert adj.std["B"] > 0 and adj.measurement.model == "given"
    R, t = sensor_to_bracket(machine, rig, current)
    assert np.linalg.norm(R @ adj.measurement.point + t - POINT) < 1e-6
    with pytest.raises(MeasurementError, match="at least 5 beams, the rig has 4"):
        adjust(rig, L, POINT, current, curvature="fit")
    d = adj.to_dict()
    assert d["surface_model"] == "given" and d["curvature"]["radius_mm"] == 1500.0


def test_feasible_target_at_a_limit_stays_feasible(rig, current):
    """B = 4.99999 deg (limit 5): the Jacobian's steps stay inside the limits (one-sided)."""
    n = _true_normal(15, 4.99999)
    ref = solve(POINT, n)
    assert ref.axes["B"] == pytest.approx(4.99999, abs=1e-9)
    L = simulate_readings(rig, current, POINT, n)
    adj = adjust(rig, L, POINT, current)
    assert adj.axes["B"] == pytest.approx(4.99999, abs=1e-6)
    # the one-sided derivative agrees with the central one a little further from the limit
    adj2 = adjust(rig, simulate_readings(rig, current, POINT, _true_normal(15, 4.9)), POINT, current)
    assert adj.std["B"] == pytest.approx(adj2.std["B"], rel=1e-2)
    assert adj.std["X"] == pytest.approx(adj2.std["X"], rel=1e-2)
    with pytest.raises(JointLimitError):
        adjust(rig, simulate_readings(rig, current, POINT, _true_normal(15, 5.01)), POINT, current)


@pytest.mark.parametrize("bad, match", [
    (None, "expected a mapping"),
    ({"X": float("nan")}, "'X' = nan is not a finite number"),
    ({"X": "12"}, "not a finite number"),
    ({"X": float("inf")}, "not a finite number"),
])
def test_current_must_be_a_mapping_of_finite_numbers(rig, current, bad, match):
    L = simulate_readings(rig, current, POINT, [0, 0, 1])
    cur = bad if bad is None else dict(current, **bad)
    with pytest.raises(InvalidTargetError, match=match):
        adjust(rig, L, POINT, cur)


def test_cli_adjust_and_normal_take_the_curvature(tmp_path, capsys, machine, rig, current):
    n = _true_normal(12, 1.0)
    L = _sphere_readings_bracket(rig, machine, current, POINT, n, 2000.0)
    cf = tmp_path / "cur.json"
    cf.write_text(json.dumps(current))
    base = ["adjust", "--distances", *map(str, L), "--point", *map(str, POINT), "--current", str(cf)]
    assert main(base) == 1
    assert "fit no plane" in capsys.readouterr().err
    assert main(base + ["--radius", "2000", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    ref = solve(POINT, n).axes
    assert all(d["axes"][k] == pytest.approx(ref[k], abs=1e-6) for k in AXES)
    assert main(base + ["--curvature", "5e-4", "5e-4", "1", "0", "0"]) == 0     # a paraboloid
    assert "curvature k1 0.0005" in capsys.readouterr().out
    assert main(base + ["--fit-curvature"]) == 1
    assert "at least 5 beams, the rig has 4" in capsys.readouterr().err
    rigfile = "models/data/seed001_rig.yaml"
    assert main(["normal", "--rig", rigfile, "--distances", *map(str, L), "--radius", "2000"]) == 0
    assert "surface model: sphere (curvature given)" in capsys.readouterr().out
    assert main(["normal", "--rig", rigfile, "--distances", *map(str, L), "--radius", "2000", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["model"] == "given" and d["curvature"]["radius_mm"] == 2000.0 and len(d["point_mm"]) == 3
    # bad option values are refused by the parser (issue 12: exit 2, the option and the cause named)
    for extra, msg in ((["--sigma", "0"], "argument --sigma: must be > 0"),
                       (["--alpha", "1"], "argument --alpha: must be in (0, 1)"),
                       (["--alpha", "0"], "argument --alpha: must be in (0, 1)")):
        with pytest.raises(SystemExit) as e:
            main(["normal", "--rig", rigfile, "--distances", "34", "34", "34", "34", *extra])
        err = capsys.readouterr().err
        last = err.strip().splitlines()[-1]
        assert e.value.code == 2 and msg in last and "unknown" not in err and "Traceback" not in err
    assert main(["normal", "--rig", rigfile, "--distances", "34", "34", "0", "34"]) == 1
    err = capsys.readouterr().err
    assert "reading of beam" in err and "Traceback" not in err
    with pytest.raises(SystemExit) as e:                    # huge: refused by the parser (issue 12)
        main(["normal", "--rig", rigfile, "--distances", *["1e200"] * 4])
    err = capsys.readouterr().err
    assert e.value.code == 2 and "argument --distances: is too large" in err and "Traceback" not in err
