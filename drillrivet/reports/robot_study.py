"""Report 05's studies of robotic drilling (notebooks/05_robotic_drilling.py calls only these).

An IRB 6640 carrying an offset drilling end effector (:func:`drilling_robot`), a curved panel of
holes in front of it (:func:`panel`), and the studies: the roll sweep of one hole
(:func:`roll_sweep`), the deflection of the chosen roll against a fixed roll over the panel
(:func:`panel_deflection`), the nominal closed form's pose error on a robot whose kinematics
deviate from the nominal (:func:`nominal_pose_errors`), the adjust loop on the robot
(:func:`adjust_study`) and the robot's joint points for a 3-D figure (:func:`joint_points`).

Units: mm and degrees at the edges, radians inside.

Example
-------
>>> robot = drilling_robot()
>>> P, N = panel(4, seed=0)
>>> P.shape, N.shape
((4, 3), (4, 3))
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drillrivet.models.robot import Robot, forward_pose
from drillrivet.foundation.rotations import tangent_basis

__all__ = ["K_DIAG", "THRUST_N", "drilling_robot", "panel", "roll_sweep", "panel_deflection", "serpentine",
           "panel_sequence", "calibrated_recovery",
           "perturbed_robot", "nominal_pose_errors", "example_rig", "adjust_study", "joint_points"]

#: assumed joint stiffness (N m / rad), of the order of a 200 kg payload arm
K_DIAG = (5e6, 5e6, 3e6, 1e6, 1e6, 5e5)
#: drilling thrust (N)
THRUST_N = 200.0
#: the offset drilling end effector on the flange: spindle along the flange's x, the TCP 250 mm
#: out and 150 mm off it; the tool z axis (the outward normal at a hole) back along the spindle
R_NT = np.column_stack([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
P_NT = np.array([250.0, 0.0, 150.0])


def drilling_robot(name: str = "irb6640") -> Robot:
    """The shipped robot with the offset drilling end effector (:data:`R_NT`, :data:`P_NT`)."""
    from drillrivet.application.api import resolve_robot

    return resolve_robot(name).replace(R_NT=R_NT, p_NT=P_NT)


def panel(n: int, *, seed: int = 0, centre=(1900.0, 0.0, 1300.0), radius: float = 2500.0,
          width: float = 800.0, height: float = 600.0) -> tuple[np.ndarray, np.ndarray]:
    """(points (n, 3) mm, outward unit normals (n, 3)): holes drawn uniformly on a vertical
    cylindrical skin (axis along z, ``radius`` mm) whose convex side faces the robot at
    ``centre``; the normals point back toward the robot (-x at the centre)."""
    rng = np.random.default_rng(seed)
    c = np.asarray(centre, float)
    axis_x = c[0] + radius                     # the cylinder's axis behind the skin
    phi = rng.uniform(-0.5, 0.5, n) * width / radius
    z = c[2] + rng.uniform(-0.5, 0.5, n) * height
    P = np.c_[axis_x - radius * np.cos(phi), c[1] + radius * np.sin(phi), z]
    N = np.c_[-np.cos(phi), np.sin(phi), np.zeros(n)]
    return P, N


def panel_surface(*, centre=(1900.0, 0.0, 1300.0), radius: float = 2500.0, width: float = 800.0,
                  height: float = 600.0, m: int = 12) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(X, Y, Z) (m, m) grids of :func:`panel`'s skin, for a surface plot."""
    c = np.asarray(centre, float)
    phi = np.linspace(-0.5, 0.5, m) * width / radius
    z = c[2] + np.linspace(-0.5, 0.5, m) * height
    Phi, Zg = np.meshgrid(phi, z)
    return c[0] + radius - radius * np.cos(Phi), c[1] + radius * np.sin(Phi), Zg


# -- the roll -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RollSweep:
    """The criterion against the roll per branch (NaN where not admissible), and the choice."""

    roll_deg: np.ndarray        # (k,)
    values: np.ndarray          # (k, B)
    labels: tuple[str, ...]     # (B,)
    choice: object              # DrillingSolution


