# drillrivet generated module: sha256=6ba66a91fee47128677e9be5dfffcf67afc424c49edd35075964aca8760bb0ac codegen=4
"""GENERATED FILE - do not edit. Written by `python -m drillrivet.symbolic.codegen`
from the sympy derivation in drillrivet.symbolic.derive (sympy 1.14.0); a test
regenerates it and fails if this file is stale.

Closed-form inverse kinematics of the machine 'seed000-gantry', in algebraic form: the cosine and sine
of each derived angle atan2(y, x) are x/r and y/r (simplified for a unit normal), so no
trigonometric function is evaluated but the atan2 of the reported angles. Target point
(px, py, pz) [mm] and unit direction (dx, dy, dz) in the work frame; branch s = +1 (principal
root of subproblem 2) or s = -1 (the other root).
Angles in radians, lengths in mm. All arguments may be numpy arrays (broadcast).
Geometry comes in `p`, a mapping of the parameter names below (Machine.flat_parameters()).

Decomposition chosen by the engine:
* direction: one revolute joint in each chain: R(A2) u = R(B) O, subproblem 2 with k1 = w_A2, k2 = w_B; two roots s = +-1; degenerate where O is parallel to ±y (B turns freely)
* position: linear in X, Y2, Z (symbolic solve, regular)
* supports: heights of Z1, Z2, Z3, Z4 from the work chain's pose
* opposed tool: A1 by subproblem 1 (axis opposite to the tool's), Y1, Z5 by a linear solve; compatibility: -O_t_x + P_A1_x = 0
"""

from numpy import add, arctan2, copyto, cos, divide, multiply, negative, sin, sqrt, subtract

#: the machine this module was derived for, and the structure (joint types, axes, chains, tool
#: and opposed axes, locked joints, supports) it is valid for
MACHINE = 'seed000-gantry'
STRUCTURE = {'joints': {'A1': ('revolute', (1, 0, 0), 'P_A1'),
            'A2': ('revolute', (1, 0, 0), 'P_A2'),
            'B': ('revolute', (0, 1, 0), 'O_w'),
            'X': ('prismatic', (1, 0, 0), None),
            'Y1': ('prismatic', (0, 1, 0), None),
            'Y2': ('prismatic', (0, 1, 0), None),
            'Z': ('prismatic', (0, 0, 1), None),
            'Z5': ('prismatic', (0, 0, 1), None)},
 'opposed_tool': (('X', 'Y1', 'Z5', 'A1'), (0, 0, -1), 0),
 'parameters': ('O_t_x',
                'O_t_y',
                'O_t_z',
                'O_w_x',
                'O_w_y',
                'O_w_z',
                'P_A1_x',
                'P_A1_y',
                'P_A1_z',
                'P_A2_x',
                'P_A2_y',
                'P_A2_z',
                'Z1_at_x',
                'Z1_at_y',
                'Z1_at_z',
                'Z2_at_x',
                'Z2_at_y',
                'Z2_at_z',
                'Z3_at_x',
                'Z3_at_y',
                'Z3_at_z',
                'Z4_at_x',
                'Z4_at_y',
                'Z4_at_z',
                'l_T1'),
 'supports': ((0, 0, 1), ('Z1', 'Z2', 'Z3', 'Z4')),
 'tool_axis': (0, 0, 1),
 'tool_chain': ('X', 'Y2', 'A2'),
 'work_chain': ('Z', 'B')}
STRUCTURE_KEY = '56169f5aaf762158'
CODEGEN_VERSION = 4

#: geometry parameters used below (mm)
PARAMETERS = ('O_t_x',
 'O_t_y',
 'O_t_z',
 'O_w_x',
 'O_w_y',
 'O_w_z',
 'P_A1_y',
 'P_A1_z',
 'P_A2_y',
 'P_A2_z',
 'Z1_at_x',
 'Z1_at_z',
 'Z2_at_x',
 'Z2_at_z',
 'Z3_at_x',
 'Z3_at_z',
 'Z4_at_x',
 'Z4_at_z',
 'l_T1')

