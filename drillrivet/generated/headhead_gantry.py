# drillrivet generated module: sha256=c9a3c5a695e99ce02a8ac919564a1f5b97e96e3945fe234afa807665b61b154e codegen=4
"""GENERATED FILE - do not edit. Written by `python -m drillrivet.symbolic.codegen`
from the sympy derivation in drillrivet.symbolic.derive (sympy 1.14.0); a test
regenerates it and fails if this file is stale.

Closed-form inverse kinematics of the machine 'headhead-gantry', in algebraic form: the cosine and sine
of each derived angle atan2(y, x) are x/r and y/r (simplified for a unit normal), so no
trigonometric function is evaluated but the atan2 of the reported angles. Target point
(px, py, pz) [mm] and unit direction (dx, dy, dz) in the work frame; branch s = +1 (principal
root of subproblem 2) or s = -1 (the other root).
Angles in radians, lengths in mm. All arguments may be numpy arrays (broadcast).
Geometry comes in `p`, a mapping of the parameter names below (Machine.flat_parameters()).

Decomposition chosen by the engine:
* direction: both revolute joints in the tool chain: R(A) u = R(-w_C, C) O, subproblem 2 with k1 = w_A, k2 = -w_C; two roots s = +-1; degenerate where O is parallel to ±z (C turns freely)
* position: linear in X, Y, Z (symbolic solve, regular)
"""

from numpy import add, arctan2, copyto, cos, divide, multiply, negative, sin, sqrt, subtract

#: the machine this module was derived for, and the structure (joint types, axes, chains, tool
#: and opposed axes, locked joints, supports) it is valid for
MACHINE = 'headhead-gantry'
STRUCTURE = {'joints': {'A': ('revolute', (1, 0, 0), 'A_pivot'),
            'C': ('revolute', (0, 0, 1), 'C_axis'),
            'X': ('prismatic', (1, 0, 0), None),
            'Y': ('prismatic', (0, 1, 0), None),
            'Z': ('prismatic', (0, 0, 1), None)},
 'parameters': ('A_pivot_x',
                'A_pivot_y',
                'A_pivot_z',
                'C_axis_x',
                'C_axis_y',
                'C_axis_z',
                'O_table_x',
                'O_table_y',
                'O_table_z',
                'T_tip_x',
                'T_tip_y',
                'T_tip_z'),
 'tool_axis': (0, 0, 1),
 'tool_chain': ('X', 'Y', 'Z', 'C', 'A'),
 'work_chain': ()}
STRUCTURE_KEY = '79ad9e361b4f6a09'
CODEGEN_VERSION = 4

#: geometry parameters used below (mm)
PARAMETERS = ('A_pivot_y',
 'A_pivot_z',
 'C_axis_x',
 'C_axis_y',
 'O_table_x',
 'O_table_y',
 'O_table_z',
 'T_tip_x',
 'T_tip_y',
 'T_tip_z')

#: derived variables, in the order they are computed
VARIABLES = ('h', 'cA', 'sA', 'A', 'cC', 'sC', 'C', 'X', 'Y', 'Z')

#: the joints and columns inverse() assigns (the runtime's outputs)
OUTPUTS = ('A', 'C', 'X', 'Y', 'Z')

#: at a singular direction (O parallel to FREE_VECTOR, work frame) FREE_AXIS turns freely:
#: inverse_singular() takes its value
FREE_AXIS = 'C'
FREE_VECTOR = (0.0, 0.0, -1.0)
#: the signs sigma for which O = sigma * FREE_VECTOR can be reached at all
FREE_REACHABLE = (1, -1)

#: every denominator of the formulas below, with its verdict: non-zero on the reachable
#: directions, or the singular set where it vanishes (symbolic.codegen.denominators)
DENOMINATORS = (('h',
  'singular set: h = 0, the two roots of subproblem 2 coincide (the edge of the reachable '
  'directions, and O parallel to FREE_VECTOR where that is reachable)'),)

