"""A serial robot (:class:`drillrivet.models.robot.Robot`) as a Drake ``MultibodyPlant``.

The plant is written from the description alone (H, P, limits, tool frame), never from a
closed form: the URDF text of the chain is generated here and parsed with
``Parser(plant).AddModelsFromString(text, "urdf")``; the flange and the tool (TCP) frame are
added as ``FixedOffsetFrame``\\ s on the last link (exact rotation matrix, no roll-pitch-yaw
round trip).

Geometry (IK-Geo's product-of-exponentials convention, the description's): joint ``i`` (1-based)
turns about the unit axis ``H[i-1]`` through the point ``P[0] + ... + P[i-1]`` (zero pose, base
frame, mm); the flange is at ``P[0] + ... + P[n]`` and, at the zero pose, aligned with the base.
Each link frame sits on its joint's point, base-aligned at the zero pose, so that a joint's
URDF origin is ``P[i-1]`` (metres) with no rotation and its axis is ``H[i-1]``.

Units: the description is mm and radians; inside the plant everything is SI (metres, radians).
Joint values are radians in both (revolute joints only).

Limits: finite limits become URDF ``revolute`` limits (ranges over 360 degrees included: Drake
keeps them as given); a joint with an infinite limit is ``continuous``.

Example
-------
>>> from drillrivet.models.robot import load_robot
>>> rp = build_robot_plant(load_robot("irb6640"))
>>> rp.num_positions, rp.joint_names == load_robot("irb6640").joints
(6, True)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from xml.sax.saxutils import quoteattr

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, JacobianWrtVariable

from drillrivet.foundation.errors import DescriptionError

__all__ = ["M_PER_MM", "TOOL", "FLANGE", "BASE", "robot_urdf_text", "RobotPlant", "build_robot_plant"]

M_PER_MM = 1e-3
#: frame names in the plant
TOOL, FLANGE, BASE = "tool", "flange", "base"
#: nominal inertia of every link (kinematics only; Drake needs a mass to finalize a tree)
_MASS_KG = 1.0
_INERTIA = 0.01


def _f(v: float) -> str:
    return repr(float(v))


def _vec(v) -> str:
    return " ".join(_f(x) for x in v)


def _link(name: str) -> str:
    return (f"  <link name={quoteattr(name)}><inertial><mass value=\"{_f(_MASS_KG)}\"/>"
            f"<inertia ixx=\"{_f(_INERTIA)}\" ixy=\"0\" ixz=\"0\" iyy=\"{_f(_INERTIA)}\" iyz=\"0\" "
            f"izz=\"{_f(_INERTIA)}\"/></inertial></link>")


def _link_name(i: int) -> str:
    return BASE if i == 0 else f"link{i}"


def _check(robot) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    H = np.asarray(robot.H, float)
    P = np.asarray(robot.P, float)
    lo = np.asarray(robot.lower, float)
    hi = np.asarray(robot.upper, float)
    n = len(robot.joints)
    if H.shape != (n, 3) or P.shape != (n + 1, 3) or lo.shape != (n,) or hi.shape != (n,):
        raise DescriptionError("joints", f"robot {robot.name!r}: H {H.shape}, P {P.shape}, limits "
                               f"{lo.shape}/{hi.shape} do not fit {n} joints", robot.source)
    if not (np.isfinite(H).all() and np.isfinite(P).all()):
        raise DescriptionError("joints", f"robot {robot.name!r}: non-finite axis or point", robot.source)
    return H, P, lo, hi


def robot_urdf_text(robot) -> str:
    """The URDF text of the robot's chain (SI units), written from its description."""
    H, P, lo, hi = _check(robot)
    lines = [f"<?xml version=\"1.0\"?>\n<robot name={quoteattr(robot.name)}>", _link(BASE)]
    for i, name in enumerate(robot.joints, start=1):
        lines.append(_link(_link_name(i)))
        finite = np.isfinite(lo[i - 1]) and np.isfinite(hi[i - 1])
        lim = (f"<limit lower=\"{_f(lo[i - 1])}\" upper=\"{_f(hi[i - 1])}\" effort=\"0\" velocity=\"0\"/>"
               if finite else "")
        axis = H[i - 1] / np.linalg.norm(H[i - 1])
        lines.append(f"  <joint name={quoteattr(name)} type=\"{'revolute' if finite else 'continuous'}\">"
                     f"<parent link={quoteattr(_link_name(i - 1))}/><child link={quoteattr(_link_name(i))}/>"
                     f"<origin xyz=\"{_vec(P[i - 1] * M_PER_MM)}\" rpy=\"0 0 0\"/>"
                     f"<axis xyz=\"{_vec(axis)}\"/>{lim}</joint>")
    lines.append("</robot>\n")
    return "\n".join(lines)


