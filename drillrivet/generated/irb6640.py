# drillrivet generated module: sha256=189f3839e6e5264fe84a0d48628b635d3eb4ec0ff90521e1a5dc506ddf0d9d43 codegen=2
"""GENERATED FILE - do not edit. Written by `python -m drillrivet.symbolic.families.codegen6r`
from the sympy derivation in drillrivet.symbolic.families.sixr (sympy 1.14.0); a test
regenerates it and fails if this file is stale.

Closed-form inverse kinematics of the robot 'irb6640', family 'spherical_two_parallel':
subproblem 4 -> q1, 3 -> q3, 1 -> q2, 2 -> q4, q5, 1 -> q6

* subproblem 4 -> q1: h2 . R(-h1, q1) (p_w - p_0) = h2 . (p_12 + p_23 + p_34)
* subproblem 3 -> q3: |R(h3, q3) p_34 + p_23| = |R1^T (p_w - p_0) - p_12|
* subproblem 1 -> q2: R(h2, q2) (p_23 + R3 p_34) = R1^T (p_w - p_0) - p_12
* subproblem 2 -> q4, q5: R(h5, q5) h6 = R(-h4, q4) R_36 h6
* subproblem 1 -> q6: R(h6, q6) h5 = (R_03 R4 R5)^T R_06 h5

inverse_all(p, R, t): R (3, 3) or (N, 3, 3) the tool frame in the base, t (3,) or (N, 3) mm;
p the geometry (Robot.canonical().flat_parameters()). Returns Q (8, 6) / (N, 8, 6) rad, one row
per branch of BRANCHES (NaN never: a branch without an exact solution carries its least-squares
answer and LS True), LS (8,) / (N, 8) and SING (8,) / (N, 8): at or near the wrist singularity
(q4 set to 0 at it; q4 + q6 is what is determined). inverse_one(p, R, t): one pose
in Python floats as lists, the same values (every branch unrolled; what comes before a root sign's first
use is computed once). The cosine and sine of a derived angle atan2(y, x) are x / r and y / r.

Singular sets:
* wrist: R_36 h6 parallel to h4 (q5 = 0): q4 + q6 determined, q4 = 0, flagged
* shoulder: the wrist centre where subproblem 4 for q1 degenerates (on the line of axis 1 offset by the shoulder's h2 distance): q1 free
* elbow: subproblem 3 tangent (arm stretched or folded): q3 a double root
"""

from math import atan2, cos as mcos, sin as msin

from numpy import (arctan2, asarray, bool_, cos, empty, float64, fromiter, maximum, ndim, reshape, shape, sin, sqrt,
                   where)

MACHINE = 'irb6640'
FAMILY = 'spherical_two_parallel'
STRUCTURE = {'H': ((0, 0, 1), (0, 1, 0), (0, 1, 0), (1, 0, 0), (0, 1, 0), (1, 0, 0)),
 'P_nonzero': ('z', 'x', 'z', 'xz', '', '', 'x'),
 'joints': ('A1', 'A2', 'A3', 'A4', 'A5', 'A6'),
 'kind': 'robot'}
STRUCTURE_KEY = 'fe5450b95e11565f'
CODEGEN_VERSION = 2
JOINTS = ('A1', 'A2', 'A3', 'A4', 'A5', 'A6')
DECOMPOSITION = 'subproblem 4 -> q1, 3 -> q3, 1 -> q2, 2 -> q4, q5, 1 -> q6'

#: geometry parameters read from p
PARAMETERS = ('NT_R00',
 'NT_R01',
 'NT_R02',
 'NT_R10',
 'NT_R11',
 'NT_R12',
 'NT_R20',
 'NT_R21',
 'NT_R22',
 'NT_p_x',
 'NT_p_y',
 'NT_p_z',
 'P0_z',
 'P1_x',
 'P2_z',
 'P3_x',
 'P3_z',
 'P6_x')

#: root signs (sg1, sg2, sg3) of each branch, in the order of Q's rows; the signs choose the roots
#: of the decomposition's three two-root subproblems in the order printed above
BRANCHES = ((1, 1, 1),
 (1, 1, -1),
 (1, -1, 1),
 (1, -1, -1),
 (-1, 1, 1),
 (-1, 1, -1),
 (-1, -1, 1),
 (-1, -1, -1))
BRANCH_LABELS = ('shoulder +, elbow +, wrist +',
 'shoulder +, elbow +, wrist -',
 'shoulder +, elbow -, wrist +',
 'shoulder +, elbow -, wrist -',
 'shoulder -, elbow +, wrist +',
 'shoulder -, elbow +, wrist -',
 'shoulder -, elbow -, wrist +',
 'shoulder -, elbow -, wrist -')

#: a discriminant below -LS_TOL * its scale is negative (least squares); the wrist is flagged
#: singular where its squared sine is below SING_TOL, and the free joint set to 0 below FREE_TOL
LS_TOL = 1e-09
SING_TOL = 1e-12
FREE_TOL = 1e-28

