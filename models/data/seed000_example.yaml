# The CATIA DMU example of seed 000, Sect. 3: the target in the bracket frame, and the
# published results (Table 1: axis values; Table 2: world points after the adjustment).
# These are published numbers to compare against, not machine geometry.
machine: seed000-gantry
target:
  point: [-3009.117, 533.120, 522.966]        # P, bracket frame, mm
  normal: [-0.0077771, -0.310949, 0.950395]   # O, bracket frame (norm 1 + 2.1e-7 as printed)
table1:                                        # "Adjustment of each axis", mm and degrees
  X:  {value: -199.387, decimals: 3}
  Y1: {value: -203.169, decimals: 3}
  Y2: {value: -409.328, decimals: 3}
  Z1: {value: -239.833, decimals: 3}
  Z2: {value: -239.833, decimals: 3}
  Z3: {value: -203.666, decimals: 3}
  Z4: {value: -203.666, decimals: 3}
  Z5: {value: -259.397, decimals: 3}
  A1: {value: 18.1164, decimals: 4}
  A2: {value: 18.1164, decimals: 4}
table2:                                        # world coordinates, mm
  tool_tip:    [-799.422, 51.851, 1810.715]
  rivet_point: [-799.746, 51.857, 1810.715]
  bucking_bar: [-799.922, 51.851, 1810.715]