def inverse(p, px, py, pz, dx, dy, dz, s):
    """Every derived variable of branch s, as a dict (mm, rad)."""
    A_pivot_y = p['A_pivot_y']
    A_pivot_z = p['A_pivot_z']
    C_axis_x = p['C_axis_x']
    C_axis_y = p['C_axis_y']
    O_table_x = p['O_table_x']
    O_table_y = p['O_table_y']
    O_table_z = p['O_table_z']
    T_tip_x = p['T_tip_x']
    T_tip_y = p['T_tip_y']
    T_tip_z = p['T_tip_z']
    h = sqrt(dx**2 + dy**2)
    cA = dz
    sA = -h*s
    A = arctan2(sA, cA)
    cC = dy*s/h
    sC = -dx*s/h
    C = arctan2(sC, cC)
    X = -C_axis_x + O_table_x - cA*sC*(A_pivot_y - T_tip_y) + cC*(C_axis_x - T_tip_x) + px + sA*sC*(A_pivot_z - T_tip_z) + sC*(A_pivot_y - C_axis_y)
    Y = -C_axis_y + O_table_y + cA*cC*(A_pivot_y - T_tip_y) - cC*sA*(A_pivot_z - T_tip_z) + cC*(-A_pivot_y + C_axis_y) + py + sC*(C_axis_x - T_tip_x)
    Z = -A_pivot_z + O_table_z + cA*(A_pivot_z - T_tip_z) + pz + sA*(A_pivot_y - T_tip_y)
    return {'h': h, 'cA': cA, 'sA': sA, 'A': A, 'cC': cC, 'sC': sC, 'C': C, 'X': X, 'Y': Y, 'Z': Z}


def inverse_singular(p, px, py, pz, dx, dy, dz, free):
    """The solution at a singular direction (O parallel to FREE_VECTOR): C = free,
    A by subproblem 1 (trigonometric form; both roots coincide)."""
    A_pivot_y = p['A_pivot_y']
    A_pivot_z = p['A_pivot_z']
    C_axis_x = p['C_axis_x']
    C_axis_y = p['C_axis_y']
    O_table_x = p['O_table_x']
    O_table_y = p['O_table_y']
    O_table_z = p['O_table_z']
    T_tip_x = p['T_tip_x']
    T_tip_y = p['T_tip_y']
    T_tip_z = p['T_tip_z']
    C = free
    A = arctan2(dx*sin(free) - dy*cos(free), dz)
    X = -C_axis_x + O_table_x + px + (A_pivot_y - C_axis_y)*sin(C) - (A_pivot_y - T_tip_y)*sin(C)*cos(A) + (A_pivot_z - T_tip_z)*sin(A)*sin(C) + (C_axis_x - T_tip_x)*cos(C)
    Y = -C_axis_y + O_table_y + py + (-A_pivot_y + C_axis_y)*cos(C) + (A_pivot_y - T_tip_y)*cos(A)*cos(C) - (A_pivot_z - T_tip_z)*sin(A)*cos(C) + (C_axis_x - T_tip_x)*sin(C)
    Z = -A_pivot_z + O_table_z + pz + (A_pivot_y - T_tip_y)*sin(A) + (A_pivot_z - T_tip_z)*cos(A)
    return {'C': C, 'A': A, 'X': X, 'Y': Y, 'Z': Z}


#: what inverse_into() writes (out[name] for each), the outputs it copies from another
#: variable (A1 = A2: the same doubles), and the work buffers it needs
INTO_OUTPUTS = ('X', 'Y', 'Z', 'C', 'A')
INTO_ALIASES = {}
WORK_BUFFERS = 4