def roll_sweep(robot: Robot, point, normal, *, criterion: str = "deflection", **options) -> RollSweep:
    """solve_drilling's candidate table of one hole as a (roll x branch) grid."""
    from drillrivet.application.api import robot_module, solve_drilling

    opts = {"stiffness": K_DIAG, "thrust_n": THRUST_N} if criterion == "deflection" else {}
    opts.update(options)
    sol = solve_drilling(point, normal, robot, criterion=criterion, **opts)
    c = sol.candidates
    B = int(c["branch"].max())
    k = len(c["roll_deg"]) // B
    labels = tuple(getattr(robot_module(robot), "BRANCH_LABELS", ())) or tuple(f"branch {b + 1}" for b in range(B))
    return RollSweep(c["roll_deg"].reshape(k, B)[:, 0], c["value"].reshape(k, B), labels, sol)


@dataclass(frozen=True)
class PanelDeflection:
    """Per hole (NaN where none is admissible): the chosen roll's deflection, the best branch
    at the fixed roll, the worst admissible candidate (mm), and the chosen roll (deg)."""

    chosen: np.ndarray
    fixed: np.ndarray
    worst: np.ndarray
    roll_deg: np.ndarray
    fixed_roll_deg: float


def panel_deflection(robot: Robot, points, normals, *, fixed_roll_deg: float = 0.0,
                     roll_step_deg: float = 1.0, margin_deg: float = 0.0) -> PanelDeflection:
    """The lateral deflection under :data:`THRUST_N` with :data:`K_DIAG` at each hole: the roll
    chosen by solve_drilling (criterion ``deflection``) against the best branch at a fixed roll."""
    from drillrivet.application.api import solve_drilling
    from drillrivet.foundation.errors import DrillrivetError

    n = len(points)
    chosen, fixed, worst, roll = (np.full(n, np.nan) for _ in range(4))
    for i, (p, nn) in enumerate(zip(points, normals)):
        try:
            sol = solve_drilling(p, nn, robot, criterion="deflection", stiffness=K_DIAG,
                                 thrust_n=THRUST_N, roll_step_deg=roll_step_deg, margin_deg=margin_deg)
        except DrillrivetError:
            continue
        c = sol.candidates
        chosen[i], roll[i] = sol.value, sol.roll_deg
        at = np.isclose(c["roll_deg"], fixed_roll_deg) & c["feasible"]
        if at.any():
            fixed[i] = float(np.nanmin(c["value"][at]))
        worst[i] = float(np.nanmax(c["value"][c["feasible"]]))
    return PanelDeflection(chosen, fixed, worst, roll, fixed_roll_deg)


# -- the panel as a sequence ---------------------------------------------------------------------
def serpentine(points, rows: int = 10) -> np.ndarray:
    """The order of holes (N, 3) as a drilling program visits them: ``rows`` bands of z, each
    band by +y and the next by -y."""
    P = np.asarray(points, float)
    z = P[:, 2]
    edges = np.linspace(z.min(), z.max() + 1e-9, rows + 1)
    band = np.clip(np.searchsorted(edges, z, side="right") - 1, 0, rows - 1)
    return np.lexsort((np.where(band % 2 == 0, P[:, 1], -P[:, 1]), band))


def panel_sequence(robot: Robot, points, normals, *, weight: float = 0.1,
                   roll_step_deg: float = 5.0) -> list[dict]:
    """The panel in :func:`serpentine` order, solved as one sequence
    (``solve_drilling_panel``: the dynamic programme, criterion deflection, ``weight``) and hole
    by hole (``solve_drilling`` at each hole alone): per pick the holes solved, the total joint
    motion (range-normalised, and in degrees summed over joints and moves) and the deflection."""
    from drillrivet.application.api import solve_drilling, solve_drilling_panel
    from drillrivet.foundation.errors import DrillrivetError
    from drillrivet.runtime.drilling_panel import joint_motion

    order = serpentine(points)
    P, N = np.asarray(points, float)[order], np.asarray(normals, float)[order]
    opts = {"stiffness": K_DIAG, "thrust_n": THRUST_N}
    dp = solve_drilling_panel(P, N, robot, weight=weight, roll_step_deg=roll_step_deg, errors="mask", **opts)
    q_each = np.full_like(dp.q, np.nan)
    v_each = np.full(len(P), np.nan)
    for i, (p, n) in enumerate(zip(P, N)):
        try:
            s = solve_drilling(p, n, robot, **opts)
        except DrillrivetError:
            continue
        q_each[i], v_each[i] = list(s.q.values()), s.value

    def row(pick, q, v):
        ok = np.isfinite(q).all(axis=1)
        return {"pick": pick, "holes": int(ok.sum()), "motion": float(joint_motion(robot, q).sum()),
                "motion_deg": float(np.degrees(np.abs(np.diff(q[ok], axis=0))).sum()),
                "median": float(np.nanmedian(v)), "max": float(np.nanmax(v))}

    return [row(f"sequence (programme, weight {weight:g})", dp.q, dp.value), row("hole by hole", q_each, v_each)]