#: derived variables, in the order they are computed
VARIABLES = ('h',
 'cA2',
 'sA2',
 'A2',
 'cB',
 'sB',
 'B',
 'X',
 'Y2',
 'Z',
 'Z1',
 'Z2',
 'Z3',
 'Z4',
 'cA1',
 'sA1',
 'A1',
 'Y1',
 'Z5')

#: the joints and columns inverse() assigns (the runtime's outputs)
OUTPUTS = ('A2', 'B', 'X', 'Y2', 'Z', 'Z1', 'Z2', 'Z3', 'Z4', 'A1', 'Y1', 'Z5')

#: at a singular direction (O parallel to FREE_VECTOR, work frame) FREE_AXIS turns freely:
#: inverse_singular() takes its value
FREE_AXIS = 'B'
FREE_VECTOR = (0.0, 1.0, 0.0)
#: the signs sigma for which O = sigma * FREE_VECTOR can be reached at all
FREE_REACHABLE = (1, -1)

#: every denominator of the formulas below, with its verdict: non-zero on the reachable
#: directions, or the singular set where it vanishes (symbolic.codegen.denominators)
DENOMINATORS = (('h',
  'singular set: h = 0, the two roots of subproblem 2 coincide (the edge of the reachable '
  'directions, and O parallel to FREE_VECTOR where that is reachable)'),)

def inverse(p, px, py, pz, dx, dy, dz, s):
    """Every derived variable of branch s, as a dict (mm, rad)."""
    O_t_x = p['O_t_x']
    O_t_y = p['O_t_y']
    O_t_z = p['O_t_z']
    O_w_x = p['O_w_x']
    O_w_y = p['O_w_y']
    O_w_z = p['O_w_z']
    P_A1_y = p['P_A1_y']
    P_A1_z = p['P_A1_z']
    P_A2_y = p['P_A2_y']
    P_A2_z = p['P_A2_z']
    Z1_at_x = p['Z1_at_x']
    Z1_at_z = p['Z1_at_z']
    Z2_at_x = p['Z2_at_x']
    Z2_at_z = p['Z2_at_z']
    Z3_at_x = p['Z3_at_x']
    Z3_at_z = p['Z3_at_z']
    Z4_at_x = p['Z4_at_x']
    Z4_at_z = p['Z4_at_z']
    l_T1 = p['l_T1']
    h = sqrt(dx**2 + dz**2)
    cA2 = h*s
    sA2 = -dy
    A2 = arctan2(sA2, cA2)
    cB = dz*s/h
    sB = -dx*s/h
    B = arctan2(sB, cB)
    X = -O_t_x + O_w_x + cB*px + pz*sB
    Y2 = O_w_y - P_A2_y + cA2*(-O_t_y + P_A2_y) + py + sA2*(O_t_z - P_A2_z)
    Z = -O_w_z + P_A2_z + cA2*(O_t_z - P_A2_z) - cB*pz + px*sB + sA2*(O_t_y - P_A2_y)
    Z1 = Z - Z1_at_x*sB + Z1_at_z*cB - Z1_at_z
    Z2 = Z - Z2_at_x*sB + Z2_at_z*cB - Z2_at_z
    Z3 = Z - Z3_at_x*sB + Z3_at_z*cB - Z3_at_z
    Z4 = Z - Z4_at_x*sB + Z4_at_z*cB - Z4_at_z
    cA1 = cA2
    sA1 = sA2
    A1 = A2
    Y1 = -P_A1_y + P_A2_y + Y2 + cA2*(O_t_y - P_A2_y) - l_T1*sA1 + sA2*(-O_t_z + P_A2_z)
    Z5 = -P_A1_z + P_A2_z + cA1*l_T1 + cA2*(O_t_z - P_A2_z) + sA2*(O_t_y - P_A2_y)
    return {'h': h, 'cA2': cA2, 'sA2': sA2, 'A2': A2, 'cB': cB, 'sB': sB, 'B': B, 'X': X, 'Y2': Y2, 'Z': Z, 'Z1': Z1, 'Z2': Z2, 'Z3': Z3, 'Z4': Z4, 'cA1': cA1, 'sA1': sA1, 'A1': A1, 'Y1': Y1, 'Z5': Z5}


