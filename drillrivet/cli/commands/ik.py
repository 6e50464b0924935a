"""``drillrivet ik``: closed-form IK of any derived machine (mm, degrees).

    drillrivet ik                                   # seed 000's example beside Table 1
    drillrivet ik --point X Y Z --normal DX DY DZ   # work frame (seed 000: bracket frame)
    drillrivet ik ... --all-branches | --json | --current AXES.json | --machine FILE|NAME
    drillrivet ik --batch IN.csv --out OUT.csv      # header x,y,z,dx,dy,dz
    drillrivet ik --batch IN.parquet --out OUT.parquet --keep-going   # a status per row, exit 3
    drillrivet ik --machine irb6640 --pose X Y Z QW QX QY QZ [--all-branches] [--json]   # a robot
    drillrivet ik --machine irb6640 --batch POSES.csv --out OUT.csv   # header x,y,z,qw,qx,qy,qz
    drillrivet ik --machine irb6640 --batch HOLES.csv --out OUT.csv --criterion deflection --stiffness K1 .. K6
                                                    # header x,y,z,dx,dy,dz: a panel of holes (drilling task)
"""

from __future__ import annotations

import argparse
import os
import sys

BATCH_IN_HEADER = ("x", "y", "z", "dx", "dy", "dz")
#: --normalize: the largest | |normal| - 1 | accepted (normalised with a warning), as normalize=True
NORMALIZE_TOL = 1e-3


def add_parser(sub) -> None:
    p = sub.add_parser(
        "ik", help="closed-form inverse kinematics of a machine (default: seed 000's gantry)",
        description="Axis values for a target point and unit direction in the machine's work frame "
                    "(mm; seed 000: the rivet point and normal in the bracket frame). Without "
                    "--point/--normal/--batch on seed 000: its CATIA example beside its Table 1.",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--point", nargs=3, type=float, metavar=("X", "Y", "Z"), help="rivet point, mm")
    p.add_argument("--normal", nargs=3, type=float, metavar=("DX", "DY", "DZ"), help="unit normal")
    p.add_argument("--pose", nargs=7, type=float, metavar=("X", "Y", "Z", "QW", "QX", "QY", "QZ"),
                   help="a six-axis robot's tool pose in its base frame: position (mm) and unit "
                        "quaternion (w, x, y, z)")
    p.add_argument("--all-branches", action="store_true", help="show every branch and why it was rejected")
    p.add_argument("--current", metavar="FILE.json",
                   help="present axis values {axis: value} (mm, deg) for choosing the nearest branch")
    p.add_argument("--machine", metavar="FILE|NAME",
                   help="machine description YAML, or a shipped machine's name (seed000, xyzac, xyzbc, "
                        "headhead, headtable); default: seed000")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object {axis: value} (mm, deg; seed 000: X..B); "
                        "\"singular\": true is added at a singular direction, \"near_singular\": true "
                        "and \"condition\" (the free axis's condition number) within 1e-3 rad of one")
    p.add_argument("--batch", metavar="IN.csv",
                   help="solve every row of IN.csv or IN.parquet (columns x,y,z,dx,dy,dz)")
    p.add_argument("--out", metavar="OUT.csv",
                   help="output of --batch (the machine's axes as columns, in output order; .parquet "
                        "for Parquet); written atomically")
    p.add_argument("--keep-going", action="store_true",
                   help="with --batch: write every row with a status column (ok, or why it failed; "
                        "NaN axes) and exit 3 if any row failed")
    p.add_argument("--normalize", action="store_true",
                   help=f"accept a normal off unit length by up to {NORMALIZE_TOL:g} (normalised, with "
                        "a warning); default: within 1e-6")
    from drillrivet.cli.commands.ik_drilling import add_arguments
    add_arguments(p)
    p.set_defaults(run=run)


