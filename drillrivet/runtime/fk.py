"""Numeric forward kinematics of any machine (numpy, vectorised): products of exponentials of
its chains. Independent of the sympy derivation and of the generated closed form: the
round-trip tests use it as the forward map. Lengths in mm, angles in radians.

Example
-------
>>> from drillrivet.models.machine import load_machine
>>> m = load_machine()
>>> pose = forward(m, {j: 0.0 for j in m.joints})
>>> pose.tool_point[0].tolist(), pose.normal[0].tolist()
([-600.35, 637.486, 1838.823], [0.0, 0.0, 1.0])
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from drillrivet.models.machine import Joint, Machine
from drillrivet.foundation.rotations import rodrigues

__all__ = ["Pose", "forward", "joint_transform", "chain_transform", "work_from_columns",
           "bracket_from_columns"]


def joint_transform(joint: Joint, theta) -> np.ndarray:
    """exp(xi^ theta) of one joint for an array of values: shape (N, 4, 4)."""
    theta = np.atleast_1d(np.asarray(theta, float))
    g = np.broadcast_to(np.eye(4), theta.shape + (4, 4)).copy()
    if joint.revolute:
        R = rodrigues(joint.axis, theta)
        g[:, :3, :3] = R
        g[:, :3, 3] = joint.point - R @ joint.point
    else:
        g[:, :3, 3] = theta[:, None] * joint.axis
    return g


def chain_transform(machine: Machine, chain, q: Mapping[str, np.ndarray]) -> np.ndarray:
    """Product of the joint exponentials of a chain, base first: shape (N, 4, 4).

    ``chain``: a list of joint names, or 'tool' | 'work' | 'opposed' (seed 000's 'lower' |
    'bracket' | 'upper').
    """
    if isinstance(chain, str):
        chain = machine.chains[{"tool": "lower", "work": "bracket", "opposed": "upper"}.get(chain, chain)]
    g = None
    for name in chain:
        gj = joint_transform(machine.joints[name], q[name])
        g = gj if g is None else g @ gj
    if g is None:
        n = max((np.size(v) for v in q.values()), default=1)
        g = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    return g


def _apply(g: np.ndarray, p: np.ndarray) -> np.ndarray:
    return np.einsum("nij,j->ni", g[:, :3, :3], p) + g[:, :3, 3]


@dataclass(frozen=True)
class Pose:
    """Forward kinematics of N configurations (world = base frame; mm, unit vectors)."""

    tool_point: np.ndarray     # (N, 3) world
    tool_axis: np.ndarray      # (N, 3) world
    work: np.ndarray           # (N, 4, 4) world pose of the work frame
    point: np.ndarray          # (N, 3) tool point in the work frame (the task's target point)
    normal: np.ndarray         # (N, 3) tool axis in the work frame (the task's direction)
    columns: Mapping[str, np.ndarray]    # support column heights (N,)
    opposed_tip: np.ndarray | None = None    # (N, 3) world
    opposed_axis: np.ndarray | None = None   # (N, 3) world

    # seed 000's names
    @property
    def lower_tip(self):
        return self.tool_point

    @property
    def lower_axis(self):
        return self.tool_axis

    @property
    def upper_tip(self):
        return self.opposed_tip

    @property
    def upper_axis(self):
        return self.opposed_axis

    @property
    def bracket(self):
        return self.work

    def to_world(self, p_work: np.ndarray) -> np.ndarray:
        """Work-frame points (N, 3) to world."""
        return np.einsum("nij,nj->ni", self.work[:, :3, :3], p_work) + self.work[:, :3, 3]


def forward(machine: Machine, q: Mapping[str, np.ndarray]) -> Pose:
    """Forward kinematics; ``q`` maps every joint name to a value or array (mm, rad) --
    locked joints may be omitted (they take their locked value)."""
    from collections.abc import Mapping as _Mapping

    from drillrivet.io.validate import as_joint_values

    if isinstance(q, _Mapping):
        q = {**{k: v for k, v in machine.locked.items()}, **q}
    # every joint, numbers or equal-length 1-D arrays (columns may come along, as in Solution.q)
    qa, _ = as_joint_values(q, tuple(machine.joints), "q", optional=tuple(machine.columns))
    gt = chain_transform(machine, list(machine.tool_chain), qa)
    gw0 = chain_transform(machine, list(machine.work_chain), qa)
    gw = gw0.copy()
    gw[:, :3, 3] = _apply(gw0, machine.work_origin)
    tool_point = _apply(gt, machine.tool_point)
    tool_axis = gt[:, :3, :3] @ machine.tool_axis
    Rt = np.transpose(gw[:, :3, :3], (0, 2, 1))
    point = np.einsum("nij,nj->ni", Rt, tool_point - gw[:, :3, 3])
    normal = np.einsum("nij,nj->ni", Rt, tool_axis)
    columns = {}
    if machine.supports is not None:
        d = machine.supports.direction
        for name, col in machine.columns.items():
            at0 = machine.work_origin + col.at
            columns[name] = (_apply(gw0, at0) - at0) @ d
    up = ua = None
    ot = machine.opposed_tool
    if ot is not None:
        go = chain_transform(machine, list(ot.chain), qa)
        up = _apply(go, ot.tip)
        ua = go[:, :3, :3] @ ot.axis
    return Pose(tool_point, tool_axis, gw, point, normal, columns, up, ua)


def work_from_columns(machine: Machine, heights: Mapping[str, float]) -> tuple[float, float, float]:
    """(Z, B, rms residual) from support column heights, by least squares (scipy), for a work
    chain of one prismatic joint along the support direction and one revolute joint (seed 000).

    Model: Z_i = Z - x_i sin B + z_i (cos B - 1), (x_i, z_i) the column's ball point; the
    residual says how consistent the heights are with a rigid work link (mm).
    """
    from scipy.optimize import least_squares

    names = [c for c in machine.columns if c in heights]
    at = np.array([machine.columns[c].at for c in names])
    h = np.array([float(heights[c]) for c in names])

    def residual(v):
        Z, B = v
        return Z - at[:, 0] * np.sin(B) + at[:, 2] * (np.cos(B) - 1) - h

    sol = least_squares(residual, [float(np.mean(h)), 0.0], xtol=1e-15, ftol=1e-15, gtol=1e-15)
    return float(sol.x[0]), float(sol.x[1]), float(np.sqrt(np.mean(sol.fun**2)))


bracket_from_columns = work_from_columns
