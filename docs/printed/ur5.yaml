# Hawkins, "Analytic Inverse Kinematics for the Universal Robots UR-5/UR-10 Arms" (Georgia
# Institute of Technology, 2013): the closed form of the UR5, transcribed for `drillrivet check`
# and checked against the shipped UR5 (models/data/ur5_robot.yaml, Universal Robots' DH table):
#
#   drillrivet check docs/printed/ur5.yaml
#
# The pose is the tool frame (DH frame 6) in the base: R00 .. R22 (T06's rotation) and
# tx, ty, tz (its position p06, mm); the DH names d1 .. d6, a1 .. a6, alpha1 .. alpha6 are the
# description's rows. The paper's intermediate transforms are written out as definitions:
# p05 = T06 (0, 0, -d6, 1); X60 and Y60 (the base axes seen from frame 6) are rows of R06;
# p14 and X34 are the position and x axis of the products T14 = T01^-1 T06 T56^-1 T45^-1 and
# T34 = T23^-1 T12^-1 T14, in the paper's frame 1 (T01 = Rz(theta1) Tz(d1): the twist alpha1
# belongs to T12 there, so the arm's plane is p14's x-z plane). Angles in radians.
#
# Each +- of the paper is one of the derivation's two-root subproblems: branch [s1, s2, s3] are
# the signs of the shoulder (q1), the wrist (q5) and the elbow (q3) in the order of
# `drillrivet derive --machine ur5`; `both` leaves a sign free. The paper's "+" of theta1 and
# theta5 is the derivation's +1; its "+" of theta3 (elbow) is the derivation's -1 (a labelling
# of the two roots, not an erratum: with the signs swapped the checker says "the other branch").
# Every formula holds on the branches it describes (exit 0): relative to the shipped UR5 the
# published set has no erratum. tests/symbolic/test_check_robot.py checks wrong variants.
machine: ur5
title: "UR5 closed form (Hawkins 2013) checked against the shipped UR5"
source: "K. P. Hawkins, Analytic Inverse Kinematics for the Universal Robots UR-5/UR-10 Arms, 2013"

definitions:
  p05x: "tx - d6*R02"
  p05y: "ty - d6*R12"
  p05z: "tz - d6*R22"
  # the frame-4 origin: p05 - d5 z4, z4 = -(sin(theta6) X6 + cos(theta6) Y6) (the columns of R06)
  p04x: "p05x + d5*(sin(J6)*R00 + cos(J6)*R01)"
  p04y: "p05y + d5*(sin(J6)*R10 + cos(J6)*R11)"
  p04z: "p05z + d5*(sin(J6)*R20 + cos(J6)*R21)"
  p14x: "cos(J1)*p04x + sin(J1)*p04y"
  p14z: "p04z - d1"
  # x4 = R06 Rz(-theta6) Rx(-alpha5) Rz(-theta5) e_x, then X14 = R01^T x4, X34 = Rz(-theta2 - theta3) X14
  x4x: "cos(J5)*cos(J6)*R00 - cos(J5)*sin(J6)*R01 - sin(J5)*R02"
  x4y: "cos(J5)*cos(J6)*R10 - cos(J5)*sin(J6)*R11 - sin(J5)*R12"
  x4z: "cos(J5)*cos(J6)*R20 - cos(J5)*sin(J6)*R21 - sin(J5)*R22"
  X14x: "cos(J1)*x4x + sin(J1)*x4y"
  X14y: "x4z"
  X34x: "cos(J2 + J3)*X14x + sin(J2 + J3)*X14y"
  X34y: "-sin(J2 + J3)*X14x + cos(J2 + J3)*X14y"

formulas:
  - id: "theta1 (+)"
    axis: J1
    branch: [1, both, both]
    text: "theta1 = atan2(p05y, p05x) + acos(d4 / |p05xy|) + pi/2"
    printed: "atan2(p05y, p05x) + acos(d4/sqrt(p05x^2 + p05y^2)) + pi/2"
  - id: "theta1 (-)"
    axis: J1
    branch: [-1, both, both]
    printed: "atan2(p05y, p05x) - acos(d4/sqrt(p05x^2 + p05y^2)) + pi/2"
  - id: "theta5 (+)"
    axis: J5
    branch: [both, 1, both]
    text: "theta5 = +acos((p06x sin(theta1) - p06y cos(theta1) - d4) / d6)"
    printed: "acos((tx*sin(J1) - ty*cos(J1) - d4)/d6)"
  - id: "theta5 (-)"
    axis: J5
    branch: [both, -1, both]
    printed: "-acos((tx*sin(J1) - ty*cos(J1) - d4)/d6)"
  - id: "theta6"
    axis: J6
    branch: both
    text: "theta6 = atan2((-X60y s1 + Y60y c1) / s5, (X60x s1 - Y60x c1) / s5)"
    printed: "atan2((-R01*sin(J1) + R11*cos(J1))/sin(J5), (R00*sin(J1) - R10*cos(J1))/sin(J5))"
  - id: "theta3 (+)"
    axis: J3
    branch: [both, both, -1]
    text: "theta3 = +acos((|p14xz|^2 - a2^2 - a3^2) / (2 a2 a3))"
    printed: "acos((p14x^2 + p14z^2 - a2^2 - a3^2)/(2*a2*a3))"
  - id: "theta3 (-)"
    axis: J3
    branch: [both, both, 1]
    printed: "-acos((p14x^2 + p14z^2 - a2^2 - a3^2)/(2*a2*a3))"
  - id: "theta2"
    axis: J2
    branch: both
    text: "theta2 = atan2(-p14z, -p14x) - asin(-a3 sin(theta3) / |p14xz|)"
    printed: "atan2(-p14z, -p14x) - asin(-a3*sin(J3)/sqrt(p14x^2 + p14z^2))"
  - id: "theta4"
    axis: J4
    branch: both
    text: "theta4 = atan2(X34y, X34x)"
    printed: "atan2(X34y, X34x)"
