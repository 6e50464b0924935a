"""Write a six-axis robot's derived program into a numpy module (every branch, single pose and
batch in one function).

    python -m drillrivet.symbolic.families.codegen6r            # (re)write the shipped robots' modules
    python -m drillrivet.symbolic.families.codegen6r --check    # exit 1 if one is stale
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from pprint import pformat

import sympy as sp
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter

from drillrivet.runtime.robot_modules import ROBOT_CODEGEN_VERSION
from drillrivet.symbolic.families.sixr import (FREE_TOL, LS_TOL, POSE_R, POSE_T, SG, SING_TOL, RobotDerivation,
                                               derive_robot)

__all__ = ["render_robot", "generate_robot", "write_shipped_robots", "ROBOT_CODEGEN_VERSION"]

COMMAND = "python -m drillrivet.symbolic.families.codegen6r"


class _Printer(NumPyPrinter):
    def __init__(self):
        super().__init__({"fully_qualified_modules": False, "allow_unknown_functions": False})

    def _print_Sqrt0(self, e):
        return f"sqrt(maximum({self._print(e.args[0])}, 0.0))"

    def _print_Where(self, e):
        return f"where({self._print(e.args[0])}, {self._print(e.args[1])}, {self._print(e.args[2])})"


_HEADER = '''"""GENERATED FILE - do not edit. Written by `{command}`
from the sympy derivation in drillrivet.symbolic.families.sixr (sympy {sympy_version}); a test
regenerates it and fails if this file is stale.

Closed-form inverse kinematics of the robot {name!r}, family {family!r}:
{summary}

{decomposition}

inverse_all(p, R, t): R (3, 3) or (N, 3, 3) the tool frame in the base, t (3,) or (N, 3) mm;
p the geometry (Robot.canonical().flat_parameters()). Returns Q (8, 6) / (N, 8, 6) rad, one row
per branch of BRANCHES (NaN never: a branch without an exact solution carries its least-squares
answer and LS True), LS (8,) / (N, 8) and SING (8,) / (N, 8): at or near the wrist singularity
({sing_joint} set to 0 at it; {sing_sum} is what is determined).