def inverse_into(p, px, py, pz, dx, dy, dz, s, out, work):
    """inverse() in three-address form, bit for bit: the same operations in the same order on
    the same doubles, each numpy operation writing into a buffer (out[name] for INTO_OUTPUTS,
    work[:WORK_BUFFERS] for the rest; arrays of one length), scalar sub-expressions first,
    each repeated sub-expression once (symbolic.fused). s is a number (+1 or -1)."""
    A_pivot_y = p['A_pivot_y']
    A_pivot_z = p['A_pivot_z']
    C_axis_x = p['C_axis_x']
    C_axis_y = p['C_axis_y']
    O_table_x = p['O_table_x']
    O_table_y = p['O_table_y']
    O_table_z = p['O_table_z']
    T_tip_x = p['T_tip_x']
    T_tip_y = p['T_tip_y']
    T_tip_z = p['T_tip_z']
    k0 = ((-C_axis_x) + O_table_x)
    k1 = (A_pivot_y - T_tip_y)
    k2 = (C_axis_x - T_tip_x)
    k3 = (A_pivot_z - T_tip_z)
    k4 = (A_pivot_y - C_axis_y)
    k5 = ((-C_axis_y) + O_table_y)
    k6 = ((-A_pivot_y) + C_axis_y)
    k7 = ((-A_pivot_z) + O_table_z)
    t0, t1, t2, t3 = work[:4]
    X = out['X']
    Y = out['Y']
    Z = out['Z']
    C = out['C']
    A = out['A']
    # h = sqrt(dx**2 + dy**2)
    multiply(dx, dx, out=t0)
    multiply(dy, dy, out=t1)
    add(t0, t1, out=t0)
    sqrt(t0, out=t0)
    # cA = dz
    # sA = -h*s
    negative(t0, out=t1)
    multiply(t1, s, out=t1)
    # A = arctan2(sA, cA)
    arctan2(t1, dz, out=A)
    # cC = dy*s/h
    multiply(dy, s, out=t2)
    divide(t2, t0, out=t2)
    # sC = -dx*s/h
    negative(dx, out=t3)
    multiply(t3, s, out=t3)
    divide(t3, t0, out=t3)
    # C = arctan2(sC, cC)
    arctan2(t3, t2, out=C)
    # X = -C_axis_x + O_table_x - cA*sC*(A_pivot_y - T_tip_y) + cC*(C_axis_x - T_tip_x) + px + sA*sC*(A_pivot_z - T_tip_z) + sC*(A_pivot_y - C_axis_y)
    multiply(dz, t3, out=X)
    multiply(X, k1, out=X)
    subtract(k0, X, out=X)
    multiply(t2, k2, out=t0)
    add(X, t0, out=X)
    add(X, px, out=X)
    multiply(t1, t3, out=t0)
    multiply(t0, k3, out=t0)
    add(X, t0, out=X)
    multiply(t3, k4, out=t0)
    add(X, t0, out=X)
    # Y = -C_axis_y + O_table_y + cA*cC*(A_pivot_y - T_tip_y) - cC*sA*(A_pivot_z - T_tip_z) + cC*(-A_pivot_y + C_axis_y) + py + sC*(C_axis_x - T_tip_x)
    multiply(dz, t2, out=Y)
    multiply(Y, k1, out=Y)
    add(k5, Y, out=Y)
    multiply(t2, t1, out=t0)
    multiply(t0, k3, out=t0)
    subtract(Y, t0, out=Y)
    multiply(t2, k6, out=t2)
    add(Y, t2, out=Y)
    add(Y, py, out=Y)
    multiply(t3, k2, out=t3)
    add(Y, t3, out=Y)
    # Z = -A_pivot_z + O_table_z + cA*(A_pivot_z - T_tip_z) + pz + sA*(A_pivot_y - T_tip_y)
    multiply(dz, k3, out=Z)
    add(k7, Z, out=Z)
    add(Z, pz, out=Z)
    multiply(t1, k1, out=t1)
    add(Z, t1, out=Z)


def compatibility(p):
    """Residuals (mm) the geometry must make zero (the opposed tool's tip on the tool axis)."""
    return []
