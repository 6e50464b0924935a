# drillrivet generated module: sha256=58be3c2a47e9381fb6f34ddcdc6a84a3ade376a4ba0283004d9e421d283ffa8a codegen=2
"""GENERATED FILE - do not edit. Written by `python -m drillrivet.symbolic.families.codegen6r`
from the sympy derivation in drillrivet.symbolic.families.sixr (sympy 1.14.0); a test
regenerates it and fails if this file is stale.

Closed-form inverse kinematics of the robot 'ur5', family 'three_parallel':
subproblem 4 -> q1, 4 -> q5, 1 -> q6, 3 -> q3, 1 -> q2, 1 -> q4

* subproblem 4 -> q1: h2 . R(-h1, q1) (p_05 - p_0) = h2 . (p_12 + p_23 + p_34 + p_45)
* subproblem 4 -> q5: h2 . R(h5, q5) h6 = h2 . R1^T R_06 h6
* subproblem 1 -> q6: R(-h6, q6) R5^T h2 = R_06^T R1 h2
* subproblem 3 -> q3: |R(h3, q3) p_34 + p_23| = |R1^T p_05 - p_12 - R_14 p_45|
* subproblem 1 -> q2: R(h2, q2) (p_23 + R3 p_34) = R1^T p_05 - p_12 - R_14 p_45
* subproblem 1 -> q4: R(h4, q4) u = (R2 R3)^T R_14 u

inverse_all(p, R, t): R (3, 3) or (N, 3, 3) the tool frame in the base, t (3,) or (N, 3) mm;
p the geometry (Robot.canonical().flat_parameters()). Returns Q (8, 6) / (N, 8, 6) rad, one row
per branch of BRANCHES (NaN never: a branch without an exact solution carries its least-squares
answer and LS True), LS (8,) / (N, 8) and SING (8,) / (N, 8): at or near the wrist singularity
(q6 set to 0 at it; q2 + q3 + q4 + q6 about parallel axes is what is determined). inverse_one(p, R, t): one pose
in Python floats as lists, the same values (every branch unrolled; what comes before a root sign's first
use is computed once). The cosine and sine of a derived angle atan2(y, x) are x / r and y / r.

Singular sets:
* wrist: R5^T h2 parallel to h6: q6 free (set to 0, flagged)
* shoulder: subproblem 4 for q1 degenerate: q1 free
* elbow: subproblem 3 tangent: q3 a double root
"""

from math import atan2, cos as mcos, sin as msin

from numpy import (arctan2, asarray, bool_, cos, empty, float64, fromiter, maximum, ndim, reshape, shape, sin, sqrt,
                   where)

MACHINE = 'ur5'
FAMILY = 'three_parallel'
STRUCTURE = {'H': ((0, 0, 1), (0, -1, 0), (0, -1, 0), (0, -1, 0), (0, 0, -1), (0, -1, 0)),
 'P_nonzero': ('z', '', 'x', 'xy', 'z', '', 'y'),
 'joints': ('J1', 'J2', 'J3', 'J4', 'J5', 'J6'),
 'kind': 'robot'}