def inverse_singular(p, px, py, pz, dx, dy, dz, free):
    """The solution at a singular direction (O parallel to FREE_VECTOR): B = free,
    A2 by subproblem 1 (trigonometric form; both roots coincide)."""
    O_t_x = p['O_t_x']
    O_t_y = p['O_t_y']
    O_t_z = p['O_t_z']
    O_w_x = p['O_w_x']
    O_w_y = p['O_w_y']
    O_w_z = p['O_w_z']
    P_A1_y = p['P_A1_y']
    P_A1_z = p['P_A1_z']
    P_A2_y = p['P_A2_y']
    P_A2_z = p['P_A2_z']
    Z1_at_x = p['Z1_at_x']
    Z1_at_z = p['Z1_at_z']
    Z2_at_x = p['Z2_at_x']
    Z2_at_z = p['Z2_at_z']
    Z3_at_x = p['Z3_at_x']
    Z3_at_z = p['Z3_at_z']
    Z4_at_x = p['Z4_at_x']
    Z4_at_z = p['Z4_at_z']
    l_T1 = p['l_T1']
    B = free
    A2 = arctan2(-dy, -dx*sin(free) + dz*cos(free))
    X = -O_t_x + O_w_x + px*cos(B) + pz*sin(B)
    Y2 = O_w_y - P_A2_y + py + (-O_t_y + P_A2_y)*cos(A2) + (O_t_z - P_A2_z)*sin(A2)
    Z = -O_w_z + P_A2_z + px*sin(B) - pz*cos(B) + (O_t_y - P_A2_y)*sin(A2) + (O_t_z - P_A2_z)*cos(A2)
    Z1 = Z - Z1_at_x*sin(B) + Z1_at_z*cos(B) - Z1_at_z
    Z2 = Z - Z2_at_x*sin(B) + Z2_at_z*cos(B) - Z2_at_z
    Z3 = Z - Z3_at_x*sin(B) + Z3_at_z*cos(B) - Z3_at_z
    Z4 = Z - Z4_at_x*sin(B) + Z4_at_z*cos(B) - Z4_at_z
    A1 = arctan2(sin(A2), cos(A2))
    Y1 = -P_A1_y + P_A2_y + Y2 - l_T1*sin(A1) + (O_t_y - P_A2_y)*cos(A2) + (-O_t_z + P_A2_z)*sin(A2)
    Z5 = -P_A1_z + P_A2_z + l_T1*cos(A1) + (O_t_y - P_A2_y)*sin(A2) + (O_t_z - P_A2_z)*cos(A2)
    return {'B': B, 'A2': A2, 'X': X, 'Y2': Y2, 'Z': Z, 'Z1': Z1, 'Z2': Z2, 'Z3': Z3, 'Z4': Z4, 'A1': A1, 'Y1': Y1, 'Z5': Z5}


#: what inverse_into() writes (out[name] for each), the outputs it copies from another
#: variable (A1 = A2: the same doubles), and the work buffers it needs
INTO_OUTPUTS = ('X', 'Y1', 'Y2', 'Z1', 'Z2', 'Z3', 'Z4', 'Z5', 'A1', 'A2', 'B', 'Z')
INTO_ALIASES = {'A1': 'A2'}
WORK_BUFFERS = 7


