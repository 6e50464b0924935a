# A six-axis arm outside every closed-form family: axis 3 tilted (no two parallel, not three
# parallel) and axis 5 lifted 0.8 mm (the wrist is not spherical). `drillrivet derive` refuses it.
kind: robot
name: generic6r
joints:
  - {name: A1, axis: [0, 0, 1], point: [0, 0, 0], limits: [-170, 170]}
  - {name: A2, axis: [0, 1, 0], point: [320, 0, 780], limits: [-65, 85]}
  - {name: A3, axis: [0, 0.6, 0.8], point: [320, 0, 1855], limits: [-180, 70]}
  - {name: A4, axis: [1, 0, 0], point: [1462.5, 0, 2055], limits: [-300, 300]}
  - {name: A5, axis: [0, 1, 0], point: [1462.5, 0, 2055.8], limits: [-120, 120]}
  - {name: A6, axis: [1, 0, 0], point: [1462.5, 0, 2055], limits: [-360, 360]}
flange: [1662.5, 0, 2055]
