"""The checker's model of a six-axis robot: its family's derivation (a straight-line program of
subproblems) and its forward kinematics behind :class:`~drillrivet.symbolic.check_model.CheckModel`,
and seeded targets that are FK images of random joint values within the limits.

A robot's printed formulas are written in the pose (the tool frame in the base: ``R00 .. R22``
and ``tx, ty, tz``, mm), the geometry (the derivation's ``P{i}_{x,y,z}`` and ``NT_*``, and for a
robot described by a DH table its rows' ``d{i}, a{i}, alpha{i}, theta{i}``, i = 1..6, mm and
radians) and the *other* joints, which take their derived values on the same branch. A branch
is ``[s1, s2, s3]``: the signs of the three two-root subproblems in the order of the
decomposition (``drillrivet derive --machine ROBOT`` prints it: e.g. the UR5's shoulder, wrist
and elbow); each entry may be ``both``. FK formulas (``output: tx`` ... ``output: R22``) are
written in the joints.

A robot outside the closed-form classes is refused with the
:class:`~drillrivet.foundation.errors.StructureError` of ``drillrivet derive``.

Example
-------
>>> from drillrivet.models.robot import load_robot
>>> cm = robot_check_model(load_robot("ur5"))
>>> cm.kind, cm.axes, len(cm.branches), cm.geometry["d4"]
('robot', ('J1', 'J2', 'J3', 'J4', 'J5', 'J6'), 8, 2183/20)
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Mapping

import numpy as np
import sympy as sp

from drillrivet.foundation.errors import FormulaError
from drillrivet.symbolic.check_eval import numeric, wrap
from drillrivet.symbolic.check_model import CheckModel
from drillrivet.symbolic.check_targets import Targets

__all__ = ["POSE", "robot_check_model", "sample_robot_targets", "dh_geometry"]

#: the target symbols of a robot formula: the tool frame's rotation and position (mm) in the base
POSE = tuple(f"R{i}{j}" for i in range(3) for j in range(3)) + ("tx", "ty", "tz")
#: a target is kept where every branch reproduces it within these (mm, rotation-matrix entries)
ROUND_TRIP_MM, ROUND_TRIP_R = 1e-8, 1e-10
#: and where no joint moves by more than this per mm or per radian of the pose (not near a
#: singular set, where the printed and the derived forms differ by the conditioning)
MAX_GAIN = 20.0


def _exact(x: float) -> sp.Expr:
    return sp.nsimplify(float(x), rational=True)


def dh_geometry(robot) -> dict[str, sp.Expr]:
    """The DH (or MDH) table of a robot read again from its description (``source``: a file or
    ``<builtin NAME>``), as exact names ``d{i}, a{i}, alpha{i}, theta{i}`` (mm, radians: degrees
    times pi / 180 exactly); empty when the robot is not described by a table."""
    from drillrivet.models.fields import read_yaml

    src = getattr(robot, "source", None) or ""
    m = re.fullmatch(r"<builtin (.+)>", src)
    if not m and not Path(src).is_file():
        return {}
    d, _ = read_yaml(None, m.group(1)) if m else read_yaml(src, "")
    rows = (d.get("dh") or d.get("mdh")) if isinstance(d, Mapping) else None
    out: dict[str, sp.Expr] = {}
    for i, row in enumerate(rows or [], 1):
        for key in ("d", "a"):
            out[f"{key}{i}"] = _exact(row.get(key, 0))
        for key in ("alpha", "theta"):
            out[f"{key}{i}"] = sp.pi * _exact(row.get(key, 0)) / 180
    return out


def robot_check_model(robot, overrides: Mapping[str, float] | None = None) -> CheckModel:
    """The :class:`CheckModel` of a six-axis robot from its family's derivation (cached by the
    robot's content: a robot loaded twice is derived once)."""
    key = (robot.name, robot.source, tuple(robot.joints), robot.H.tobytes(), robot.P.tobytes(),
           robot.lower.tobytes(), robot.upper.tobytes(), robot.R_NT.tobytes(), robot.p_NT.tobytes(),
           tuple(sorted((overrides or {}).items())))
    if key not in _MODELS:
        if len(_MODELS) >= 8:
            _MODELS.clear()
        _MODELS[key] = _robot_model(robot, key[-1])
    return _MODELS[key]


_MODELS: dict = {}