#: the root signs; in inverse_all sg1 on axis 1, sg2 on axis 2, sg3 on axis 3 of (N, 2, 2, 2)
#: arrays, so a step before the second root runs on 2 branches, not 8 (row-major = BRANCHES)
SIGNS = (1.0, -1.0)


def inverse_all(p, R, t):
    """Every branch at once: (Q, LS, SING); see the module docstring."""
    R = asarray(R, dtype=float64)
    t = asarray(t, dtype=float64)
    single = ndim(R) == 2
    R = reshape(R, (-1, 3, 3))
    t = reshape(t, (-1, 3))

    R00 = R[:, 0, 0, None, None, None]
    R01 = R[:, 0, 1, None, None, None]
    R02 = R[:, 0, 2, None, None, None]
    R10 = R[:, 1, 0, None, None, None]
    R11 = R[:, 1, 1, None, None, None]
    R12 = R[:, 1, 2, None, None, None]
    R20 = R[:, 2, 0, None, None, None]
    R21 = R[:, 2, 1, None, None, None]
    R22 = R[:, 2, 2, None, None, None]
    tx = t[:, 0, None, None, None]
    ty = t[:, 1, None, None, None]
    tz = t[:, 2, None, None, None]
    sg1 = reshape(SIGNS, (2, 1, 1))
    sg2 = reshape(SIGNS, (1, 2, 1))
    sg3 = reshape(SIGNS, (1, 1, 2))
    NT_R00 = p['NT_R00']
    NT_R01 = p['NT_R01']
    NT_R02 = p['NT_R02']
    NT_R10 = p['NT_R10']
    NT_R11 = p['NT_R11']
    NT_R12 = p['NT_R12']
    NT_R20 = p['NT_R20']
    NT_R21 = p['NT_R21']
    NT_R22 = p['NT_R22']
    NT_p_x = p['NT_p_x']
    NT_p_y = p['NT_p_y']
    NT_p_z = p['NT_p_z']
    P0_z = p['P0_z']
    P1_x = p['P1_x']
    P2_z = p['P2_z']
    P3_x = p['P3_x']
    P3_z = p['P3_z']
    P6_x = p['P6_x']
    R06_00 = NT_R00*R00 + NT_R01*R01 + NT_R02*R02
    R06_01 = NT_R10*R00 + NT_R11*R01 + NT_R12*R02
    R06_02 = NT_R20*R00 + NT_R21*R01 + NT_R22*R02
    R06_10 = NT_R00*R10 + NT_R01*R11 + NT_R02*R12
    R06_11 = NT_R10*R10 + NT_R11*R11 + NT_R12*R12
    R06_12 = NT_R20*R10 + NT_R21*R11 + NT_R22*R12
    R06_20 = NT_R00*R20 + NT_R01*R21 + NT_R02*R22
    R06_21 = NT_R10*R20 + NT_R11*R21 + NT_R12*R22
    R06_22 = NT_R20*R20 + NT_R21*R21 + NT_R22*R22
    p06_x = -NT_p_x*R06_00 - NT_p_y*R06_01 - NT_p_z*R06_02 + tx
    p06_y = -NT_p_x*R06_10 - NT_p_y*R06_11 - NT_p_z*R06_12 + ty
    p06_z = -NT_p_x*R06_20 - NT_p_y*R06_21 - NT_p_z*R06_22 + tz
    pw_x = -P6_x*R06_00 + p06_x
    pw_y = -P6_x*R06_10 + p06_y
    pw_z = -P6_x*R06_20 + p06_z
    p16_z = -P0_z + pw_z
    a1 = -pw_x
    rho1 = a1**2 + pw_y**2
    ls1 = rho1 < -LS_TOL * rho1
    xi1 = sqrt(maximum(rho1, 0.0))
    q1 = arctan2(pw_y*sg1*xi1, -a1*sg1*xi1)
    c1 = cos(q1)
    s1 = sin(q1)
    v_x = -P1_x + c1*pw_x + pw_y*s1
    v_y = c1*pw_y - pw_x*s1
    dd3 = (1/2)*P2_z**2 + (1/2)*P3_x**2 + (1/2)*P3_z**2 - 1/2*p16_z**2 - 1/2*v_x**2 - 1/2*v_y**2
    a3 = P2_z*P3_x
    b3 = -P2_z*P3_z
    rho3 = a3**2 + b3**2
    disc3 = -dd3**2 + rho3
    ls3 = disc3 < -LS_TOL * rho3
    xi3 = sqrt(maximum(disc3, 0.0))
    q3 = arctan2(a3*dd3 + b3*sg2*xi3, -a3*sg2*xi3 + b3*dd3)
    c3 = cos(q3)
    s3 = sin(q3)
    x2_x = P3_x*c3 + P3_z*s3
    x2_z = P2_z - P3_x*s3 + P3_z*c3
    y2 = -p16_z*x2_x + v_x*x2_z
    x2 = p16_z*x2_z + v_x*x2_x
    q2 = arctan2(y2, x2)
    c2 = cos(q2)
    s2 = sin(q2)
    R36_00 = R06_00*c1*c2*c3 - R06_00*c1*s2*s3 + R06_10*c2*c3*s1 - R06_10*s1*s2*s3 - R06_20*c2*s3 - R06_20*c3*s2
    R36_01 = R06_01*c1*c2*c3 - R06_01*c1*s2*s3 + R06_11*c2*c3*s1 - R06_11*s1*s2*s3 - R06_21*c2*s3 - R06_21*c3*s2
    R36_10 = -R06_00*s1 + R06_10*c1
    R36_11 = -R06_01*s1 + R06_11*c1
    R36_20 = R06_00*c1*c2*s3 + R06_00*c1*c3*s2 + R06_10*c2*s1*s3 + R06_10*c3*s1*s2 + R06_20*c2*c3 - R06_20*s2*s3
    R36_21 = R06_01*c1*c2*s3 + R06_01*c1*c3*s2 + R06_11*c2*s1*s3 + R06_11*c3*s1*s2 + R06_21*c2*c3 - R06_21*s2*s3
    wsin = R36_10**2 + R36_20**2
    sing = wsin < SING_TOL
    free = wsin < FREE_TOL
    u4 = -R36_00
    gg5 = 1 - u4**2
    ls5 = gg5 < -LS_TOL * 1
    g5 = sqrt(maximum(gg5, 0.0))
    z5_x = -u4
    z5_z = g5*sg3
    y5 = -z5_z
    q5 = arctan2(y5, z5_x)
    h_q5 = sqrt(z5_x*z5_x + y5*y5)
    z_q5 = h_q5 == 0
    i_q5 = 1/(h_q5 + z_q5)
    c5 = i_q5*(z5_x + z_q5)
    s5 = i_q5*y5
    y4 = -R36_10*z5_z
    x4 = R36_20*z5_z
    q4 = where(free, 0, arctan2(y4, x4))
    h_q4 = sqrt(x4*x4 + y4*y4)
    z_q4 = h_q4 == 0
    i_q4 = 1/(h_q4 + z_q4)
    c4 = where(free, 1, i_q4*(x4 + z_q4))
    s4 = where(free, 0, i_q4*y4)
    v6_y = R36_11*c4 + R36_21*s4
    v6_z = R36_01*s5 - R36_11*c5*s4 + R36_21*c4*c5
    q6 = arctan2(v6_z, v6_y)
    tree = (shape(R)[0], 2, 2, 2)
    Q = empty(tree + (6,))
    Q[..., 0] = q1
    Q[..., 1] = q2
    Q[..., 2] = q3
    Q[..., 3] = q4
    Q[..., 4] = q5
    Q[..., 5] = q6
    Q = reshape(Q, (-1, 8, 6))
    LS = empty(tree, dtype=bool_)
    LS[...] = ls1 | ls3 | ls5
    LS = reshape(LS, (-1, 8))
    SING = empty(tree, dtype=bool_)
    SING[...] = sing
    SING = reshape(SING, (-1, 8))
    if single:
        return Q[0], LS[0], SING[0]
    return Q, LS, SING


