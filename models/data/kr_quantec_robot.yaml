# KUKA KR Quantec-class arm (KR 210 R2700-class): spherical wrist, axes 2 and 3 parallel.
# Geometry: the standard DH table commonly published for the KR 210 R2700 (a1 = 350,
# d1 = 675, a2 = 1150, a3 = 41 (elbow offset), d4 = 1200, d6 = 215 mm); the values are
# assumed (KUKA publishes the dimensions as a drawing, not a table).
# Limits: KUKA's KR 210 R2700 data sheet (A1 +-185, A2 -140..-5, A3 -120..+168, A4 +-350,
# A5 +-125, A6 +-350 degrees). A2 and A3 are given in KUKA's zero, which differs from this
# table's (theta offset -90 on A2): their ranges here are shifted accordingly and assumed.
kind: robot
name: kr_quantec
source: "KR 210 R2700 DH table (assumed); KUKA KR QUANTEC data sheet (limits)"
dh:
  - {name: A1, d: 675, theta: 0, a: 350, alpha: -90, limits: [-185, 185]}
  - {name: A2, d: 0, theta: -90, a: 1150, alpha: 0, limits: [-50, 85], assumed: true}
  - {name: A3, d: 0, theta: 0, a: -41, alpha: -90, limits: [-120, 168], assumed: true}
  - {name: A4, d: 1200, theta: 0, a: 0, alpha: 90, limits: [-350, 350]}
  - {name: A5, d: 0, theta: 0, a: 0, alpha: -90, limits: [-125, 125]}
  - {name: A6, d: 215, theta: 0, a: 0, alpha: 0, limits: [-350, 350]}
