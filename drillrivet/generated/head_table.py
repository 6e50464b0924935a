# drillrivet generated module: sha256=7d6211a0b09fbe12ef33e80a11be12ad33d123729cc2744af356e9426d0f5b6c codegen=4
"""GENERATED FILE - do not edit. Written by `python -m drillrivet.symbolic.codegen`
from the sympy derivation in drillrivet.symbolic.derive (sympy 1.14.0); a test
regenerates it and fails if this file is stale.

Closed-form inverse kinematics of the machine 'head-table', in algebraic form: the cosine and sine
of each derived angle atan2(y, x) are x/r and y/r (simplified for a unit normal), so no
trigonometric function is evaluated but the atan2 of the reported angles. Target point
(px, py, pz) [mm] and unit direction (dx, dy, dz) in the work frame; branch s = +1 (principal
root of subproblem 2) or s = -1 (the other root).
Angles in radians, lengths in mm. All arguments may be numpy arrays (broadcast).
Geometry comes in `p`, a mapping of the parameter names below (Machine.flat_parameters()).

Decomposition chosen by the engine:
* direction: one revolute joint in each chain: R(B) u = R(C) O, subproblem 2 with k1 = w_B, k2 = w_C; two roots s = +-1; degenerate where O is parallel to ±z (C turns freely)
* position: linear in X, Y, Z (symbolic solve, regular)
"""

from numpy import add, arctan2, copyto, cos, divide, multiply, negative, sin, sqrt, subtract

#: the machine this module was derived for, and the structure (joint types, axes, chains, tool
#: and opposed axes, locked joints, supports) it is valid for
MACHINE = 'head-table'
STRUCTURE = {'joints': {'B': ('revolute', (0, 1, 0), 'B_pivot'),
            'C': ('revolute', (0, 0, 1), 'C_centre'),
            'X': ('prismatic', (1, 0, 0), None),
            'Y': ('prismatic', (0, 1, 0), None),
            'Z': ('prismatic', (0, 0, 1), None)},
 'parameters': ('B_pivot_x',
                'B_pivot_y',
                'B_pivot_z',
                'C_centre_x',
                'C_centre_y',
                'C_centre_z',
                'O_table_x',
                'O_table_y',
                'O_table_z',
                'T_tip_x',
                'T_tip_y',
                'T_tip_z'),
 'tool_axis': (0, 0, 1),
 'tool_chain': ('X', 'Y', 'Z', 'B'),
 'work_chain': ('C',)}
STRUCTURE_KEY = 'da08c29904d781c3'
CODEGEN_VERSION = 4

#: geometry parameters used below (mm)
PARAMETERS = ('B_pivot_x',
 'B_pivot_z',
 'C_centre_x',
 'C_centre_y',
 'O_table_x',
 'O_table_y',
 'O_table_z',
 'T_tip_x',
 'T_tip_y',
 'T_tip_z')

#: derived variables, in the order they are computed
VARIABLES = ('h', 'cB', 'sB', 'B', 'cC', 'sC', 'C', 'X', 'Y', 'Z')

#: the joints and columns inverse() assigns (the runtime's outputs)
OUTPUTS = ('B', 'C', 'X', 'Y', 'Z')

#: at a singular direction (O parallel to FREE_VECTOR, work frame) FREE_AXIS turns freely:
#: inverse_singular() takes its value
FREE_AXIS = 'C'
FREE_VECTOR = (0.0, 0.0, 1.0)
#: the signs sigma for which O = sigma * FREE_VECTOR can be reached at all
FREE_REACHABLE = (1, -1)

#: every denominator of the formulas below, with its verdict: non-zero on the reachable
#: directions, or the singular set where it vanishes (symbolic.codegen.denominators)
DENOMINATORS = (('h',
  'singular set: h = 0, the two roots of subproblem 2 coincide (the edge of the reachable '
  'directions, and O parallel to FREE_VECTOR where that is reachable)'),)

def inverse(p, px, py, pz, dx, dy, dz, s):
    """Every derived variable of branch s, as a dict (mm, rad)."""
    B_pivot_x = p['B_pivot_x']
    B_pivot_z = p['B_pivot_z']
    C_centre_x = p['C_centre_x']
    C_centre_y = p['C_centre_y']
    O_table_x = p['O_table_x']
    O_table_y = p['O_table_y']
    O_table_z = p['O_table_z']
    T_tip_x = p['T_tip_x']
    T_tip_y = p['T_tip_y']
    T_tip_z = p['T_tip_z']
    h = sqrt(dx**2 + dy**2)
    cB = dz
    sB = h*s
    B = arctan2(sB, cB)
    cC = dx*s/h
    sC = -dy*s/h
    C = arctan2(sC, cC)
    X = -B_pivot_x + C_centre_x + cB*(B_pivot_x - T_tip_x) + cC*(-C_centre_x + O_table_x + px) + sB*(B_pivot_z - T_tip_z) + sC*(C_centre_y - O_table_y - py)
    Y = C_centre_y - T_tip_y + cC*(-C_centre_y + O_table_y + py) + sC*(-C_centre_x + O_table_x + px)
    Z = -B_pivot_z + O_table_z + cB*(B_pivot_z - T_tip_z) + pz + sB*(-B_pivot_x + T_tip_x)
    return {'h': h, 'cB': cB, 'sB': sB, 'B': B, 'cC': cC, 'sC': sC, 'C': C, 'X': X, 'Y': Y, 'Z': Z}