def calibrated_recovery(nominal: Robot, *, sigma_mm: float, sigma_mrad: float, n: int, seed: int = 0) -> dict:
    """The calibrated solver (nominal closed form + Newton on the exact model) on a robot with
    seeded Gaussian deviations: for ``n`` joint vectors inside the limits, the exact tool poses
    solved on every branch; the share of poses whose generating joints are recovered (a
    converged branch within 1e-6 rad, modulo 2 pi), the largest residual of a converged branch
    (mm) and the branches flagged not converged."""
    from drillrivet.models.robot_deviations import random_deviations
    from drillrivet.runtime.robot_calibrated import solve_calibrated

    true = random_deviations(nominal, sigma_mm=sigma_mm, sigma_mrad=sigma_mrad, seed=seed)
    rng = np.random.default_rng(seed + 1)
    q = rng.uniform(true.lower, true.upper, (n, true.n))
    R, p = forward_pose(true, q)
    sol = solve_calibrated(true, R, p)
    d = np.abs(np.angle(np.exp(1j * (sol.Q - q[:, None])))).max(axis=2)
    hit = (d < 1e-6) & sol.converged
    return {"poses": n, "recovered": float(hit.any(axis=1).mean()),
            "max_res_mm": float(sol.res_mm[sol.converged].max()), "not_converged": int((~sol.converged).sum()),
            "branches": int(sol.converged.size)}


# -- kinematics errors ---------------------------------------------------------------------------
def perturbed_robot(robot: Robot, *, sigma_mm: float = 0.1, sigma_mrad: float = 0.1,
                    seed: int = 0) -> Robot:
    """The robot with each joint axis tilted by Gaussian small rotations (``sigma_mrad`` per
    component normal to it) and each offset ``P[i]`` moved by Gaussian ``sigma_mm`` per
    coordinate (seeded): a stand-in for identified kinematics."""
    rng = np.random.default_rng(seed)
    B = tangent_basis(robot.H)
    H = robot.H + 1e-3 * sigma_mrad * np.einsum("nk,nkj->nj", rng.normal(size=(robot.n, 2)), B)
    H /= np.linalg.norm(H, axis=1, keepdims=True)
    P = robot.P + rng.normal(0.0, sigma_mm, robot.P.shape)
    return robot.replace(H=H, P=P)


def nominal_pose_errors(nominal: Robot, true: Robot, n: int, *, seed: int = 0,
                        margin_deg: float = 10.0) -> dict[str, np.ndarray]:
    """The nominal closed form on the true robot: for ``n`` random joint vectors (``margin_deg``
    inside the limits, |sin q5| > 0.2) the true robot's tool pose, solved by the nominal closed
    form (the branch nearest the generating joints) and driven on the true robot by
    :func:`forward_pose`: the position error (mm) and the angle error (mrad) of the pose reached."""
    from drillrivet.application.api import solve_pose
    from drillrivet.foundation.errors import DrillrivetError

    rng = np.random.default_rng(seed)
    lo = np.maximum(nominal.lower, -math.pi) + math.radians(margin_deg)
    hi = np.minimum(nominal.upper, math.pi) - math.radians(margin_deg)
    pos, ang = [], []
    while len(pos) < n:
        q = rng.uniform(lo, hi)
        if abs(math.sin(q[4])) < 0.2:
            continue
        R, p = forward_pose(true, q)
        try:
            s = solve_pose(R, p, nominal, current=dict(zip(nominal.joints, np.degrees(q).tolist())))
        except DrillrivetError:
            continue
        R2, p2 = forward_pose(true, np.array([s.q[j] for j in nominal.joints]))
        pos.append(float(np.linalg.norm(p2 - p)))
        c = (np.trace(R2.T @ R) - 1) / 2
        ang.append(1e3 * math.acos(max(-1.0, min(1.0, c))))
    return {"position_mm": np.array(pos), "angle_mrad": np.array(ang)}


