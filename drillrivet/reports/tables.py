"""Tables, maps and the text/JSON forms of results shared by the CLI and the notebooks, so a
report shows the CLI's numbers and the commands only parse, call and print.

Example
-------
>>> rows = table1_rows()
>>> [(r["axis"], r["rounded"], r["table1"], r["match"]) for r in rows][:2]
[('X', -199.387, -199.387, True), ('Y1', -203.169, -203.169, True)]
"""

from __future__ import annotations

import numpy as np

from drillrivet.models.machine import AXES, Example, Machine, load_example


def unit(axis: str, machine: Machine | None = None) -> str:
    """'deg' or 'mm': the user unit of an axis of ``machine`` (default: seed 000's)."""
    from drillrivet.models.machine import default_machine
    return (machine or default_machine()).unit(axis)


def solution_json(sol, axes, *, all_branches: bool = False):
    """The JSON form of ``drillrivet ik --json``: {axis: value} (mm, deg) in the machine's
    output order, or with ``all_branches`` one object per branch (branch, feasible, reasons,
    axes); ``"singular": true`` is added at a singular direction, ``"near_singular": true`` and
    ``"condition"`` (the free axis's condition number) near one."""
    extra = {"singular": True} if sol.singular else {}
    if getattr(sol, "near_singular", False) and not sol.singular:
        extra |= {"near_singular": True, "condition": float(sol.condition)}
    if all_branches:
        return [{"branch": b.branch, "feasible": b.feasible, "reasons": b.reasons, "axes": b.axes, **extra}
                for b in sol.branches]
    return {a: sol.axes[a] for a in axes} | extra


def format_solution(sol, machine: Machine, point, *, root_axis: str, embedded: bool = False,
                    singular_note: str | None = None) -> str:
    """The header of ``drillrivet ik``'s text output: machine, target, branch (and a note at a
    singular direction)."""
    name = "seed000-gantry (embedded)" if embedded else machine.name
    frame = "bracket frame" if machine.name == "seed000-gantry" else "work frame"
    lines = [f"machine: {name}",
             f"target ({frame}): P = ({', '.join(f'{v:g}' for v in point)}) mm, "
             f"O = ({', '.join(f'{v:.7g}' for v in sol.normal)})",
             f"branch: {sol.branch:+d} ({'principal' if sol.branch == 1 else 'second root'} of "
             f"{root_axis})\n"]
    if singular_note is not None:
        lines.append(f"note: singular direction: the target direction is along the {sol.free_axis} "
                     f"axis, which turns freely; {sol.free_axis} kept at "
                     f"{sol.axes.get(sol.free_axis, 0.0):g} deg ({singular_note})\n")
    return "\n".join(lines)


def format_axes(axes, machine: Machine) -> str:
    """One line per axis: name, unit, value (mm, deg)."""
    lines = [f"{'axis':5s} {'unit':4s} {'value':>14s}"]
    lines += [f"{a:5s} {unit(a, machine):4s} {v:14.6f}" for a, v in axes.items()]
    return "\n".join(lines)


def format_branches(sol, axes) -> str:
    """Every branch with its verdict (feasible, or every reason it was rejected)."""
    lines = ["branches:"]
    for b in sol.branches:
        verdict = "feasible" if b.feasible else "rejected: " + "; ".join(b.reasons)
        chosen = "  <- chosen" if b.branch == sol.branch else ""
        vals = ", ".join(f"{a}={b.axes[a]:.4f}" for a in axes)
        lines.append(f"  {b.branch:+d}: {verdict}{chosen}\n      {vals}")
    return "\n".join(lines)


def table1_rows(machine: Machine | None = None, example: Example | None = None,
                solution=None) -> list[dict]:
    """The closed form at seed 000's example beside Table 1: one row per axis.

    Keys: axis, unit, value (full precision), rounded (to the printed decimals), table1, diff,
    match (equal at every printed digit); the last three are None for B (not printed).
    """
    from drillrivet.application.api import solve

    example = example or load_example()
    sol = solution or solve(example.point, example.normal, machine)
    rows = []
    for a in AXES:
        v = sol.axes[a]
        row = {"axis": a, "unit": unit(a), "value": v, "rounded": None, "table1": None,
               "diff": None, "match": None, "decimals": None}
        if a in example.table1:
            t, dec = example.table1[a]
            row.update(rounded=round(v, dec), table1=t, diff=v - t, decimals=dec,
                       match=f"{round(v, dec):.{dec}f}" == f"{t:.{dec}f}")
        rows.append(row)
    return rows


