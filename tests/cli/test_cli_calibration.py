"""``drillrivet calibrate`` and ``drillrivet normal``: files, errors naming the line, --demo."""

import json

import numpy as np
import pytest

from drillrivet.calibration.beams import readings
from drillrivet.calibration.example import design_planes, nominal_rig, simulate, true_rig
from drillrivet.calibration.measurements import write_measurements, write_pose_measurements
from drillrivet.calibration.studies import design_points
from drillrivet.cli.main import main
from drillrivet.models.rig import load_rig


@pytest.fixture()
def files(tmp_path):
    truth = true_rig()
    P = design_planes()
    meas = write_measurements(tmp_path / "meas.csv", P, simulate(truth, P))
    nom = nominal_rig().dump(tmp_path / "nominal.yaml")
    return tmp_path, meas, nom


def test_calibrate_writes_the_calibrated_rig(files, capsys):
    tmp, meas, nom = files
    out = tmp / "cal.yaml"
    assert main(["calibrate", str(meas), "--rig", str(nom), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "wrote" in text and "LR4" in text
    cal = load_rig(out)
    truth = true_rig()
    assert np.abs(cal.origins - truth.origins).max() < 1e-6
    assert np.abs(cal.directions - truth.directions).max() < 1e-8
    assert cal.covariances is not None and cal.reading_sigma is not None
    assert "mm and degrees" in out.read_text()


def test_calibrate_json(files, capsys):
    tmp, meas, nom = files
    out = tmp / "cal.yaml"
    assert main(["calibrate", str(meas), "--rig", str(nom), "--out", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["solver"] == "snopt" and d["datum"] == "planes" and d["fit"]["passed"] is True
    assert [b["jacobian_rank"] for b in d["beams"]] == [5, 5, 5, 5]
    np.testing.assert_allclose([b["origin"] for b in d["beams"]], true_rig().origins, atol=1e-6)


def _corrupt(meas, line_no, new_line):
    lines = meas.read_text().splitlines()
    lines[line_no - 1] = new_line
    meas.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("line_no, new_line, message", [
    (1, "a,b,c,L1,L2,L3,L4", "line 1: missing column(s) d"),
    (1, "a,b,c,d,L1,L2,L3", "line 1: wrong beam count: the header has 3 reading column(s), "
                            "the rig has 4 beams"),
    (1, "a,b,c,d,L1,L2,L4,L3", "line 1: header"),
    (4, "0,0,1,5,34,abc,34,34", "line 4: field 'L2' is not a number: 'abc'"),
    (5, "0,0,1.01,5,34,34,34,34", "line 5: plane normal (a, b, c) is not a unit vector"),
    (3, "0,0,1,5,34,34,34", "line 3: expected 8 fields"),
    (6, "0,0,1,5,34,34,nan,34", "line 6: field 'L3' is not finite: 'nan'"),
    (2, "0,0,1,5,34,-34,34,34", "line 2: field 'L2': a reading must be positive"),
])
def test_bad_measurement_files_name_the_line_and_write_nothing(files, capsys, line_no,
                                                                new_line, message):
    tmp, meas, nom = files
    _corrupt(meas, line_no, new_line)
    out = tmp / "cal.yaml"
    assert main(["calibrate", str(meas), "--rig", str(nom), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert message in err and str(meas) in err
    assert not out.exists()
    assert sorted(p.name for p in tmp.iterdir()) == ["meas.csv", "nominal.yaml"]


def test_not_identifiable_design_exits_nonzero_without_output(tmp_path, capsys):
    truth = true_rig()
    n0 = truth.datum_plane[:3]
    P = np.array([np.r_[n0, truth.datum_plane[3] + off] for off in (-6, -3, 0, 3, 6, 9)])
    meas = write_measurements(tmp_path / "m.csv", P, simulate(truth, P))
    nom = nominal_rig().dump(tmp_path / "n.yaml")
    out = tmp_path / "c.yaml"
    assert main(["calibrate", str(meas), "--rig", str(nom), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "pure translations of one plane" in err and "Jacobian rank 2 of 5" in err
    assert not out.exists()


def test_unwritable_output_is_a_typed_error(files, capsys):
    tmp, meas, nom = files
    assert main(["calibrate", str(meas), "--rig", str(nom), "--out",
                 str(tmp / "missing" / "cal.yaml")]) == 1
    assert "cannot write" in capsys.readouterr().err


def test_missing_arguments_are_usage_errors(files, capsys):
    tmp, meas, nom = files
    with pytest.raises(SystemExit) as e:
        main(["calibrate", str(meas), "--rig", str(nom)])
    assert e.value.code == 2
    assert "--out" in capsys.readouterr().err


def test_normal_command(files, capsys):
    tmp, meas, nom = files
    out = tmp / "cal.yaml"
    assert main(["calibrate", str(meas), "--rig", str(nom), "--out", str(out)]) == 0
    capsys.readouterr()
    truth = true_rig()
    L = readings(truth.origins, truth.directions, truth.datum_plane[None])[0]
    args = ["normal", "--rig", str(out), "--distances", *map(repr, L.tolist())]
    assert main(args) == 0
    assert "normal (0.544989, 0.445991, 0.709985)" in capsys.readouterr().out
    assert main(args + ["--json", "--sigma", "0.01"]) == 0
    d = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(d["normal"], truth.datum_plane[:3], atol=1e-9)
    assert d["dof"] == 1 and d["excluded"] == []


def test_normal_command_errors(files, capsys):
    tmp, meas, nom = files
    assert main(["normal", "--rig", str(nom), "--distances", "34", "34", "34"]) == 1
    assert "expected 4 readings" in capsys.readouterr().err
    L = readings(true_rig().origins, true_rig().directions, true_rig().datum_plane[None])[0]
    L[0] += 0.5
    assert main(["normal", "--rig", str(nom), "--distances", *map(str, L)]) == 1
    assert "faulty reading detected" in capsys.readouterr().err
    bad = tmp / "bad.yaml"
    bad.write_text("name: x\nbeams: []\n")
    assert main(["normal", "--rig", str(bad), "--distances", "1", "2", "3"]) == 1
    assert "field 'beams'" in capsys.readouterr().err


def test_demo_prints_both_tables_normals_and_the_verdict(capsys):
    assert main(["calibrate", "--demo"]) == 0
    out = capsys.readouterr().out
    for s in ("Table 1", "40.45", "0.589", "calibrated values", "nominal values",
              "(0.555, 0.453, 0.698)", "NOT reproducible", "29x below"):
        assert s in out, s
    assert main(["calibrate", "--demo", "--noise", "0", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["noise_free_max_origin_error_mm"] < 1e-6
    assert d["verdict"]["worst_both_deg"] < 0.05


def test_demo_verdict_is_computed_from_its_numbers():
    from drillrivet.calibration import example as ex

    v = ex.verdict_numbers()
    assert ex.verdict(v) == (False, "NOT reproducible")
    assert ex.verdict(dict(v, worst_both_deg=0.9 * v["printed_nominal_error_deg"]))[0]
    assert ex.verdict(dict(v, worst_both_deg=0.4 * v["printed_nominal_error_deg"]))[0] is False


def test_demo_json_carries_the_verdict(capsys):
    assert main(["calibrate", "--demo", "--noise", "0", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["reproducible"] is False


@pytest.fixture()
def point_files(tmp_path):
    truth = true_rig()
    P = design_planes()
    X = design_points(truth, P, 12, seed=3)
    rng = np.random.default_rng(4)
    X = [x + rng.normal(0, 0.02, x.shape) for x in X]
    poses = [10 + k for k in range(len(P))]
    meas, pts = write_pose_measurements(tmp_path / "pmeas.csv", tmp_path / "points.csv", X,
                                        simulate(truth, P, noise=0.01, seed=4), poses)
    nom = nominal_rig().dump(tmp_path / "nominal.yaml")
    return tmp_path, meas, pts, nom


def test_calibrate_from_datum_plane_points(point_files, capsys):
    tmp, meas, pts, nom = point_files
    out = tmp / "cal.yaml"
    assert main(["calibrate", str(meas), "--points", str(pts), "--rig", str(nom), "--out",
                 str(out), "--point-sigma", "0.02", "--sigma", "0.01"]) == 0
    text = capsys.readouterr().out
    assert "planes estimated from points" in text and "pose   10" in text
    assert "goodness of fit passed" in text and "wrote" in text
    cal = load_rig(out)
    assert np.abs(cal.origins - true_rig().origins).max() < 0.5
    assert main(["calibrate", str(meas), "--points", str(pts), "--rig", str(nom), "--out",
                 str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["datum"] == "points" and [p["pose"] for p in d["planes"]][:2] == ["10", "11"]
    assert all(len(p["plane_std"]) == 4 and p["points_used"] == 12 for p in d["planes"])


@pytest.mark.parametrize("edit, message", [
    (("points", 3, "10,1,2"), "points.csv, line 3: expected 4 fields"),
    (("points", 2, "99,1,2,3"), "pose 99 has no readings in the measurement file"),
    (("meas", 3, "10,30,30,30,30"), "meas.csv, line 3: pose 10 appears twice (also line 2)"),
    (("meas", 2, "1.5,30,30,30,30"), "field 'pose' must be an integer label"),
])
def test_bad_point_files_name_the_file_and_line(point_files, capsys, edit, message):
    tmp, meas, pts, nom = point_files
    which, line_no, new = edit
    _corrupt(pts if which == "points" else meas, line_no, new)
    out = tmp / "cal.yaml"
    assert main(["calibrate", str(meas), "--points", str(pts), "--rig", str(nom), "--out",
                 str(out)]) == 1
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_forms_and_points_must_match(point_files, files, capsys):
    tmp, meas, pts, nom = point_files
    out = tmp / "cal.yaml"
    assert main(["calibrate", str(meas), "--rig", str(nom), "--out", str(out)]) == 1
    assert "needs --points" in capsys.readouterr().err
    _, plane_meas, _ = files
    assert main(["calibrate", str(plane_meas), "--points", str(pts), "--rig", str(nom), "--out",
                 str(out)]) == 1
    assert "--points needs the header pose" in capsys.readouterr().err
    assert not out.exists()


def test_pure_noise_readings_exit_1_and_write_nothing_unless_accepted(tmp_path, capsys):
    P = design_planes()
    L = np.random.default_rng(0).uniform(20.0, 50.0, (len(P), 4))
    meas = write_measurements(tmp_path / "noise.csv", P, L)
    nom = nominal_rig().dump(tmp_path / "nominal.yaml")
    out = tmp_path / "cal.yaml"
    assert main(["calibrate", str(meas), "--rig", str(nom), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "goodness of fit FAILED: chi-square" in err and "--accept-poor-fit" in err
    assert len(err.strip().splitlines()) == 1 and not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["noise.csv", "nominal.yaml"]
    assert main(["calibrate", str(meas), "--rig", str(nom), "--out", str(out),
                 "--accept-poor-fit"]) == 0
    cap = capsys.readouterr()
    assert "goodness of fit FAILED: chi-square" in cap.out and "written anyway" in cap.err
    assert out.exists() and "ACCEPTED DESPITE A POOR FIT" in out.read_text()
