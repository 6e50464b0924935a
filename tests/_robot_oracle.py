"""Oracles for the robot tests, written here independently of drillrivet's closed form and FK.

* :func:`fk` -- product-of-exponentials forward kinematics from H, P (Rodrigues, a plain loop);
* :func:`ikgeo_cases` -- IK-Geo's published test vectors (tests/data/ikgeo, BSD-3, attributed);
* IK-Geo's published kinematics of the IRB 6640 and the UR5 (metres, as in
  matlab/+hardcoded_IK_setups/{IRB_6640,ur5}.m), as robot descriptions in mm;
* :func:`distinct` -- distinct joint vectors modulo 2 pi.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

DATA = Path(__file__).parent / "data" / "ikgeo"
EX, EY, EZ, ZV = np.eye(3)[0], np.eye(3)[1], np.eye(3)[2], np.zeros(3)

#: IK-Geo's published kinematics (metres)
IKGEO = {
    "IRB_6640": (np.array([EZ, EY, EY, EX, EY, EX]),
                 np.array([ZV, 0.32 * EX + 0.78 * EZ, 1.075 * EZ, 1.1425 * EX + 0.2 * EZ, ZV, ZV, 0.2 * EX])),
    "ur5": (np.array([EZ, EY, EY, EY, -EZ, EY]),
            np.array([0.089159 * EZ, 0.1358 * EY, -0.1197 * EY + 0.425 * EX, 0.3922 * EX,
                      0.093 * EY - 0.0946 * EZ, ZV, 0.0823 * EY])),
}


def rot(k, theta: float) -> np.ndarray:
    k = np.asarray(k, float)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(theta) * K + (1.0 - math.cos(theta)) * (K @ K)


def fk(H, P, q, R_NT=None, p_NT=None) -> tuple[np.ndarray, np.ndarray]:
    """(R_0T, p_0T) for one q: R = prod R(h_i, q_i), p = P0 + sum R_0i P_i, then the tool."""
    R = np.eye(3)
    p = np.array(P[0], float)
    for i in range(len(H)):
        R = R @ rot(H[i], float(q[i]))
        p = p + R @ P[i + 1]
    if R_NT is None:
        return R, p
    return R @ R_NT, p + R @ p_NT


def robot_fk(robot, q):
    return fk(robot.H, robot.P, q, robot.R_NT, robot.p_NT)


def ikgeo_cases(name: str) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(R (3, 3), T (3,) in metres, Q (6,) rad) per row; R_1..R_9 column-major (MATLAB R(:))."""
    rows = []
    with open(DATA / f"{name}.csv", newline="") as fh:
        for r in csv.DictReader(fh):
            R = np.array([float(r[f"R_{i}"]) for i in range(1, 10)]).reshape(3, 3, order="F")
            T = np.array([float(r[f"T_{i}"]) for i in range(1, 4)])
            Q = np.array([float(r[f"Q_{i}"]) for i in range(1, 7)])
            rows.append((R, T, Q))
    return rows


def ikgeo_robot_dict(name: str, limits_deg=(-720, 720)) -> dict:
    """IK-Geo's robot as a drillrivet robot description (mm; joint points from P)."""
    H, P = IKGEO[name]
    pts = np.cumsum(P[:-1], axis=0) * 1000.0
    return {"kind": "robot", "name": f"ikgeo_{name.lower()}",
            "joints": [{"name": f"J{i + 1}", "axis": H[i].tolist(), "point": pts[i].tolist(),
                        "limits": list(limits_deg)} for i in range(6)],
            "flange": (P.sum(axis=0) * 1000.0).tolist()}


def wrap(a):
    return (np.asarray(a, float) + math.pi) % (2 * math.pi) - math.pi


def same(q1, q2, tol: float) -> bool:
    """Equal modulo 2 pi per joint."""
    return bool(np.abs(wrap(np.asarray(q1) - np.asarray(q2))).max() <= tol)


def distinct(qs, tol: float = 1e-6) -> list[np.ndarray]:
    out: list[np.ndarray] = []
    for q in qs:
        if not any(same(q, o, tol) for o in out):
            out.append(np.asarray(q, float))
    return out
