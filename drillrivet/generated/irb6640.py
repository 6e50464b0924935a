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
(q4 set to 0 at it; q4 + q6 is what is determined).

Singular sets:
* wrist: R_36 h6 parallel to h4 (q5 = 0): q4 + q6 determined, q4 = 0, flagged
* shoulder: the wrist centre where subproblem 4 for q1 degenerates (on the line of axis 1 offset by the shoulder's h2 distance): q1 free
* elbow: subproblem 3 tangent (arm stretched or folded): q3 a double root
"""

from math import atan2, cos as _cos, sin as _sin, sqrt as _sqrt

from numpy import arctan2, asarray, broadcast_to, cos, float64, maximum, sin, sqrt, stack, where

MACHINE = 'irb6640'
FAMILY = 'spherical_two_parallel'
STRUCTURE = {'H': ((0, 0, 1), (0, 1, 0), (0, 1, 0), (1, 0, 0), (0, 1, 0), (1, 0, 0)),
 'P_nonzero': ('z', 'x', 'z', 'xz', '', '', 'x'),
 'joints': ('A1', 'A2', 'A3', 'A4', 'A5', 'A6'),
 'kind': 'robot'}
STRUCTURE_KEY = 'fe5450b95e11565f'
CODEGEN_VERSION = 1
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

#: the signs as a tree: sg1 on axis 1, sg2 on axis 2, sg3 on axis 3 of (N, 2, 2, 2) arrays, so a
#: step before the second root runs on 2 branches, not 8 (row-major order = BRANCHES order)
_SG1 = asarray([1.0, -1.0]).reshape(2, 1, 1)
_SG2 = asarray([1.0, -1.0]).reshape(1, 2, 1)
_SG3 = asarray([1.0, -1.0]).reshape(1, 1, 2)


def inverse_all(p, R, t):
    """Every branch at once: (Q, LS, SING); see the module docstring."""
    R = asarray(R, dtype=float64)
    t = asarray(t, dtype=float64)
    single = R.ndim == 2
    R = R.reshape(-1, 3, 3)
    t = t.reshape(-1, 3)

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
    sg1 = _SG1
    sg2 = _SG2
    sg3 = _SG3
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
    R36_02 = R06_02*c1*c2*c3 - R06_02*c1*s2*s3 + R06_12*c2*c3*s1 - R06_12*s1*s2*s3 - R06_22*c2*s3 - R06_22*c3*s2
    R36_10 = -R06_00*s1 + R06_10*c1
    R36_11 = -R06_01*s1 + R06_11*c1
    R36_12 = -R06_02*s1 + R06_12*c1
    R36_20 = R06_00*c1*c2*s3 + R06_00*c1*c3*s2 + R06_10*c2*s1*s3 + R06_10*c3*s1*s2 + R06_20*c2*c3 - R06_20*s2*s3
    R36_21 = R06_01*c1*c2*s3 + R06_01*c1*c3*s2 + R06_11*c2*s1*s3 + R06_11*c3*s1*s2 + R06_21*c2*c3 - R06_21*s2*s3
    R36_22 = R06_02*c1*c2*s3 + R06_02*c1*c3*s2 + R06_12*c2*s1*s3 + R06_12*c3*s1*s2 + R06_22*c2*c3 - R06_22*s2*s3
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
    c5 = cos(q5)
    s5 = sin(q5)
    y4 = -R36_10*z5_z
    x4 = R36_20*z5_z
    q4 = where(free, 0, arctan2(y4, x4))
    c4 = cos(q4)
    s4 = sin(q4)
    v6_x = R36_01*c5 + R36_11*s4*s5 - R36_21*c4*s5
    v6_y = R36_11*c4 + R36_21*s4
    v6_z = R36_01*s5 - R36_11*c5*s4 + R36_21*c4*c5
    q6 = arctan2(v6_z, v6_y)
    c6 = cos(q6)
    s6 = sin(q6)
    shape = (R.shape[0], 2, 2, 2)
    Q = stack([broadcast_to(q1, shape), broadcast_to(q2, shape), broadcast_to(q3, shape), broadcast_to(q4, shape), broadcast_to(q5, shape), broadcast_to(q6, shape)], axis=-1).reshape(-1, 8, 6)
    LS = broadcast_to(ls1 | ls3 | ls5, shape).reshape(-1, 8)
    SING = broadcast_to(sing, shape).reshape(-1, 8)
    if single:
        return Q[0], LS[0], SING[0]
    return Q, LS, SING


def inverse_one(p, R, t):
    """One pose in Python floats: (Q (8, 6), LS (8,), SING (8,)) as inverse_all gives them."""
    (R00, R01, R02), (R10, R11, R12), (R20, R21, R22) = (tuple(map(float, row)) for row in R)
    tx, ty, tz = map(float, t)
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
    Q, LS, SING = [], [], []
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
    xi1 = _sqrt(max(rho1, 0.0))
    for sg1 in (1.0, -1.0):
        q1 = atan2(pw_y*sg1*xi1, -a1*sg1*xi1)
        c1 = _cos(q1)
        s1 = _sin(q1)
        v_x = -P1_x + c1*pw_x + pw_y*s1
        v_y = c1*pw_y - pw_x*s1
        dd3 = (1/2)*P2_z**2 + (1/2)*P3_x**2 + (1/2)*P3_z**2 - 1/2*p16_z**2 - 1/2*v_x**2 - 1/2*v_y**2
        a3 = P2_z*P3_x
        b3 = -P2_z*P3_z
        rho3 = a3**2 + b3**2
        disc3 = -dd3**2 + rho3
        ls3 = disc3 < -LS_TOL * rho3
        xi3 = _sqrt(max(disc3, 0.0))
        for sg2 in (1.0, -1.0):
            q3 = atan2(a3*dd3 + b3*sg2*xi3, -a3*sg2*xi3 + b3*dd3)
            c3 = _cos(q3)
            s3 = _sin(q3)
            x2_x = P3_x*c3 + P3_z*s3
            x2_z = P2_z - P3_x*s3 + P3_z*c3
            y2 = -p16_z*x2_x + v_x*x2_z
            x2 = p16_z*x2_z + v_x*x2_x
            q2 = atan2(y2, x2)
            c2 = _cos(q2)
            s2 = _sin(q2)
            R36_00 = R06_00*c1*c2*c3 - R06_00*c1*s2*s3 + R06_10*c2*c3*s1 - R06_10*s1*s2*s3 - R06_20*c2*s3 - R06_20*c3*s2
            R36_01 = R06_01*c1*c2*c3 - R06_01*c1*s2*s3 + R06_11*c2*c3*s1 - R06_11*s1*s2*s3 - R06_21*c2*s3 - R06_21*c3*s2
            R36_02 = R06_02*c1*c2*c3 - R06_02*c1*s2*s3 + R06_12*c2*c3*s1 - R06_12*s1*s2*s3 - R06_22*c2*s3 - R06_22*c3*s2
            R36_10 = -R06_00*s1 + R06_10*c1
            R36_11 = -R06_01*s1 + R06_11*c1
            R36_12 = -R06_02*s1 + R06_12*c1
            R36_20 = R06_00*c1*c2*s3 + R06_00*c1*c3*s2 + R06_10*c2*s1*s3 + R06_10*c3*s1*s2 + R06_20*c2*c3 - R06_20*s2*s3
            R36_21 = R06_01*c1*c2*s3 + R06_01*c1*c3*s2 + R06_11*c2*s1*s3 + R06_11*c3*s1*s2 + R06_21*c2*c3 - R06_21*s2*s3
            R36_22 = R06_02*c1*c2*s3 + R06_02*c1*c3*s2 + R06_12*c2*s1*s3 + R06_12*c3*s1*s2 + R06_22*c2*c3 - R06_22*s2*s3
            wsin = R36_10**2 + R36_20**2
            sing = wsin < SING_TOL
            free = wsin < FREE_TOL
            u4 = -R36_00
            gg5 = 1 - u4**2
            ls5 = gg5 < -LS_TOL * 1
            g5 = _sqrt(max(gg5, 0.0))
            z5_x = -u4
            for sg3 in (1.0, -1.0):
                z5_z = g5*sg3
                y5 = -z5_z
                q5 = atan2(y5, z5_x)
                c5 = _cos(q5)
                s5 = _sin(q5)
                y4 = -R36_10*z5_z
                x4 = R36_20*z5_z
                q4 = (0 if free else atan2(y4, x4))
                c4 = _cos(q4)
                s4 = _sin(q4)
                v6_x = R36_01*c5 + R36_11*s4*s5 - R36_21*c4*s5
                v6_y = R36_11*c4 + R36_21*s4
                v6_z = R36_01*s5 - R36_11*c5*s4 + R36_21*c4*c5
                q6 = atan2(v6_z, v6_y)
                c6 = _cos(q6)
                s6 = _sin(q6)
                Q.append((q1, q2, q3, q4, q5, q6))
                LS.append(ls1 or ls3 or ls5)
                SING.append(sing)
    return asarray(Q), asarray(LS), asarray(SING)
