"""Identified (calibrated) kinematics of a robot: per joint an axis tilt and an offset of its point.

A robot description may carry the deviations a calibration identified (issue 21)::

    deviations:                       # mm and mrad; every key optional; joints by name
      A2: {axis_tilt_mrad: [0.12, -0.05], point_offset_mm: [0.1, 0.0, -0.2]}
      A5: {axis_tilt_mrad: [0.0, 0.3]}
      flange: {point_offset_mm: [0.05, 0.0, 0.0]}

* ``axis_tilt_mrad: [a, b]`` turns the nominal axis ``h`` by the angle ``|t|`` towards ``t / |t|``
  with ``t = a e1 + b e2`` (mrad), ``(e1, e2) = tangent_basis(h)``
  (:func:`drillrivet.foundation.rotations.tangent_basis`: ``e1 = h x`` the coordinate axis least aligned with
  ``h``, normalised, ``e2 = h x e1``); for ``h = z``: ``e1 = y, e2 = -x``; ``h = y``: ``e1 = -z,
  e2 = -x``; ``h = x``: ``e1 = z, e2 = -y``. The identified axis is
  ``cos|t| h + sin|t| t / |t|`` (a unit vector).
* ``point_offset_mm: [x, y, z]`` moves the joint's point (zero pose, base frame); ``flange``
  moves the flange point. (A component along the axis changes nothing.)

The :class:`Robot` then carries the *identified* ``H`` and ``P`` (its forward kinematics
:func:`~drillrivet.models.robot.forward_pose` is the exact model) and ``deviations`` a
:class:`Deviations` holding the nominal ``H``, ``P`` (the closed form's robot,
:func:`nominal_robot`) and the values given. The closed form of the nominal robot seeds Newton
steps on the exact model (:mod:`drillrivet.runtime.robot_calibrated`).

Limits: ``|t| <= MAX_TILT_MRAD`` and each offset ``<= MAX_OFFSET_MM`` (a calibration's
deviations, not another robot); anything else is a :class:`~drillrivet.foundation.errors.DescriptionError`
naming the field.

Example
-------
>>> from drillrivet.models.robot import load_robot
>>> r = with_deviations(load_robot("irb6640"), {"A2": {"axis_tilt_mrad": [1.0, 0.0]}})
>>> r.H[1].round(4).tolist(), nominal_robot(r).H[1].tolist()
([0.0, 1.0, -0.001], [0.0, 1.0, 0.0])
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from drillrivet.foundation.errors import ArgumentError, DescriptionError
from drillrivet.models.fields import check_keys, number, vector
from drillrivet.foundation.rotations import tangent_basis

__all__ = ["Deviations", "MAX_TILT_MRAD", "MAX_OFFSET_MM", "deviations_from_dict", "with_deviations",
           "nominal_robot", "random_deviations", "tilted_axis"]

#: the largest axis tilt accepted (mrad; 5.7 degrees)
MAX_TILT_MRAD = 100.0
#: the largest point offset accepted (mm, each component)
MAX_OFFSET_MM = 100.0
_ENTRY = ("axis_tilt_mrad", "point_offset_mm")


@dataclass(frozen=True, eq=False)
class Deviations:
    """The identified deviations of a robot and its nominal geometry.

    ``tilt_mrad`` (n, 2) and ``offset_mm`` (n, 3) per joint, ``flange_offset_mm`` (3,);
    ``H_nominal`` (n, 3), ``P_nominal`` (n+1, 3) mm: the description without them."""

    tilt_mrad: np.ndarray
    offset_mm: np.ndarray
    flange_offset_mm: np.ndarray
    H_nominal: np.ndarray
    P_nominal: np.ndarray

    def __post_init__(self):
        for f in ("tilt_mrad", "offset_mm", "flange_offset_mm", "H_nominal", "P_nominal"):
            a = np.array(getattr(self, f), float)
            a.setflags(write=False)
            object.__setattr__(self, f, a)

    def as_dict(self, joints) -> dict:
        """The YAML form (only the non-zero entries)."""
        out: dict = {}
        for j, t, o in zip(joints, self.tilt_mrad.tolist(), self.offset_mm.tolist()):
            e = {}
            if any(t):
                e["axis_tilt_mrad"] = t
            if any(o):
                e["point_offset_mm"] = o
            if e:
                out[j] = e
        if self.flange_offset_mm.any():
            out["flange"] = {"point_offset_mm": self.flange_offset_mm.tolist()}
        return out


def tilted_axis(h, tilt_rad) -> np.ndarray:
    """The unit axis ``h`` tilted by ``tilt_rad = (a, b)`` (rad) in ``tangent_basis(h)``.

    >>> tilted_axis([0.0, 0.0, 1.0], [0.0, 0.0]).tolist()
    [0.0, 0.0, 1.0]
    """
    h = np.asarray(h, float)
    e1, e2 = tangent_basis(h)
    t = tilt_rad[0] * e1 + tilt_rad[1] * e2
    th = float(np.linalg.norm(t))
    if th == 0.0:
        return h.copy()
    v = math.cos(th) * h + math.sin(th) * (t / th)
    return v / np.linalg.norm(v)


def deviations_from_dict(d: Any, joints, src: str | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate a ``deviations:`` mapping -> (tilt_mrad (n, 2), offset_mm (n, 3), flange (3,))."""
    if not isinstance(d, Mapping) or not d:
        raise DescriptionError("deviations", "expected a non-empty mapping of joint names (or 'flange') "
                               "to {axis_tilt_mrad: [a, b], point_offset_mm: [x, y, z]}", src)
    joints = tuple(joints)
    n = len(joints)
    tilt, off, fl = np.zeros((n, 2)), np.zeros((n, 3)), np.zeros(3)
    for key, entry in d.items():
        f = f"deviations.{key}"
        if key != "flange" and key not in joints:
            raise DescriptionError(f, f"no joint named {key!r} (joints: {', '.join(joints)}; or 'flange')", src)
        if not isinstance(entry, Mapping) or not entry:
            raise DescriptionError(f, "expected a mapping with axis_tilt_mrad and/or point_offset_mm", src)
        check_keys(entry, ("point_offset_mm",) if key == "flange" else _ENTRY, f, src)
        o = vector(entry.get("point_offset_mm", [0, 0, 0]), 3, f"{f}.point_offset_mm", src)
        big = np.abs(o) > MAX_OFFSET_MM
        if big.any():
            i = int(np.argmax(big))
            raise DescriptionError(f"{f}.point_offset_mm[{i}]", f"{o[i]:g} mm exceeds the {MAX_OFFSET_MM:g} mm "
                                   "of an identified deviation (describe the robot's geometry instead)", src)
        if key == "flange":
            fl = o
            continue
        t = vector(entry.get("axis_tilt_mrad", [0, 0]), 2, f"{f}.axis_tilt_mrad", src)
        mag = float(np.hypot(*t))
        if mag > MAX_TILT_MRAD:
            raise DescriptionError(f"{f}.axis_tilt_mrad", f"a tilt of {mag:g} mrad exceeds the "
                                   f"{MAX_TILT_MRAD:g} mrad of an identified deviation", src)
        k = joints.index(key)
        tilt[k], off[k] = t, o
    return tilt, off, fl


