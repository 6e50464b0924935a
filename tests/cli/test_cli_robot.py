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


# -- a batch of holes: the drilling task on a panel (issue 21) ----------------------------------
K6 = ["5e6", "5e6", "3e6", "1e6", "1e6", "5e5"]


def _holes_csv(path, robot, n, seed=3, extra=()):
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(n):
        R, p = robot_fk(robot, rng.uniform(robot.lower * 0.5, robot.upper * 0.5))
        rows.append((*p, *R[:, 2]))
    rows += list(extra)
    path.write_text("x,y,z,dx,dy,dz\n" + "".join(",".join(repr(float(v)) for v in r) + "\n" for r in rows))
    return np.array(rows, float)


def _read(path):
    import csv
    with open(path) as fh:
        return list(csv.DictReader(fh))


def test_holes_batch_solves_the_panel(capsys, tmp_path):
    robot = load_robot("irb6640")
    holes = _holes_csv(tmp_path / "holes.csv", robot, 6)
    out = tmp_path / "out.csv"
    rc, _, err = run(capsys, "ik", "--machine", "irb6640", "--batch", tmp_path / "holes.csv", "--out", out,
                     "--criterion", "deflection", "--stiffness", *K6, "--thrust", "150", "--margin", "1")
    assert rc == 0 and "solved 6 holes" in err and "criterion deflection" in err
    rows = _read(out)
    assert list(rows[0]) == [*robot.joints, "branch", "roll", "deflection", "motion"]
    for r, h in zip(rows, holes):
        q = np.radians([float(r[j]) for j in robot.joints])
        R, p = robot_fk(robot, q)
        assert np.linalg.norm(p - h[:3]) < 1e-7 and np.linalg.norm(R[:, 2] - h[3:]) < 1e-9
        assert 1 <= int(float(r["branch"])) <= 8 and float(r["deflection"]) > 0


def test_holes_batch_keep_going_and_errors(capsys, tmp_path):
    robot = load_robot("irb6640")
    _holes_csv(tmp_path / "holes.csv", robot, 3, extra=[(9000.0, 0, 0, 1.0, 0, 0)])
    out = tmp_path / "out.csv"
    base = ["ik", "--machine", "irb6640", "--batch", tmp_path / "holes.csv", "--out", out]
    rc, _, err = run(capsys, *base, "--criterion", "margin")
    assert rc == 1 and "line 5: out of reach" in err and not out.exists()
    rc, _, err = run(capsys, *base, "--criterion", "margin", "--keep-going")
    rows = _read(out)
    assert rc == 3 and [r["status"] for r in rows][:3] == ["ok"] * 3 and "out of reach" in rows[3]["status"]
    rc, _, err = run(capsys, *base)
    assert rc == 1 and "--stiffness" in err
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n")
    rc, _, err = run(capsys, "ik", "--machine", "irb6640", "--batch", tmp_path / "bad.csv", "--out", out)
    assert rc == 1 and "x,y,z,qw,qx,qy,qz (tool poses) or x,y,z,dx,dy,dz (holes" in err
    rc, _, err = run(capsys, "ik", "--machine", "irb6640", "--pose", *_pose_args(robot, Q_DEG), "--criterion", "margin")
    assert rc == 1 and "--criterion goes with a batch of holes" in err
    rc, _, err = run(capsys, "ik", "--point", "0", "0", "0", "--normal", "0", "0", "1", "--criterion", "margin")
    assert rc == 1 and "six-axis robot" in err
