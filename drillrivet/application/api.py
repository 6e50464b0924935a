"""The public API (application layer): solve, solve_batch, forward and derive for any machine.

A machine is a :class:`~drillrivet.models.machine.Machine`, a description file's path, a
shipped machine's short name ('xyzac', ...) or None (seed 000's gantry). The first use of a
machine without a generated module derives it (sympy, :mod:`drillrivet.symbolic`) into the
cache; afterwards only numpy is used.

Example
-------
>>> sol = solve([-3009.117, 533.120, 522.966], [-0.0077771, -0.310949, 0.950395])
>>> round(sol.axes["X"], 3), sol.branch
(-199.387, 1)
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from drillrivet.io import strict as _strict
from drillrivet.foundation.errors import CacheIntegrityError, NotDerivedError
from drillrivet.models.machine import Machine, resolve_machine
from drillrivet.runtime import fk as _fk
from drillrivet.runtime import modules as _modules
from drillrivet.runtime import batch as _batch
from drillrivet.runtime import solve as _solve
from drillrivet.models.robot import Robot
from drillrivet.runtime import robot as _robot_rt
from drillrivet.runtime.robot import PoseBatchSolution, PoseSolution
from drillrivet.runtime.solve import BatchSolution, Solution

__all__ = ["solve", "solve_batch", "solve_columns", "forward", "kinematics", "derive_machine", "Solution",
           "BatchSolution", "solve_pose", "solve_pose_batch", "resolve_robot", "is_robot", "robot_module",
           "derive_robot", "PoseSolution", "PoseBatchSolution", "solve_drilling",
           "solve_drilling_panel"]

MachineLike = Machine | Path | str | None
#: argument types that cannot be masked arrays (solve's one-target fast check)
_PLAIN = frozenset({list, tuple, np.ndarray})


_NAMED: dict[str, Machine] = {}


def _machine(machine: MachineLike) -> Machine:
    """resolve_machine, a shipped machine's name read once per process (its description is
    package data: the same Machine, so the same Kinematics, on every call)."""
    if type(machine) is str:
        hit = _NAMED.get(machine)
        if hit is not None:
            return hit
        from drillrivet.models.machine import shipped_machines

        m = resolve_machine(machine)
        if machine in shipped_machines():
            _NAMED[machine] = m
        return m
    return resolve_machine(machine)


def derive_machine(machine: MachineLike, *, out: Path | None = None):
    """Derive, prove nothing, and write the machine's module into the cache (or ``out``);
    returns (path, derivation). Imports sympy."""
    from drillrivet.symbolic.codegen import generate

    return generate(resolve_machine(machine), out)


def kinematics(machine: MachineLike) -> _modules.Kinematics:
    """The machine bound to its generated module, derived first if there is none yet."""
    m = resolve_machine(machine)
    try:
        return _modules.kinematics(m)
    except CacheIntegrityError as exc:         # a damaged cached module: never imported, derived again once
        import sys
        print(f"drillrivet: {exc}; deriving it again", file=sys.stderr)
        derive_machine(m)
        _modules._LOADED.pop(_modules.cache_file(m), None)
        return _modules.kinematics(m)
    except NotDerivedError:
        import sys
        import time

        t0 = time.perf_counter()
        print(f"drillrivet: deriving {m.name} (first use) ...", file=sys.stderr, flush=True)
        derive_machine(m)
        print(f"drillrivet: derived {m.name} in {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)
        return _modules.kinematics(m)


def solve(point, normal, machine: MachineLike = None,
          current: Mapping[str, float] | None = None, *, normalize: bool = False) -> Solution:
    """Axis values (mm, degrees) for a target point and unit direction in the work frame (mm).

    ``current``: present axis values (mm, degrees; any subset) for choosing the nearest branch
    and 2 pi-equivalent, kept by the free axis at a singular direction. ``normalize``: accept
    a normal off unit length by up to 1e-3 (normalised, with a NormalizedWarning); by default
    it must be unit within 1e-6.
    """
    if normalize is not False:
        normalize = _strict.flag(normalize, "normalize")
    if type(point) not in _PLAIN:                  # a list, tuple or ndarray is no masked array
        _strict.plain_array(point, "point")
    if type(normal) not in _PLAIN:
        _strict.plain_array(normal, "normal")
    m = machine if type(machine) is Machine else _machine(machine)
    try:
        return _solve.solve(point, normal, m, current, normalize=normalize)
    except NotDerivedError:              # first use, or a damaged cached module: kinematics() derives
        kinematics(m)                    # (and says which), then solve
        return _solve.solve(point, normal, m, current, normalize=normalize)


def solve_batch(points, normals=None, machine: MachineLike = None,
                current: Mapping[str, float] | None = None, *, errors: str = "raise",
                normalize: bool = False, out: BatchSolution | None = None):
    """Vectorised :func:`solve` over N targets ((N, 3) arrays), the same rules, fused
    (:mod:`drillrivet.runtime.batch`). ``errors="mask"``: every target answered, ``ok`` and
    ``failures`` per target. ``points`` may be a DataFrame with columns x, y, z, dx, dy, dz
    (``normals`` omitted): the result is then a DataFrame (``df``'s index) of its other columns
    passed through, the axes, ``branch``, ``singular`` and, with ``errors="mask"``, ``status``.
    ``normalize``: as in :func:`solve`. ``out``: an earlier result of the same machine and N,
    whose arrays are overwritten (no fresh memory for repeated solves).

    A six-axis robot (``machine="irb6640"``, a Robot or a robot file): the poses, as
    :func:`solve_pose_batch` (a DataFrame with columns x, y, z, qw, qx, qy, qz, or rotations and
    positions as the first two arguments)."""
    if machine is not None and is_robot(machine):
        return solve_pose_batch(points, normals, machine, current, errors=errors)
    normalize = _strict.flag(normalize, "normalize")
    if hasattr(points, "columns"):
        _strict.frame_columns(points, _batch.INPUT_COLUMNS)
    _strict.plain_array(points, "points")
    _strict.plain_array(normals, "normals")
    kin = kinematics(machine)
    return _batch.solve_batch(points, normals, kin.machine, current, errors=errors,
                              normalize=normalize, out=out)


def solve_columns(cols, machine: MachineLike = None, current: Mapping[str, float] | None = None, *,
                  errors: str = "raise", start: int = 0, normalize: bool = False) -> BatchSolution:
    """:func:`solve_batch` on six (N,) columns x, y, z, dx, dy, dz (a chunk of a batch file;
    ``start`` is added to the reported indices)."""
    normalize = _strict.flag(normalize, "normalize")
    kin = kinematics(machine)
    return _batch.solve_columns(cols, kin.machine, current, errors=errors, start=start, normalize=normalize)


def forward(machine: MachineLike, q) -> _fk.Pose:
    """Numeric PoE forward kinematics; ``q`` maps joint names to internal values (mm, rad)."""
    return _fk.forward(resolve_machine(machine), q)


# -- six-axis robots ---------------------------------------------------------------------------
def is_robot(machine) -> bool:
    """True if ``machine`` is a robot: a :class:`~drillrivet.models.robot.Robot`, a shipped
    robot's name ('irb6640', 'kr_quantec', 'ur5') or a description file with ``kind: robot``."""
    from drillrivet.models.robot import Robot, shipped_robots

    if isinstance(machine, Robot):
        return True
    if isinstance(machine, str) and machine in shipped_robots():
        return True
    if isinstance(machine, (str, Path)) and str(machine).lower().endswith((".yaml", ".yml")):
        from drillrivet.models.fields import parse_yaml, read_text
        from drillrivet.models.robot import is_robot_description

        try:
            text, src = read_text(machine, "")
            return is_robot_description(parse_yaml(text, src))
        except Exception:       # an unreadable file is for the loader to report
            return False
    return False


def resolve_robot(robot=None):
    """A :class:`~drillrivet.models.robot.Robot` from a Robot, a shipped robot's name, a robot
    description file or None (the IRB 6640)."""
    if type(robot) is Robot:
        return robot
    if type(robot) is str:
        hit = _SHIPPED_ROBOTS.get(robot)
        if hit is not None:
            return hit
    from drillrivet.models.robot import load_robot, shipped_robots

    if isinstance(robot, Robot):
        return robot
    if robot is None or (isinstance(robot, str) and robot in shipped_robots()):
        key = robot or "irb6640"
        hit = _SHIPPED_ROBOTS.get(key)
        if hit is None:
            hit = _SHIPPED_ROBOTS[key] = load_robot(key)     # package data: read once
        return hit
    return load_robot(robot)


_SHIPPED_ROBOTS: dict = {}


def derive_robot(robot, *, out: Path | None = None):
    """Derive, prove and write the robot's module into the cache (or ``out``); imports sympy.
    A robot outside every derivation family is a
    :class:`~drillrivet.foundation.errors.StructureError` giving each family's reason and distance."""
    from drillrivet.models.robot_deviations import nominal_robot
    from drillrivet.symbolic.families.codegen6r import generate_robot

    return generate_robot(nominal_robot(resolve_robot(robot)), out)     # deviations: the nominal one


def robot_module(robot):
    """The robot's generated closed form, derived first if there is none yet."""
    from drillrivet.runtime import robot as _robot

    robot = resolve_robot(robot)
    try:
        return _robot.robot_module(robot)
    except NotDerivedError:
        derive_robot(robot)
        return _robot.robot_module(robot)


def solve_pose(rotation, position, machine=None, current: Mapping[str, float] | None = None, *,
               all_branches: bool = True) -> PoseSolution:
    """Joint values (degrees) of a six-axis robot for a tool pose in the base frame: rotation a
    3x3 matrix or a unit quaternion (w, x, y, z), position in mm. Every branch of the closed
    form with its flags, label and feasibility (:mod:`drillrivet.runtime.robot`).

    ``machine``: a Robot, a shipped robot's name or a robot description file (default the IRB
    6640). ``current``: present joint values (degrees, any subset) for the nearest branch and
    winding.
    """
    robot = resolve_robot(machine)
    try:
        _robot_rt.robot_module(robot)        # found once per Robot (a first use derives it)
    except NotDerivedError:
        robot_module(robot)
    return _robot_rt.solve_pose(rotation, position, robot, current, all_branches=all_branches)


def solve_pose_batch(rotations, positions=None, machine=None, current: Mapping[str, float] | None = None, *,
                     errors: str = "raise", start: int = 0):
    """:func:`solve_pose` over N poses (vectorised). ``rotations`` may be a DataFrame with
    columns x, y, z, qw, qx, qy, qz (``positions`` omitted): the result is then a DataFrame of
    the joints in degrees (and ``status`` with ``errors="mask"``)."""
    from drillrivet.runtime import robot as _robot

    robot = resolve_robot(machine)
    robot_module(robot)
    return _robot.solve_pose_batch(rotations, positions, robot, current, errors=errors, start=start)


def solve_drilling(point, axis, machine=None, *, criterion: str = "deflection",
                   current: Mapping[str, float] | None = None, **options):
    """The 5-D drilling task of a six-axis robot: the TCP on ``point`` (mm), the drill axis along
    the unit outward normal ``axis``, the roll about it chosen by ``criterion`` over every
    branch (:func:`drillrivet.runtime.drilling.solve_drilling`; ``options``: roll_step_deg,
    margin_deg, min_sin_q5, stiffness, thrust_n, refine, direct: a drill axis coaxial with the
    last joint is solved without a sweep unless ``direct=False``)."""
    from drillrivet.runtime import drilling as _drilling

    robot = resolve_robot(machine)
    robot_module(robot)
    return _drilling.solve_drilling(point, axis, robot, criterion=criterion, current=current, **options)


def solve_drilling_panel(points, axes, machine=None, *, criterion: str = "deflection",
                         current: Mapping[str, float] | None = None, **options):
    """A panel of holes on a six-axis robot: points (N, 3) mm and unit outward drill axes (N, 3);
    per hole a roll and a branch chosen by a dynamic programme that keeps the sequence
    continuous (joint motion between holes plus ``weight`` times the criterion's excess;
    :func:`drillrivet.runtime.drilling_panel.solve_drilling_panel`; ``options``: roll_step_deg,
    margin_deg, min_sin_q5, stiffness, thrust_n, weight, method ("dp" or "hole"), errors
    ("raise" or "mask": a ``status`` per hole), start). Returns a
    :class:`~drillrivet.runtime.drilling_panel.DrillingPanel`."""
    from drillrivet.runtime import drilling_panel as _panel

    robot = resolve_robot(machine)
    robot_module(robot)
    return _panel.solve_drilling_panel(points, axes, robot, criterion=criterion, current=current, **options)