Singular sets:
{singular}
"""

from math import atan2, cos as _cos, sin as _sin, sqrt as _sqrt

from numpy import arctan2, asarray, broadcast_to, cos, float64, maximum, sin, sqrt, stack, where

MACHINE = {name!r}
FAMILY = {family!r}
STRUCTURE = {structure}
STRUCTURE_KEY = {key!r}
CODEGEN_VERSION = {version}
JOINTS = {joints!r}
DECOMPOSITION = {summary!r}

#: geometry parameters read from p
PARAMETERS = {parameters}

#: root signs (sg1, sg2, sg3) of each branch, in the order of Q's rows; the signs choose the roots
#: of the decomposition's three two-root subproblems in the order printed above
BRANCHES = {branches}
BRANCH_LABELS = {labels}

#: a discriminant below -LS_TOL * its scale is negative (least squares); the wrist is flagged
#: singular where its squared sine is below SING_TOL, and the free joint set to 0 below FREE_TOL
LS_TOL = {ls_tol!r}
SING_TOL = {sing_tol!r}
FREE_TOL = {free_tol!r}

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
'''


def render_robot(d: RobotDerivation) -> str:
    pr = _Printer()
    r = d.robot
    prog = d.program
    sing_joint = "q4" if d.family.startswith("spherical") else "q6"
    out = [_HEADER.format(
        command=COMMAND, sympy_version=sp.__version__, name=r.name, family=d.family, summary=d.summary,
        decomposition="\n".join(f"* {line}" for line in d.decomposition),
        sing_joint=sing_joint, sing_sum="q4 + q6" if sing_joint == "q4" else "q2 + q3 + q4 + q6 about parallel axes",
        singular="\n".join(f"* {s}" for s in d.singular),
        structure=pformat(r.structure(), width=92, sort_dicts=True), key=r.structure_key(),
        version=ROBOT_CODEGEN_VERSION, joints=tuple(r.joints), parameters=pformat(d.parameters, width=92),
        branches=pformat(d.branches, width=92), labels=pformat(d.labels, width=92),
        ls_tol=LS_TOL, sing_tol=SING_TOL, free_tol=FREE_TOL)]
    for i in range(3):
        for j in range(3):
            out.append(f"    {POSE_R[i, j]} = R[:, {i}, {j}, None, None, None]")
    for i, s in enumerate(POSE_T):
        out.append(f"    {s} = t[:, {i}, None, None, None]")
    for i, s in enumerate(SG):
        out.append(f"    {s} = _SG{i + 1}")
    for name in d.parameters:
        out.append(f"    {name} = p[{name!r}]")
    ls_after = {str(disc): (name, scale) for name, disc, scale in prog.ls_flags}
    sing_after = {str(e): name for name, e in prog.sing_flags}
    for sym, e in prog.assignments:
        out.append(f"    {sym} = {pr.doprint(e)}")
        if str(sym) in ls_after:
            name, scale = ls_after[str(sym)]
            out.append(f"    {name} = {sym} < -LS_TOL * {pr.doprint(scale)}")
        if str(sym) in sing_after:
            out.append(f"    {sing_after[str(sym)]} = {sym} < SING_TOL")
            out.append(f"    free = {sym} < FREE_TOL")
    ls_names = [name for name, _, _ in prog.ls_flags]
    out.append("    shape = (R.shape[0], 2, 2, 2)")
    out.append("    Q = stack([" + ", ".join(f"broadcast_to(q{i}, shape)" for i in range(1, 7))
               + f"], axis=-1).reshape(-1, {len(d.branches)}, 6)")
    out.append("    LS = broadcast_to(" + " | ".join(ls_names) + f", shape).reshape(-1, {len(d.branches)})")
    out.append(f"    SING = broadcast_to(sing, shape).reshape(-1, {len(d.branches)})")
    out.append("    if single:")
    out.append("        return Q[0], LS[0], SING[0]")
    out.append("    return Q, LS, SING")
    out += _render_one(d)
    return "\n".join(out) + "\n"


class _ScalarPrinter(PythonCodePrinter):
    def __init__(self):
        super().__init__({"fully_qualified_modules": False})

    def _print_Sqrt0(self, e):
        return f"_sqrt(max({self._print(e.args[0])}, 0.0))"

    def _print_Where(self, e):
        return f"({self._print(e.args[1])} if {self._print(e.args[0])} else {self._print(e.args[2])})"

    def doprint(self, expr, *args, **kwargs):     # the math module's functions, imported as _cos, ...
        text = super().doprint(expr, *args, **kwargs).replace("math.", "")
        return re.sub(r"(?<![\w.])(cos|sin|sqrt)\(", r"_\1(", text)


def _render_one(d: RobotDerivation) -> list[str]:
    """inverse_one(p, R, t): one pose in Python floats (math), the branches as nested loops over
    the three root signs (what comes before a sign's first use is computed once)."""
    pr = _ScalarPrinter()
    prog = d.program
    ls_after = {str(disc): (name, scale) for name, disc, scale in prog.ls_flags}
    sing_after = {str(e): name for name, e in prog.sing_flags}
    out = ["\n\ndef inverse_one(p, R, t):",
           '    """One pose in Python floats: (Q (8, 6), LS (8,), SING (8,)) as inverse_all gives them."""',
           "    (R00, R01, R02), (R10, R11, R12), (R20, R21, R22) = (tuple(map(float, row)) for row in R)",
           "    tx, ty, tz = map(float, t)"]
    out += [f"    {name} = p[{name!r}]" for name in d.parameters]
    out += ["    Q, LS, SING = [], [], []"]
    depth, opened = 1, 0
    ls_names = [name for name, _, _ in prog.ls_flags]
    for sym, e in prog.assignments:
        names = {str(x) for x in e.free_symbols}
        needed = max([k for k in (1, 2, 3) if f"sg{k}" in names], default=0)
        while opened < needed:
            opened += 1
            out.append("    " * depth + f"for sg{opened} in (1.0, -1.0):")
            depth += 1
        ind = "    " * depth
        out.append(f"{ind}{sym} = {pr.doprint(e)}")
        if str(sym) in ls_after:
            name, scale = ls_after[str(sym)]
            out.append(f"{ind}{name} = {sym} < -LS_TOL * {pr.doprint(scale)}")
        if str(sym) in sing_after:
            out.append(f"{ind}{sing_after[str(sym)]} = {sym} < SING_TOL")
            out.append(f"{ind}free = {sym} < FREE_TOL")
    while opened < 3:
        opened += 1
        out.append("    " * depth + f"for sg{opened} in (1.0, -1.0):")
        depth += 1
    ind = "    " * depth
    out.append(f"{ind}Q.append((q1, q2, q3, q4, q5, q6))")
    out.append(f"{ind}LS.append({' or '.join(ls_names)})")
    out.append(f"{ind}SING.append(sing)")
    out.append("    return asarray(Q), asarray(LS), asarray(SING)")
    return out


def _render_index(entries: dict) -> str:
    lines = ['"""Generated closed-form modules of the shipped robots (GENERATED index - do not edit;',
             f'written by `{COMMAND}`). Structure key -> ((module, robot, family), ...): robots of',
             'one structure share a derivation; each shipped robot has its own module."""', "",
             "ROBOT_MODULES = {"]
    for key, val in sorted(entries.items(), key=lambda kv: kv[1]):
        lines.append(f"    {key!r}: {tuple(sorted(val))!r},")
    lines.append("}")
    return "\n".join(lines) + "\n"


def module_file_name(robot) -> str:
    from drillrivet.runtime.robot_modules import robot_module_name
    return robot_module_name(robot)


def generate_robot(robot, out: Path | None = None, derivation: RobotDerivation | None = None):
    """Derive a robot and write its module (default: into the cache); returns (path, derivation)."""
    from drillrivet.io import write_atomic
    from drillrivet.runtime.robot_modules import robot_cache_file

    d = derivation or derive_robot(robot)
    text = render_robot(d)
    path = Path(out) if out is not None else robot_cache_file(robot)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(str(path), lambda fh: fh.write(text))
    return path, d


def _generated_dir() -> Path:
    from importlib import resources
    return Path(str(resources.files("drillrivet.generated")))


def shipped_texts() -> dict[Path, str]:
    from drillrivet.models.robot import load_robot, shipped_robots
    out_dir = _generated_dir()
    files, entries = {}, {}
    for name in shipped_robots():
        r = load_robot(name)
        d = derive_robot(r)
        mod = module_file_name(r)
        entries.setdefault(r.canonical().structure_key(), []).append((mod, r.name, d.family))
        files[out_dir / f"{mod}.py"] = render_robot(d)
    files[out_dir / "robot_index.py"] = _render_index(entries)
    return files


def write_shipped_robots(check: bool = False) -> int:
    files = shipped_texts()
    stale = [p for p, t in files.items() if (p.read_text() if p.exists() else "") != t]
    if check:
        for p in stale:
            print(f"{p} is stale: run `{COMMAND}`", file=sys.stderr)
        return 1 if stale else 0
    from drillrivet.io import write_atomic
    for p in stale:
        write_atomic(str(p), lambda fh, t=files[p]: fh.write(t))
    print(f"wrote {len(stale)} of {len(files)} generated robot files")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog=COMMAND, description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    return write_shipped_robots(check=args.check)


if __name__ == "__main__":
    sys.exit(main())
