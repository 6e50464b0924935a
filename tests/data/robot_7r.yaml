# A seven-axis arm (KUKA LBR iiwa-like: S-R-S, axes alternating z/y; link lengths in mm): redundant,
# outside every six-axis family.
kind: robot
name: arm7r
joints:
  - {name: J1, axis: [0, 0, 1], point: [0, 0, 0], limits: [-170, 170]}
  - {name: J2, axis: [0, 1, 0], point: [0, 0, 340], limits: [-120, 120]}
  - {name: J3, axis: [0, 0, 1], point: [0, 0, 340], limits: [-170, 170]}
  - {name: J4, axis: [0, -1, 0], point: [0, 0, 740], limits: [-120, 120]}
  - {name: J5, axis: [0, 0, 1], point: [0, 0, 740], limits: [-170, 170]}
  - {name: J6, axis: [0, 1, 0], point: [0, 0, 1140], limits: [-120, 120]}
  - {name: J7, axis: [0, 0, 1], point: [0, 0, 1140], limits: [-175, 175]}
flange: [0, 0, 1266]
