# An example rig for the shipped xyzac machine (README, adjust on any machine): five laser
# rangefinders on the spindle, 45 mm around the tool axis, pointing down and 6.8 deg inward.
# Every number is ASSUMED. Sensor-head frame, mm; directions point toward the surface.
#
# mounting: the head rides on the tool link (`link: tool`, the whole tool chain X, Y, Z). The
# link frame is the tool frame at the zero pose: origin at the tool tip, the base frame's axes;
# p_link = rotation p_sensor + translation (here: the head frame 60 mm above the tool tip, the beams' zero points 80 mm above it).
name: xyzac-example-rig
reading_sigma: 0.01   # mm, ASSUMED
mounting:
  link: tool
  rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
  translation: [0, 0, 60]
beams:
  - {name: R1, origin: [45.0, 0.0, 20.0], direction: [-0.119145220618, 0.0, -0.992876838487]}
  - {name: R2, origin: [13.905764747, 42.797543233, 20.0], direction: [-0.03681789797, -0.113313838455, -0.992876838487]}
  - {name: R3, origin: [-36.405764747, 26.450336353, 20.0], direction: [0.096390508279, -0.070031803561, -0.992876838487]}
  - {name: R4, origin: [-36.405764747, -26.450336353, 20.0], direction: [0.096390508279, 0.070031803561, -0.992876838487]}
  - {name: R5, origin: [13.905764747, -42.797543233, 20.0], direction: [-0.03681789797, 0.113313838455, -0.992876838487]}
