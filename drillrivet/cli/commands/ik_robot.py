"""``drillrivet ik --machine ROBOT``: a six-axis robot's pose, batch of poses or batch of holes.

    drillrivet ik --machine irb6640 --pose X Y Z QW QX QY QZ [--all-branches] [--json]
    drillrivet ik --machine irb6640 --batch POSES.csv --out OUT.csv   # header x,y,z,qw,qx,qy,qz

The options are ``drillrivet ik``'s (:mod:`drillrivet.cli.commands.ik`); a batch of holes goes
to :mod:`drillrivet.cli.commands.ik_drilling`.
"""

from __future__ import annotations

import sys


def run_robot(args) -> int:
    """``ik --machine ROBOT --pose ...`` and ``ik --machine ROBOT --batch POSES``."""
    from drillrivet.application.api import resolve_robot, robot_module
    from drillrivet.foundation.errors import OptionError

    for opt, val in (("--point", args.point), ("--normal", args.normal)):
        if val is not None:
            raise OptionError(opt, f"{opt} is for a five-axis machine; a robot takes --pose X Y Z QW QX QY QZ")
    if args.normalize:
        raise OptionError("--normalize", "--normalize is for normals; a robot's quaternion must be unit within 1e-6")
    from drillrivet.cli.commands.ik import _batch_options

    _batch_options(args, bool(args.pose or args.all_branches), "--pose/--all-branches")
    if not args.batch and args.pose is None:
        raise OptionError("--pose", "a robot needs --pose X Y Z QW QX QY QZ (mm, unit quaternion) or --batch")
    if args.out:
        from drillrivet.io.files import check_distinct
        check_distinct(args.out, (args.batch, args.current, args.machine))
    from drillrivet.cli.commands import ik_drilling

    kind = ik_drilling.batch_kind(args.batch, args) if args.batch else None
    if kind != "hole" and ik_drilling.given(args):
        opt = ik_drilling.given(args)[0]
        raise OptionError(opt, f"{opt} goes with a batch of holes (--batch HOLES.csv, columns x,y,z,dx,dy,dz)")
    robot = resolve_robot(args.machine)
    robot_module(robot)                     # derived first if needed (a StructureError if it cannot be)
    current = _robot_current(args.current, robot) if args.current else None
    if kind == "hole":
        return ik_drilling.run_holes(args, robot, current)
    if args.batch:
        return _robot_batch(args, robot, current)

    from drillrivet.runtime.robot import solve_pose

    sol = solve_pose(args.pose[3:], args.pose[:3], robot, current, all_branches=True)
    if args.json:
        import json
        d = sol.to_dict()
        if not args.all_branches:
            d["branches"] = [b for b in d["branches"] if b["branch"] == sol.branch]
        print(json.dumps(d, indent=2))
        return 0
    x, y, z, *quat = args.pose
    print(f"robot {robot.name}: tool pose p = [{x:g}, {y:g}, {z:g}] mm, q (w, x, y, z) = "
          f"[{', '.join(f'{v:g}' for v in quat)}]")
    flags = ", singular wrist (A4 kept at " + ("the current value" if current and robot.joints[3] in current
                                              else "0: no --current") + ")" if sol.singular else ""
    print(f"branch {sol.branch} of {len(sol.branches)}: {sol.label}{flags}")
    print(f"{'joint':5s} {'unit':4s} {'value':>14s}")
    for j, v in sol.joints.items():
        print(f"{j:5s} {'deg':4s} {v:14.6f}")
    if args.all_branches:
        print("\nbranches:")
        for b in sol.branches:
            if b.feasible:
                verdict = "feasible"
            else:
                verdict = "rejected: " + "; ".join(b.reasons)
            flag = ("exact" if b.exact else "least squares" if b.least_squares else "no solution") + \
                (", singular" if b.singular else "")
            chosen = "  <- chosen" if b.branch == sol.branch else ""
            vals = ", ".join(f"{j}={v:.4f}" for j, v in b.joints.items())
            print(f"  {b.branch}: {b.label} [{flag}] {verdict}{chosen}\n      {vals}")
    return 0


def _robot_current(path: str, robot) -> dict[str, float]:
    """--current FILE.json for a robot: {joint: degrees}, checked against its joints here."""
    from drillrivet.foundation.errors import InputFileError, InvalidTargetError
    from drillrivet.io.files import read_current
    from drillrivet.runtime.robot import check_robot_current

    current = read_current(path)
    try:
        return check_robot_current(robot, current)
    except InvalidTargetError as exc:
        raise InputFileError(path, str(exc).removeprefix("current: ")) from None


def _robot_batch(args, robot, current) -> int:
    """Stream POSES (x, y, z, qw, qx, qy, qz) through solve_pose_batch into OUT (joints in
    degrees, then the branch; a status with --keep-going), atomically."""
    import numpy as np

    from drillrivet.cli.commands.ik import _row_error
    from drillrivet.io.batch import BatchReader, BatchWriter, is_parquet
    from drillrivet.foundation.errors import InvalidTargetError, JointLimitError
    from drillrivet.io.files import write_atomic
    from drillrivet.runtime.robot import POSE_COLUMNS, pose_columns, solve_pose_batch

    reader = BatchReader(args.batch, POSE_COLUMNS)
    keep = bool(args.keep_going)
    counts = {"n": 0, "failed": 0, "singular": 0}
    columns = list(robot.joints) + ["branch"]

    def write(fh):
        writer = BatchWriter(fh.buffer, columns, parquet=is_parquet(args.out), status=keep)
        try:
            for chunk in reader:
                d = chunk.data
                quat, pos = pose_columns([d[:, k] for k in range(d.shape[1])])
                try:
                    sol = solve_pose_batch(quat, pos, robot, current, errors="mask" if keep else "raise",
                                           start=chunk.start)
                except (InvalidTargetError, JointLimitError) as exc:
                    if exc.index is None:
                        raise
                    raise _row_error(args.batch, reader, chunk, exc, "pose") from None
                writer.write([np.degrees(sol.q[:, k]) for k in range(robot.n)] +
                             [sol.branch.astype(float)], sol.status if keep else None)
                counts["n"] += len(sol.ok)
                counts["failed"] += int(np.count_nonzero(~sol.ok))
                counts["singular"] += int(np.count_nonzero(sol.singular))
        finally:
            writer.close()       # on an error too (the temporary file is discarded)

    write_atomic(args.out, write, inputs=(args.batch, args.current, args.machine))
    n, f = counts["n"], counts["failed"]
    solved = f"{n - f} of {n}" if keep else f"{n}"
    sing = f"; {counts['singular']} singular wrist" if counts["singular"] else ""
    print(f"solved {solved} poses -> {args.out} (robot {robot.name}"
          f"{f', failed: {f}' if keep else ''}{sing})", file=sys.stderr)
    return 3 if f else 0
