"""Numeric forward kinematics (numpy, vectorised): products of exponentials of the chains.

This is an implementation independent of the sympy derivation and of the generated closed
form; the round-trip tests use it as the forward map. Lengths in mm, angles in radians.

Example
-------
>>> from drillrivet.models.machine import load_machine
>>> m = load_machine()
>>> pose = forward(m, {j: 0.0 for j in m.joints})
>>> pose.lower_tip[0].tolist(), pose.normal[0].tolist()
([-600.35, 637.486, 1838.823], [0.0, 0.0, 1.0])
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from drillrivet.models.machine import Joint, Machine


def _hat(w: np.ndarray) -> np.ndarray:
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def joint_transform(joint: Joint, theta) -> np.ndarray:
    """exp(xi^ theta) of one joint for an array of values: shape (N, 4, 4)."""
    theta = np.atleast_1d(np.asarray(theta, float))
    g = np.broadcast_to(np.eye(4), theta.shape + (4, 4)).copy()
    if joint.revolute:
        K = _hat(joint.axis)
        s, c = np.sin(theta)[:, None, None], np.cos(theta)[:, None, None]
        R = np.eye(3) + s * K + (1 - c) * (K @ K)
        g[:, :3, :3] = R
        g[:, :3, 3] = joint.point - R @ joint.point
    else:
        g[:, :3, 3] = theta[:, None] * joint.axis
    return g


def chain_transform(machine: Machine, chain: str, q: Mapping[str, np.ndarray]) -> np.ndarray:
    """Product of the joint exponentials of a chain, base first: shape (N, 4, 4)."""
    g = None
    for name in machine.chains[chain]:
        gj = joint_transform(machine.joints[name], q[name])
        g = gj if g is None else g @ gj
    return g


def _apply(g: np.ndarray, p: np.ndarray) -> np.ndarray:
    return np.einsum("nij,j->ni", g[:, :3, :3], p) + g[:, :3, 3]


@dataclass(frozen=True)
class Pose:
    """Forward kinematics of N configurations (world = base frame; mm, unit vectors)."""

    lower_tip: np.ndarray      # (N, 3) bucking-bar point
    lower_axis: np.ndarray     # (N, 3)
    upper_tip: np.ndarray      # (N, 3) drilling tool tip
    upper_axis: np.ndarray     # (N, 3)
    bracket: np.ndarray        # (N, 4, 4) world pose of the bracket frame
    point: np.ndarray          # (N, 3) lower tool point in the bracket frame (P of Eq. 6)
    normal: np.ndarray         # (N, 3) lower tool axis in the bracket frame (O of Eq. 6)
    columns: Mapping[str, np.ndarray]  # POGO column heights (N,)

    def to_world(self, p_bracket: np.ndarray) -> np.ndarray:
        """Bracket-frame points (N, 3) to world."""
        return np.einsum("nij,nj->ni", self.bracket[:, :3, :3], p_bracket) + self.bracket[:, :3, 3]


def forward(machine: Machine, q: Mapping[str, np.ndarray]) -> Pose:
    """Forward kinematics; ``q`` maps every joint name to a value or array (mm, rad)."""
    missing = [j for j in machine.joints if j not in q]
    if missing:
        raise KeyError(f"forward kinematics needs joint values for {missing}")
    n = max(np.size(v) for v in q.values())
    qa = {k: np.broadcast_to(np.asarray(v, float).ravel(), (n,)) if np.size(v) in (1, n) else v
          for k, v in q.items()}
    gl = chain_transform(machine, "lower", qa)
    gu = chain_transform(machine, "upper", qa)
    gb0 = chain_transform(machine, "bracket", qa)
    gb = gb0.copy()
    gb[:, :3, 3] = _apply(gb0, machine.points["O_w"])
    lower_tip = _apply(gl, machine.points["O_t"])
    lower_axis = gl[:, :3, :3] @ machine.tool_axes["lower"]
    upper_tip = _apply(gu, machine.upper_tool_tip)
    upper_axis = gu[:, :3, :3] @ machine.tool_axes["upper"]
    Rt = np.transpose(gb[:, :3, :3], (0, 2, 1))
    point = np.einsum("nij,nj->ni", Rt, lower_tip - gb[:, :3, 3])
    normal = np.einsum("nij,nj->ni", Rt, lower_axis)
    columns = {}
    for name, col in machine.columns.items():
        at0 = machine.points["O_w"] + col.at
        columns[name] = _apply(gb0, at0)[:, 2] - at0[2]
    return Pose(lower_tip, lower_axis, upper_tip, upper_axis, gb, point, normal, columns)


def bracket_from_columns(machine: Machine, heights: Mapping[str, float]) -> tuple[float, float, float]:
    """(Z, B, rms residual) from POGO column heights, by least squares (scipy).

    Model: Z_i = Z - x_i sin B + z_i (cos B - 1), (x_i, z_i) the column's ball point; the
    residual says how consistent the heights are with a rigid bracket (mm).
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