def inverse_into(p, px, py, pz, dx, dy, dz, s, out, work):
    """inverse() in three-address form, bit for bit: the same operations in the same order on
    the same doubles, each numpy operation writing into a buffer (out[name] for INTO_OUTPUTS,
    work[:WORK_BUFFERS] for the rest; arrays of one length), scalar sub-expressions first,
    each repeated sub-expression once (symbolic.fused). s is a number (+1 or -1)."""
    O_t_x = p['O_t_x']
    O_t_y = p['O_t_y']
    O_t_z = p['O_t_z']
    O_w_x = p['O_w_x']
    O_w_y = p['O_w_y']
    O_w_z = p['O_w_z']
    P_A1_y = p['P_A1_y']
    P_A1_z = p['P_A1_z']
    P_A2_y = p['P_A2_y']
    P_A2_z = p['P_A2_z']
    Z1_at_x = p['Z1_at_x']
    Z1_at_z = p['Z1_at_z']
    Z2_at_x = p['Z2_at_x']
    Z2_at_z = p['Z2_at_z']
    Z3_at_x = p['Z3_at_x']
    Z3_at_z = p['Z3_at_z']
    Z4_at_x = p['Z4_at_x']
    Z4_at_z = p['Z4_at_z']
    l_T1 = p['l_T1']
    k0 = ((-O_t_x) + O_w_x)
    k1 = (O_w_y - P_A2_y)
    k2 = ((-O_t_y) + P_A2_y)
    k3 = (O_t_z - P_A2_z)
    k4 = ((-O_w_z) + P_A2_z)
    k5 = (O_t_y - P_A2_y)
    k6 = ((-P_A1_y) + P_A2_y)
    k7 = ((-O_t_z) + P_A2_z)
    k8 = ((-P_A1_z) + P_A2_z)
    t0, t1, t2, t3, t4, t5, t6 = work[:7]
    X = out['X']
    Y1 = out['Y1']
    Y2 = out['Y2']
    Z1 = out['Z1']
    Z2 = out['Z2']
    Z3 = out['Z3']
    Z4 = out['Z4']
    Z5 = out['Z5']
    A1 = out['A1']
    A2 = out['A2']
    B = out['B']
    Z = out['Z']
    # h = sqrt(dx**2 + dz**2)
    multiply(dx, dx, out=t0)
    multiply(dz, dz, out=t1)
    add(t0, t1, out=t0)
    sqrt(t0, out=t0)
    # cA2 = h*s
    multiply(t0, s, out=t1)
    # sA2 = -dy
    negative(dy, out=t2)
    # A2 = arctan2(sA2, cA2)
    arctan2(t2, t1, out=A2)
    # cB = dz*s/h
    multiply(dz, s, out=t3)
    divide(t3, t0, out=t3)
    # sB = -dx*s/h
    negative(dx, out=t4)
    multiply(t4, s, out=t4)
    divide(t4, t0, out=t4)
    # B = arctan2(sB, cB)
    arctan2(t4, t3, out=B)
    # X = -O_t_x + O_w_x + cB*px + pz*sB
    multiply(t3, px, out=X)
    add(k0, X, out=X)
    multiply(pz, t4, out=t0)
    add(X, t0, out=X)
    # Y2 = O_w_y - P_A2_y + cA2*(-O_t_y + P_A2_y) + py + sA2*(O_t_z - P_A2_z)
    multiply(t1, k2, out=Y2)
    add(k1, Y2, out=Y2)
    add(Y2, py, out=Y2)
    multiply(t2, k3, out=t0)
    add(Y2, t0, out=Y2)
    # Z = -O_w_z + P_A2_z + cA2*(O_t_z - P_A2_z) - cB*pz + px*sB + sA2*(O_t_y - P_A2_y)
    multiply(t1, k3, out=t0)
    add(k4, t0, out=Z)
    multiply(t3, pz, out=t5)
    subtract(Z, t5, out=Z)
    multiply(px, t4, out=t5)
    add(Z, t5, out=Z)
    multiply(t2, k5, out=t5)
    add(Z, t5, out=Z)
    # Z1 = Z - Z1_at_x*sB + Z1_at_z*cB - Z1_at_z
    multiply(Z1_at_x, t4, out=Z1)
    subtract(Z, Z1, out=Z1)
    multiply(Z1_at_z, t3, out=t6)
    add(Z1, t6, out=Z1)
    subtract(Z1, Z1_at_z, out=Z1)
    # Z2 = Z - Z2_at_x*sB + Z2_at_z*cB - Z2_at_z
    multiply(Z2_at_x, t4, out=Z2)
    subtract(Z, Z2, out=Z2)
    multiply(Z2_at_z, t3, out=t6)
    add(Z2, t6, out=Z2)
    subtract(Z2, Z2_at_z, out=Z2)
    # Z3 = Z - Z3_at_x*sB + Z3_at_z*cB - Z3_at_z
    multiply(Z3_at_x, t4, out=Z3)
    subtract(Z, Z3, out=Z3)
    multiply(Z3_at_z, t3, out=t6)
    add(Z3, t6, out=Z3)
    subtract(Z3, Z3_at_z, out=Z3)
    # Z4 = Z - Z4_at_x*sB + Z4_at_z*cB - Z4_at_z
    multiply(Z4_at_x, t4, out=Z4)
    subtract(Z, Z4, out=Z4)
    multiply(Z4_at_z, t3, out=t3)
    add(Z4, t3, out=Z4)
    subtract(Z4, Z4_at_z, out=Z4)
    # cA1 = cA2
    # sA1 = sA2
    # A1 = A2
    copyto(A1, A2)
    # Y1 = -P_A1_y + P_A2_y + Y2 + cA2*(O_t_y - P_A2_y) - l_T1*sA1 + sA2*(-O_t_z + P_A2_z)
    add(k6, Y2, out=Y1)
    multiply(t1, k5, out=t3)
    add(Y1, t3, out=Y1)
    multiply(l_T1, t2, out=t3)
    subtract(Y1, t3, out=Y1)
    multiply(t2, k7, out=t2)
    add(Y1, t2, out=Y1)
    # Z5 = -P_A1_z + P_A2_z + cA1*l_T1 + cA2*(O_t_z - P_A2_z) + sA2*(O_t_y - P_A2_y)
    multiply(t1, l_T1, out=Z5)
    add(k8, Z5, out=Z5)
    add(Z5, t0, out=Z5)
    add(Z5, t5, out=Z5)