def run(args) -> int:
    from drillrivet.application.api import is_robot
    from drillrivet.foundation.errors import OptionError
    from drillrivet.io.files import check_distinct
    from drillrivet.models.machine import load_example, resolve_machine

    if args.machine and is_robot(args.machine):
        from drillrivet.cli.commands.ik_robot import run_robot
        return run_robot(args)
    from drillrivet.cli.commands.ik_drilling import given
    if given(args):
        raise OptionError(given(args)[0], f"{given(args)[0]} is for a six-axis robot's batch of holes "
                          "(--machine irb6640 --batch HOLES.csv with columns x,y,z,dx,dy,dz)")
    if args.pose is not None:
        raise OptionError("--pose", "--pose is for a six-axis robot (--machine irb6640, kr_quantec, ur5 or a "
                          "robot description); a machine takes --point and --normal")

    if (args.point is None) != (args.normal is None):
        raise OptionError("--point", "--point and --normal go together")
    _batch_options(args, bool(args.point or args.all_branches), "--point/--normal/--all-branches")
    if args.out:
        check_distinct(args.out, (args.batch, args.current, args.machine))
    machine = resolve_machine(args.machine) if args.machine else None
    current = _read_current(args.current, machine) if args.current else None

    if args.batch:
        return _batch(args, machine, current)

    from drillrivet.application.api import solve
    from drillrivet.models.machine import default_machine

    m = machine or default_machine()
    example = None
    if args.point is None:
        if m.structure_key() != default_machine().structure_key() or m.name != default_machine().name:
            raise OptionError("--point", f"--point and --normal are needed for machine {m.name!r} "
                              "(the example without them is seed 000's)")
        example = load_example()
        point, normal = example.point, example.normal
    else:
        point, normal = args.point, args.normal
        if args.normalize:
            import numpy as np
            normal = _normalize(np.array([normal], float), None)[0]
    sol = solve(point, normal, machine=m, current=current)
    axes = m.axes

    from drillrivet.reports import tables as reports

    if args.json:
        import json
        print(json.dumps(reports.solution_json(sol, axes, all_branches=args.all_branches), indent=2))
        return 0
    note = None
    if sol.singular:
        note = ("the current value" if current and sol.free_axis in current else "no --current: 0")
    print(reports.format_solution(sol, m, point, root_axis=_root_axis(m), embedded=machine is None,
                                  singular_note=note))
    if example is not None:
        _table_vs_paper(sol, example)
    else:
        print(reports.format_axes(sol.axes, m))
    if args.all_branches:
        print("\n" + reports.format_branches(sol, axes))
    return 0


def _root_axis(machine) -> str:
    """The axis whose two roots the branches are (the first revolute joint of subproblem 2)."""
    from drillrivet.application.api import kinematics
    mod = kinematics(machine).module
    return next((v for v in mod.VARIABLES if v in machine.joints and machine.joints[v].revolute
                 and v != mod.FREE_AXIS), mod.FREE_AXIS)


def _table_vs_paper(sol, example) -> None:
    from drillrivet.reports.tables import format_table1, table1_rows

    print(format_table1(table1_rows(example=example, solution=sol)))


def _batch(args, machine, current) -> int:
    """Stream IN through the solver into OUT, chunk by chunk (flat memory), atomically."""
    import numpy as np

    from drillrivet.application.api import solve_columns
    from drillrivet.io.batch import BatchReader, BatchWriter, is_parquet
    from drillrivet.foundation.errors import InvalidTargetError, JointLimitError
    from drillrivet.io.files import PROGRESS_MIN_ROWS, write_atomic
    from drillrivet.models.machine import default_machine

    m = machine or default_machine()
    reader = BatchReader(args.batch, BATCH_IN_HEADER)
    keep = bool(args.keep_going)
    counts = {1: 0, -1: 0, 0: 0, "singular": 0}
    fixed = {"n": 0, "off": -1.0}    # --normalize: count and worst over every chunk

    def write(fh):
        writer = BatchWriter(fh.buffer, m.axes, parquet=is_parquet(args.out), status=keep)
        bar = None
        if reader.total >= PROGRESS_MIN_ROWS * (1 if reader.parquet else 30):
            from tqdm import tqdm
            bar = tqdm(total=reader.total, unit=reader.unit, unit_scale=reader.unit == "B",
                       desc=f"solving {os.path.basename(args.batch)}", file=sys.stderr)
        try:
            for chunk in reader:
                d = chunk.data
                cols = [d[:, k] for k in range(d.shape[1])]
                if args.normalize:
                    cols[3:], n_fix, k, norm_k = _normalize_columns(cols[3:])
                    if n_fix:
                        fixed["n"] += n_fix
                        if abs(norm_k - 1) > fixed["off"]:
                            prefix, line = reader.location(chunk.where(k))
                            fixed.update(off=abs(norm_k - 1), norm=norm_k,
                                         where=f"line {line}, " if line is not None else prefix.replace(": ", ", "))
                try:
                    sol = solve_columns(cols, m, current, errors="mask" if keep else "raise",
                                        start=chunk.start)
                except (InvalidTargetError, JointLimitError) as exc:
                    if exc.index is None:
                        raise
                    raise _row_error(args.batch, reader, chunk, exc, "target") from None
                writer.write([sol.axes[a] for a in m.axes], sol.status if keep else None)
                for b in (1, -1, 0):
                    counts[b] += int(np.count_nonzero(sol.branch == b))
                counts["singular"] += int(np.count_nonzero(sol.singular))
                if bar is not None:
                    bar.update(chunk.progress)
        except BaseException:
            writer.abort()          # else ParquetWriter.__del__ reports the half-written file
            raise
        finally:
            if bar is not None:
                bar.close()
        writer.close()

    write_atomic(args.out, write, inputs=(args.batch, args.current, args.machine))
    if fixed["n"]:
        _warn_normalized(fixed["n"], fixed["where"], fixed["norm"])
    n = counts[1] + counts[-1] + counts[0]
    solved = f"{n - counts[0]} of {n}" if keep else f"{n}"
    failed = f", failed: {counts[0]}" if keep else ""
    sing = f"; {counts['singular']} singular (free axis kept)" if counts["singular"] else ""
    print(f"solved {solved} targets -> {args.out} "
          f"(branch +1: {counts[1]}, branch -1: {counts[-1]}{failed}{sing})", file=sys.stderr)
    return 3 if counts[0] else 0


