"""drillrivet.optimization: the Drake side, the independent second method for any machine.

``spec`` (what the Drake side reads from a description), ``plant`` (the ``MultibodyPlant``
generated from it, or Drake's own parse of a URDF description), ``ik_program``
(``InverseKinematics`` / SNOPT of the point-and-direction task), ``targets`` (reachable targets
from Drake's forward kinematics), ``fk`` (forward kinematics of axis values), ``table2`` (seed
000's Table 2), ``view`` (the 3-D view). It never imports the closed-form runtime; the
comparison of both methods is the application layer's (``drillrivet.application.crosscheck``).
"""