def with_deviations(robot, deviations, *, source: str | None = None):
    """The robot with identified deviations: a ``deviations:`` mapping (as in the YAML) or a
    (tilt_mrad (n, 2), offset_mm (n, 3)[, flange_offset_mm (3,)]) tuple. The result's ``H``, ``P``
    are the identified ones; ``robot`` must be nominal (no deviations yet)."""
    if getattr(robot, "deviations", None) is not None:
        raise ArgumentError("robot", f"robot {robot.name!r} already carries deviations; start from the nominal robot")
    src = source if source is not None else robot.source
    if isinstance(deviations, Mapping):
        tilt, off, fl = deviations_from_dict(deviations, robot.joints, src)
    elif isinstance(deviations, tuple) and len(deviations) in (2, 3):
        parts = [np.asarray(a, float) for a in deviations]
        shapes = [(robot.n, 2), (robot.n, 3), (3,)][:len(parts)]
        if any(a.shape != sh for a, sh in zip(parts, shapes)):
            raise ArgumentError("deviations", f"expected arrays of shapes {shapes}, got {[a.shape for a in parts]}")
        tilt, off = parts[0], parts[1]
        fl = parts[2] if len(parts) == 3 else np.zeros(3)
        y = {j: {"axis_tilt_mrad": t.tolist(), "point_offset_mm": o.tolist()}
             for j, t, o in zip(robot.joints, tilt, off)}
        y["flange"] = {"point_offset_mm": fl.tolist()}
        tilt, off, fl = deviations_from_dict(y, robot.joints, src)     # the same checks
    else:
        deviations_from_dict(deviations, robot.joints, src)      # not a mapping: its error
    H = np.array([tilted_axis(h, t * 1e-3) for h, t in zip(robot.H, tilt)])
    pts = robot.points() + off
    flange = robot.flange_point() + fl
    P = np.diff(np.vstack([np.zeros(3), pts, flange]), axis=0)
    dev = Deviations(tilt, off, fl, robot.H, robot.P)
    return robot.replace(H=H, P=P, deviations=dev)


def nominal_robot(robot):
    """The robot without its deviations (the nominal H, P: what the closed form is derived for);
    a nominal robot is returned as is."""
    dev = getattr(robot, "deviations", None)
    if dev is None:
        return robot
    return robot.replace(H=dev.H_nominal, P=dev.P_nominal, deviations=None)


def random_deviations(robot, *, sigma_mm: float, sigma_mrad: float, seed: int = 0, flange: bool = True):
    """The robot with Gaussian deviations (every joint's two tilts sigma_mrad, its point offset
    sigma_mm per component, and the flange point's), seeded: a calibrated robot to study."""
    rng = np.random.default_rng(seed)
    tilt = rng.normal(0.0, sigma_mrad, (robot.n, 2))
    off = rng.normal(0.0, sigma_mm, (robot.n, 3))
    fl = rng.normal(0.0, sigma_mm, 3) if flange else np.zeros(3)
    return with_deviations(robot, (tilt, off, fl))