def _read_current(path: str, machine) -> dict[str, float]:
    """--current FILE.json, its axes checked here so that an unknown one names this file."""
    from drillrivet.foundation.errors import InputFileError, InvalidTargetError
    from drillrivet.io.files import read_current
    from drillrivet.models.machine import default_machine
    from drillrivet.runtime.solve import check_current

    current = read_current(path)
    try:
        check_current(machine or default_machine(), current)
    except InvalidTargetError as exc:
        raise InputFileError(path, str(exc).removeprefix("current: ")) from None
    return current


def _normalize_columns(cols):
    """--normalize on three normal columns: those within NORMALIZE_TOL of unit length (and
    off by more than NORM_TOL) divided by their norm (copies; unit rows keep their doubles);
    (columns, count, index of the worst, its norm)."""
    import numpy as np

    from drillrivet.runtime.solve import NORM_TOL

    dx, dy, dz = (np.asarray(c, float) for c in cols)
    with np.errstate(invalid="ignore", over="ignore"):
        norm = np.linalg.norm(np.column_stack([dx, dy, dz]), axis=1)
        off = np.abs(norm - 1)
        fix = (off > NORM_TOL) & (off <= NORMALIZE_TOL)
    if not fix.any():
        return [dx, dy, dz], 0, -1, 1.0
    k = int(np.argmax(np.where(fix, off, -1)))
    out = []
    for c in (dx, dy, dz):
        c = c.copy()
        c[fix] /= norm[fix]
        out.append(c)
    return out, int(fix.sum()), k, float(norm[k])


def _warn_normalized(count: int, where: str, norm: float) -> None:
    print(f"drillrivet ik: warning: normalised {count} normal(s) off unit length "
          f"(worst: {where}norm {norm:.9g}; --normalize accepts up to {NORMALIZE_TOL:g})",
          file=sys.stderr)


def _normalize(O, lines):
    """--normalize: normals within NORMALIZE_TOL of unit length are normalised, with one
    warning on stderr (the count and the worst one); the others are left for the solver to
    refuse with its message."""
    import numpy as np

    cols, count, k, norm = _normalize_columns([O[:, 0], O[:, 1], O[:, 2]])
    if count:
        _warn_normalized(count, f"line {lines[k]}, " if lines is not None else "", norm)
        return np.column_stack(cols)
    return O


def _row_error(path, reader, chunk, exc, noun: str):
    """A batch row's typed error (``exc`` with its ``index`` in the whole batch) as the
    InputFileError naming the file and the row's line (its "``noun`` N: " prefix dropped)."""
    from drillrivet.foundation.errors import InputFileError

    prefix, line = reader.location(chunk.where(exc.index - chunk.start))
    return InputFileError(path, prefix + str(exc).replace(f"{noun} {exc.index}: ", ""), line)


def _batch_options(args, single: bool, single_options: str) -> None:
    """The --batch/--out/--keep-going rules of both target kinds (``single``: an option of one
    target was given, ``single_options`` their names)."""
    from drillrivet.foundation.errors import OptionError

    if args.batch and single:
        raise OptionError("--batch", f"--batch does not combine with {single_options}")
    if args.keep_going and not args.batch:
        raise OptionError("--keep-going", "--keep-going goes with --batch")
    if bool(args.batch) != bool(args.out):
        raise OptionError("--batch" if args.out is None else "--out",
                          "--batch IN.csv needs --out OUT.csv (and --out needs --batch)")