from math import cos as mcos, sin as msin, sqrt as msqrt  # noqa: E402 (the one-pose forms)


#: the checked axes inverse_one() returns, in this order
ONE_OUTPUTS = ('X', 'Y1', 'Y2', 'Z', 'Z1', 'Z2', 'Z3', 'Z4', 'Z5', 'A1', 'A2', 'B')


def inverse_one(p, px, py, pz, dx, dy, dz, s):
    """inverse() on Python floats: the checked axes of branch s as a tuple (ONE_OUTPUTS);
    p the values of PARAMETERS in their order."""
    (O_t_x, O_t_y, O_t_z, O_w_x, O_w_y, O_w_z, P_A1_y, P_A1_z, P_A2_y, P_A2_z, Z1_at_x, Z1_at_z, Z2_at_x, Z2_at_z, Z3_at_x, Z3_at_z, Z4_at_x, Z4_at_z, l_T1) = p
    h = msqrt(dx*dx + dz*dz)
    cA2 = h*s
    sA2 = -dy
    A2 = arctan2(sA2, cA2)
    cB = dz*s/h
    sB = -dx*s/h
    B = arctan2(sB, cB)
    X = -O_t_x + O_w_x + cB*px + pz*sB
    Y2 = O_w_y - P_A2_y + cA2*(-O_t_y + P_A2_y) + py + sA2*(O_t_z - P_A2_z)
    Z = -O_w_z + P_A2_z + cA2*(O_t_z - P_A2_z) - cB*pz + px*sB + sA2*(O_t_y - P_A2_y)
    Z1 = Z - Z1_at_x*sB + Z1_at_z*cB - Z1_at_z
    Z2 = Z - Z2_at_x*sB + Z2_at_z*cB - Z2_at_z
    Z3 = Z - Z3_at_x*sB + Z3_at_z*cB - Z3_at_z
    Z4 = Z - Z4_at_x*sB + Z4_at_z*cB - Z4_at_z
    cA1 = cA2
    sA1 = sA2
    A1 = A2
    Y1 = -P_A1_y + P_A2_y + Y2 + cA2*(O_t_y - P_A2_y) - l_T1*sA1 + sA2*(-O_t_z + P_A2_z)
    Z5 = -P_A1_z + P_A2_z + cA1*l_T1 + cA2*(O_t_z - P_A2_z) + sA2*(O_t_y - P_A2_y)
    return (X, Y1, Y2, Z, Z1, Z2, Z3, Z4, Z5, A1, A2, B)