@dataclass
class RobotPlant:
    """A finalized plant of a robot and its frames; ``q`` is Drake's positions vector (rad),
    in the order of ``robot.joints``."""

    robot: object
    text: str
    plant: MultibodyPlant
    _context: object = field(default=None, repr=False)

    def __post_init__(self):
        p = self.plant
        self.joint_names = tuple(p.GetJointByName(j).name() for j in self.robot.joints)
        self._start = np.array([p.GetJointByName(j).position_start() for j in self.robot.joints])
        self._context = p.CreateDefaultContext()

    @property
    def num_positions(self) -> int:
        return self.plant.num_positions()

    def frame(self, name: str):
        return self.plant.GetFrameByName(name)

    def positions(self, q_joints) -> np.ndarray:
        """Drake's q from joint values in the description's order (rad)."""
        q = np.zeros(self.num_positions)
        q[self._start] = np.asarray(q_joints, float)
        return q

    def joints_of(self, q: np.ndarray) -> np.ndarray:
        """Joint values in the description's order (rad) from Drake's q."""
        return np.asarray(q, float)[self._start]

    def tool_pose(self, q_joints) -> tuple[np.ndarray, np.ndarray]:
        """(R_WT (3, 3), p_WT (3,) mm): the tool frame in the base frame by Drake's kinematics."""
        self.plant.SetPositions(self._context, self.positions(q_joints))
        X = self.plant.CalcRelativeTransform(self._context, self.plant.world_frame(), self.frame(TOOL))
        return X.rotation().matrix(), X.translation() / M_PER_MM

    def tool_jacobian(self, q_joints) -> np.ndarray:
        """(6, n): the tool frame's spatial velocity Jacobian by Drake's kinematics, in the base
        frame, rows angular (rad per rad) then the tool origin's translational (mm per rad),
        columns in the description's joint order."""
        self.plant.SetPositions(self._context, self.positions(q_joints))
        J = self.plant.CalcJacobianSpatialVelocity(self._context, JacobianWrtVariable.kQDot, self.frame(TOOL),
                                                   np.zeros(3), self.plant.world_frame(), self.plant.world_frame())
        J = J[:, self._start]
        J[3:] /= M_PER_MM
        return J


def build_robot_plant(robot) -> RobotPlant:
    """Parse the robot into a finalized ``MultibodyPlant`` with ``base`` welded to the world
    and the frames ``flange`` and ``tool`` on the last link."""
    H, P, _, _ = _check(robot)
    text = robot_urdf_text(robot)
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModelsFromString(text, "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(BASE))
    last = plant.GetFrameByName(_link_name(len(robot.joints)))
    flange = plant.AddFrame(FixedOffsetFrame(FLANGE, last, RigidTransform(P[-1] * M_PER_MM)))
    R_NT = np.asarray(robot.R_NT, float)
    p_NT = np.asarray(robot.p_NT, float)
    plant.AddFrame(FixedOffsetFrame(TOOL, flange, RigidTransform(RotationMatrix(R_NT), p_NT * M_PER_MM)))
    plant.Finalize()
    return RobotPlant(robot, text, plant)