# -- the adjust loop ------------------------------------------------------------------------------
def example_rig(link: str = "tool", *, sigma: float = 0.01, s_origin: float = 0.004,
                s_tilt_deg: float = 0.004):
    """A 5-beam rig on the robot's ``link`` (tool or flange): beams 45 mm around the tool axis,
    80 mm out along it, pointing back at the surface 6.8 deg inward, with a diagonal calibration
    covariance (``s_origin`` mm, ``s_tilt_deg`` deg) and the reading noise ``sigma`` mm."""
    from drillrivet.models.rig import rig_from_dict

    phi = np.radians([0.0, 72.0, 144.0, 216.0, 288.0])
    o = np.c_[45 * np.cos(phi), 45 * np.sin(phi), np.full(5, 80.0)]
    u = np.c_[-0.12 * np.cos(phi), -0.12 * np.sin(phi), -np.ones(5)]
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    if link == "flange":
        o, u = o @ R_NT.T + P_NT, u @ R_NT.T
    cov = np.diag([s_origin ** 2] * 3 + [s_tilt_deg ** 2] * 2).tolist()
    beams = [{"name": f"B{i + 1}", "origin": o[i].tolist(), "direction": u[i].tolist(),
              "direction_basis": tangent_basis(u[i]).tolist(), "covariance": cov} for i in range(5)]
    return rig_from_dict({"name": f"robot-rig-{link}", "reading_sigma": sigma, "beams": beams,
                          "mounting": {"link": link, "rotation": np.eye(3).tolist(),
                                       "translation": [0.0, 0.0, 0.0]}})


@dataclass(frozen=True)
class AdjustStudy:
    """The adjust loop's Monte Carlo: per trial d2 of the commanded drill axis against the true
    normal, its angle error (deg) and the joints' errors (deg) against the ideal command; the
    reported 1-sigma (deg) of the first trial, and the coverage of the 1-sigma ellipse."""

    d2: np.ndarray
    angle_deg: np.ndarray
    joint_error_deg: np.ndarray       # (trials, 6)
    joint_std_deg: np.ndarray         # (6,)
    joint_coverage: np.ndarray        # (6,) fraction with |error| <= reported std
    coverage: float
    before_deg: float                 # the current tool axis's angle to the true normal
    first: object                     # the first trial's RobotAdjustment


def adjust_study(robot: Robot, rig, current_deg, tilt_deg: float = 2.0, trials: int = 200, *,
                 seed: int = 0) -> AdjustStudy:
    """Simulated readings of a plane through the current TCP, ``tilt_deg`` off the current tool
    axis, from a true rig drawn from the calibration covariance, with Gaussian reading noise;
    :func:`drillrivet.application.robot_adjust.adjust_robot` per trial (readings by
    :func:`~drillrivet.application.robot_adjust.simulate_robot_readings`)."""
    from scipy.stats import chi2

    from drillrivet.application.api import solve_drilling
    from drillrivet.application.robot_adjust import adjust_robot, simulate_robot_readings

    rng = np.random.default_rng(seed)
    cur = dict(zip(robot.joints, [float(v) for v in current_deg]))
    R, p = forward_pose(robot, np.radians(list(cur.values())))
    e1 = tangent_basis(R[:, 2])[0]
    t = math.radians(tilt_deg)
    n_true = math.cos(t) * R[:, 2] + math.sin(t) * e1
    ideal = solve_drilling(p, n_true, robot, criterion="current", current=cur).joints
    T = tangent_basis(n_true)
    o0, u0 = np.array(rig.origins), np.array(rig.directions)
    covs, bases = rig.covariances, rig.bases
    d2, ang, err = [], [], []
    first = None
    for _ in range(trials):
        x = np.array([rng.multivariate_normal(np.zeros(5), c) for c in covs])
        o = o0 + x[:, :3]
        u = u0 + np.einsum("nk,nkj->nj", x[:, 3:], bases)
        true = rig.with_geometry(o, u)
        L = simulate_robot_readings(true, cur, p, n_true, robot, noise=rig.reading_sigma, rng=rng)
        a = adjust_robot(rig, L, cur, robot, check=False)
        first = first or a
        axis = forward_pose(robot, np.radians([a.joints[j] for j in robot.joints]))[0][:, 2]
        e = T @ (axis - n_true)
        d2.append(float(e @ np.linalg.solve(T @ a.normal_covariance @ T.T, e)))
        ang.append(math.degrees(math.acos(min(1.0, float(axis @ n_true)))))
        err.append([a.joints[j] - ideal[j] for j in robot.joints])
    err = np.array(err)
    std = np.array([first.std[j] for j in robot.joints])
    d2 = np.array(d2)
    return AdjustStudy(d2, np.array(ang), err, std, (np.abs(err) <= std).mean(axis=0),
                       float((d2 <= chi2.ppf(math.erf(1 / math.sqrt(2)), 2)).mean()), tilt_deg, first)