#: the one-pose residual check: the joint values it takes (q, in this order), and the hash
#: of its program (drillrivet.runtime.residual_one.program_key) the runtime compares
RESIDUAL_INPUTS = ('X', 'Y1', 'Y2', 'Z', 'Z1', 'Z2', 'Z3', 'Z4', 'Z5', 'A1', 'A2', 'B')
RESIDUAL_KEY = '008a635abefe387d'


def residual_one(k, q, px, py, pz, dx, dy, dz):
    """The forward kinematics of joint values q against the target (P, O): position and
    direction residual squared (then the opposed tool's), then each column's height error;
    k the geometry (drillrivet.runtime.residual_one.constants)."""
    (k0, k1, k2, k3, k4, k5, k6, k7, k8, k9, k10, k11, k12, k13, k14, k15, k16, k17, k18, k19, k20, k21, k22, k23, k24, k25, k26, k27, k28, k29, k30, k31, k32, k33, k34, k35, k36, k37, k38, k39, k40, k41, k42, k43, k44) = k
    (v0, v1, v2, v3, v4, v5, v6, v7, v8, v9, v10, v11) = q
    zero = 0.0
    c10 = mcos(v10)
    s10 = msin(v10)
    a0 = k1 - k6
    a1 = k2 - k7
    a2 = k6 + (a0*c10 - a1*s10)
    a3 = k7 + (a0*s10 + a1*c10)
    a4 = c10*k4 - k5*s10
    a5 = c10*k5 + k4*s10
    a6 = a2 + v2
    a7 = k0 + v0
    a8 = a3 - v3
    c11 = mcos(v11)
    s11 = msin(v11)
    a9 = a8 - k8
    a10 = a7 - k9
    a11 = k8 + (a10*s11 + a9*c11)
    a12 = k9 + (a10*c11 - a9*s11)
    a13 = a5*c11 + k3*s11
    a14 = -a5*s11 + c11*k3
    a15 = -px + (a12 - k10)
    a16 = -py + (a6 - k11)
    a17 = -pz + (a11 - k12)
    a18 = a14 - dx
    a19 = a4 - dy
    a20 = a13 - dz
    a21 = a17*a17 + (a15*a15 + a16*a16)
    a22 = a20*a20 + (a18*a18 + a19*a19)
    c9 = mcos(v9)
    s9 = msin(v9)
    a23 = k14 - k19
    a24 = k15 - k20
    a25 = k19 + (a23*c9 - a24*s9)
    a26 = k20 + (a23*s9 + a24*c9)
    a27 = c9*k17 - k18*s9
    a28 = c9*k18 + k17*s9
    a29 = a26 + v8
    a30 = a25 + v1
    a31 = k13 + v0
    a32 = a31 - (a7 + k21*k3)
    a33 = a30 - (a4*k21 + a6)
    a34 = a29 - (a3 + a5*k21)
    a35 = k16 + k3
    a36 = a27 + a4
    a37 = a28 + a5
    a38 = a34*a34 + (a32*a32 + a33*a33)
    a39 = a37*a37 + (a35*a35 + a36*a36)
    a45 = c11*k24 + k22*s11
    a46 = c11*k22 - k24*s11
    a47 = -k27 + zero
    a48 = -k28 + zero
    a49 = k27 + (a47*c11 - a48*s11)
    a50 = k28 + (a47*s11 + a48*c11)
    a51 = a49 + v3
    a52 = a51*k24 + (a50*k22 + k23*zero)
    a53 = (a52 - k32) + (a45*k31 + (a46*k29 + k23*k30))
    a54 = -a53 + v4
    a55 = (a52 - k36) + (a45*k35 + (a46*k33 + k23*k34))
    a56 = -a55 + v5
    a57 = (a52 - k40) + (a45*k39 + (a46*k37 + k23*k38))
    a58 = -a57 + v6
    a59 = (a52 - k44) + (a45*k43 + (a46*k41 + k23*k42))
    a60 = -a59 + v7
    return (a21, a22, a38, a39, a54, a56, a58, a60)


def compatibility(p):
    """Residuals (mm) the geometry must make zero (the opposed tool's tip on the tool axis)."""
    O_t_x = p['O_t_x']
    P_A1_x = p['P_A1_x']
    return [('-O_t_x + P_A1_x', -O_t_x + P_A1_x)]