def inverse_singular(p, px, py, pz, dx, dy, dz, free):
    """The solution at a singular direction (O parallel to FREE_VECTOR): C = free,
    B by subproblem 1 (trigonometric form; both roots coincide)."""
    B_pivot_x = p['B_pivot_x']
    B_pivot_z = p['B_pivot_z']
    C_centre_x = p['C_centre_x']
    C_centre_y = p['C_centre_y']
    O_table_x = p['O_table_x']
    O_table_y = p['O_table_y']
    O_table_z = p['O_table_z']
    T_tip_x = p['T_tip_x']
    T_tip_y = p['T_tip_y']
    T_tip_z = p['T_tip_z']
    C = free
    B = arctan2(dx*cos(free) - dy*sin(free), dz)
    X = -B_pivot_x + C_centre_x + (B_pivot_x - T_tip_x)*cos(B) + (B_pivot_z - T_tip_z)*sin(B) + (-C_centre_x + O_table_x + px)*cos(C) + (C_centre_y - O_table_y - py)*sin(C)
    Y = C_centre_y - T_tip_y + (-C_centre_x + O_table_x + px)*sin(C) + (-C_centre_y + O_table_y + py)*cos(C)
    Z = -B_pivot_z + O_table_z + pz + (-B_pivot_x + T_tip_x)*sin(B) + (B_pivot_z - T_tip_z)*cos(B)
    return {'C': C, 'B': B, 'X': X, 'Y': Y, 'Z': Z}


#: what inverse_into() writes (out[name] for each), the outputs it copies from another
#: variable (A1 = A2: the same doubles), and the work buffers it needs
INTO_OUTPUTS = ('X', 'Y', 'Z', 'B', 'C')
INTO_ALIASES = {}
WORK_BUFFERS = 5


def inverse_into(p, px, py, pz, dx, dy, dz, s, out, work):
    """inverse() in three-address form, bit for bit: the same operations in the same order on
    the same doubles, each numpy operation writing into a buffer (out[name] for INTO_OUTPUTS,
    work[:WORK_BUFFERS] for the rest; arrays of one length), scalar sub-expressions first,
    each repeated sub-expression once (symbolic.fused). s is a number (+1 or -1)."""
    B_pivot_x = p['B_pivot_x']
    B_pivot_z = p['B_pivot_z']
    C_centre_x = p['C_centre_x']
    C_centre_y = p['C_centre_y']
    O_table_x = p['O_table_x']
    O_table_y = p['O_table_y']
    O_table_z = p['O_table_z']
    T_tip_x = p['T_tip_x']
    T_tip_y = p['T_tip_y']
    T_tip_z = p['T_tip_z']
    k0 = ((-B_pivot_x) + C_centre_x)
    k1 = (B_pivot_x - T_tip_x)
    k2 = ((-C_centre_x) + O_table_x)
    k3 = (B_pivot_z - T_tip_z)
    k4 = (C_centre_y - O_table_y)
    k5 = (C_centre_y - T_tip_y)
    k6 = ((-C_centre_y) + O_table_y)
    k7 = ((-B_pivot_z) + O_table_z)
    k8 = ((-B_pivot_x) + T_tip_x)
    t0, t1, t2, t3, t4 = work[:5]
    X = out['X']
    Y = out['Y']
    Z = out['Z']
    B = out['B']
    C = out['C']
    # h = sqrt(dx**2 + dy**2)
    multiply(dx, dx, out=t0)
    multiply(dy, dy, out=t1)
    add(t0, t1, out=t0)
    sqrt(t0, out=t0)
    # cB = dz
    # sB = h*s
    multiply(t0, s, out=t1)
    # B = arctan2(sB, cB)
    arctan2(t1, dz, out=B)
    # cC = dx*s/h
    multiply(dx, s, out=t2)
    divide(t2, t0, out=t2)
    # sC = -dy*s/h
    negative(dy, out=t3)
    multiply(t3, s, out=t3)
    divide(t3, t0, out=t3)
    # C = arctan2(sC, cC)
    arctan2(t3, t2, out=C)
    # X = -B_pivot_x + C_centre_x + cB*(B_pivot_x - T_tip_x) + cC*(-C_centre_x + O_table_x + px) + sB*(B_pivot_z - T_tip_z) + sC*(C_centre_y - O_table_y - py)
    multiply(dz, k1, out=X)
    add(k0, X, out=X)
    add(k2, px, out=t0)
    multiply(t2, t0, out=t4)
    add(X, t4, out=X)
    multiply(t1, k3, out=t4)
    add(X, t4, out=X)
    subtract(k4, py, out=t4)
    multiply(t3, t4, out=t4)
    add(X, t4, out=X)
    # Y = C_centre_y - T_tip_y + cC*(-C_centre_y + O_table_y + py) + sC*(-C_centre_x + O_table_x + px)
    add(k6, py, out=Y)
    multiply(t2, Y, out=Y)
    add(k5, Y, out=Y)
    multiply(t3, t0, out=t3)
    add(Y, t3, out=Y)
    # Z = -B_pivot_z + O_table_z + cB*(B_pivot_z - T_tip_z) + pz + sB*(-B_pivot_x + T_tip_x)
    multiply(dz, k3, out=Z)
    add(k7, Z, out=Z)
    add(Z, pz, out=Z)
    multiply(t1, k8, out=t1)
    add(Z, t1, out=Z)

