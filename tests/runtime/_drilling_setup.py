"""The drilling tests' set-up (tests/runtime/test_robot_drilling*.py and the Drake one in
tests/optimization): the joint stiffness, report 05's offset drilling end effector on an IRB
6640, and report 05's panel of holes, written out here (not imported from the reports)."""

import numpy as np

from drillrivet.models.robot import load_robot

#: N m / rad (assumed, of the order of a 200 kg arm)
K_DIAG = [5e6, 5e6, 3e6, 1e6, 1e6, 5e5]
#: report 05's end effector: an offset drilling spindle (not coaxial with A6)
R_OFFSET = np.column_stack([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
P_OFFSET = np.array([250.0, 0.0, 150.0])


def offset_robot():
    """The IRB 6640 carrying the offset end effector."""
    return load_robot("irb6640").replace(R_NT=R_OFFSET, p_NT=P_OFFSET)


def panel_holes(n, seed=0, centre=(1900.0, 0.0, 1300.0), radius=2500.0):
    """Holes (points (n, 3) mm, outward normals (n, 3)) on a vertical cylindrical skin facing the
    robot (report 05's panel)."""
    rng = np.random.default_rng(seed)
    phi = rng.uniform(-0.5, 0.5, n) * 800.0 / radius
    z = centre[2] + rng.uniform(-0.5, 0.5, n) * 600.0
    P = np.c_[centre[0] + radius - radius * np.cos(phi), centre[1] + radius * np.sin(phi), z]
    return P, np.c_[-np.cos(phi), np.sin(phi), np.zeros(n)]