def format_table1(rows: list[dict]) -> str:
    lines = ["seed 000, Table 1 (CATIA DMU example):",
             f"{'axis':5s} {'unit':4s} {'drillrivet':>14s} {'rounded':>11s} {'Table 1':>11s} "
             f"{'diff':>11s}  match"]
    for r in rows:
        if r["table1"] is None:
            lines.append(f"{r['axis']:5s} {r['unit']:4s} {r['value']:14.6f} {'':>11s} {'(not printed)':>11s}")
        else:
            d = r["decimals"]
            lines.append(f"{r['axis']:5s} {r['unit']:4s} {r['value']:14.6f} {r['rounded']:11.{d}f} "
                         f"{r['table1']:11.{d}f} {r['diff']:+11.6f}  {'yes' if r['match'] else 'NO'}")
    matched = sum(bool(r["match"]) for r in rows)
    printed = sum(r["table1"] is not None for r in rows)
    lines.append(f"\n{matched} of {printed} Table 1 values equal the paper at every printed digit.")
    return "\n".join(lines)


def feasibility_map(machine: Machine, point, tilt_a_deg: np.ndarray, tilt_b_deg: np.ndarray):
    """Which branch is feasible over a grid of normal tilts at a rivet point.

    The normal with tilts (a, b) is the lower tool axis R_y(-b) R_x(a) e_z in the bracket frame
    (a about X, b about Y). Returns an int array (len(b), len(a)): 0 none feasible,
    1 principal only, 2 second root only, 3 both; a normal parallel to Y counts as none.
    """
    from drillrivet.application.api import kinematics
    from drillrivet.runtime.branches import evaluate_branch
    from drillrivet.runtime.solve import validate_targets

    A, B = np.meshgrid(np.radians(tilt_a_deg), np.radians(tilt_b_deg))
    O = np.column_stack([-np.sin(B.ravel()) * np.cos(A.ravel()), -np.sin(A.ravel()),
                         np.cos(B.ravel()) * np.cos(A.ravel())])
    P = np.tile(np.asarray(point, float), (len(O), 1))
    out = np.zeros(len(O), dtype=int)
    ok = np.hypot(O[:, 0], O[:, 2]) > 1e-9
    if ok.any():
        On = validate_targets(P[ok], O[ok])
        kin = kinematics(machine)
        ev1, ev2 = (evaluate_branch(kin, P[ok], On, s) for s in (1, -1))
        out[ok] = ev1.feasible.astype(int) + 2 * ev2.feasible.astype(int)
    return out.reshape(A.shape)


def description_hash(obj) -> str:
    """SHA-256 (first 16 hex digits) of a machine's or rig's description, as loaded.

    Two descriptions with the same hash hold the same numbers (the canonical JSON of the raw
    mapping for a machine, of ``to_dict()`` for a rig).

    >>> from drillrivet.models.machine import load_machine
    >>> description_hash(load_machine()) == description_hash(load_machine())
    True
    """
    import hashlib
    import json

    data = dict(obj.raw) if hasattr(obj, "raw") and obj.raw else obj.to_dict()
    text = json.dumps(data, sort_keys=True, default=lambda v: np.asarray(v).tolist())
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def checkout_root():
    """The folder above the installed ``drillrivet`` package: the repository root of a checkout
    (editable install), site-packages for a wheel (found through importlib.resources)."""
    from importlib import resources
    from pathlib import Path

    return Path(str(resources.files("drillrivet"))).resolve().parent


def git_commit(root=None) -> str:
    """``git rev-parse HEAD`` of the checkout drillrivet runs from, with ``(modified)`` when the
    working tree differs from it; ``"not a git checkout"`` for an installed copy."""
    import subprocess
    from pathlib import Path

    root = Path(root) if root else checkout_root()
    if not (root / ".git").exists():
        return "not a git checkout"
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=20, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=20).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "not a git checkout"
    return head + (" (modified)" if dirty else "")


def provenance(machine: Machine | None = None, rig=None) -> dict[str, str]:
    """What a report was computed with: versions, commit, date, and the descriptions used.

    Keys: drillrivet, git commit, date (UTC), Python, numpy, sympy, drake, then ``machine``
    and/or ``rig`` (name, source file and :func:`description_hash`).
    """
    import datetime
    import platform
    from importlib.metadata import PackageNotFoundError, version

    def ver(dist):
        try:
            return version(dist)
        except PackageNotFoundError:
            return "not installed"

    out = {"drillrivet": ver("drillrivet"), "git commit": git_commit(),
           "date (UTC)": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M"),
           "Python": platform.python_version(), "numpy": ver("numpy"), "sympy": ver("sympy"),
           "drake": ver("drake")}
    for label, obj in (("machine", machine), ("rig", rig)):
        if obj is not None:
            src = getattr(obj, "source", None) or "built in code"
            out[label] = f"{obj.name} ({src}), sha256 {description_hash(obj)}"
    return out


