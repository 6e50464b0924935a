"""Write a six-axis robot's derived program into a numpy module (every branch; a batch form and
a single-pose form on Python floats), sealed with the hash header of
:func:`drillrivet.symbolic.codegen.seal` and checked by the runtime's ``check_source`` (robot
profile) before it is written; the shipped robots' sha256 in ``robot_index.SHA256``.

    python -m drillrivet.symbolic.families.codegen6r            # (re)write the shipped robots' modules
    python -m drillrivet.symbolic.families.codegen6r --check    # exit 1 if one is stale
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from pprint import pformat

import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from drillrivet.runtime.robot_modules import ROBOT_CODEGEN_VERSION
from drillrivet.symbolic.families.codegen6r_one import (ALGEBRAIC_LEVEL, CosG, Hyp0, InvZ,  # noqa: F401 (re-exported)
                                                      IsZero, SinG, _plan, _render_one, _ScalarPrinter)
from drillrivet.symbolic.families.sixr import (FREE_TOL, LS_TOL, POSE_R, POSE_T, SG, SING_TOL, RobotDerivation,  # noqa: F401
                                               Where, derive_robot)

__all__ = ["render_robot", "generate_robot", "robot_module", "write_shipped_robots", "ROBOT_CODEGEN_VERSION"]

COMMAND = "python -m drillrivet.symbolic.families.codegen6r"


class _Printer(NumPyPrinter):
    def __init__(self):
        super().__init__({"fully_qualified_modules": False, "allow_unknown_functions": False})

    def _print_Sqrt0(self, e):
        return f"sqrt(maximum({self._print(e.args[0])}, 0.0))"

    def _print_Where(self, e):
        return f"where({self._print(e.args[0])}, {self._print(e.args[1])}, {self._print(e.args[2])})"

    def _print_Hyp0(self, e):
        x, y = (self._print(a) for a in e.args)
        return f"sqrt({x}*{x} + {y}*{y})"

    def _print_IsZero(self, e):
        return f"{self._print(e.args[0])} == 0"

    def _print_InvZ(self, e):
        return f"1/({self._print(e.args[0])} + {self._print(e.args[1])})"


_HEADER = '''"""GENERATED FILE - do not edit. Written by `{command}`
from the sympy derivation in drillrivet.symbolic.families.sixr (sympy {sympy_version}); a test
regenerates it and fails if this file is stale.

Closed-form inverse kinematics of the robot {name_doc}, family {family_doc}:
{summary}

{decomposition}

inverse_all(p, R, t): R (3, 3) or (N, 3, 3) the tool frame in the base, t (3,) or (N, 3) mm;
p the geometry (Robot.canonical().flat_parameters()). Returns Q (8, 6) / (N, 8, 6) rad, one row
per branch of BRANCHES (NaN never: a branch without an exact solution carries its least-squares
answer and LS True), LS (8,) / (N, 8) and SING (8,) / (N, 8): at or near the wrist singularity
({sing_joint} set to 0 at it; {sing_sum} is what is determined). inverse_one(p, R, t): one pose
in Python floats as lists, the same values (every branch unrolled; what comes before a root sign's first
use is computed once). The cosine and sine of a derived angle atan2(y, x) are x / r and y / r.