STRUCTURE_KEY = 'ce437c9f2468e380'
CODEGEN_VERSION = 2
JOINTS = ('J1', 'J2', 'J3', 'J4', 'J5', 'J6')
DECOMPOSITION = 'subproblem 4 -> q1, 4 -> q5, 1 -> q6, 3 -> q3, 1 -> q2, 1 -> q4'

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
 'P2_x',
 'P3_x',
 'P3_y',
 'P4_z',
 'P6_y')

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
BRANCH_LABELS = ('shoulder +, wrist +, elbow +',
 'shoulder +, wrist +, elbow -',
 'shoulder +, wrist -, elbow +',
 'shoulder +, wrist -, elbow -',
 'shoulder -, wrist +, elbow +',
 'shoulder -, wrist +, elbow -',
 'shoulder -, wrist -, elbow +',
 'shoulder -, wrist -, elbow -')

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
    P2_x = p['P2_x']
    P3_x = p['P3_x']
    P3_y = p['P3_y']
    P4_z = p['P4_z']
    P6_y = p['P6_y']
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
    p05_x = -P6_y*R06_01 + p06_x
    p05_y = -P6_y*R06_11 + p06_y
    p05_z = -P0_z - P6_y*R06_21 + p06_z
    b1 = -p05_y
    cc1 = -P3_y
    rho1 = b1**2 + p05_x**2
    disc1 = -cc1**2 + rho1
    ls1 = disc1 < -LS_TOL * rho1
    xi1 = sqrt(maximum(disc1, 0.0))
    q1 = arctan2(b1*sg1*xi1 + cc1*p05_x, b1*cc1 - p05_x*sg1*xi1)
    c1 = cos(q1)
    s1 = sin(q1)
    e5 = -R06_01*s1 + R06_11*c1
    disc5 = 1 - e5**2
    ls5 = disc5 < -LS_TOL * 1
    xi5 = sqrt(maximum(disc5, 0.0))
    q5 = arctan2(sg2*xi5, e5)
    s5 = sin(q5)
    v6_x = R06_00*s1 - R06_10*c1
    v6_z = R06_02*s1 - R06_12*c1
    wsin = s5**2
    sing = wsin < SING_TOL
    free = wsin < FREE_TOL
    y6 = -s5*v6_z
    x6 = s5*v6_x
    q6 = where(free, 0, arctan2(y6, x6))
    c6 = cos(q6)
    s6 = sin(q6)
    R14_02 = R06_00*c1*s6 + R06_02*c1*c6 + R06_10*s1*s6 + R06_12*c6*s1
    R14_12 = -R06_00*s1*s6 - R06_02*c6*s1 + R06_10*c1*s6 + R06_12*c1*c6
    R14_22 = R06_20*s6 + R06_22*c6
    w_x = -P4_z*R14_02 + c1*p05_x + p05_y*s1
    w_y = -P4_z*R14_12 + c1*p05_y - p05_x*s1
    w_z = -P4_z*R14_22 + p05_z
    dd3 = (1/2)*P2_x**2 + (1/2)*P3_x**2 + (1/2)*P3_y**2 - 1/2*w_x**2 - 1/2*w_y**2 - 1/2*w_z**2
    b3 = -P2_x*P3_x
    rho3 = b3**2
    disc3 = -dd3**2 + rho3
    ls3 = disc3 < -LS_TOL * rho3
    xi3 = sqrt(maximum(disc3, 0.0))
    y_q3 = b3*sg3*xi3
    x_q3 = b3*dd3
    q3 = arctan2(y_q3, x_q3)
    h_q3 = sqrt(x_q3*x_q3 + y_q3*y_q3)
    z_q3 = h_q3 == 0
    i_q3 = 1/(h_q3 + z_q3)
    c3 = i_q3*(x_q3 + z_q3)
    s3 = i_q3*y_q3
    x2_x = P2_x + P3_x*c3
    x2_z = P3_x*s3
    y2 = -w_x*x2_z + w_z*x2_x
    x2 = w_x*x2_x + w_z*x2_z
    q2 = arctan2(y2, x2)
    h_q2 = sqrt(x2*x2 + y2*y2)
    z_q2 = h_q2 == 0
    i_q2 = 1/(h_q2 + z_q2)
    c2 = i_q2*(x2 + z_q2)
    s2 = i_q2*y2
    v4_x = R14_02*c2*c3 - R14_02*s2*s3 + R14_22*c2*s3 + R14_22*c3*s2
    v4_z = -R14_02*c2*s3 - R14_02*c3*s2 + R14_22*c2*c3 - R14_22*s2*s3
    y4 = -v4_x
    q4 = arctan2(y4, v4_z)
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
    LS[...] = ls1 | ls5 | ls3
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
    P2_x = p['P2_x']
    P3_x = p['P3_x']
    P3_y = p['P3_y']
    P4_z = p['P4_z']
    P6_y = p['P6_y']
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
    p05_x = -P6_y*R06_01 + p06_x
    p05_y = -P6_y*R06_11 + p06_y
    p05_z = -P0_z - P6_y*R06_21 + p06_z
    b1 = -p05_y
    cc1 = -P3_y
    rho1 = b1*b1 + p05_x*p05_x
    disc1 = -cc1*cc1 + rho1
    ls1 = disc1 < -LS_TOL * rho1
    xi1 = (disc1 if disc1 > 0.0 else 0.0)**0.5
    q1_P = atan2(b1*xi1 + cc1*p05_x, b1*cc1 - p05_x*xi1)
    q1_M = atan2(-b1*xi1 + cc1*p05_x, b1*cc1 + p05_x*xi1)
    c1_P = mcos(q1_P)
    c1_M = mcos(q1_M)
    s1_P = msin(q1_P)
    s1_M = msin(q1_M)
    e5_P = -R06_01*s1_P + R06_11*c1_P
    e5_M = -R06_01*s1_M + R06_11*c1_M
    disc5_P = 1 - e5_P*e5_P
    disc5_M = 1 - e5_M*e5_M
    ls5_P = disc5_P < -LS_TOL * 1
    ls5_M = disc5_M < -LS_TOL * 1
    xi5_P = (disc5_P if disc5_P > 0.0 else 0.0)**0.5
    xi5_M = (disc5_M if disc5_M > 0.0 else 0.0)**0.5
    q5_PP = atan2(xi5_P, e5_P)
    q5_PM = atan2(-xi5_P, e5_P)
    q5_MP = atan2(xi5_M, e5_M)
    q5_MM = atan2(-xi5_M, e5_M)
    s5_PP = msin(q5_PP)
    s5_PM = msin(q5_PM)
    s5_MP = msin(q5_MP)
    s5_MM = msin(q5_MM)
    v6_x_P = R06_00*s1_P - R06_10*c1_P
    v6_x_M = R06_00*s1_M - R06_10*c1_M
    v6_z_P = R06_02*s1_P - R06_12*c1_P
    v6_z_M = R06_02*s1_M - R06_12*c1_M
    wsin_PP = s5_PP*s5_PP
    wsin_PM = s5_PM*s5_PM
    wsin_MP = s5_MP*s5_MP
    wsin_MM = s5_MM*s5_MM
    sing_PP = wsin_PP < SING_TOL
    free_PP = wsin_PP < FREE_TOL
    sing_PM = wsin_PM < SING_TOL
    free_PM = wsin_PM < FREE_TOL
    sing_MP = wsin_MP < SING_TOL
    free_MP = wsin_MP < FREE_TOL
    sing_MM = wsin_MM < SING_TOL
    free_MM = wsin_MM < FREE_TOL
    y6_PP = -s5_PP*v6_z_P
    y6_PM = -s5_PM*v6_z_P
    y6_MP = -s5_MP*v6_z_M
    y6_MM = -s5_MM*v6_z_M
    x6_PP = s5_PP*v6_x_P
    x6_PM = s5_PM*v6_x_P
    x6_MP = s5_MP*v6_x_M
    x6_MM = s5_MM*v6_x_M
    q6_PP = (0 if free_PP else atan2(y6_PP, x6_PP))
    q6_PM = (0 if free_PM else atan2(y6_PM, x6_PM))
    q6_MP = (0 if free_MP else atan2(y6_MP, x6_MP))
    q6_MM = (0 if free_MM else atan2(y6_MM, x6_MM))
    c6_PP = mcos(q6_PP)
    c6_PM = mcos(q6_PM)
    c6_MP = mcos(q6_MP)
    c6_MM = mcos(q6_MM)
    s6_PP = msin(q6_PP)
    s6_PM = msin(q6_PM)
    s6_MP = msin(q6_MP)
    s6_MM = msin(q6_MM)
    R14_02_PP = R06_00*c1_P*s6_PP + R06_02*c1_P*c6_PP + R06_10*s1_P*s6_PP + R06_12*c6_PP*s1_P
    R14_02_PM = R06_00*c1_P*s6_PM + R06_02*c1_P*c6_PM + R06_10*s1_P*s6_PM + R06_12*c6_PM*s1_P
    R14_02_MP = R06_00*c1_M*s6_MP + R06_02*c1_M*c6_MP + R06_10*s1_M*s6_MP + R06_12*c6_MP*s1_M
    R14_02_MM = R06_00*c1_M*s6_MM + R06_02*c1_M*c6_MM + R06_10*s1_M*s6_MM + R06_12*c6_MM*s1_M
    R14_12_PP = -R06_00*s1_P*s6_PP - R06_02*c6_PP*s1_P + R06_10*c1_P*s6_PP + R06_12*c1_P*c6_PP
    R14_12_PM = -R06_00*s1_P*s6_PM - R06_02*c6_PM*s1_P + R06_10*c1_P*s6_PM + R06_12*c1_P*c6_PM
    R14_12_MP = -R06_00*s1_M*s6_MP - R06_02*c6_MP*s1_M + R06_10*c1_M*s6_MP + R06_12*c1_M*c6_MP
    R14_12_MM = -R06_00*s1_M*s6_MM - R06_02*c6_MM*s1_M + R06_10*c1_M*s6_MM + R06_12*c1_M*c6_MM
    R14_22_PP = R06_20*s6_PP + R06_22*c6_PP
    R14_22_PM = R06_20*s6_PM + R06_22*c6_PM
    R14_22_MP = R06_20*s6_MP + R06_22*c6_MP
    R14_22_MM = R06_20*s6_MM + R06_22*c6_MM
    w_x_PP = -P4_z*R14_02_PP + c1_P*p05_x + p05_y*s1_P
    w_x_PM = -P4_z*R14_02_PM + c1_P*p05_x + p05_y*s1_P
    w_x_MP = -P4_z*R14_02_MP + c1_M*p05_x + p05_y*s1_M
    w_x_MM = -P4_z*R14_02_MM + c1_M*p05_x + p05_y*s1_M
    w_y_PP = -P4_z*R14_12_PP + c1_P*p05_y - p05_x*s1_P
    w_y_PM = -P4_z*R14_12_PM + c1_P*p05_y - p05_x*s1_P
    w_y_MP = -P4_z*R14_12_MP + c1_M*p05_y - p05_x*s1_M
    w_y_MM = -P4_z*R14_12_MM + c1_M*p05_y - p05_x*s1_M
    w_z_PP = -P4_z*R14_22_PP + p05_z
    w_z_PM = -P4_z*R14_22_PM + p05_z
    w_z_MP = -P4_z*R14_22_MP + p05_z
    w_z_MM = -P4_z*R14_22_MM + p05_z
    dd3_PP = (1/2)*P2_x*P2_x + (1/2)*P3_x*P3_x + (1/2)*P3_y*P3_y - 1/2*w_x_PP*w_x_PP - 1/2*w_y_PP*w_y_PP - 1/2*w_z_PP*w_z_PP
    dd3_PM = (1/2)*P2_x*P2_x + (1/2)*P3_x*P3_x + (1/2)*P3_y*P3_y - 1/2*w_x_PM*w_x_PM - 1/2*w_y_PM*w_y_PM - 1/2*w_z_PM*w_z_PM
    dd3_MP = (1/2)*P2_x*P2_x + (1/2)*P3_x*P3_x + (1/2)*P3_y*P3_y - 1/2*w_x_MP*w_x_MP - 1/2*w_y_MP*w_y_MP - 1/2*w_z_MP*w_z_MP
    dd3_MM = (1/2)*P2_x*P2_x + (1/2)*P3_x*P3_x + (1/2)*P3_y*P3_y - 1/2*w_x_MM*w_x_MM - 1/2*w_y_MM*w_y_MM - 1/2*w_z_MM*w_z_MM
    b3 = -P2_x*P3_x
    rho3 = b3*b3
    disc3_PP = -dd3_PP*dd3_PP + rho3
    disc3_PM = -dd3_PM*dd3_PM + rho3
    disc3_MP = -dd3_MP*dd3_MP + rho3
    disc3_MM = -dd3_MM*dd3_MM + rho3
    ls3_PP = disc3_PP < -LS_TOL * rho3
    ls3_PM = disc3_PM < -LS_TOL * rho3
    ls3_MP = disc3_MP < -LS_TOL * rho3
    ls3_MM = disc3_MM < -LS_TOL * rho3
    xi3_PP = (disc3_PP if disc3_PP > 0.0 else 0.0)**0.5
    xi3_PM = (disc3_PM if disc3_PM > 0.0 else 0.0)**0.5
    xi3_MP = (disc3_MP if disc3_MP > 0.0 else 0.0)**0.5
    xi3_MM = (disc3_MM if disc3_MM > 0.0 else 0.0)**0.5
    y_q3_PPP = b3*xi3_PP
    y_q3_PPM = -b3*xi3_PP
    y_q3_PMP = b3*xi3_PM
    y_q3_PMM = -b3*xi3_PM
    y_q3_MPP = b3*xi3_MP
    y_q3_MPM = -b3*xi3_MP
    y_q3_MMP = b3*xi3_MM
    y_q3_MMM = -b3*xi3_MM
    x_q3_PP = b3*dd3_PP
    x_q3_PM = b3*dd3_PM
    x_q3_MP = b3*dd3_MP
    x_q3_MM = b3*dd3_MM
    q3_PPP = atan2(y_q3_PPP, x_q3_PP)
    q3_PPM = atan2(y_q3_PPM, x_q3_PP)
    q3_PMP = atan2(y_q3_PMP, x_q3_PM)
    q3_PMM = atan2(y_q3_PMM, x_q3_PM)
    q3_MPP = atan2(y_q3_MPP, x_q3_MP)
    q3_MPM = atan2(y_q3_MPM, x_q3_MP)
    q3_MMP = atan2(y_q3_MMP, x_q3_MM)
    q3_MMM = atan2(y_q3_MMM, x_q3_MM)
    h_q3_PPP = (x_q3_PP*x_q3_PP + y_q3_PPP*y_q3_PPP)**0.5
    h_q3_PPM = (x_q3_PP*x_q3_PP + y_q3_PPM*y_q3_PPM)**0.5
    h_q3_PMP = (x_q3_PM*x_q3_PM + y_q3_PMP*y_q3_PMP)**0.5
    h_q3_PMM = (x_q3_PM*x_q3_PM + y_q3_PMM*y_q3_PMM)**0.5
    h_q3_MPP = (x_q3_MP*x_q3_MP + y_q3_MPP*y_q3_MPP)**0.5
    h_q3_MPM = (x_q3_MP*x_q3_MP + y_q3_MPM*y_q3_MPM)**0.5
    h_q3_MMP = (x_q3_MM*x_q3_MM + y_q3_MMP*y_q3_MMP)**0.5
    h_q3_MMM = (x_q3_MM*x_q3_MM + y_q3_MMM*y_q3_MMM)**0.5
    c3_PPP = (x_q3_PP/h_q3_PPP if h_q3_PPP > 0.0 else 1.0)
    c3_PPM = (x_q3_PP/h_q3_PPM if h_q3_PPM > 0.0 else 1.0)
    c3_PMP = (x_q3_PM/h_q3_PMP if h_q3_PMP > 0.0 else 1.0)
    c3_PMM = (x_q3_PM/h_q3_PMM if h_q3_PMM > 0.0 else 1.0)
    c3_MPP = (x_q3_MP/h_q3_MPP if h_q3_MPP > 0.0 else 1.0)
    c3_MPM = (x_q3_MP/h_q3_MPM if h_q3_MPM > 0.0 else 1.0)
    c3_MMP = (x_q3_MM/h_q3_MMP if h_q3_MMP > 0.0 else 1.0)
    c3_MMM = (x_q3_MM/h_q3_MMM if h_q3_MMM > 0.0 else 1.0)
    s3_PPP = (y_q3_PPP/h_q3_PPP if h_q3_PPP > 0.0 else 0.0)
    s3_PPM = (y_q3_PPM/h_q3_PPM if h_q3_PPM > 0.0 else 0.0)
    s3_PMP = (y_q3_PMP/h_q3_PMP if h_q3_PMP > 0.0 else 0.0)
    s3_PMM = (y_q3_PMM/h_q3_PMM if h_q3_PMM > 0.0 else 0.0)
    s3_MPP = (y_q3_MPP/h_q3_MPP if h_q3_MPP > 0.0 else 0.0)
    s3_MPM = (y_q3_MPM/h_q3_MPM if h_q3_MPM > 0.0 else 0.0)
    s3_MMP = (y_q3_MMP/h_q3_MMP if h_q3_MMP > 0.0 else 0.0)
    s3_MMM = (y_q3_MMM/h_q3_MMM if h_q3_MMM > 0.0 else 0.0)
    x2_x_PPP = P2_x + P3_x*c3_PPP
    x2_x_PPM = P2_x + P3_x*c3_PPM
    x2_x_PMP = P2_x + P3_x*c3_PMP
    x2_x_PMM = P2_x + P3_x*c3_PMM
    x2_x_MPP = P2_x + P3_x*c3_MPP
    x2_x_MPM = P2_x + P3_x*c3_MPM
    x2_x_MMP = P2_x + P3_x*c3_MMP
    x2_x_MMM = P2_x + P3_x*c3_MMM
    x2_z_PPP = P3_x*s3_PPP
    x2_z_PPM = P3_x*s3_PPM
    x2_z_PMP = P3_x*s3_PMP
    x2_z_PMM = P3_x*s3_PMM
    x2_z_MPP = P3_x*s3_MPP
    x2_z_MPM = P3_x*s3_MPM
    x2_z_MMP = P3_x*s3_MMP
    x2_z_MMM = P3_x*s3_MMM
    y2_PPP = -w_x_PP*x2_z_PPP + w_z_PP*x2_x_PPP
    y2_PPM = -w_x_PP*x2_z_PPM + w_z_PP*x2_x_PPM
    y2_PMP = -w_x_PM*x2_z_PMP + w_z_PM*x2_x_PMP
    y2_PMM = -w_x_PM*x2_z_PMM + w_z_PM*x2_x_PMM
    y2_MPP = -w_x_MP*x2_z_MPP + w_z_MP*x2_x_MPP
    y2_MPM = -w_x_MP*x2_z_MPM + w_z_MP*x2_x_MPM
    y2_MMP = -w_x_MM*x2_z_MMP + w_z_MM*x2_x_MMP
    y2_MMM = -w_x_MM*x2_z_MMM + w_z_MM*x2_x_MMM
    x2_PPP = w_x_PP*x2_x_PPP + w_z_PP*x2_z_PPP
    x2_PPM = w_x_PP*x2_x_PPM + w_z_PP*x2_z_PPM
    x2_PMP = w_x_PM*x2_x_PMP + w_z_PM*x2_z_PMP
    x2_PMM = w_x_PM*x2_x_PMM + w_z_PM*x2_z_PMM
    x2_MPP = w_x_MP*x2_x_MPP + w_z_MP*x2_z_MPP
    x2_MPM = w_x_MP*x2_x_MPM + w_z_MP*x2_z_MPM
    x2_MMP = w_x_MM*x2_x_MMP + w_z_MM*x2_z_MMP
    x2_MMM = w_x_MM*x2_x_MMM + w_z_MM*x2_z_MMM
    q2_PPP = atan2(y2_PPP, x2_PPP)
    q2_PPM = atan2(y2_PPM, x2_PPM)
    q2_PMP = atan2(y2_PMP, x2_PMP)
    q2_PMM = atan2(y2_PMM, x2_PMM)
    q2_MPP = atan2(y2_MPP, x2_MPP)
    q2_MPM = atan2(y2_MPM, x2_MPM)
    q2_MMP = atan2(y2_MMP, x2_MMP)
    q2_MMM = atan2(y2_MMM, x2_MMM)
    h_q2_PPP = (x2_PPP*x2_PPP + y2_PPP*y2_PPP)**0.5
    h_q2_PPM = (x2_PPM*x2_PPM + y2_PPM*y2_PPM)**0.5
    h_q2_PMP = (x2_PMP*x2_PMP + y2_PMP*y2_PMP)**0.5
    h_q2_PMM = (x2_PMM*x2_PMM + y2_PMM*y2_PMM)**0.5
    h_q2_MPP = (x2_MPP*x2_MPP + y2_MPP*y2_MPP)**0.5
    h_q2_MPM = (x2_MPM*x2_MPM + y2_MPM*y2_MPM)**0.5
    h_q2_MMP = (x2_MMP*x2_MMP + y2_MMP*y2_MMP)**0.5
    h_q2_MMM = (x2_MMM*x2_MMM + y2_MMM*y2_MMM)**0.5
    c2_PPP = (x2_PPP/h_q2_PPP if h_q2_PPP > 0.0 else 1.0)
    c2_PPM = (x2_PPM/h_q2_PPM if h_q2_PPM > 0.0 else 1.0)
    c2_PMP = (x2_PMP/h_q2_PMP if h_q2_PMP > 0.0 else 1.0)
    c2_PMM = (x2_PMM/h_q2_PMM if h_q2_PMM > 0.0 else 1.0)
    c2_MPP = (x2_MPP/h_q2_MPP if h_q2_MPP > 0.0 else 1.0)
    c2_MPM = (x2_MPM/h_q2_MPM if h_q2_MPM > 0.0 else 1.0)
    c2_MMP = (x2_MMP/h_q2_MMP if h_q2_MMP > 0.0 else 1.0)
    c2_MMM = (x2_MMM/h_q2_MMM if h_q2_MMM > 0.0 else 1.0)
    s2_PPP = (y2_PPP/h_q2_PPP if h_q2_PPP > 0.0 else 0.0)
    s2_PPM = (y2_PPM/h_q2_PPM if h_q2_PPM > 0.0 else 0.0)
    s2_PMP = (y2_PMP/h_q2_PMP if h_q2_PMP > 0.0 else 0.0)
    s2_PMM = (y2_PMM/h_q2_PMM if h_q2_PMM > 0.0 else 0.0)
    s2_MPP = (y2_MPP/h_q2_MPP if h_q2_MPP > 0.0 else 0.0)
    s2_MPM = (y2_MPM/h_q2_MPM if h_q2_MPM > 0.0 else 0.0)
    s2_MMP = (y2_MMP/h_q2_MMP if h_q2_MMP > 0.0 else 0.0)
    s2_MMM = (y2_MMM/h_q2_MMM if h_q2_MMM > 0.0 else 0.0)
    v4_x_PPP = R14_02_PP*c2_PPP*c3_PPP - R14_02_PP*s2_PPP*s3_PPP + R14_22_PP*c2_PPP*s3_PPP + R14_22_PP*c3_PPP*s2_PPP
    v4_x_PPM = R14_02_PP*c2_PPM*c3_PPM - R14_02_PP*s2_PPM*s3_PPM + R14_22_PP*c2_PPM*s3_PPM + R14_22_PP*c3_PPM*s2_PPM
    v4_x_PMP = R14_02_PM*c2_PMP*c3_PMP - R14_02_PM*s2_PMP*s3_PMP + R14_22_PM*c2_PMP*s3_PMP + R14_22_PM*c3_PMP*s2_PMP
    v4_x_PMM = R14_02_PM*c2_PMM*c3_PMM - R14_02_PM*s2_PMM*s3_PMM + R14_22_PM*c2_PMM*s3_PMM + R14_22_PM*c3_PMM*s2_PMM
    v4_x_MPP = R14_02_MP*c2_MPP*c3_MPP - R14_02_MP*s2_MPP*s3_MPP + R14_22_MP*c2_MPP*s3_MPP + R14_22_MP*c3_MPP*s2_MPP
    v4_x_MPM = R14_02_MP*c2_MPM*c3_MPM - R14_02_MP*s2_MPM*s3_MPM + R14_22_MP*c2_MPM*s3_MPM + R14_22_MP*c3_MPM*s2_MPM
    v4_x_MMP = R14_02_MM*c2_MMP*c3_MMP - R14_02_MM*s2_MMP*s3_MMP + R14_22_MM*c2_MMP*s3_MMP + R14_22_MM*c3_MMP*s2_MMP
    v4_x_MMM = R14_02_MM*c2_MMM*c3_MMM - R14_02_MM*s2_MMM*s3_MMM + R14_22_MM*c2_MMM*s3_MMM + R14_22_MM*c3_MMM*s2_MMM
    v4_z_PPP = -R14_02_PP*c2_PPP*s3_PPP - R14_02_PP*c3_PPP*s2_PPP + R14_22_PP*c2_PPP*c3_PPP - R14_22_PP*s2_PPP*s3_PPP
    v4_z_PPM = -R14_02_PP*c2_PPM*s3_PPM - R14_02_PP*c3_PPM*s2_PPM + R14_22_PP*c2_PPM*c3_PPM - R14_22_PP*s2_PPM*s3_PPM
    v4_z_PMP = -R14_02_PM*c2_PMP*s3_PMP - R14_02_PM*c3_PMP*s2_PMP + R14_22_PM*c2_PMP*c3_PMP - R14_22_PM*s2_PMP*s3_PMP
    v4_z_PMM = -R14_02_PM*c2_PMM*s3_PMM - R14_02_PM*c3_PMM*s2_PMM + R14_22_PM*c2_PMM*c3_PMM - R14_22_PM*s2_PMM*s3_PMM
    v4_z_MPP = -R14_02_MP*c2_MPP*s3_MPP - R14_02_MP*c3_MPP*s2_MPP + R14_22_MP*c2_MPP*c3_MPP - R14_22_MP*s2_MPP*s3_MPP
    v4_z_MPM = -R14_02_MP*c2_MPM*s3_MPM - R14_02_MP*c3_MPM*s2_MPM + R14_22_MP*c2_MPM*c3_MPM - R14_22_MP*s2_MPM*s3_MPM
    v4_z_MMP = -R14_02_MM*c2_MMP*s3_MMP - R14_02_MM*c3_MMP*s2_MMP + R14_22_MM*c2_MMP*c3_MMP - R14_22_MM*s2_MMP*s3_MMP
    v4_z_MMM = -R14_02_MM*c2_MMM*s3_MMM - R14_02_MM*c3_MMM*s2_MMM + R14_22_MM*c2_MMM*c3_MMM - R14_22_MM*s2_MMM*s3_MMM
    y4_PPP = -v4_x_PPP
    y4_PPM = -v4_x_PPM
    y4_PMP = -v4_x_PMP
    y4_PMM = -v4_x_PMM
    y4_MPP = -v4_x_MPP
    y4_MPM = -v4_x_MPM
    y4_MMP = -v4_x_MMP
    y4_MMM = -v4_x_MMM
    q4_PPP = atan2(y4_PPP, v4_z_PPP)
    q4_PPM = atan2(y4_PPM, v4_z_PPM)
    q4_PMP = atan2(y4_PMP, v4_z_PMP)
    q4_PMM = atan2(y4_PMM, v4_z_PMM)
    q4_MPP = atan2(y4_MPP, v4_z_MPP)
    q4_MPM = atan2(y4_MPM, v4_z_MPM)
    q4_MMP = atan2(y4_MMP, v4_z_MMP)
    q4_MMM = atan2(y4_MMM, v4_z_MMM)
    Q = [(q1_P, q2_PPP, q3_PPP, q4_PPP, q5_PP, q6_PP),
         (q1_P, q2_PPM, q3_PPM, q4_PPM, q5_PP, q6_PP),
         (q1_P, q2_PMP, q3_PMP, q4_PMP, q5_PM, q6_PM),
         (q1_P, q2_PMM, q3_PMM, q4_PMM, q5_PM, q6_PM),
         (q1_M, q2_MPP, q3_MPP, q4_MPP, q5_MP, q6_MP),
         (q1_M, q2_MPM, q3_MPM, q4_MPM, q5_MP, q6_MP),
         (q1_M, q2_MMP, q3_MMP, q4_MMP, q5_MM, q6_MM),
         (q1_M, q2_MMM, q3_MMM, q4_MMM, q5_MM, q6_MM)]
    LS = [ls1 | ls5_P | ls3_PP,
          ls1 | ls5_P | ls3_PP,
          ls1 | ls5_P | ls3_PM,
          ls1 | ls5_P | ls3_PM,
          ls1 | ls5_M | ls3_MP,
          ls1 | ls5_M | ls3_MP,
          ls1 | ls5_M | ls3_MM,
          ls1 | ls5_M | ls3_MM]
    SING = [sing_PP, sing_PP, sing_PM, sing_PM, sing_MP, sing_MP, sing_MM, sing_MM]
    return Q, LS, SING