def inverse_one(p, R, t):
    """One pose in Python floats: (Q, LS, SING) as inverse_all gives them, as lists: Q one
    tuple of joint values per branch, LS and SING one bool per branch."""
    (R00, R01, R02), (R10, R11, R12), (R20, R21, R22) = asarray(R, dtype=float64).tolist()
    tx, ty, tz = asarray(t, dtype=float64).tolist()
    NT_R00 = p['NT_R00']
    NT_R01 = p['NT_R01']
    NT_R02 = p['NT_R02']
    NT_R10 = p['NT_R10']
    NT_R11 = p['NT_R11']
    NT_R12 = p['NT_R12']
    NT_R20 = p['NT_R20']
    NT_R21 = p['NT_R21']
    NT_R22 = p['NT_R22']
    NT_p_x = p['NT_p_x']
    NT_p_y = p['NT_p_y']
    NT_p_z = p['NT_p_z']
    P0_z = p['P0_z']
    P1_x = p['P1_x']
    P2_z = p['P2_z']
    P3_x = p['P3_x']
    P3_z = p['P3_z']
    P6_x = p['P6_x']
    R06_00 = NT_R00*R00 + NT_R01*R01 + NT_R02*R02
    R06_01 = NT_R10*R00 + NT_R11*R01 + NT_R12*R02
    R06_02 = NT_R20*R00 + NT_R21*R01 + NT_R22*R02
    R06_10 = NT_R00*R10 + NT_R01*R11 + NT_R02*R12
    R06_11 = NT_R10*R10 + NT_R11*R11 + NT_R12*R12
    R06_12 = NT_R20*R10 + NT_R21*R11 + NT_R22*R12
    R06_20 = NT_R00*R20 + NT_R01*R21 + NT_R02*R22
    R06_21 = NT_R10*R20 + NT_R11*R21 + NT_R12*R22
    R06_22 = NT_R20*R20 + NT_R21*R21 + NT_R22*R22
    p06_x = -NT_p_x*R06_00 - NT_p_y*R06_01 - NT_p_z*R06_02 + tx
    p06_y = -NT_p_x*R06_10 - NT_p_y*R06_11 - NT_p_z*R06_12 + ty
    p06_z = -NT_p_x*R06_20 - NT_p_y*R06_21 - NT_p_z*R06_22 + tz
    pw_x = -P6_x*R06_00 + p06_x
    pw_y = -P6_x*R06_10 + p06_y
    pw_z = -P6_x*R06_20 + p06_z
    p16_z = -P0_z + pw_z
    a1 = -pw_x
    rho1 = a1*a1 + pw_y*pw_y
    ls1 = rho1 < -LS_TOL * rho1
    xi1 = (rho1 if rho1 > 0.0 else 0.0)**0.5
    q1_P = atan2(pw_y*xi1, -a1*xi1)
    q1_M = atan2(-pw_y*xi1, a1*xi1)
    c1_P = mcos(q1_P)
    c1_M = mcos(q1_M)
    s1_P = msin(q1_P)
    s1_M = msin(q1_M)
    v_x_P = -P1_x + c1_P*pw_x + pw_y*s1_P
    v_x_M = -P1_x + c1_M*pw_x + pw_y*s1_M
    v_y_P = c1_P*pw_y - pw_x*s1_P
    v_y_M = c1_M*pw_y - pw_x*s1_M
    dd3_P = (1/2)*P2_z*P2_z + (1/2)*P3_x*P3_x + (1/2)*P3_z*P3_z - 1/2*p16_z*p16_z - 1/2*v_x_P*v_x_P - 1/2*v_y_P*v_y_P
    dd3_M = (1/2)*P2_z*P2_z + (1/2)*P3_x*P3_x + (1/2)*P3_z*P3_z - 1/2*p16_z*p16_z - 1/2*v_x_M*v_x_M - 1/2*v_y_M*v_y_M
    a3 = P2_z*P3_x
    b3 = -P2_z*P3_z
    rho3 = a3*a3 + b3*b3
    disc3_P = -dd3_P*dd3_P + rho3
    disc3_M = -dd3_M*dd3_M + rho3
    ls3_P = disc3_P < -LS_TOL * rho3
    ls3_M = disc3_M < -LS_TOL * rho3
    xi3_P = (disc3_P if disc3_P > 0.0 else 0.0)**0.5
    xi3_M = (disc3_M if disc3_M > 0.0 else 0.0)**0.5
    q3_PP = atan2(a3*dd3_P + b3*xi3_P, -a3*xi3_P + b3*dd3_P)
    q3_PM = atan2(a3*dd3_P - b3*xi3_P, a3*xi3_P + b3*dd3_P)
    q3_MP = atan2(a3*dd3_M + b3*xi3_M, -a3*xi3_M + b3*dd3_M)
    q3_MM = atan2(a3*dd3_M - b3*xi3_M, a3*xi3_M + b3*dd3_M)
    c3_PP = mcos(q3_PP)
    c3_PM = mcos(q3_PM)
    c3_MP = mcos(q3_MP)
    c3_MM = mcos(q3_MM)
    s3_PP = msin(q3_PP)
    s3_PM = msin(q3_PM)
    s3_MP = msin(q3_MP)
    s3_MM = msin(q3_MM)
    x2_x_PP = P3_x*c3_PP + P3_z*s3_PP
    x2_x_PM = P3_x*c3_PM + P3_z*s3_PM
    x2_x_MP = P3_x*c3_MP + P3_z*s3_MP
    x2_x_MM = P3_x*c3_MM + P3_z*s3_MM
    x2_z_PP = P2_z - P3_x*s3_PP + P3_z*c3_PP
    x2_z_PM = P2_z - P3_x*s3_PM + P3_z*c3_PM
    x2_z_MP = P2_z - P3_x*s3_MP + P3_z*c3_MP
    x2_z_MM = P2_z - P3_x*s3_MM + P3_z*c3_MM
    y2_PP = -p16_z*x2_x_PP + v_x_P*x2_z_PP
    y2_PM = -p16_z*x2_x_PM + v_x_P*x2_z_PM
    y2_MP = -p16_z*x2_x_MP + v_x_M*x2_z_MP
    y2_MM = -p16_z*x2_x_MM + v_x_M*x2_z_MM
    x2_PP = p16_z*x2_z_PP + v_x_P*x2_x_PP
    x2_PM = p16_z*x2_z_PM + v_x_P*x2_x_PM
    x2_MP = p16_z*x2_z_MP + v_x_M*x2_x_MP
    x2_MM = p16_z*x2_z_MM + v_x_M*x2_x_MM
    q2_PP = atan2(y2_PP, x2_PP)
    q2_PM = atan2(y2_PM, x2_PM)
    q2_MP = atan2(y2_MP, x2_MP)
    q2_MM = atan2(y2_MM, x2_MM)
    c2_PP = mcos(q2_PP)
    c2_PM = mcos(q2_PM)
    c2_MP = mcos(q2_MP)
    c2_MM = mcos(q2_MM)
    s2_PP = msin(q2_PP)
    s2_PM = msin(q2_PM)
    s2_MP = msin(q2_MP)
    s2_MM = msin(q2_MM)
    R36_00_PP = R06_00*c1_P*c2_PP*c3_PP - R06_00*c1_P*s2_PP*s3_PP + R06_10*c2_PP*c3_PP*s1_P - R06_10*s1_P*s2_PP*s3_PP - R06_20*c2_PP*s3_PP - R06_20*c3_PP*s2_PP
    R36_00_PM = R06_00*c1_P*c2_PM*c3_PM - R06_00*c1_P*s2_PM*s3_PM + R06_10*c2_PM*c3_PM*s1_P - R06_10*s1_P*s2_PM*s3_PM - R06_20*c2_PM*s3_PM - R06_20*c3_PM*s2_PM
    R36_00_MP = R06_00*c1_M*c2_MP*c3_MP - R06_00*c1_M*s2_MP*s3_MP + R06_10*c2_MP*c3_MP*s1_M - R06_10*s1_M*s2_MP*s3_MP - R06_20*c2_MP*s3_MP - R06_20*c3_MP*s2_MP
    R36_00_MM = R06_00*c1_M*c2_MM*c3_MM - R06_00*c1_M*s2_MM*s3_MM + R06_10*c2_MM*c3_MM*s1_M - R06_10*s1_M*s2_MM*s3_MM - R06_20*c2_MM*s3_MM - R06_20*c3_MM*s2_MM
    R36_01_PP = R06_01*c1_P*c2_PP*c3_PP - R06_01*c1_P*s2_PP*s3_PP + R06_11*c2_PP*c3_PP*s1_P - R06_11*s1_P*s2_PP*s3_PP - R06_21*c2_PP*s3_PP - R06_21*c3_PP*s2_PP
    R36_01_PM = R06_01*c1_P*c2_PM*c3_PM - R06_01*c1_P*s2_PM*s3_PM + R06_11*c2_PM*c3_PM*s1_P - R06_11*s1_P*s2_PM*s3_PM - R06_21*c2_PM*s3_PM - R06_21*c3_PM*s2_PM
    R36_01_MP = R06_01*c1_M*c2_MP*c3_MP - R06_01*c1_M*s2_MP*s3_MP + R06_11*c2_MP*c3_MP*s1_M - R06_11*s1_M*s2_MP*s3_MP - R06_21*c2_MP*s3_MP - R06_21*c3_MP*s2_MP
    R36_01_MM = R06_01*c1_M*c2_MM*c3_MM - R06_01*c1_M*s2_MM*s3_MM + R06_11*c2_MM*c3_MM*s1_M - R06_11*s1_M*s2_MM*s3_MM - R06_21*c2_MM*s3_MM - R06_21*c3_MM*s2_MM
    R36_10_P = -R06_00*s1_P + R06_10*c1_P
    R36_10_M = -R06_00*s1_M + R06_10*c1_M
    R36_11_P = -R06_01*s1_P + R06_11*c1_P
    R36_11_M = -R06_01*s1_M + R06_11*c1_M
    R36_20_PP = R06_00*c1_P*c2_PP*s3_PP + R06_00*c1_P*c3_PP*s2_PP + R06_10*c2_PP*s1_P*s3_PP + R06_10*c3_PP*s1_P*s2_PP + R06_20*c2_PP*c3_PP - R06_20*s2_PP*s3_PP
    R36_20_PM = R06_00*c1_P*c2_PM*s3_PM + R06_00*c1_P*c3_PM*s2_PM + R06_10*c2_PM*s1_P*s3_PM + R06_10*c3_PM*s1_P*s2_PM + R06_20*c2_PM*c3_PM - R06_20*s2_PM*s3_PM
    R36_20_MP = R06_00*c1_M*c2_MP*s3_MP + R06_00*c1_M*c3_MP*s2_MP + R06_10*c2_MP*s1_M*s3_MP + R06_10*c3_MP*s1_M*s2_MP + R06_20*c2_MP*c3_MP - R06_20*s2_MP*s3_MP
    R36_20_MM = R06_00*c1_M*c2_MM*s3_MM + R06_00*c1_M*c3_MM*s2_MM + R06_10*c2_MM*s1_M*s3_MM + R06_10*c3_MM*s1_M*s2_MM + R06_20*c2_MM*c3_MM - R06_20*s2_MM*s3_MM
    R36_21_PP = R06_01*c1_P*c2_PP*s3_PP + R06_01*c1_P*c3_PP*s2_PP + R06_11*c2_PP*s1_P*s3_PP + R06_11*c3_PP*s1_P*s2_PP + R06_21*c2_PP*c3_PP - R06_21*s2_PP*s3_PP
    R36_21_PM = R06_01*c1_P*c2_PM*s3_PM + R06_01*c1_P*c3_PM*s2_PM + R06_11*c2_PM*s1_P*s3_PM + R06_11*c3_PM*s1_P*s2_PM + R06_21*c2_PM*c3_PM - R06_21*s2_PM*s3_PM
    R36_21_MP = R06_01*c1_M*c2_MP*s3_MP + R06_01*c1_M*c3_MP*s2_MP + R06_11*c2_MP*s1_M*s3_MP + R06_11*c3_MP*s1_M*s2_MP + R06_21*c2_MP*c3_MP - R06_21*s2_MP*s3_MP
    R36_21_MM = R06_01*c1_M*c2_MM*s3_MM + R06_01*c1_M*c3_MM*s2_MM + R06_11*c2_MM*s1_M*s3_MM + R06_11*c3_MM*s1_M*s2_MM + R06_21*c2_MM*c3_MM - R06_21*s2_MM*s3_MM
    wsin_PP = R36_10_P*R36_10_P + R36_20_PP*R36_20_PP
    wsin_PM = R36_10_P*R36_10_P + R36_20_PM*R36_20_PM
    wsin_MP = R36_10_M*R36_10_M + R36_20_MP*R36_20_MP
    wsin_MM = R36_10_M*R36_10_M + R36_20_MM*R36_20_MM
    sing_PP = wsin_PP < SING_TOL
    free_PP = wsin_PP < FREE_TOL
    sing_PM = wsin_PM < SING_TOL
    free_PM = wsin_PM < FREE_TOL
    sing_MP = wsin_MP < SING_TOL
    free_MP = wsin_MP < FREE_TOL
    sing_MM = wsin_MM < SING_TOL
    free_MM = wsin_MM < FREE_TOL
    u4_PP = -R36_00_PP
    u4_PM = -R36_00_PM
    u4_MP = -R36_00_MP
    u4_MM = -R36_00_MM
    gg5_PP = 1 - u4_PP*u4_PP
    gg5_PM = 1 - u4_PM*u4_PM
    gg5_MP = 1 - u4_MP*u4_MP
    gg5_MM = 1 - u4_MM*u4_MM
    ls5_PP = gg5_PP < -LS_TOL * 1
    ls5_PM = gg5_PM < -LS_TOL * 1
    ls5_MP = gg5_MP < -LS_TOL * 1
    ls5_MM = gg5_MM < -LS_TOL * 1
    g5_PP = (gg5_PP if gg5_PP > 0.0 else 0.0)**0.5
    g5_PM = (gg5_PM if gg5_PM > 0.0 else 0.0)**0.5
    g5_MP = (gg5_MP if gg5_MP > 0.0 else 0.0)**0.5
    g5_MM = (gg5_MM if gg5_MM > 0.0 else 0.0)**0.5
    z5_x_PP = -u4_PP
    z5_x_PM = -u4_PM
    z5_x_MP = -u4_MP
    z5_x_MM = -u4_MM
    z5_z_PPP = g5_PP
    z5_z_PPM = -g5_PP
    z5_z_PMP = g5_PM
    z5_z_PMM = -g5_PM
    z5_z_MPP = g5_MP
    z5_z_MPM = -g5_MP
    z5_z_MMP = g5_MM
    z5_z_MMM = -g5_MM
    y5_PPP = -z5_z_PPP
    y5_PPM = -z5_z_PPM
    y5_PMP = -z5_z_PMP
    y5_PMM = -z5_z_PMM
    y5_MPP = -z5_z_MPP
    y5_MPM = -z5_z_MPM
    y5_MMP = -z5_z_MMP
    y5_MMM = -z5_z_MMM
    q5_PPP = atan2(y5_PPP, z5_x_PP)
    q5_PPM = atan2(y5_PPM, z5_x_PP)
    q5_PMP = atan2(y5_PMP, z5_x_PM)
    q5_PMM = atan2(y5_PMM, z5_x_PM)
    q5_MPP = atan2(y5_MPP, z5_x_MP)
    q5_MPM = atan2(y5_MPM, z5_x_MP)
    q5_MMP = atan2(y5_MMP, z5_x_MM)
    q5_MMM = atan2(y5_MMM, z5_x_MM)
    h_q5_PPP = (z5_x_PP*z5_x_PP + y5_PPP*y5_PPP)**0.5
    h_q5_PPM = (z5_x_PP*z5_x_PP + y5_PPM*y5_PPM)**0.5
    h_q5_PMP = (z5_x_PM*z5_x_PM + y5_PMP*y5_PMP)**0.5
    h_q5_PMM = (z5_x_PM*z5_x_PM + y5_PMM*y5_PMM)**0.5
    h_q5_MPP = (z5_x_MP*z5_x_MP + y5_MPP*y5_MPP)**0.5
    h_q5_MPM = (z5_x_MP*z5_x_MP + y5_MPM*y5_MPM)**0.5
    h_q5_MMP = (z5_x_MM*z5_x_MM + y5_MMP*y5_MMP)**0.5
    h_q5_MMM = (z5_x_MM*z5_x_MM + y5_MMM*y5_MMM)**0.5
    c5_PPP = (z5_x_PP/h_q5_PPP if h_q5_PPP > 0.0 else 1.0)
    c5_PPM = (z5_x_PP/h_q5_PPM if h_q5_PPM > 0.0 else 1.0)
    c5_PMP = (z5_x_PM/h_q5_PMP if h_q5_PMP > 0.0 else 1.0)
    c5_PMM = (z5_x_PM/h_q5_PMM if h_q5_PMM > 0.0 else 1.0)
    c5_MPP = (z5_x_MP/h_q5_MPP if h_q5_MPP > 0.0 else 1.0)
    c5_MPM = (z5_x_MP/h_q5_MPM if h_q5_MPM > 0.0 else 1.0)
    c5_MMP = (z5_x_MM/h_q5_MMP if h_q5_MMP > 0.0 else 1.0)
    c5_MMM = (z5_x_MM/h_q5_MMM if h_q5_MMM > 0.0 else 1.0)
    s5_PPP = (y5_PPP/h_q5_PPP if h_q5_PPP > 0.0 else 0.0)
    s5_PPM = (y5_PPM/h_q5_PPM if h_q5_PPM > 0.0 else 0.0)
    s5_PMP = (y5_PMP/h_q5_PMP if h_q5_PMP > 0.0 else 0.0)
    s5_PMM = (y5_PMM/h_q5_PMM if h_q5_PMM > 0.0 else 0.0)
    s5_MPP = (y5_MPP/h_q5_MPP if h_q5_MPP > 0.0 else 0.0)
    s5_MPM = (y5_MPM/h_q5_MPM if h_q5_MPM > 0.0 else 0.0)
    s5_MMP = (y5_MMP/h_q5_MMP if h_q5_MMP > 0.0 else 0.0)
    s5_MMM = (y5_MMM/h_q5_MMM if h_q5_MMM > 0.0 else 0.0)
    y4_PPP = -R36_10_P*z5_z_PPP
    y4_PPM = -R36_10_P*z5_z_PPM
    y4_PMP = -R36_10_P*z5_z_PMP
    y4_PMM = -R36_10_P*z5_z_PMM
    y4_MPP = -R36_10_M*z5_z_MPP
    y4_MPM = -R36_10_M*z5_z_MPM
    y4_MMP = -R36_10_M*z5_z_MMP
    y4_MMM = -R36_10_M*z5_z_MMM
    x4_PPP = R36_20_PP*z5_z_PPP
    x4_PPM = R36_20_PP*z5_z_PPM
    x4_PMP = R36_20_PM*z5_z_PMP
    x4_PMM = R36_20_PM*z5_z_PMM
    x4_MPP = R36_20_MP*z5_z_MPP
    x4_MPM = R36_20_MP*z5_z_MPM
    x4_MMP = R36_20_MM*z5_z_MMP
    x4_MMM = R36_20_MM*z5_z_MMM
    q4_PPP = (0 if free_PP else atan2(y4_PPP, x4_PPP))
    q4_PPM = (0 if free_PP else atan2(y4_PPM, x4_PPM))
    q4_PMP = (0 if free_PM else atan2(y4_PMP, x4_PMP))
    q4_PMM = (0 if free_PM else atan2(y4_PMM, x4_PMM))
    q4_MPP = (0 if free_MP else atan2(y4_MPP, x4_MPP))
    q4_MPM = (0 if free_MP else atan2(y4_MPM, x4_MPM))
    q4_MMP = (0 if free_MM else atan2(y4_MMP, x4_MMP))
    q4_MMM = (0 if free_MM else atan2(y4_MMM, x4_MMM))
    h_q4_PPP = (x4_PPP*x4_PPP + y4_PPP*y4_PPP)**0.5
    h_q4_PPM = (x4_PPM*x4_PPM + y4_PPM*y4_PPM)**0.5
    h_q4_PMP = (x4_PMP*x4_PMP + y4_PMP*y4_PMP)**0.5
    h_q4_PMM = (x4_PMM*x4_PMM + y4_PMM*y4_PMM)**0.5
    h_q4_MPP = (x4_MPP*x4_MPP + y4_MPP*y4_MPP)**0.5
    h_q4_MPM = (x4_MPM*x4_MPM + y4_MPM*y4_MPM)**0.5
    h_q4_MMP = (x4_MMP*x4_MMP + y4_MMP*y4_MMP)**0.5
    h_q4_MMM = (x4_MMM*x4_MMM + y4_MMM*y4_MMM)**0.5
    c4_PPP = (1 if free_PP else (x4_PPP/h_q4_PPP if h_q4_PPP > 0.0 else 1.0))
    c4_PPM = (1 if free_PP else (x4_PPM/h_q4_PPM if h_q4_PPM > 0.0 else 1.0))
    c4_PMP = (1 if free_PM else (x4_PMP/h_q4_PMP if h_q4_PMP > 0.0 else 1.0))
    c4_PMM = (1 if free_PM else (x4_PMM/h_q4_PMM if h_q4_PMM > 0.0 else 1.0))
    c4_MPP = (1 if free_MP else (x4_MPP/h_q4_MPP if h_q4_MPP > 0.0 else 1.0))
    c4_MPM = (1 if free_MP else (x4_MPM/h_q4_MPM if h_q4_MPM > 0.0 else 1.0))
    c4_MMP = (1 if free_MM else (x4_MMP/h_q4_MMP if h_q4_MMP > 0.0 else 1.0))
    c4_MMM = (1 if free_MM else (x4_MMM/h_q4_MMM if h_q4_MMM > 0.0 else 1.0))
    s4_PPP = (0 if free_PP else (y4_PPP/h_q4_PPP if h_q4_PPP > 0.0 else 0.0))
    s4_PPM = (0 if free_PP else (y4_PPM/h_q4_PPM if h_q4_PPM > 0.0 else 0.0))
    s4_PMP = (0 if free_PM else (y4_PMP/h_q4_PMP if h_q4_PMP > 0.0 else 0.0))
    s4_PMM = (0 if free_PM else (y4_PMM/h_q4_PMM if h_q4_PMM > 0.0 else 0.0))
    s4_MPP = (0 if free_MP else (y4_MPP/h_q4_MPP if h_q4_MPP > 0.0 else 0.0))
    s4_MPM = (0 if free_MP else (y4_MPM/h_q4_MPM if h_q4_MPM > 0.0 else 0.0))
    s4_MMP = (0 if free_MM else (y4_MMP/h_q4_MMP if h_q4_MMP > 0.0 else 0.0))
    s4_MMM = (0 if free_MM else (y4_MMM/h_q4_MMM if h_q4_MMM > 0.0 else 0.0))
    v6_y_PPP = R36_11_P*c4_PPP + R36_21_PP*s4_PPP
    v6_y_PPM = R36_11_P*c4_PPM + R36_21_PP*s4_PPM
    v6_y_PMP = R36_11_P*c4_PMP + R36_21_PM*s4_PMP
    v6_y_PMM = R36_11_P*c4_PMM + R36_21_PM*s4_PMM
    v6_y_MPP = R36_11_M*c4_MPP + R36_21_MP*s4_MPP
    v6_y_MPM = R36_11_M*c4_MPM + R36_21_MP*s4_MPM
    v6_y_MMP = R36_11_M*c4_MMP + R36_21_MM*s4_MMP
    v6_y_MMM = R36_11_M*c4_MMM + R36_21_MM*s4_MMM
    v6_z_PPP = R36_01_PP*s5_PPP - R36_11_P*c5_PPP*s4_PPP + R36_21_PP*c4_PPP*c5_PPP
    v6_z_PPM = R36_01_PP*s5_PPM - R36_11_P*c5_PPM*s4_PPM + R36_21_PP*c4_PPM*c5_PPM
    v6_z_PMP = R36_01_PM*s5_PMP - R36_11_P*c5_PMP*s4_PMP + R36_21_PM*c4_PMP*c5_PMP
    v6_z_PMM = R36_01_PM*s5_PMM - R36_11_P*c5_PMM*s4_PMM + R36_21_PM*c4_PMM*c5_PMM
    v6_z_MPP = R36_01_MP*s5_MPP - R36_11_M*c5_MPP*s4_MPP + R36_21_MP*c4_MPP*c5_MPP
    v6_z_MPM = R36_01_MP*s5_MPM - R36_11_M*c5_MPM*s4_MPM + R36_21_MP*c4_MPM*c5_MPM
    v6_z_MMP = R36_01_MM*s5_MMP - R36_11_M*c5_MMP*s4_MMP + R36_21_MM*c4_MMP*c5_MMP
    v6_z_MMM = R36_01_MM*s5_MMM - R36_11_M*c5_MMM*s4_MMM + R36_21_MM*c4_MMM*c5_MMM
    q6_PPP = atan2(v6_z_PPP, v6_y_PPP)
    q6_PPM = atan2(v6_z_PPM, v6_y_PPM)
    q6_PMP = atan2(v6_z_PMP, v6_y_PMP)
    q6_PMM = atan2(v6_z_PMM, v6_y_PMM)
    q6_MPP = atan2(v6_z_MPP, v6_y_MPP)
    q6_MPM = atan2(v6_z_MPM, v6_y_MPM)
    q6_MMP = atan2(v6_z_MMP, v6_y_MMP)
    q6_MMM = atan2(v6_z_MMM, v6_y_MMM)
    Q = [(q1_P, q2_PP, q3_PP, q4_PPP, q5_PPP, q6_PPP),
         (q1_P, q2_PP, q3_PP, q4_PPM, q5_PPM, q6_PPM),
         (q1_P, q2_PM, q3_PM, q4_PMP, q5_PMP, q6_PMP),
         (q1_P, q2_PM, q3_PM, q4_PMM, q5_PMM, q6_PMM),
         (q1_M, q2_MP, q3_MP, q4_MPP, q5_MPP, q6_MPP),
         (q1_M, q2_MP, q3_MP, q4_MPM, q5_MPM, q6_MPM),
         (q1_M, q2_MM, q3_MM, q4_MMP, q5_MMP, q6_MMP),
         (q1_M, q2_MM, q3_MM, q4_MMM, q5_MMM, q6_MMM)]
    LS = [ls1 | ls3_P | ls5_PP,
          ls1 | ls3_P | ls5_PP,
          ls1 | ls3_P | ls5_PM,
          ls1 | ls3_P | ls5_PM,
          ls1 | ls3_M | ls5_MP,
          ls1 | ls3_M | ls5_MP,
          ls1 | ls3_M | ls5_MM,
          ls1 | ls3_M | ls5_MM]
    SING = [sing_PP, sing_PP, sing_PM, sing_PM, sing_MP, sing_MP, sing_MM, sing_MM]
    return Q, LS, SING