def _robot_model(robot, overrides: tuple) -> CheckModel:
    from drillrivet.symbolic.families import classify
    from drillrivet.symbolic.families.sixr import FREE_TOL, SG

    fam = classify(robot)           # a robot outside the classes: derive's StructureError
    if robot.deviations is not None:
        raise FormulaError("machine", "a robot with identified deviations has no closed form to check "
                                      "(check its nominal description)")
    if overrides:
        raise FormulaError("parameters", "printed geometry values are not supported for a robot "
                                         "(describe the printed robot instead)")
    d = fam.derive(robot)
    r = d.robot
    params = r.flat_parameters()
    geom = {k: _exact(v) for k, v in params.items()}
    gsubs = {sp.Symbol(k, real=True): v for k, v in geom.items()}
    joints = tuple(robot.joints)
    qs = {sp.Symbol(f"q{i + 1}", real=True): sp.Symbol(j, real=True) for i, j in enumerate(joints)}
    assignments = []
    for s, e in d.program.assignments:
        name = str(qs.get(s, s))
        assignments.append((name, e.xreplace(gsubs).xreplace(qs)))
        if name == "wsin":          # the free joint's flag (as the generated module sets it)
            assignments.append(("free", sp.StrictLessThan(sp.Symbol("wsin", real=True), FREE_TOL)))
    geom.update(dh_geometry(robot))
    # the forward model in the joints (exact axes and offsets of the canonical robot)
    H = [sp.Matrix([sp.nsimplify(float(x), [sp.sqrt(2), sp.sqrt(3)], tolerance=1e-15) for x in h]) for h in r.H]
    P = [sp.Matrix([_exact(x) for x in p]) for p in r.P]
    R = sp.eye(3)
    p = P[0]
    for i, j in enumerate(joints):
        q = sp.Symbol(j, real=True)
        K = sp.Matrix([[0, -H[i][2], H[i][1]], [H[i][2], 0, -H[i][0]], [-H[i][1], H[i][0], 0]])
        R = R * (sp.eye(3) + sp.sin(q) * K + (1 - sp.cos(q)) * K * K)
        p = p + R * P[i + 1]
    R_NT = sp.Matrix(3, 3, [_exact(x) for x in np.ravel(r.R_NT)])
    p_NT = sp.Matrix([_exact(x) for x in r.p_NT])
    R_T, p_T = R * R_NT, p + R * p_NT
    outputs = {f"R{i}{k}": R_T[i, k] for i in range(3) for k in range(3)}
    outputs.update({f"t{c}": p_T[i] for i, c in enumerate("xyz")})
    limits = {j: (float(lo), float(hi)) for j, lo, hi in zip(joints, robot.lower, robot.upper)}
    syms = {k: sp.Symbol(k, real=True) for k in POSE}
    syms.update({j: sp.Symbol(j, real=True) for j in joints})
    syms.update({k: sp.Symbol(k, real=True) for k in geom})
    references = {}
    for step in d.program.steps:
        for i in step.joints:
            references[joints[i - 1]] = step.text.replace(f"-> q{i}", f"-> {joints[i - 1]}")
    cm = CheckModel(name=robot.name, assignments=assignments, axes=joints, rotary=frozenset(joints),
                    independent=joints, outputs=outputs, dependent={}, geometry=geom, limits=limits,
                    example=None, symbols=syms, root_sign=tuple(SG),
                    kind="robot", branches=tuple(d.branches), target_names=POSE,
                    functions={"Sqrt0": lambda x: np.sqrt(np.maximum(x, 0.0)),
                               "Where": lambda f, a, b: np.where(np.asarray(f, float) != 0, a, b)},
                    references=references, family=fam.name, labels=tuple(d.labels))
    cm.builder = lambda values: robot_check_model(robot, values)
    return cm


def _rotations(axis: int, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    i, j = [k for k in range(3) if k != axis]
    m = np.eye(3)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def _pose_values(R: np.ndarray, t: np.ndarray) -> dict[str, np.ndarray]:
    out = {f"R{i}{k}": R[:, i, k].copy() for i in range(3) for k in range(3)}
    out.update({f"t{c}": t[:, i].copy() for i, c in enumerate("xyz")})
    return out


def _joints(num, values: Mapping[str, np.ndarray], s) -> np.ndarray:
    ax = num.derived(values, s)
    return np.column_stack([ax[j] for j in num.cm.axes])


def sample_robot_targets(cm: CheckModel, robot, samples: int = 1000, seed: int = 0) -> Targets:
    """Seeded targets: the forward kinematics (``models.robot.forward_pose``) of uniform joint
    values within the limits (``[-pi, pi]`` for a continuous joint), kept where every branch of
    the derivation is an exact solution that reproduces the pose (numeric FK of the derived
    joints) and is not near a singular set (no joint moves by more than MAX_GAIN per mm or per
    radian of the pose)."""
    from drillrivet.models.robot import forward_pose

    rng = np.random.default_rng(seed)
    num = numeric(cm)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    c, h = (lo + hi) / 2, (hi - lo) / 2 * 0.98
    kept_q, kept_v, have = [], [], 0
    for _ in range(50):
        m = max(2 * (samples - have), 256)
        q = rng.uniform(c - h, c + h, (m, robot.n))
        R, t = forward_pose(robot, q)
        vals = _pose_values(R, t)
        ok = np.ones(m, bool)
        eps_t, eps_r = 1e-4, 1e-7
        moved = [{**vals, "tx": vals["tx"] + eps_t}, {**vals, "ty": vals["ty"] + eps_t},
                 {**vals, "tz": vals["tz"] + eps_t}]
        for axis in range(3):
            R2 = _rotations(axis, eps_r) @ R
            moved.append({**_pose_values(R2, t), "tx": vals["tx"], "ty": vals["ty"], "tz": vals["tz"]})
        for s in cm.branches:
            Q = _joints(num, vals, s)
            ok &= np.isfinite(Q).all(axis=1)
            Rb, tb = forward_pose(robot, np.nan_to_num(Q))
            ok &= np.abs(tb - t).max(axis=1) <= ROUND_TRIP_MM * max(1.0, float(np.abs(t).max()))
            ok &= np.abs(Rb - R).reshape(m, 9).max(axis=1) <= ROUND_TRIP_R
            for k, mv in enumerate(moved):
                gain = np.abs(wrap(_joints(num, mv, s) - Q)).max(axis=1) / (eps_t if k < 3 else eps_r)
                ok &= gain <= MAX_GAIN
        kept_q.append(q[ok])
        kept_v.append({k: v[ok] for k, v in vals.items()})
        have += int(ok.sum())
        if have >= samples:
            break
    else:
        raise FormulaError("targets", f"only {have} of {samples} drawn poses have every branch "
                                      "exact and away from the singular sets")
    values = {k: np.concatenate([g[k] for g in kept_v])[:samples] for k in POSE}
    q = np.concatenate(kept_q)[:samples]
    return Targets(values, np.array(["reachable"] * samples, dtype=object),
                   joints={j: q[:, i] for i, j in enumerate(robot.joints)})
