# A head-table machine with a tilted, exact-rational head axis B = (3/5, 0, 4/5) (not orthogonal
# to the table's C axis z): near-singular tests (the tool axis near z, where C turns freely).
name: pythagorean-head
points: {B_pivot: [20, -10, 600], T_tip: [20, -10, 350], C_centre: [40, 15, 100], O_table: [40, 15, 140]}
joints:
  X: {type: prismatic, axis: [1, 0, 0], limits: [-900, 900]}
  Y: {type: prismatic, axis: [0, 1, 0], limits: [-900, 900]}
  Z: {type: prismatic, axis: [0, 0, 1], limits: [-900, 900]}
  B: {type: revolute, axis: [0.6, 0, 0.8], point: B_pivot, limits: [-180, 180]}
  C: {type: revolute, axis: [0, 0, 1], point: C_centre, limits: [-360, 360]}
tool_chain: [X, Y, Z, B]
work_chain: [C]
tool: {point: T_tip, axis: [0, 0, 1]}
work: {origin: O_table}
