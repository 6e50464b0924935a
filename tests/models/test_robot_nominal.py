"""Near-exact robot descriptions (models/robot_nominal.py): a CAD-exported URDF's 1e-12 axis noise
and a calibration's few-mrad tilts are solved as the nominal class with the difference routed
through the calibrated path, so the answers are exact on the true model (the oracle FK written in
the tests); beyond the stated tolerance, one StructureError with the distance."""

import math

import numpy as np
import pytest

from _robot_oracle import fk, wrap
from drillrivet.application.api import solve_pose
from drillrivet.foundation.errors import StructureError
from drillrivet.models.robot import load_robot
from drillrivet.models.robot_nominal import NEAR_TOL_MM, NEAR_TOL_RAD, nominalize


def _urdf(name, H, P, lo, hi):
    """A URDF of the chain (link frames base-aligned at the zero pose on each joint's point), as a
    CAD exporter writes it: metres, every axis and origin printed to 17 digits."""
    lines = [f'<?xml version="1.0"?>\n<robot name="{name}">', '<link name="base"/>']
    for i in range(len(H)):
        lines.append(f'<link name="l{i + 1}"/>')
        xyz = " ".join(repr(float(v) * 1e-3) for v in P[i])
        ax = " ".join(repr(float(v)) for v in H[i])
        lines.append(f'<joint name="J{i + 1}" type="revolute"><parent link="{"base" if i == 0 else f"l{i}"}"/>'
                     f'<child link="l{i + 1}"/><origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{ax}"/>'
                     f'<limit lower="{float(lo[i])!r}" upper="{float(hi[i])!r}" effort="0" velocity="0"/></joint>')
    lines.append('<link name="flange"/>')
    xyz = " ".join(repr(float(v) * 1e-3) for v in P[-1])
    lines.append(f'<joint name="F" type="fixed"><parent link="l{len(H)}"/><child link="flange"/>'
                 f'<origin xyz="{xyz}" rpy="0 0 0"/></joint>')
    return "\n".join(lines) + "\n</robot>\n"


def _write(tmp_path, base, H, P, tag):
    (tmp_path / f"{tag}.urdf").write_text(_urdf(tag, H, P, base.lower, base.upper))
    z, x = base.R_NT[:, 2], base.R_NT[:, 0]
    (tmp_path / f"{tag}.yaml").write_text(
        f"kind: robot\nname: {tag}\nurdf: {tag}.urdf\ntip_link: flange\n"
        f"tool: {{point: {list(map(float, base.p_NT))}, axis: {list(map(float, z))}, reference: {list(map(float, x))}}}\n")
    return load_robot(tmp_path / f"{tag}.yaml")


def _perturb(base, rng, tilt_rad, offset_mm):
    """The base geometry with every axis tilted by up to ``tilt_rad`` about a random perpendicular
    and every joint point moved by up to ``offset_mm`` (wrist points together: they stay within
    the tolerance of a common point)."""
    H = []
    for h in base.H:
        w = np.cross(h, rng.normal(size=3))
        w /= np.linalg.norm(w)
        a = rng.uniform(0.3, 1.0) * tilt_rad
        H.append(math.cos(a) * h + math.sin(a) * w)
    pts = np.cumsum(base.P[:-1], axis=0) + rng.uniform(-offset_mm, offset_mm, (base.n, 3))
    P = np.diff(np.vstack([np.zeros(3), pts, base.P.sum(axis=0)]), axis=0)
    return np.array(H), P


# CAD noise beyond the readers' own 1e-12 snap, and a calibration's few mrad and few 0.01 mm
CASES = [("irb6640", 3e-11, 3e-11), ("ur5", 3e-11, 3e-11), ("irb6640", 3e-3, 0.04), ("ur5", 3e-3, 0.04)]


@pytest.mark.parametrize("name, tilt, offset", CASES)
def test_perturbed_urdf_solves_exactly_on_the_true_model(tmp_path, name, tilt, offset):
    base = load_robot(name)
    rng = np.random.default_rng(11)
    H, P = _perturb(base, rng, tilt, offset)
    robot = _write(tmp_path, base, H, P, f"{name}_cad")
    assert robot.deviations is not None                      # solved as the nominal class
    # the true model as read (the readers snap a component within 1e-12 of an integer, no more)
    assert np.abs(robot.H - H).max() <= 1e-12 and np.abs(robot.P - P).max() <= 1e-9
    nominal = robot.deviations
    assert np.array_equal(nominal.H_nominal, base.H)        # the shipped class, exactly
    worst = 0.0
    for _ in range(20):
        lo, hi = np.maximum(robot.lower, -3.0) + 0.05, np.minimum(robot.upper, 3.0) - 0.05
        q = rng.uniform(lo, hi)                               # inside the limits
        while abs(math.sin(q[4])) < 0.2:                       # away from the wrist singularity
            q[4] = rng.uniform(lo[4], hi[4])
        R, p = fk(robot.H, robot.P, q, robot.R_NT, robot.p_NT)
        sol = solve_pose(R, p, robot, all_branches=True)
        found = False
        for b in sol.branches:
            if b.least_squares or not np.isfinite(list(b.q.values())).all():
                continue
            qb = np.array([b.q[j] for j in robot.joints])
            R2, p2 = fk(robot.H, robot.P, qb, robot.R_NT, robot.p_NT)     # the oracle on the true model
            worst = max(worst, float(np.linalg.norm(p2 - p)))
            assert np.linalg.norm(p2 - p) <= 1e-9 and np.abs(R2 - R).max() <= 1e-12, (b.branch, p2 - p)
            found |= bool(np.abs(wrap(qb - q)).max() < 1e-8)
        assert found, q                                       # the generating q among the answers
    assert worst <= 1e-9


def test_beyond_the_tolerance_one_error_with_the_distance(tmp_path):
    base = load_robot("irb6640")
    P = base.P.copy()
    P[5] = P[5] + [0.0, 0.8, 0.0]           # joint 6 off the wrist centre by 0.8 mm
    P[6] = P[6] - [0.0, 0.8, 0.0]
    robot = _write(tmp_path, base, base.H, P, "off")
    assert robot.deviations is None
    with pytest.raises(StructureError, match=r"axes 4, 5, 6 miss a common point by 0\.\d+ mm"):
        solve_pose(np.eye(3), [1600.0, 0.0, 1500.0], robot)
    H = base.H.copy()
    H[2] = [0.0, math.cos(0.05), math.sin(0.05)]            # axis 3 tilted 50 mrad: beyond 10 mrad
    robot = _write(tmp_path, base, H, base.P, "tilted")
    with pytest.raises(StructureError, match=r"axes 2 and 3 are not parallel \(2\.86 deg\)"):
        solve_pose(np.eye(3), [1600.0, 0.0, 1500.0], robot)


def test_exact_descriptions_are_unchanged():
    for name in ("irb6640", "ur5", "kr_quantec"):
        r = load_robot(name)
        assert nominalize(r) is r and r.deviations is None
    assert NEAR_TOL_RAD == 0.010 and NEAR_TOL_MM == 0.25          # the tolerances docs/robot-format.md states
