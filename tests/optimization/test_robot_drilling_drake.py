"""Drake's InverseKinematics of the drilling task seeded from the closed form's choice (issue 21).

On a panel of 200 holes (the offset drilling end effector of report 05), the choice of
``solve_drilling_panel`` and of ``solve_drilling`` (criterion deflection) is handed to
``optimization.robot_drilling_ik.solve_drilling_ik`` as its guess (the Drake side never imports
the closed form): Drake must accept it, its TCP must be within 1e-6 mm of the hole and of the
choice's TCP, both by the plant's forward kinematics (independent of the runtime's).
"""

import numpy as np
import pytest

from _drilling_setup import K_DIAG, offset_robot, panel_holes

pytestmark = [pytest.mark.drake, pytest.mark.slow]



def test_drake_seeded_from_the_choice_agrees_on_200_holes():
    from drillrivet.optimization.robot_drilling_ik import drilling_residuals, solve_drilling_ik
    from drillrivet.optimization.robot_ik import robot_plant
    from drillrivet.runtime.drilling import solve_drilling
    from drillrivet.runtime.drilling_panel import solve_drilling_panel

    robot = offset_robot()
    P, N = panel_holes(200)
    panel = solve_drilling_panel(P, N, robot, stiffness=K_DIAG, weight=0.1)
    assert panel.ok.all()
    rp = robot_plant(robot)
    worst_mm, worst_q, worst_choice = 0.0, 0.0, 0.0
    for i in range(200):
        q = panel.q[i]
        if i % 10 == 0:             # also the single-hole choice (Brent-refined) on every 10th hole
            q = np.array(list(solve_drilling(P[i], N[i], robot, stiffness=K_DIAG).q.values()))
        sol = solve_drilling_ik(rp, P[i], N[i], guess=q)
        assert sol.success, (i, sol.reason)
        e_mm, e_rad = drilling_residuals(rp, q, P[i], N[i])       # the choice, by the plant's FK
        _, p_drake = rp.tool_pose(sol.q)
        _, p_choice = rp.tool_pose(q)
        worst_choice = max(worst_choice, e_mm)
        worst_mm = max(worst_mm, sol.position_error_mm, float(np.linalg.norm(p_drake - p_choice)))
        worst_q = max(worst_q, float(np.abs(sol.q - q).max()))
        assert e_rad < 1e-9
    assert worst_choice < 1e-6 and worst_mm < 1e-6, (worst_choice, worst_mm)
    assert worst_q < 1e-6, worst_q                 # seeded on a solution, Drake stays on it