# -- 3-D ------------------------------------------------------------------------------------------
def joint_points(robot: Robot, q) -> np.ndarray:
    """(n + 3, 3) mm: the base origin, the joint points at joints ``q`` (rad), the flange and
    the TCP (a polyline of the arm for a 3-D figure)."""
    from scipy.spatial.transform import Rotation

    q = np.asarray(q, float)
    R = np.eye(3)
    p = np.array(robot.P[0], float)
    pts = [np.zeros(3), p.copy()]
    for i in range(robot.n):
        R = R @ Rotation.from_rotvec(robot.H[i] * q[i]).as_matrix()
        p = p + R @ robot.P[i + 1]
        pts.append(p.copy())
    pts.append(p + R @ robot.p_NT)
    return np.array(pts)


def robot_view(robot: Robot, q, points, normals, *, hole: int = 0, height_px: int = 560):
    """The interactive 3-D view of ``drillrivet view`` (Drake Meshcat,
    :func:`drillrivet.optimization.view_robot.robot_view_html`): the arm at joints ``q`` (rad) on
    hole ``hole`` of the panel (``points`` mm, ``normals``), every hole drawn, embedded in the
    report as a self-contained frame (``srcdoc``: no server, no file beside the report)."""
    from html import escape

    from IPython.display import HTML

    from drillrivet.optimization.view_robot import robot_view_html

    points, normals = np.asarray(points, float), np.asarray(normals, float)
    page = robot_view_html(robot, q, holes=(points, normals), target=(points[hole], normals[hole]),
                           title=f"{robot.name} at hole {hole + 1} of {len(points)}")
    return HTML(f'<iframe srcdoc="{escape(page, quote=True)}" style="width:100%;height:{height_px}px;'
                'border:1px solid #ccc" title="3-D view of the robot at a hole"></iframe>')


def robot_hash(robot: Robot) -> str:
    """SHA-256 (first 16 hex digits) of the robot's numbers (axes, offsets, limits, tool)."""
    import hashlib
    import json

    data = {"name": robot.name, "joints": list(robot.joints), "H": robot.H.tolist(), "P": robot.P.tolist(),
            "lower": robot.lower.tolist(), "upper": robot.upper.tolist(), "R_NT": robot.R_NT.tolist(),
            "p_NT": robot.p_NT.tolist()}
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def provenance_block(robot: Robot, rig=None):
    """The report's provenance (:func:`drillrivet.reports.tables.provenance`) with the robot's line."""
    from html import escape

    from IPython.display import Markdown

    from drillrivet.reports.tables import provenance

    p = provenance(rig=rig)
    p["robot"] = (f"{robot.name} ({robot.source or 'built in code'}) with the offset drilling end "
                  f"effector of drillrivet.reports.robot_study, sha256 {robot_hash(robot)}")
    lines = ["**Provenance**", "", "| item | value |", "|---|---|"]
    lines += [f"| {k} | {escape(v)} |" for k, v in p.items()]
    return Markdown("\n".join(lines))


def summary_stats(x) -> dict[str, float]:
    """Median, 90th percentile and maximum of the finite values, and their count."""
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    return {"median": float(np.median(x)), "p90": float(np.percentile(x, 90)), "max": float(x.max()),
            "n": int(x.size)}
