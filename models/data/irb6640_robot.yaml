# ABB IRB 6640-class arm: spherical wrist, axes 2 and 3 parallel.
# Geometry: IK-Geo's published kinematics of the IRB 6640 (rpiRobotics/ik-geo,
# matlab/+hardcoded_IK_setups/IRB_6640.m: H = [ez ey ey ex ey ex],
# P = [0, 0.32 ex + 0.78 ez, 1.075 ez, 1.1425 ex + 0.2 ez, 0, 0, 0.2 ex] m), in mm.
# Limits: ABB's IRB 6640 product specification (axis 1 +-170, axis 2 -65..+85, axis 3
# -180..+70, axis 4 +-300, axis 5 +-120, axis 6 +-360 degrees); axis 2 and 3 ranges are
# given in ABB's zero, which this zero pose matches only up to the sign of the y axes:
# they are marked assumed.
kind: robot
name: irb6640
source: "IK-Geo IRB_6640 kinematics; ABB IRB 6640 product specification (limits)"
joints:
  - {name: A1, axis: [0, 0, 1], point: [0, 0, 0], limits: [-170, 170]}
  - {name: A2, axis: [0, 1, 0], point: [320, 0, 780], limits: [-65, 85], assumed: true}
  - {name: A3, axis: [0, 1, 0], point: [320, 0, 1855], limits: [-180, 70], assumed: true}
  - {name: A4, axis: [1, 0, 0], point: [1462.5, 0, 2055], limits: [-300, 300]}
  - {name: A5, axis: [0, 1, 0], point: [1462.5, 0, 2055], limits: [-120, 120]}
  - {name: A6, axis: [1, 0, 0], point: [1462.5, 0, 2055], limits: [-360, 360]}
flange: [1662.5, 0, 2055]
