"""The gallery page of a six-axis robot (``drillrivet gallery irb6640``, notebooks/gallery_robot.py):
its description, the derivation family and decomposition, the symbolic proof, a round trip over
random joint values and a figure of the arm. The notebook only calls these functions.

Example
-------
>>> rows = description_rows(load("ur5"))
>>> rows[0]["joint"], rows[0]["axis"]
('J1', '(0.0, 0.0, 1.0)')
"""

from __future__ import annotations

import numpy as np

__all__ = ["load", "description_rows", "derivation_summary", "step_rows", "proof_rows", "round_trip", "arm_figure"]


def load(name_or_path: str):
    """The robot (a shipped name or a description file)."""
    from drillrivet.application.api import resolve_robot

    return resolve_robot(name_or_path)


def description_rows(robot) -> list[dict]:
    """One row per joint: axis, point (zero pose, base frame), limits (deg)."""
    pts = robot.points()
    out = []
    for i, j in enumerate(robot.joints):
        lo, hi = robot.limits_deg[i]
        out.append({"joint": j, "axis": str(tuple(float(v) for v in robot.H[i])),
                    "point (mm)": str(tuple(round(float(v), 3) for v in pts[i])),
                    "limits (deg)": "continuous" if not np.isfinite(lo) else f"[{lo:g}, {hi:g}]",
                    "limit assumed": bool(robot.assumed[i]) if robot.assumed else False})
    return out


def derivation_summary(robot):
    """(family name, the derivation) of the robot's nominal structure."""
    from drillrivet.models.robot_deviations import nominal_robot
    from drillrivet.symbolic.families import classify

    nom = nominal_robot(robot)
    fam = classify(nom)
    return fam.name, fam.derive(nom)


def step_rows(derivation) -> list[dict]:
    """The decomposition, one row per subproblem: step, the joints it gives, the equation."""
    out = []
    for k, text in enumerate(derivation.decomposition, start=1):
        head, _, eq = text.partition(": ")
        out.append({"step": k, "subproblem": head, "equation": eq})
    return out


def proof_rows(derivation) -> list[dict]:
    """The stepwise proof's checks, one row per check with the branches it was proven on."""
    from drillrivet.symbolic.families.proof6r import prove_robot

    rows: dict[str, dict] = {}
    for c in prove_robot(derivation):
        r = rows.setdefault(c.name, {"check": c.name, "branches": 0, "holds": True})
        r["branches"] += c.branch is not None
        r["holds"] = r["holds"] and c.ok
    return [{**r, "branches": r["branches"] or "all"} for r in rows.values()]


def round_trip(robot, n: int = 200, seed: int = 0) -> dict:
    """Random joint values inside the limits -> forward kinematics -> every branch: the share
    of poses whose generating q is among the answers and the worst tool-point residual (mm)."""
    from drillrivet.application.api import solve_pose
    from drillrivet.models.robot import forward_pose

    rng = np.random.default_rng(seed)
    lo, hi = np.maximum(robot.lower, -np.pi) + 0.05, np.minimum(robot.upper, np.pi) - 0.05
    found, worst, done = 0, 0.0, 0
    for _ in range(n):
        q = rng.uniform(lo, hi)
        if abs(np.sin(q[4])) < 0.1:
            continue
        R, p = forward_pose(robot, q)
        sol = solve_pose(R, p, robot)
        done += 1
        qs = [np.array([b.q[j] for j in robot.joints]) for b in sol.branches if b.exact]
        for qb in qs:
            worst = max(worst, float(np.linalg.norm(forward_pose(robot, qb)[1] - p)))
        found += any(np.abs((qb - q + np.pi) % (2 * np.pi) - np.pi).max() < 1e-8 for qb in qs)
    return {"poses": done, "recovered": found, "worst residual (mm)": worst}


def arm_figure(robot, q_deg=(0, 20, 10, 0, 40, 0)):
    """A matplotlib 3-D figure of the arm's joint points at ``q_deg`` and at the zero pose."""
    import matplotlib.pyplot as plt

    from drillrivet.reports.robot_study import joint_points

    fig = plt.figure(figsize=(7, 5.5))
    ax = fig.add_subplot(projection="3d")
    for q, style, lab in ((np.zeros(robot.n), "--o", "zero pose"), (np.radians(q_deg), "-o", f"q = {tuple(q_deg)} deg")):
        pts = joint_points(robot, q) / 1000.0
        ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], style, lw=2.5, ms=4, label=lab)
    ax.set_xlabel("x (m)"), ax.set_ylabel("y (m)"), ax.set_zlabel("z (m)")
    ax.legend(fontsize=8)
    ax.set_title(f"{robot.name}: joint points, base to tool point")
    return fig