Singular sets:
{singular}
"""

from math import atan2, cos as mcos, sin as msin

from numpy import (arctan2, asarray, bool_, cos, empty, float64, fromiter, maximum, ndim, reshape, shape, sin, sqrt,
                   where)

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
'''


def _numpy_lines(d: RobotDerivation) -> list[str]:
    pr = _Printer()
    out = []
    for it in _plan(d, "numpy"):
        if it[0] == "ls":
            out.append(f"    {it[1]} = {it[2]} < -LS_TOL * {pr.doprint(it[3])}")
        elif it[0] == "sing":
            out.append(f"    sing = {it[1]} < SING_TOL")
            out.append(f"    free = {it[1]} < FREE_TOL")
        else:
            out.append(f"    {it[0]} = {pr.doprint(it[1])}")
    return out


def render_robot(d: RobotDerivation) -> str:
    """The sealed text of the robot's module (the hash header of symbolic.codegen.seal; the
    printed text checked by the runtime's check_source, robot profile)."""
    from drillrivet.runtime.modules import check_source
    from drillrivet.symbolic.codegen import doc_text, seal

    r = d.robot
    prog = d.program
    sing_joint = "q4" if d.family.startswith("spherical") else "q6"
    out = [_HEADER.format(
        command=COMMAND, sympy_version=sp.__version__, name=r.name, family=d.family,
        name_doc=doc_text(repr(r.name)), family_doc=doc_text(repr(d.family)), summary=doc_text(d.summary),
        decomposition="\n".join(f"* {doc_text(line)}" for line in d.decomposition),
        sing_joint=sing_joint, sing_sum="q4 + q6" if sing_joint == "q4" else "q2 + q3 + q4 + q6 about parallel axes",
        singular="\n".join(f"* {doc_text(s)}" for s in d.singular),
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
        out.append(f"    {s} = reshape(SIGNS, {tuple(2 if k == i else 1 for k in range(3))})")
    for name in d.parameters:
        out.append(f"    {name} = p[{name!r}]")
    out += _numpy_lines(d)
    ls_names = [name for name, _, _ in prog.ls_flags]
    n = len(d.branches)
    out.append("    tree = (shape(R)[0], 2, 2, 2)")
    out.append("    Q = empty(tree + (6,))")
    out += [f"    Q[..., {i - 1}] = q{i}" for i in range(1, 7)]
    out.append(f"    Q = reshape(Q, (-1, {n}, 6))")
    out.append("    LS = empty(tree, dtype=bool_)")
    out.append("    LS[...] = " + " | ".join(ls_names))
    out.append(f"    LS = reshape(LS, (-1, {n}))")
    out.append("    SING = empty(tree, dtype=bool_)")
    out.append("    SING[...] = sing")
    out.append(f"    SING = reshape(SING, (-1, {n}))")
    out.append("    if single:")
    out.append("        return Q[0], LS[0], SING[0]")
    out.append("    return Q, LS, SING")
    out += _render_one(d)
    body = "\n".join(out) + "\n"
    check_source(body, f"<generated module of robot {r.name!r}>", "robot")     # the printer's output, checked
    return seal(body, ROBOT_CODEGEN_VERSION)


def _render_index(entries: dict, hashes: dict | None = None) -> str:
    from drillrivet.symbolic.codegen_write import sha256_lines

    lines = ['"""Generated closed-form modules of the shipped robots (GENERATED index - do not edit;',
             f'written by `{COMMAND}`). Structure key -> ((module, robot, family), ...): robots of',
             'one structure share a derivation; each shipped robot has its own module. Module -> sha256',
             '(the runtime checks a committed module against it before importing it)."""', "",
             "ROBOT_MODULES = {"]
    for key, val in sorted(entries.items(), key=lambda kv: kv[1]):
        lines.append(f"    {key!r}: {tuple(sorted(val))!r},")
    lines.append("}")
    return "\n".join(lines + sha256_lines(hashes)) + "\n"


def module_file_name(robot) -> str:
    from drillrivet.runtime.robot_modules import robot_module_name
    return robot_module_name(robot)


def generate_robot(robot, out: Path | None = None, derivation: RobotDerivation | None = None):
    """Derive a robot and write its module (default: into the cache, through sec's writer of
    symbolic.codegen: the directory checked and made 0700, a link or odd file there replaced,
    mode 0644); returns (path, derivation)."""
    from drillrivet.runtime.robot_modules import robot_cache_file
    from drillrivet.symbolic.codegen import _write

    d = derivation or derive_robot(robot)
    text = render_robot(d)
    path = Path(out) if out is not None else robot_cache_file(robot)
    _write(path, text, cached=out is None)
    return path, d


def robot_module(robot):
    """The robot's verified module, derived first if there is none in the cache; a damaged
    cached one (:class:`~drillrivet.foundation.errors.CacheIntegrityError`) is never imported: derived
    again once, with a message on stderr. An unsafe cache directory is refused
    (:class:`~drillrivet.foundation.errors.CacheSecurityError`), nothing written."""
    from drillrivet.foundation.errors import CacheIntegrityError, NotDerivedError
    from drillrivet.runtime import robot_modules

    try:
        return robot_modules.find_robot_module(robot)
    except CacheIntegrityError as exc:
        print(f"drillrivet: {exc}; deriving it again", file=sys.stderr)
    except NotDerivedError:
        pass
    path, _ = generate_robot(robot)
    robot_modules._LOADED.pop(path, None)
    return robot_modules.find_robot_module(robot)


def _generated_dir() -> Path:
    from importlib import resources
    return Path(str(resources.files("drillrivet.generated")))


def shipped_texts() -> dict[Path, str]:
    from drillrivet.models.robot import load_robot, shipped_robots
    out_dir = _generated_dir()
    import hashlib

    files, entries, hashes = {}, {}, {}
    for name in shipped_robots():
        r = load_robot(name)
        d = derive_robot(r)
        mod = module_file_name(r)
        entries.setdefault(r.canonical().structure_key(), []).append((mod, r.name, d.family))
        text = render_robot(d)
        files[out_dir / f"{mod}.py"] = text
        hashes[mod] = hashlib.sha256(text.encode("utf-8")).hexdigest()
    files[out_dir / "robot_index.py"] = _render_index(entries, hashes)
    return files


def write_shipped_robots(check: bool = False) -> int:
    files = shipped_texts()
    stale = [p for p, t in files.items() if (p.read_text() if p.exists() else "") != t]
    if check:
        for p in stale:
            print(f"{p} is stale: run `{COMMAND}`", file=sys.stderr)
        return 1 if stale else 0
    from drillrivet.symbolic.codegen import _write
    for p in stale:
        _write(p, files[p])
    print(f"wrote {len(stale)} of {len(files)} generated robot files")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog=COMMAND, description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    return write_shipped_robots(check=args.check)


if __name__ == "__main__":
    sys.exit(main())
