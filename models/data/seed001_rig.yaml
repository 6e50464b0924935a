# Rangefinder rig of seed 001's example: four laser rangefinders on a drilling-riveting
# end effector (Du Zhaocai, "Measurement method for evaluating normal direction of surface for
# digital drilling and riveting", Sect. 3 and Table 1). Sensor-head frame, mm.
#
# This is the rig *as installed* (Table 1, the calibrated values), not the design intent.
# The design intent of the text: all four zero points equidistant from the theoretical datum
# plane and all four beams parallel. Table 1 shows the two installation errors the text states:
#  * LR4's zero point is 0.1 mm closer to the datum plane: distances n.p - d of the printed
#    origins are 33.9354, 33.9353, 33.9336 and 33.8328 mm (LR4 0.102 mm closer);
#  * LR3 is tilted against the others: the printed directions differ by 0.515 deg.
#
# Directions. Table 1 prints (m, n, q) = (0.582, 0.463, 0.669) for LR1, LR2, LR4 and
# (0.589, 0.459, 0.665) for LR3. Those point AWAY from the datum plane (n.(m,n,q) > 0 while the
# origins lie 33.9 mm on the positive side); Eq. (19) takes an absolute value, so the paper never
# needed the sign. Here a direction points from the origin toward the surface, so the file holds
# the NEGATED printed vectors, normalised (the printed ones have norms 1.000327 and 0.999913).
#
# Datum plane. Printed 0.545x + 0.446y + 0.710z = 2.645; |(0.545, 0.446, 0.710)| = 1.0000205
# (3-digit rounding), so [a, b, c, d] below is the printed row divided by that norm.
#
# reading_sigma: the paper gives no reading noise. 0.01 mm is ASSUMED (a typical triangulation
# laser rangefinder at ~34 mm); it only sets the fault test and uncertainty of `drillrivet normal`
# for this uncalibrated description.

name: seed001-rig
source: "seed 001, Sect. 3, Table 1"
frame: sensor head
datum_plane: [0.5449888278435426, 0.44599085728113763, 0.7099854454475508, 2.644945779167285]
reading_sigma: 0.01   # mm, ASSUMED (not in the paper)
beams:
  - {name: LR1, origin: [40.45, 47.89, -9.61],
     direction: [-0.5818097792981709, -0.46284867322174084, -0.6687813442448048]}
  - {name: LR2, origin: [-41.36, 46.39, 54.13],
     direction: [-0.5818097792981709, -0.46284867322174084, -0.6687813442448048]}
  - {name: LR3, origin: [42.38, -45.26, 47.42],
     direction: [-0.589050955111521, -0.4590397086522719, -0.6650575299646205]}
  - {name: LR4, origin: [-46.34, -49.24, 117.88],
     direction: [-0.5818097792981709, -0.46284867322174084, -0.6687813442448048]}
# Mounting on the drilling (upper) effector of the seed-000 gantry: not in either paper, ASSUMED.
# The theoretical datum plane is the plane through the tool tip normal to the tool axis (the
# beams then read ~34 mm when the tool tip touches a surface normal to the tool).
mounting: {effector: upper, rule: datum_plane_at_tool_tip}
