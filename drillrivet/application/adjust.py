"""End-to-end posture adjustment: rangefinder readings -> surface normal -> axis commands, for
any machine.

The rangefinders sit on a link of the machine (``rig.mounting``): seed 001's rig on seed 000's
drilling (upper) effector (``effector: upper``), or any link of a machine's tool chain
(``link: NAME``, see :class:`drillrivet.models.rig.Mounting`). At the machine's current axes
their readings give the surface normal in the sensor frame
(:func:`drillrivet.calibration.measure_normal`, at the point where the tool axis meets the
surface); the mounting and the forward kinematics of the current axes carry it into the work
frame; the closed form with branch selection then gives the axes that put the tool on the rivet
point along that normal. On a curved skin pass ``curvature`` (see
:func:`drillrivet.calibration.measure_normal`). The normal's covariance (reading noise,
calibration covariance, fitted curvature) is carried to the axes by the closed form's Jacobian:
differences of :func:`drillrivet.solve` along two directions normal to the measured normal,
central where both steps stay inside the joint limits, one-sided (second order) on the feasible
side next to a limit, so a feasible target is never made infeasible by the step.

Frames, ``effector: upper`` (seed 000): sensor --mounting--> upper tool frame (origin at the
tool tip, base axes at the zero pose) --g_upper(X, Y1, Z5, A1)--> world --g_bw(Z, B)^-1-->
bracket. The bracket's (Z, B) come from the current POGO column heights Z1-Z4 (least squares,
:func:`drillrivet.runtime.fk.work_from_columns`). The target direction is the measured normal
(toward the rangefinders), the lower tool's axis convention.

Frames, ``link: NAME``: sensor --mounting--> link frame at the zero pose --PoE of the tool-chain
joints up to NAME--> world --(work chain PoE, work origin)^-1--> work frame. The target direction
is the measured normal signed like the current tool axis: a description whose tool axis points
out of the work (``+z`` back into the spindle, the shipped machines) gets the outward normal, one
whose tool axis points into the work gets the inward one (``Adjustment.direction``).

Example
-------
>>> import numpy as np
>>> from drillrivet.models.rig import load_rig
>>> rig = load_rig()
>>> cur = solve([-3009.117, 533.120, 522.966], [-0.0077771, -0.310949, 0.950395]).axes
>>> L = simulate_readings(rig, cur, [-3009.117, 533.120, 522.966], [0, 0, 1])
>>> adj = adjust(rig, L, [-3009.117, 533.120, 522.966], cur)
>>> abs(round(adj.axes["A2"], 6)), abs(round(adj.axes["B"], 6)), adj.solution.branch
(0.0, 0.0, 1)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Mapping

import numpy as np

from drillrivet.application.api import Solution, solve
from drillrivet.foundation.errors import DescriptionError, InvalidTargetError, JointLimitError
from drillrivet.models.machine import Machine, default_machine
from drillrivet.foundation.rotations import tangent_basis
from drillrivet.runtime.fk import chain_transform, work_from_columns

#: columns inconsistent with a rigid bracket beyond this rms (mm) are an error
COLUMN_RMS_TOL = 1e-3
#: step (rad) of the central differences that carry the normal's covariance to the axes
FD_STEP = 1e-6
NEEDED = ("X", "Y1", "Z5", "A1", "Z1", "Z2", "Z3", "Z4")


@dataclass(frozen=True)
class Adjustment:
    """Axis commands (mm, deg) for a measured surface, with their standard deviations."""

    axes: dict[str, float]
    std: dict[str, float | None]          # 1-sigma of each axis from the normal's covariance
    normal: np.ndarray                    # measured normal in the bracket frame (unit)
    normal_covariance: np.ndarray | None  # 3x3 (rad^2), bracket frame (None: noise unknown)
    uncertainty_deg: float | None         # RMS angle of the normal
    solution: Solution                    # the closed form's solution (branches, reasons)
    measurement: object                   # drillrivet.calibration.NormalMeasurement
    #: the target direction given to the closed form (work frame): ``normal`` signed like the
    #: current tool axis (``None``: seed 000's upper-effector form, where it is ``normal``)
    direction: np.ndarray | None = None

    def to_dict(self) -> dict:
        return {"axes": self.axes, "std": self.std, "normal": self.normal.tolist(),
                "uncertainty_deg": self.uncertainty_deg, "branch": self.solution.branch,
                "excluded_beams": list(self.measurement.excluded),
                "fault_detected": bool(self.measurement.fault_detected),
                "surface_model": self.measurement.model,
                "curvature": (None if self.measurement.curvature is None
                              else self.measurement.curvature.to_dict()),
                **({} if self.direction is None else {"direction": self.direction.tolist()})}

    def __repr__(self) -> str:
        ax = ", ".join(f"{a}={v:.4f}" + ("" if self.std.get(a) is None else f"±{self.std[a]:.2g}")
                       for a, v in self.axes.items())
        unc = "" if self.uncertainty_deg is None else f", normal ±{self.uncertainty_deg:.4f} deg"
        return f"Adjustment({ax} (mm, deg), branch {self.solution.branch:+d}{unc})"



def feasible_difference(at, f0, h: float, tries: int):
    """d f / d s at s = 0 by differences that stay feasible: central where ``at(+-h)`` are both
    answers (``at`` returns None for an infeasible step), else the second-order one-sided
    formula on the feasible side, else a step 100 times smaller (``tries`` times in all); None
    when no step is left."""
    for _ in range(tries):
        fp, fm = at(h), at(-h)
        if fp is not None and fm is not None:
            return (fp - fm) / (2 * h)
        for sgn, f1 in ((1.0, fp), (-1.0, fm)):
            if f1 is not None:
                f2 = at(2 * sgn * h)
                if f2 is not None:
                    return (-3 * f0 + 4 * f1 - f2) / (2 * sgn * h)
        h /= 100.0
    return None


def _check_current_values(current) -> None:
    """``current`` is a mapping of finite numbers (mm, deg), else an InvalidTargetError naming
    the axis."""
    if not isinstance(current, Mapping):
        raise InvalidTargetError(f"current: expected a mapping {{axis: value}} (mm, deg), got "
                                 f"{type(current).__name__}")
    for k, v in current.items():
        try:
            ok = isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool) \
                and math.isfinite(float(v))
        except OverflowError:
            ok = False
        if not ok:
            raise InvalidTargetError(f"current: axis {k!r} = {v!r} is not a finite number (mm, deg)")

def _current_joints(machine: Machine, current: Mapping[str, float]) -> dict[str, float]:
    """Joint values (mm, rad) of the current axes (mm, deg), the bracket from its columns."""
    _check_current_values(current)
    missing = [a for a in NEEDED if a not in current]
    if missing:
        raise InvalidTargetError(f"current: the posture adjustment needs axes {', '.join(missing)}")
    for k in current:
        if k not in machine.axes:
            raise InvalidTargetError(f"current: unknown axis {k!r} (axes: {', '.join(machine.axes)})")
    Z, B, rms = work_from_columns(machine, {c: current[c] for c in ("Z1", "Z2", "Z3", "Z4")})
    if rms > COLUMN_RMS_TOL:
        raise InvalidTargetError(f"current: the column heights Z1-Z4 do not fit a rigid bracket "
                                 f"(rms {rms:.3g} mm > {COLUMN_RMS_TOL:g} mm)")
    if "B" in current and abs(np.degrees(B) - current["B"]) > 1e-6:
        raise InvalidTargetError(f"current: B = {current['B']:.6g} deg disagrees with the columns' "
                                 f"{np.degrees(B):.6g} deg")
    q = {j: 0.0 for j in machine.joints}
    for a in ("X", "Y1", "Z5", "Y2"):
        if a in current and a in q:
            q[a] = float(current[a])
    for a in ("A1", "A2"):
        if a in current:
            q[a] = float(np.radians(current[a]))
    q["Z"], q["B"] = Z, B
    return q


def sensor_to_bracket(machine: Machine, rig, current: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """(R, t): p_work = R p_sensor + t at the current axes (mm); the work frame is seed 000's
    bracket. Any machine and mounting form (:func:`sensor_to_work`)."""
    return sensor_to_work(machine, rig, current)


def _mounting(rig):
    m = getattr(rig, "mounting", None)
    if m is None:
        raise DescriptionError("mounting", "the rig description says nothing about its mounting on "
                               "the machine, which the posture adjustment needs (a Rig or a "
                               "calibration result with a mounting: effector: upper, or link: NAME "
                               "of the tool chain)", getattr(rig, "source", None))
    return m


def _upper_to_bracket(machine: Machine, m, current, src=None):
    if machine.opposed_tool is None or machine.supports is None:
        raise DescriptionError("mounting.effector", f"'upper' is seed 000's drilling effector; "
                               f"machine {machine.name!r} has no opposed tool and support columns: "
                               f"mount the rig on a link of its tool chain instead (mounting: "
                               f"{{link: NAME, rotation, translation}}, NAME one of "
                               f"{', '.join(machine.tool_chain)} or 'tool')", src)
    q = _current_joints(machine, current)
    gu = chain_transform(machine, "upper", q)[0]
    R_tool = gu[:3, :3]
    p_tool = gu[:3, :3] @ machine.upper_tool_tip + gu[:3, 3]
    gb = chain_transform(machine, "bracket", q)[0]
    R_b = gb[:3, :3]
    p_b = gb[:3, :3] @ machine.work_origin + gb[:3, 3]
    R = R_b.T @ R_tool @ m.R
    t = R_b.T @ (R_tool @ m.t + p_tool - p_b)
    return R, t


@dataclass(frozen=True)
class _LinkFrames:
    """A ``link:`` mounting at the current axes: the sensor in the work frame, the tool line in
    the sensor frame and the current tool axis in the work frame."""

    R: np.ndarray          # p_work = R p_sensor + t
    t: np.ndarray
    line: tuple            # (point, direction) of the tool axis, sensor frame
    tool_axis: np.ndarray  # current tool axis, work frame


@lru_cache(maxsize=16)
def _urdf_link(machine: Machine, link: str):
    """(moving joints, R0, p0) of a URDF link of the machine's URDF at the zero pose (mm), or
    None if the URDF has no such link (read once per machine and link)."""
    from pathlib import Path

    from drillrivet.models.urdf import _path_to, _zero_pose, parse_urdf

    ujoints, links = parse_urdf(Path(machine.urdf).read_text(), machine.urdf)
    if link not in links:
        return None
    path = _path_to(link, ujoints, links, "mounting.link", machine.source)
    R0, p0 = _zero_pose(path, ujoints)
    return tuple(j for j in path if j in machine.joints), R0, p0


def _link_zero_pose(machine: Machine, link: str, src) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """(tool-chain prefix carrying the link, R0, p0 of the link frame at the zero pose)."""
    chain = tuple(machine.tool_chain)
    if link == "tool":
        return chain, np.eye(3), np.array(machine.tool_point, float)
    if link in chain:
        return chain[:chain.index(link) + 1], np.eye(3), np.array(machine.tool_point, float)
    if machine.urdf is not None:
        found = _urdf_link(machine, link)
        if found is not None:
            moving, R0, p0 = found
            if moving != chain[:len(moving)]:
                raise DescriptionError("mounting.link", f"URDF link {link!r} is carried by "
                                       f"{', '.join(moving) or 'no joint'}, not by the tool chain "
                                       f"{', '.join(chain)} (base first)", src)
            return moving, R0.copy(), p0.copy()
    urdf = ", a URDF link of the tool chain" if machine.urdf is not None else ""
    raise DescriptionError("mounting.link", f"{link!r} is not on machine {machine.name!r}'s tool "
                           f"chain: expected one of its joints ({', '.join(chain)}), 'tool'{urdf}", src)


def _joints_any(machine: Machine, current: Mapping[str, float], needed) -> dict[str, float]:
    """Joint values (mm, rad) of the ``needed`` joints from the current axes (mm, deg); a
    missing virtual work joint pair (Z, B) comes from the support columns when they are given."""
    _check_current_values(current)
    known = set(machine.joints) | set(machine.columns)
    for k in current:
        if k not in known:
            raise InvalidTargetError(f"current: unknown axis {k!r} (axes: {', '.join(machine.axes)})")
    q = {j: float(v) for j, v in machine.locked.items()}
    for j in machine.joints:
        if j in current:
            q[j] = float(np.radians(current[j])) if machine.is_rotary(j) else float(current[j])
    missing = [j for j in needed if j not in q]
    cols = [c for c in machine.columns if c in current]
    if missing and cols and len(machine.work_chain) == 2 and set(missing) <= set(machine.work_chain):
        Z, B, rms = work_from_columns(machine, {c: current[c] for c in cols})
        if rms > COLUMN_RMS_TOL:
            raise InvalidTargetError(f"current: the column heights {', '.join(cols)} do not fit a "
                                     f"rigid work link (rms {rms:.3g} mm > {COLUMN_RMS_TOL:g} mm)")
        zj, bj = machine.work_chain
        q.setdefault(zj, Z)
        q.setdefault(bj, B)
        missing = [j for j in needed if j not in q]
    if missing:
        raise InvalidTargetError(f"current: the posture adjustment on {machine.name!r} needs axes "
                                 f"{', '.join(missing)} (the tool and work chains)")
    return q


def _link_frames(machine: Machine, m, current, src=None) -> _LinkFrames:
    prefix, R0, p0 = _link_zero_pose(machine, m.link, src)
    needed = tuple(dict.fromkeys((*machine.tool_chain, *machine.work_chain)))
    q = _joints_any(machine, current, needed)
    g = chain_transform(machine, list(prefix), q)[0]
    R_WS = g[:3, :3] @ R0 @ m.R
    p_WS = g[:3, :3] @ (R0 @ m.t + p0) + g[:3, 3]
    gw = chain_transform(machine, list(machine.work_chain), q)[0]
    R_w = gw[:3, :3]
    p_w = R_w @ machine.work_origin + gw[:3, 3]
    gt = chain_transform(machine, list(machine.tool_chain), q)[0]
    tip = gt[:3, :3] @ machine.tool_point + gt[:3, 3]
    axis = gt[:3, :3] @ machine.tool_axis
    line = (R_WS.T @ (tip - p_WS), R_WS.T @ axis)
    return _LinkFrames(R_w.T @ R_WS, R_w.T @ (p_WS - p_w), line, R_w.T @ axis)


def sensor_to_work(machine: Machine, rig, current: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """(R, t): p_work = R p_sensor + t at the current axes (mm, deg), for the rig's mounting on
    the machine (``effector: upper``: seed 000's bracket frame; ``link: NAME``: the work frame)."""
    m = _mounting(rig)
    if m.link is None:
        return _upper_to_bracket(machine, m, current, getattr(rig, "source", None))
    f = _link_frames(machine, m, current, getattr(rig, "source", None))
    return f.R, f.t


def simulate_readings(rig, current: Mapping[str, float], point, normal, machine: Machine | None = None,
                      noise: float = 0.0, rng: np.random.Generator | None = None) -> np.ndarray:
    """Readings (mm) of the rig at the current axes on the plane through ``point`` with unit
    ``normal`` (work frame; seed 000's bracket), plus Gaussian noise of std ``noise``."""
    from drillrivet.calibration.beams import readings

    from drillrivet.models.machine import resolve_machine

    machine = resolve_machine(machine)
    R, t = sensor_to_work(machine, rig, current)
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    # the plane in the sensor frame: n_s . x = d_s
    n_s = R.T @ n
    d_s = float(n @ np.asarray(point, float) - n @ t)
    L = readings(np.array(rig.origins), np.array(rig.directions), np.array([[*n_s, d_s]]))[0]
    if noise:
        L = L + (rng or np.random.default_rng(0)).normal(0.0, noise, size=L.shape)
    return L


def _directional_derivative(point, n, t, machine, here, base, h=FD_STEP):
    """d axes / d (normal along t) (mm or deg per rad) by differences of the closed form that
    stay inside the joint limits: central when both steps are feasible, else the second-order
    one-sided formula on the feasible side, else a step 100 times smaller (three times)."""
    names = list(base)

    def at(step):
        try:
            ax = solve(point, n + step * t, machine, current=here).axes
        except JointLimitError:
            return None
        return np.array([ax[a] for a in names])

    f0 = np.array([base[a] for a in names])
    d = feasible_difference(at, f0, h, 4)
    if d is None:
        raise InvalidTargetError("the target is feasible but the joint limits leave no room for a "
                                 f"difference step of {h / 1e6:.0e} rad in the normal: its covariance "
                                 "cannot be carried to the axes")
    return d


def adjust(rig, distances, point, current: Mapping[str, float], machine=None,
           **measure_kw) -> Adjustment:
    """Axis commands for the rivet ``point`` (work frame, mm) from the rig's readings taken
    at the ``current`` axes (mm, deg).

    ``machine``: a Machine, a description file, a shipped machine's name or ``None`` (seed
    000). ``current``: seed 001's rig on seed 000 (``effector: upper``) needs X, Y1, Z5, A1 and
    the columns Z1-Z4; a ``link:`` mounting needs every joint of the tool and work chains (a
    pair of virtual work joints may come from the support columns). ``measure_kw`` go to
    :func:`drillrivet.calibration.measure_normal` (``sigma``, ``curvature`` (head frame),
    ``alpha``, ``check``); ``at`` defaults to the tool axis at the current axes.

    A six-axis robot (``machine="irb6640"``, a Robot or a robot file): ``current`` is every
    joint (degrees), ``point`` may be ``None`` (the hole where the current tool axis meets the
    surface), the drilling options (``criterion``, default ``"current"``, ``stiffness``, ...)
    choose the roll, and the result is a :class:`drillrivet.application.robot_adjust.RobotAdjustment`.
    """
    from drillrivet.application.api import is_robot

    if machine is not None and is_robot(machine):
        # a six-axis robot: the drilling task, the roll by its criterion (drillrivet.application.robot_adjust)
        from drillrivet.application.robot_adjust import adjust_robot, split_options

        drill, measure = split_options(measure_kw)
        return adjust_robot(rig, distances, current, machine, point=point, **drill, **measure)
    from drillrivet.calibration import measure_normal
    from drillrivet.calibration.normal import tool_line
    from drillrivet.models.machine import resolve_machine

    machine = resolve_machine(machine)
    m = _mounting(rig)
    frames = None
    if m.link is None:
        R, _ = _upper_to_bracket(machine, m, current, getattr(rig, "source", None))
        measure_kw.setdefault("at", tool_line(rig, machine))
    else:
        frames = _link_frames(machine, m, current, getattr(rig, "source", None))
        R = frames.R
        measure_kw.setdefault("at", frames.line)
    meas = measure_normal(rig, distances, **measure_kw)
    n = R @ meas.normal
    n /= np.linalg.norm(n)
    direction = n
    if frames is not None and float(frames.tool_axis @ n) < 0:
        direction = -n
    sol = solve(point, direction, machine, current=current)
    out_dir = None if frames is None else direction
    if meas.covariance is None:
        return Adjustment(dict(sol.axes), {a: None for a in sol.axes}, n, None, None, sol, meas,
                          out_dir)
    cov = R @ meas.covariance @ R.T
    # carry the normal's covariance to the axes: J = d axes / d (two tangent angles)
    T = tangent_basis(direction)
    here = dict(sol.axes)
    J = np.array([_directional_derivative(point, direction, t, machine, here, here) for t in T]).T
    cov_t = T @ cov @ T.T
    std = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", J, cov_t, J), 0.0))
    return Adjustment(dict(sol.axes), dict(zip(list(here), map(float, std))), n, cov,
                      float(meas.uncertainty_deg), sol, meas, out_dir)