from math import cos as mcos, sin as msin, sqrt as msqrt  # noqa: E402 (the one-pose forms)


#: the checked axes inverse_one() returns, in this order
ONE_OUTPUTS = ('X', 'Y', 'Z', 'B', 'C')


def inverse_one(p, px, py, pz, dx, dy, dz, s):
    """inverse() on Python floats: the checked axes of branch s as a tuple (ONE_OUTPUTS);
    p the values of PARAMETERS in their order."""
    (B_pivot_x, B_pivot_z, C_centre_x, C_centre_y, O_table_x, O_table_y, O_table_z, T_tip_x, T_tip_y, T_tip_z) = p
    h = msqrt(dx*dx + dy*dy)
    cB = dz
    sB = h*s
    B = arctan2(sB, cB)
    cC = dx*s/h
    sC = -dy*s/h
    C = arctan2(sC, cC)
    X = -B_pivot_x + C_centre_x + cB*(B_pivot_x - T_tip_x) + cC*(-C_centre_x + O_table_x + px) + sB*(B_pivot_z - T_tip_z) + sC*(C_centre_y - O_table_y - py)
    Y = C_centre_y - T_tip_y + cC*(-C_centre_y + O_table_y + py) + sC*(-C_centre_x + O_table_x + px)
    Z = -B_pivot_z + O_table_z + cB*(B_pivot_z - T_tip_z) + pz + sB*(-B_pivot_x + T_tip_x)
    return (X, Y, Z, B, C)


#: the one-pose residual check: the joint values it takes (q, in this order), and the hash
#: of its program (drillrivet.runtime.residual_one.program_key) the runtime compares
RESIDUAL_INPUTS = ('X', 'Y', 'Z', 'B', 'C')
RESIDUAL_KEY = '8e22e362c90f2282'


def residual_one(k, q, px, py, pz, dx, dy, dz):
    """The forward kinematics of joint values q against the target (P, O): position and
    direction residual squared (then the opposed tool's), then each column's height error;
    k the geometry (drillrivet.runtime.residual_one.constants)."""
    (k0, k1, k2, k3, k4, k5, k6, k7, k8, k9, k10, k11, k12) = k
    (v0, v1, v2, v3, v4) = q
    c3 = mcos(v3)
    s3 = msin(v3)
    a0 = k2 - k6
    a1 = k0 - k7
    a2 = k6 + (a0*c3 - a1*s3)
    a3 = k7 + (a0*s3 + a1*c3)
    a4 = c3*k5 - k3*s3
    a5 = c3*k3 + k5*s3
    a6 = a2 + v2
    a7 = k1 + v1
    a8 = a3 + v0
    c4 = mcos(v4)
    s4 = msin(v4)
    a9 = a8 - k8
    a10 = a7 - k9
    a11 = k8 + (a10*s4 + a9*c4)
    a12 = k9 + (a10*c4 - a9*s4)
    a13 = a5*c4 + k4*s4
    a14 = -a5*s4 + c4*k4
    a15 = -px + (a11 - k10)
    a16 = -py + (a12 - k11)
    a17 = -pz + (a6 - k12)
    a18 = a13 - dx
    a19 = a14 - dy
    a20 = a4 - dz
    a21 = a17*a17 + (a15*a15 + a16*a16)
    a22 = a20*a20 + (a18*a18 + a19*a19)
    return (a21, a22)


def compatibility(p):
    """Residuals (mm) the geometry must make zero (the opposed tool's tip on the tool axis)."""
    return []
