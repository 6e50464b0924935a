# Two revolute joints in the head (B1 about y, then C1 about the tilted axis (3/5, 0, 4/5)), a
# fixed table: non-orthogonal head axes. Issue 25: C1 = 180 deg is an ordinary pose (the tool
# axis tilted 73.7 deg), where a simplification left a removable 1 + cos C1 denominator.
name: tilted-double-head
points: {B1_pivot: [0, 0, 500], C1_centre: [10, 5, 400], T_tip: [10, 5, 250], O_table: [0, 0, 0]}
joints:
  X: {type: prismatic, axis: [1, 0, 0], limits: [-2000, 2000]}
  Y: {type: prismatic, axis: [0, 1, 0], limits: [-2000, 2000]}
  Z: {type: prismatic, axis: [0, 0, 1], limits: [-2000, 2000]}
  B1: {type: revolute, axis: [0, 1, 0], point: B1_pivot, limits: [-180, 180]}
  C1: {type: revolute, axis: [0.6, 0, 0.8], point: C1_centre, limits: [-360, 360]}
tool_chain: [X, Y, Z, B1, C1]
work_chain: []
tool: {point: T_tip, axis: [0, 0, 1]}
work: {origin: O_table}
