# Universal Robots UR5 (CB3): three parallel axes (2, 3, 4), axes 5 and 6 intersecting.
# Geometry: Universal Robots' published DH parameters of the UR5 (d1 = 89.159, a2 = -425,
# a3 = -392.25, d4 = 109.15, d5 = 94.65, d6 = 82.3 mm; alpha1 = 90, alpha4 = 90,
# alpha5 = -90 degrees), standard DH. Limits: +-360 degrees on every joint (UR5 datasheet).
# The tool is the DH frame 6 (the tool flange).
kind: robot
name: ur5
source: "Universal Robots, DH parameters for calculations of kinematics and dynamics (UR5)"
dh:
  - {name: J1, d: 89.159, theta: 0, a: 0, alpha: 90, limits: [-360, 360]}
  - {name: J2, d: 0, theta: 0, a: -425, alpha: 0, limits: [-360, 360]}
  - {name: J3, d: 0, theta: 0, a: -392.25, alpha: 0, limits: [-360, 360]}
  - {name: J4, d: 109.15, theta: 0, a: 0, alpha: 90, limits: [-360, 360]}
  - {name: J5, d: 94.65, theta: 0, a: 0, alpha: -90, limits: [-360, 360]}
  - {name: J6, d: 82.3, theta: 0, a: 0, alpha: 0, limits: [-360, 360]}
