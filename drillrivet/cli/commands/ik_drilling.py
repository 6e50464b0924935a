"""``drillrivet ik --machine ROBOT --batch HOLES --out OUT``: a panel of holes on a six-axis robot.

A robot's batch file with the columns ``x,y,z,dx,dy,dz`` is the drilling task (the TCP on the
point, mm, the drill axis along the unit outward normal), solved as one panel by
:func:`drillrivet.runtime.drilling_panel.solve_drilling_panel` (roll and branch per hole, the
sequence continuous); ``x,y,z,qw,qx,qy,qz`` stays the 6-D pose batch. OUT gets the joints
(degrees), ``branch``, ``roll`` (degrees), the criterion's value (column named after it) and
``motion`` (range-normalised joint motion from the previous hole); with ``--keep-going`` a
``status`` per row and exit 3 if any failed. The whole file is read first (the programme
needs every hole), then written atomically.
"""

from __future__ import annotations

import sys

HOLE_COLUMNS = ("x", "y", "z", "dx", "dy", "dz")
#: the options that belong to the drilling task
DRILLING_OPTIONS = ("criterion", "stiffness", "thrust", "margin", "roll_step", "weight")


def add_arguments(p) -> None:
    """The drilling task's options of ``drillrivet ik`` (robots, a batch of holes)."""
    from drillrivet.runtime.drilling_sweep import CRITERIA

    g = p.add_argument_group("a robot's batch of holes (columns x,y,z,dx,dy,dz: the drilling task)")
    g.add_argument("--criterion", choices=CRITERIA, help="what the roll is chosen by (default: deflection)")
    g.add_argument("--stiffness", nargs="+", type=float, metavar="K",
                   help="joint stiffness, N m / rad, one per joint (criterion deflection)")
    g.add_argument("--thrust", type=float, metavar="N", help="drilling thrust along the drill axis, N (default 200)")
    g.add_argument("--margin", type=float, metavar="DEG", help="keep every joint this far inside its limits (deg)")
    g.add_argument("--roll-step", type=float, metavar="DEG", help="roll samples per hole (default 5 deg)")
    g.add_argument("--weight", type=float, metavar="W",
                   help="the criterion's weight against joint motion in the panel's programme (default 1)")


def given(args) -> list[str]:
    """The drilling options given on the command line ('--criterion', ...)."""
    return ["--" + o.replace("_", "-") for o in DRILLING_OPTIONS if getattr(args, o, None) is not None]


def _peek(path: str, columns) -> None:
    """Open ``path`` as a batch file of ``columns`` (the header checked) and close it again."""
    from drillrivet.io.batch import BatchReader

    r = BatchReader(path, columns)
    for h in (getattr(r, "_fh", None), getattr(r, "_pf", None)):
        if h is not None:
            h.close()


def batch_kind(path: str, args) -> str:
    """"pose" or "hole": a drilling option given means holes; else the columns of a regular
    file decide (a pipe, which can be read once, is a batch of poses); the header error of
    neither names both."""
    import os
    import stat

    from drillrivet.foundation.errors import InputFileError
    from drillrivet.runtime.robot import POSE_COLUMNS

    if given(args):
        return "hole"
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            return "pose"
    except OSError:
        return "pose"                  # the reader names the cause
    try:
        _peek(path, POSE_COLUMNS)
        return "pose"
    except InputFileError as e_pose:
        if "header must be" not in e_pose.reason and "columns must include" not in e_pose.reason:
            raise
        try:
            _peek(path, HOLE_COLUMNS)
            return "hole"
        except InputFileError as e_hole:
            if "header must be" not in e_hole.reason and "columns must include" not in e_hole.reason:
                raise
            raise InputFileError(path, f"expected the columns {','.join(POSE_COLUMNS)} (tool poses) or "
                                 f"{','.join(HOLE_COLUMNS)} (holes: the drilling task); {e_hole.reason}",
                                 e_hole.line) from None


def run_holes(args, robot, current) -> int:
    """Solve the holes of ``args.batch`` as one panel into ``args.out`` (see the module)."""
    import numpy as np

    from drillrivet.foundation.errors import InputFileError, InvalidTargetError, JointLimitError
    from drillrivet.io.batch import BatchReader, BatchWriter, is_parquet
    from drillrivet.io.files import write_atomic
    from drillrivet.runtime.drilling_panel import solve_drilling_panel

    from drillrivet.foundation.errors import OptionError

    criterion = args.criterion or "deflection"
    if criterion == "deflection" and args.stiffness is None:
        raise OptionError("--stiffness", f"criterion deflection needs --stiffness K1 .. K{robot.n} (N m / rad, "
                          "one per joint), or choose another --criterion")
    if criterion != "deflection" and (args.stiffness is not None or args.thrust is not None):
        raise OptionError("--stiffness" if args.stiffness is not None else "--thrust",
                          "--stiffness and --thrust go with --criterion deflection")
    if criterion == "current" and current is None:
        raise OptionError("--current", "criterion current needs --current FILE.json")
    reader = BatchReader(args.batch, HOLE_COLUMNS)
    data, lines = [], []
    for chunk in reader:
        data.append(chunk.data)
        lines.append(chunk.lines)
    D = np.concatenate(data) if data else np.zeros((0, 6))
    where = np.concatenate(lines) if lines else np.zeros(0, np.int64)
    keep = bool(args.keep_going)
    opts = {k: v for k, v in (("stiffness", args.stiffness), ("thrust_n", args.thrust), ("margin_deg", args.margin),
                              ("roll_step_deg", args.roll_step), ("weight", args.weight)) if v is not None}
    try:
        sol = solve_drilling_panel(D[:, :3], D[:, 3:], robot, criterion=criterion, current=current,
                                   errors="mask" if keep else "raise", **opts)
    except (InvalidTargetError, JointLimitError) as exc:
        if exc.index is None:
            raise
        prefix, line = reader.location(int(where[exc.index]))
        import re
        raise InputFileError(args.batch, prefix + re.sub(r"^(hole|pose|target) \d+: ", "", str(exc)), line) from None
    columns = list(robot.joints) + ["branch", "roll", criterion, "motion"]

    def write(fh):
        writer = BatchWriter(fh.buffer, columns, parquet=is_parquet(args.out), status=keep)
        try:
            writer.write([np.degrees(sol.q[:, k]) for k in range(robot.n)] +
                         [sol.branch.astype(float), sol.roll_deg, sol.value, sol.motion],
                         sol.status if keep else None)
        except BaseException:
            writer.abort()
            raise
        writer.close()

    write_atomic(args.out, write, inputs=(args.batch, args.current, args.machine))
    n, f = len(sol.ok), int(np.count_nonzero(~sol.ok))
    solved = f"{n - f} of {n}" if keep else f"{n}"
    print(f"solved {solved} holes -> {args.out} (robot {robot.name}, criterion {criterion}, "
          f"joint motion {sol.total_motion:.4g}{f', failed: {f}' if keep else ''})", file=sys.stderr)
    return 3 if f else 0
