"""Seed 001 on a six-axis robot: rangefinder readings at the current joints -> drilling commands.

The rig rides on the robot's tool frame or flange (``mounting: {link: tool | flange, rotation,
translation}``: ``p_link = R p_sensor + t``, mm). At the current joints the robot's forward
kinematics (:func:`drillrivet.models.robot.forward_pose`) places the sensor frame in the base
frame; the readings give the surface normal in the sensor frame
(:func:`drillrivet.calibration.measure_normal`, at the point where the current tool axis meets
the surface); the hole is that point and the drill axis the normal, both carried into the base
frame; :func:`drillrivet.runtime.drilling.solve_drilling` then chooses the roll and branch by
its criterion (``"current"`` by default: the nearest to the current joints).

Frames: sensor --mounting--> link (the tool frame T: TCP, ``R_NT``; or the flange frame N)
--forward_pose(q)--> base. The target direction is the measured normal (toward the
rangefinders, the outward normal of solve_drilling), signed like the current tool axis.

Uncertainty: the normal's covariance (reading noise and calibration covariance, base frame) is
carried to the joints by a finite-difference Jacobian of the drilling solution along the two
tangent directions of the normal: central differences of step :data:`FD_STEP` where both steps
stay feasible, the second-order one-sided formula on the feasible side next to a limit. The
perturbed solutions keep the chosen branch and re-optimise the roll by the same criterion
(Newton steps on 3-point differences of the criterion in the roll where its optimum is a smooth
interior minimum, else Brent's method to :data:`ROLL_XATOL` rad; within :data:`ROLL_WINDOW_DEG`
of the chosen roll). The command itself is that refinement at the measured normal: the roll of
solve_drilling's Brent step (to 1e-5 rad) moves the joints by up to ~6e-4 degrees, a fifth of
the smallest 1-sigma in the tests, so it is refined the same way,
so the joints' 1-sigma includes the roll's response to the normal. A curved surface model
(``curvature=``) also reports the hole point's covariance: it is carried the same way (steps of
:data:`POINT_STEP` mm along the base axes) and added, its cross-covariance with the normal being
unknown. The plane model's hole point is not carried (its effect on the joints is below the
normal's by orders of magnitude in the tests).

Example
-------
>>> import numpy as np
>>> from drillrivet.models.robot import load_robot, forward_pose
>>> from drillrivet.models.rig import rig_from_dict
>>> robot = load_robot("irb6640")
>>> rig = rig_from_dict({"name": "ring", "reading_sigma": 0.01, "mounting": {"link": "tool",
...     "rotation": np.eye(3).tolist(), "translation": [0, 0, 0]}, "beams": [
...     {"name": f"B{i}", "origin": [40 * np.cos(a), 40 * np.sin(a), 80], "direction": [0, 0, -1]}
...     for i, a in enumerate(np.radians([0, 90, 180, 270]))]})
>>> current = {"A1": 5, "A2": 10, "A3": -10, "A4": 20, "A5": 40, "A6": 0}
>>> R, p = forward_pose(robot, np.radians(list(current.values())))
>>> L = simulate_robot_readings(rig, current, p, R[:, 2], robot)    # the plane the TCP is on
>>> a = adjust_robot(rig, L, current, robot)
>>> [round(v, 4) + 0.0 for v in a.joints.values()]      # the roll to Brent's 1e-5 rad
[5.0, 10.0, -10.0, 20.0, 40.0, 0.0]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from drillrivet.foundation.errors import DescriptionError, InvalidTargetError
from drillrivet.models.robot import Robot, forward_pose
from drillrivet.foundation.rotations import tangent_basis

__all__ = ["RobotAdjustment", "adjust_robot", "link_pose", "sensor_pose", "simulate_robot_readings",
           "ROBOT_LINKS", "DRILLING_OPTIONS", "FD_STEP"]

#: the links of a robot a rig may ride on
ROBOT_LINKS = ("tool", "flange")
#: keywords of :func:`adjust_robot` that go to the drilling task (the others to measure_normal)
DRILLING_OPTIONS = ("criterion", "roll_step_deg", "margin_deg", "min_sin_q5", "stiffness", "thrust_n")
#: step (rad) of the differences that carry the normal's covariance to the joints
FD_STEP = 1e-4
#: step (mm) of the differences that carry a curved model's hole-point covariance to the joints
POINT_STEP = 1e-3
#: Brent's tolerance (rad) on the re-optimised roll of a perturbed normal
ROLL_XATOL = 1e-10
#: the roll step (rad) of the Newton iteration's 3-point differences
NEWTON_STEP = 1e-5
#: half-width (deg) of the window in which a perturbed normal's roll is re-optimised
ROLL_WINDOW_DEG = 2.0


@dataclass(frozen=True)
class RobotAdjustment:
    """Joint commands (degrees) for the measured hole, with their 1-sigma (degrees)."""

    joints: dict[str, float]
    std: dict[str, float | None]          # 1-sigma of each joint from the normal's covariance (deg)
    point: np.ndarray                     # the hole: where the current tool axis meets the surface (base, mm)
    normal: np.ndarray                    # measured normal, base frame (unit, toward the rangefinders)
    normal_covariance: np.ndarray | None  # 3x3 (rad^2), base frame (None: noise unknown)
    uncertainty_deg: float | None         # RMS angle of the normal
    direction: np.ndarray                 # the drill axis given to solve_drilling (base frame)
    drilling: object                      # drillrivet.runtime.drilling.DrillingSolution
    measurement: object                   # drillrivet.calibration.NormalMeasurement
    jacobian: np.ndarray | None = None    # (n, 2) deg per rad along the two tangent directions

    @property
    def axes(self) -> dict[str, float]:
        """The joint commands (degrees), as :class:`drillrivet.application.adjust.Adjustment` names them."""
        return self.joints

    def to_dict(self) -> dict:
        d = self.drilling
        return {"joints_deg": self.joints, "std_deg": self.std, "point_mm": self.point.tolist(),
                "normal": self.normal.tolist(), "direction": self.direction.tolist(),
                "uncertainty_deg": self.uncertainty_deg, "roll_deg": d.roll_deg, "branch": d.branch,
                "branch_label": d.label, "criterion": d.criterion, "criterion_value": d.value,
                "excluded_beams": list(self.measurement.excluded),
                "fault_detected": bool(self.measurement.fault_detected),
                "surface_model": self.measurement.model}

    def __repr__(self) -> str:
        j = ", ".join(f"{a}={v:.4f}" + ("" if self.std.get(a) is None else f"±{self.std[a]:.2g}")
                      for a, v in self.joints.items())
        unc = "" if self.uncertainty_deg is None else f", normal ±{self.uncertainty_deg:.4f} deg"
        return (f"RobotAdjustment({j} (deg), roll {self.drilling.roll_deg:.3f} deg, branch "
                f"{self.drilling.branch}{unc})")

    def _repr_html_(self) -> str:
        from drillrivet.foundation.display import html_table, num, vec

        rows = [(a, num(v, 6), "" if self.std[a] is None else num(self.std[a], 3))
                for a, v in self.joints.items()]
        cap = (f"hole {vec(self.point, 4)} mm, drill axis {vec(self.direction, 6)}, roll "
               f"{num(self.drilling.roll_deg, 5)} deg, branch {self.drilling.branch} ({self.drilling.label})")
        return html_table(rows, ["joint", "command (deg)", "1 sigma (deg)"], cap)


# -- frames ------------------------------------------------------------------------------------
def link_pose(robot: Robot, link: str, q) -> tuple[np.ndarray, np.ndarray]:
    """(R, p) of the robot's ``link`` ('tool': the TCP frame T; 'flange': the flange frame N)
    in the base frame at joints ``q`` (rad), mm."""
    R_0T, p_0T = forward_pose(robot, np.asarray(q, float))
    if link == "tool":
        return R_0T, p_0T
    R_0N = R_0T @ robot.R_NT.T
    return R_0N, p_0T - R_0N @ robot.p_NT


def _mounting(rig, robot: Robot):
    m = getattr(rig, "mounting", None)
    src = getattr(rig, "source", None)
    if m is None:
        raise DescriptionError("mounting", "the rig description says nothing about its mounting on "
                               f"the robot, which the posture adjustment needs (mounting: {{link: "
                               f"tool or flange, rotation, translation}})", src)
    if m.link not in ROBOT_LINKS:
        what = "effector: upper (seed 000's gantry)" if m.link is None else f"link {m.link!r}"
        raise DescriptionError("mounting.link", f"{what} is not a link of robot {robot.name!r}: a rig "
                               f"on a robot rides on its tool frame or flange (link: tool or link: "
                               f"flange, with rotation and translation)", src)
    return m


def sensor_pose(robot: Robot, rig, q) -> tuple[np.ndarray, np.ndarray]:
    """(R_0S, p_0S): ``p_base = R_0S p_sensor + p_0S`` at joints ``q`` (rad), mm."""
    m = _mounting(rig, robot)
    R_0L, p_0L = link_pose(robot, m.link, q)
    return R_0L @ m.R, R_0L @ m.t + p_0L


def _joints(robot: Robot, current: Mapping[str, float]) -> np.ndarray:
    """The current joints (degrees, every joint) as q (rad), checked."""
    from drillrivet.runtime.robot import check_robot_current

    if not isinstance(current, Mapping):
        raise InvalidTargetError(f"current: expected a mapping {{joint: value}} (degrees), got "
                                 f"{type(current).__name__}")
    cur = check_robot_current(robot, current)
    missing = [j for j in robot.joints if j not in (cur or {})]
    if missing:
        raise InvalidTargetError(f"current: the posture adjustment on robot {robot.name!r} needs "
                                 f"every joint (degrees); missing {', '.join(missing)}")
    return np.radians([cur[j] for j in robot.joints])


def simulate_robot_readings(rig, current: Mapping[str, float], point, normal, robot: Robot,
                            noise: float = 0.0, rng: np.random.Generator | None = None) -> np.ndarray:
    """Readings (mm) of the rig at the ``current`` joints (degrees) on the plane through
    ``point`` with unit ``normal`` (base frame), plus Gaussian noise of std ``noise``."""
    from drillrivet.calibration.beams import readings

    R, t = sensor_pose(robot, rig, _joints(robot, current))
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    L = readings(np.array(rig.origins), np.array(rig.directions),
                 np.array([[*(R.T @ n), float(n @ (np.asarray(point, float) - t))]]))[0]
    if noise:
        L = L + (rng or np.random.default_rng(0)).normal(0.0, noise, size=L.shape)
    return L


# -- the drilling solution at a perturbed normal -------------------------------------------------
class _Resolver:
    """The chosen branch's joints for a drill axis near the measured one, the roll re-optimised
    by the criterion near the chosen roll (tight Brent), verified by the forward kinematics."""

    def __init__(self, robot, point, sol, criterion, opts, current):
        from drillrivet.runtime import drilling as D
        from drillrivet.runtime import robot as rt

        self.D, self.robot, self.point = D, robot, np.asarray(point, float)
        self.mod = rt.robot_module(robot)
        self.c = rt._consts(robot)
        self.cur_rad = rt._cur_rad(robot, rt.check_robot_current(robot, current))
        self.b = sol.branch - 1
        self.roll = math.radians(sol.roll_deg)
        self.criterion = criterion
        self.sign = -1.0 if criterion in D._MAXIMISE else 1.0
        self.margin = math.radians(opts.get("margin_deg", 0.0))
        self.min_sin = opts.get("min_sin_q5", D.MIN_SIN_Q5)
        self.kw = {"stiffness": opts.get("stiffness"), "thrust_n": opts.get("thrust_n", 200.0)}
        self.wrist = getattr(self.mod, "WRIST", (3, 4, 5))[1]

    def _q(self, n, psi, verify=False, point=None):
        point = self.point if point is None else point
        tb, _, _ = self.D._table_at(self.robot, self.mod, point, n, np.array([psi]), self.cur_rad,
                                    verify=verify)
        q = tb.Q[0, self.b]
        c = self.c
        ok = (bool(tb.feasible[0, self.b]) and bool(((q >= c.lo + self.margin) & (q <= c.hi - self.margin)).all())
              and abs(math.sin(q[self.wrist])) >= self.min_sin)
        return q, ok

    def _values(self, n, psis, point):
        tb, _, _ = self.D._table_at(self.robot, self.mod, point, n, psis, self.cur_rad, verify=False)
        Q = tb.Q[:, self.b]
        c = self.c
        ok = (tb.feasible[:, self.b] & ((Q >= c.lo + self.margin) & (Q <= c.hi - self.margin)).all(axis=1)
              & (np.abs(np.sin(Q[:, self.wrist])) >= self.min_sin))
        if not ok.all():
            return None
        return self.sign * self.D.criterion_values(self.robot, Q, n, self.criterion,
                                                   current_rad=self.cur_rad, **self.kw)

    def _newton(self, n, psi, point):
        """The criterion's stationary roll by Newton steps on 3-point differences (one batched
        closed-form call each); None where the optimum is not a smooth interior minimum."""
        d, w = NEWTON_STEP, math.radians(ROLL_WINDOW_DEG)
        start = psi
        for _ in range(5):
            f = self._values(n, psi + np.array([-d, 0.0, d]), point)
            if f is None:
                return None
            g, H = (f[2] - f[0]) / (2 * d), (f[2] - 2 * f[1] + f[0]) / (d * d)
            if not H > 0:
                return None
            step = -g / H
            psi += step
            if abs(psi - start) > w:
                return None
            if abs(step) < 1e-10:      # the next step is below the differences' own error
                break
        return psi

    def __call__(self, n, point=None) -> np.ndarray | None:
        """q (rad) at drill axis n (and hole ``point``), or None where no admissible roll is near."""
        from scipy.optimize import minimize_scalar

        n = np.asarray(n, float) / np.linalg.norm(n)
        point = self.point if point is None else np.asarray(point, float)
        psi = self._newton(n, self.roll, point)
        if psi is not None:
            q, ok = self._q(n, psi, verify=True, point=point)
            if ok:
                return q

        def f(psi):
            q, ok = self._q(n, psi, point=point)
            if not ok:
                return 1e30
            return self.sign * float(self.D.criterion_values(self.robot, q[None], n, self.criterion,
                                                             current_rad=self.cur_rad, **self.kw)[0])

        w = math.radians(ROLL_WINDOW_DEG)
        r = minimize_scalar(f, bounds=(self.roll - w, self.roll + w), method="bounded",
                            options={"xatol": ROLL_XATOL})
        if not r.fun < 1e30:
            return None
        q, ok = self._q(n, float(r.x), verify=True, point=point)
        return q if ok else None


def _derivative(resolve, n, t, f0, h=FD_STEP, point=None):
    """d q / d (angle along t) (rad / rad) by differences that stay feasible (see the module);
    with ``point``: d q / d (the hole moved along t) (rad / mm)."""
    def at(s):
        return resolve(n + s * t) if point is None else resolve(n, point + s * t)

    from drillrivet.application.adjust import feasible_difference

    d = feasible_difference(at, f0, h, 3)
    if d is None:
        raise InvalidTargetError("the hole is feasible but the limits leave no room for a difference "
                                 f"step of {h / 1e4:.0e} rad in the drill axis: its covariance cannot be "
                                 "carried to the joints")
    return d


# -- the adjustment ----------------------------------------------------------------------------
def adjust_robot(rig, distances, current: Mapping[str, float], machine, *, point=None,
                 criterion: str = "current", roll_step_deg: float = 1.0, margin_deg: float = 0.0,
                 min_sin_q5: float | None = None, stiffness=None, thrust_n: float = 200.0,
                 **measure_kw) -> RobotAdjustment:
    """Joint commands (degrees) for the hole the rig sees from the ``current`` joints (degrees).

    ``machine``: a Robot, a shipped robot's name or a robot file. ``point`` (base frame, mm):
    the hole; default where the current tool axis meets the measured surface. ``criterion`` and
    the drilling options go to :func:`drillrivet.solve_drilling` (the roll choice; ``current``
    is the current joints); ``measure_kw`` to :func:`drillrivet.calibration.measure_normal`
    (``sigma``, ``curvature`` (sensor frame), ``alpha``, ``check``).
    """
    from drillrivet.application.api import resolve_robot, solve_drilling
    from drillrivet.calibration import measure_normal
    from drillrivet.runtime.drilling import MIN_SIN_Q5

    robot = resolve_robot(machine)
    _mounting(rig, robot)
    q = _joints(robot, current)
    cur_deg = dict(zip(robot.joints, np.degrees(q).tolist()))
    R_0S, p_0S = sensor_pose(robot, rig, q)
    R_0T, p_0T = forward_pose(robot, q)
    axis = R_0T[:, 2]
    measure_kw.setdefault("at", (R_0S.T @ (p_0T - p_0S), R_0S.T @ axis))
    meas = measure_normal(rig, distances, **measure_kw)
    n = R_0S @ meas.normal
    n /= np.linalg.norm(n)
    hole = R_0S @ meas.point + p_0S if point is None else np.asarray(point, float)
    direction = n if float(axis @ n) >= 0 else -n
    opts = {"roll_step_deg": roll_step_deg, "margin_deg": margin_deg,
            "min_sin_q5": MIN_SIN_Q5 if min_sin_q5 is None else min_sin_q5,
            "stiffness": stiffness, "thrust_n": thrust_n}
    sol = solve_drilling(hole, direction, robot, criterion=criterion, current=cur_deg, **opts)
    joints = dict(sol.joints)
    resolve = _Resolver(robot, hole, sol, criterion, opts, cur_deg)
    q0 = resolve(direction)
    if q0 is None:                      # the tight roll is not admissible: the sweep's own answer
        q0 = np.array([sol.q[j] for j in robot.joints])
    else:                               # the criterion's optimum on the chosen branch to ~1e-9 rad
        joints = dict(zip(robot.joints, np.degrees(q0).tolist()))   # (the sweep's Brent: 1e-5 rad)
    if meas.covariance is None:
        return RobotAdjustment(joints, {j: None for j in joints}, hole, n, None, None, direction, sol, meas)
    cov = R_0S @ meas.covariance @ R_0S.T
    T = tangent_basis(direction)
    J = np.degrees(np.array([_derivative(resolve, direction, t, q0) for t in T]).T)    # (n, 2)
    cov_t = T @ cov @ T.T
    var = np.einsum("ij,jk,ik->i", J, cov_t, J)
    if meas.point_covariance is not None:      # a curved model's hole point (the cross term is not known)
        Cp = R_0S @ meas.point_covariance @ R_0S.T
        Jp = np.degrees(np.array([_derivative(resolve, direction, e, q0, h=POINT_STEP, point=hole)
                                  for e in np.eye(3)]).T)                           # (n, 3) deg / mm
        var = var + np.einsum("ij,jk,ik->i", Jp, Cp, Jp)
    std = np.sqrt(np.maximum(var, 0.0))
    return RobotAdjustment(joints, dict(zip(robot.joints, map(float, std))), hole, n, cov,
                           float(meas.uncertainty_deg), direction, sol, meas, J)


def split_options(kw: dict) -> tuple[dict, dict]:
    """(drilling options, measure_normal options) of :func:`drillrivet.application.adjust.adjust`'s keywords."""
    drill = {k: kw[k] for k in DRILLING_OPTIONS if k in kw}
    return drill, {k: v for k, v in kw.items() if k not in DRILLING_OPTIONS}

