"""`drillrivet ik --machine ROBOT --pose ...`, `ik --batch` on pose columns, `crosscheck --machine ROBOT`."""

import json

import numpy as np
import pytest

from _robot_oracle import robot_fk
from drillrivet.application.api import solve_pose
from drillrivet.cli.main import main
from drillrivet.models.robot import load_robot
from drillrivet.runtime.robot import matrix_quaternion

Q_DEG = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0]


def run(capsys, *args):
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return rc, out, err


def _pose_args(robot, q_deg):
    R, p = robot_fk(robot, np.radians(q_deg))
    return [repr(float(v)) for v in (*p, *matrix_quaternion(R))]


def test_pose_text(capsys, tmp_path):
    robot = load_robot("irb6640")
    rc, out, err = run(capsys, "ik", "--machine", "irb6640", "--pose", *_pose_args(robot, Q_DEG))
    assert rc == 0 and err == ""
    assert "robot irb6640" in out and "branch " in out
    vals = {l.split()[0]: float(l.split()[2]) for l in out.splitlines() if l[:2] in ("A1", "A2", "A3", "A4", "A5", "A6")}
    R, p = robot_fk(robot, np.radians(Q_DEG))
    assert vals == pytest.approx(solve_pose(R, p, robot).joints, abs=1e-6)
    # with --current at the generating joints, they are chosen
    cur = tmp_path / "cur.json"
    cur.write_text(json.dumps(dict(zip(robot.joints, Q_DEG))))
    rc, out, _ = run(capsys, "ik", "--machine", "irb6640", "--pose", *_pose_args(robot, Q_DEG), "--current", cur,
                     "--json")
    assert rc == 0 and json.loads(out)["joints_deg"] == pytest.approx(dict(zip(robot.joints, Q_DEG)), abs=1e-9)


def test_pose_json_all_branches(capsys):
    robot = load_robot("irb6640")
    rc, out, _ = run(capsys, "ik", "--machine", "irb6640", "--pose", *_pose_args(robot, Q_DEG), "--json",
                     "--all-branches")
    d = json.loads(out)
    assert rc == 0 and d["robot"] == "irb6640" and len(d["branches"]) == 8
    chosen = next(b for b in d["branches"] if b["branch"] == d["branch"])
    assert chosen["feasible"] and chosen["exact"] and chosen["joints_deg"] == d["joints_deg"]
    assert all(b["reasons"] for b in d["branches"] if not b["feasible"])
    rc, out, _ = run(capsys, "ik", "--machine", "irb6640", "--pose", *_pose_args(robot, Q_DEG), "--json")
    assert len(json.loads(out)["branches"]) == 1


def test_pose_all_branches_text(capsys):
    robot = load_robot("irb6640")
    rc, out, _ = run(capsys, "ik", "--machine", "irb6640", "--pose", *_pose_args(robot, Q_DEG), "--all-branches")
    assert rc == 0 and out.count("<- chosen") == 1 and "rejected: " in out


@pytest.mark.parametrize("pose, match", [
    ([0, 0, 0, 1, 1, 0, 0], "unit quaternion"),
    ([1e5, 0, 0, 1, 0, 0, 0], "out of reach"),
])
def test_bad_pose_is_one_line(capsys, pose, match):
    rc, out, err = run(capsys, "ik", "--machine", "irb6640", "--pose", *pose)
    assert rc == 1 and out == "" and err.startswith("drillrivet ik: error: ") and match in err
    assert err.count("\n") == 1


def test_pose_options_refused(capsys):
    rc, _, err = run(capsys, "ik", "--machine", "irb6640", "--point", 0, 0, 0, "--normal", 0, 0, 1)
    assert rc == 1 and "--pose" in err
    rc, _, err = run(capsys, "ik", "--pose", 0, 0, 0, 1, 0, 0, 0)
    assert rc == 1 and "robot" in err


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_batch_pose_columns(capsys, tmp_path, fmt):
    robot = load_robot("irb6640")
    rows = [[float(v) for v in _pose_args(robot, q)] for q in (Q_DEG, [0, 10, 10, 10, 10, 10])]
    rows.append([1e5, 0, 0, 1, 0, 0, 0])
    cols = ["x", "y", "z", "qw", "qx", "qy", "qz"]
    src = tmp_path / f"poses.{fmt}"
    if fmt == "csv":
        src.write_text(",".join(cols) + "\n" + "".join(",".join(repr(v) for v in r) + "\n" for r in rows))
    else:
        import pyarrow as pa
        import pyarrow.parquet as pq
        pq.write_table(pa.table({c: [r[k] for r in rows] for k, c in enumerate(cols)}), src)
    out = tmp_path / f"out.{fmt}"
    rc, _, err = run(capsys, "ik", "--machine", "irb6640", "--batch", src, "--out", out, "--keep-going")
    assert rc == 3 and "solved 2 of 3 poses" in err
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq
    t = (pacsv.read_csv(out) if fmt == "csv" else pq.read_table(out)).to_pydict()
    assert list(t) == [*robot.joints, "branch", "status"]
    assert t["status"][:2] == ["ok", "ok"] and "out of reach" in t["status"][2]
    R, p = robot_fk(robot, np.radians(Q_DEG))
    assert [t[j][0] for j in robot.joints] == pytest.approx(list(solve_pose(R, p, robot).joints.values()), abs=1e-9)
    out2 = tmp_path / f"out2.{fmt}"
    rc, _, err = run(capsys, "ik", "--machine", "irb6640", "--batch", src, "--out", out2)
    assert rc == 1 and not out2.exists()
    if fmt == "csv":
        assert "line 4" in err


def test_crosscheck_robot(capsys):
    rc, out, _ = run(capsys, "crosscheck", "--machine", "irb6640", "--samples", 3, "--json")
    d = json.loads(out)
    assert rc == 0 and d["ok"] and d["failures"] == 0 and d["solves"] >= 6
    assert d["max_abs_diff_deg"] <= 1e-6 and d["generating_missed"] == 0