def reason_labels(machine: Machine) -> list[str]:
    """Labels of :func:`reason_map`'s codes: 0 'feasible', 1 'singular direction' (unused
    by machines whose runtime resolves it), then the checked axes in their order."""
    return ["feasible", "singular direction", *machine.checked_axes]


def tilted_directions(tilt_a_deg: np.ndarray, tilt_b_deg: np.ndarray) -> np.ndarray:
    """Unit directions R_y(-b) R_x(a) e_z over a grid (len(b) * len(a), 3), b-major: the work
    frame's z axis tilted by a about x and b about y.

    >>> tilted_directions(np.array([0.0]), np.array([0.0]))
    array([[-0., -0.,  1.]])
    """
    A, B = np.meshgrid(np.radians(tilt_a_deg), np.radians(tilt_b_deg))
    return np.column_stack([-np.sin(B.ravel()) * np.cos(A.ravel()), -np.sin(A.ravel()),
                            np.cos(B.ravel()) * np.cos(A.ravel())])


def reason_map(machine: Machine, point, tilt_a_deg: np.ndarray, tilt_b_deg: np.ndarray,
               s: int) -> np.ndarray:
    """Why branch ``s`` is (not) feasible over a grid of directions at a target point.

    The directions are :func:`tilted_directions`. Returns an int array (len(b), len(a)) of
    codes into :func:`reason_labels`: 0 feasible, 2 + k when the k-th checked axis is the first
    outside its limits.
    """
    from drillrivet.application.api import kinematics
    from drillrivet.runtime.branches import evaluate_branch
    from drillrivet.runtime.solve import validate_targets

    O = tilted_directions(tilt_a_deg, tilt_b_deg)
    P = np.tile(np.asarray(point, float), (len(O), 1))
    kin = kinematics(machine)
    with np.errstate(divide="ignore", invalid="ignore"):
        ev = evaluate_branch(kin, P, validate_targets(P, O), s)
    code = np.zeros(len(O), dtype=int)
    axes = list(kin.machine.checked_axes)
    for k, axis in reversed(list(enumerate(axes))):
        if axis in ev.violated:
            code = np.where(ev.violated[axis], 2 + k, code)
    return code.reshape(len(tilt_b_deg), len(tilt_a_deg))


def working_point(machine: Machine, margin_mm: float = 100.0, step_mm: float = 5.0) -> np.ndarray:
    """The target point (work frame, mm) at which the reports map the reachable directions:
    the zero pose's tool point, lowered to ``margin_mm`` above the lowest height at which the
    tool still reaches the work along the work frame's z axis (either branch within every
    limit), searched in ``step_mm`` steps over the travel of the axes.

    The zero pose's own tool point is usually far above the work (a head-head gantry's 820 mm
    above its table), where every direction is reachable; near the work the prismatic travel
    left for a tilt is what limits the directions.

    >>> from drillrivet.models.machine import load_machine
    >>> working_point(load_machine("headhead")).tolist()      # tool tip 820 mm, Z down to -800
    [0.0, 40.0, 120.0]
    """
    from drillrivet.application.api import kinematics
    from drillrivet.runtime.branches import evaluate_branch

    P0 = np.asarray(machine.tool_point - machine.work_origin, float)
    travel = sum(abs(j.limits[1] - j.limits[0]) * abs(float(np.asarray(j.axis, float)[2]))
                 for j in machine.joints.values() if not j.revolute)
    travel = max(float(travel), 1000.0)
    z = np.arange(P0[2] - travel, P0[2] + travel + step_mm, step_mm)
    P = np.tile(P0, (len(z), 1))
    P[:, 2] = z
    O = np.tile([0.0, 0.0, 1.0], (len(z), 1))
    kin = kinematics(machine)
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = evaluate_branch(kin, P, O, 1).feasible | evaluate_branch(kin, P, O, -1).feasible
    if not ok.any():
        return P0
    out = P0.copy()
    out[2] = z[np.argmax(ok)] + margin_mm
    return out
