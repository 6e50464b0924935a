# A six-axis arm outside the closed-form classes: the IRB 6640-class geometry with the wrist
# axes 4, 5, 6 missing a common point (joint 6's point 0.8 mm off along y) and axes 2, 3 no longer
# parallel (joint 3 tilted 2 degrees about x): neither a spherical wrist nor three parallel axes.
kind: robot
name: general6r
joints:
  - {name: A1, axis: [0, 0, 1], point: [0, 0, 0], limits: [-170, 170]}
  - {name: A2, axis: [0, 1, 0], point: [320, 0, 780], limits: [-65, 85]}
  - {name: A3, axis: [0, 0.9993908270190958, 0.03489949670250097], point: [320, 0, 1855], limits: [-180, 70]}
  - {name: A4, axis: [1, 0, 0], point: [1462.5, 0, 2055], limits: [-300, 300]}
  - {name: A5, axis: [0, 1, 0], point: [1462.5, 0, 2055], limits: [-120, 120]}
  - {name: A6, axis: [1, 0, 0], point: [1462.5, 0.8, 2055], limits: [-360, 360]}
flange: [1662.5, 0.8, 2055]
