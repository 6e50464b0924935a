"""``drillrivet view``: the 3-D view of an adjustment, or of a robot, as one self-contained HTML page.

    drillrivet view [--machine FILE] [--point X Y Z --normal DX DY DZ] --out view.html
    drillrivet view --machine irb6640 [--pose X Y Z QW QX QY QZ | --point X Y Z --normal DX DY DZ]
                    [--holes holes.csv] --out view.html

A five-axis machine: the Drake plant (Meshcat) animated from the zero pose to the pose for the
target (default: seed 000's example), with the gantry rails, the panel, the normal as an
arrow, labels of the joints and frames, a legend and a time slider
(:mod:`drillrivet.optimization.view_scene`).

A six-axis robot (a shipped robot's name or a ``kind: robot`` description): the arm drawn from
its description (:mod:`drillrivet.optimization.view_robot`) at the closed form's answer for a
tool pose (``--pose``: position mm, unit quaternion w x y z, the selected branch) or for a hole
(``--point``/``--normal`` in the base frame: :func:`drillrivet.solve_drilling`, ``--criterion``),
with the tool frame and an optional panel of holes (``--holes``: a CSV with the header
``x,y,z,dx,dy,dz``, base frame, mm and unit outward normals); without a target, the first hole
of the panel, else the zero pose. A robot no derivation family accepts is refused as
``drillrivet derive`` refuses it (the same StructureError). pydrake is imported only when the
command runs.
"""

from __future__ import annotations

#: the columns of a panel of holes
HOLE_COLUMNS = ("x", "y", "z", "dx", "dy", "dz")


def add_parser(sub) -> None:
    from drillrivet.cli.commands.options import finite_float

    p = sub.add_parser(
        "view", help="3-D view of an adjustment or of a robot at a pose or hole (self-contained HTML, Drake Meshcat)",
        description="Write the 3-D view of the machine animated from its zero pose to the pose for a "
                    "target (a robot: to a tool pose or a hole, with an optional panel of holes), as one "
                    "HTML file that needs no server.")
    p.add_argument("--machine", metavar="FILE", help="machine or robot description YAML, or a shipped "
                   "name (default: seed 000)")
    p.add_argument("--point", nargs=3, type=finite_float, metavar=("X", "Y", "Z"),
                   help="rivet point in the bracket frame (a robot: the hole in the base frame) (mm); "
                        "default: seed 000's example")
    p.add_argument("--normal", nargs=3, type=float, metavar=("DX", "DY", "DZ"),
                   help="unit surface normal (a robot: the outward drill axis); default: seed 000's example")
    p.add_argument("--pose", nargs=7, type=finite_float, metavar=("X", "Y", "Z", "QW", "QX", "QY", "QZ"),
                   help="a robot's tool pose in its base frame: position (mm), unit quaternion")
    p.add_argument("--holes", metavar="holes.csv",
                   help="a robot: a panel of holes to draw (CSV header x,y,z,dx,dy,dz; base frame, mm)")
    p.add_argument("--criterion", default="margin",
                   help="a robot at a hole: the roll's criterion (deflection, margin, singularity, "
                        "manipulability; default margin; deflection needs a stiffness: use the API)")
    p.add_argument("--out", required=True, metavar="view.html", help="the HTML file to write")
    p.set_defaults(run=run, _parser=p)


def run(args) -> int:
    import os

    from drillrivet.io.files import check_target

    if (args.point is None) != (args.normal is None):
        args._parser.error("--point and --normal go together")
    from drillrivet.application.api import is_robot

    if args.machine and is_robot(args.machine):
        return _robot(args)
    from drillrivet.foundation.errors import OptionError

    for opt, given in (("--pose", args.pose), ("--holes", args.holes)):
        if given is not None:
            raise OptionError(opt, f"{opt} is for a six-axis robot (--machine irb6640, kr_quantec, ur5 or a "
                                   "robot description); a machine takes --point and --normal")
    from drillrivet.models.machine import load_machine

    inputs = [args.machine]
    check_target(args.out, inputs)             # refused before any Drake work
    machine = load_machine(args.machine) if args.machine else None
    if machine is not None:
        inputs.append(getattr(machine, "urdf", None))
        check_target(args.out, inputs)
    if args.normal is not None:        # the rules of ik: finite, a unit normal within 1e-6
        import numpy as np

        from drillrivet.runtime.solve import validate_targets

        validate_targets(np.array([args.point], float), np.array([args.normal], float), batch=False)
    from drillrivet.io.files import write_atomic
    from drillrivet.optimization.view_scene import view_html

    html = view_html(machine, args.point, args.normal)
    write_atomic(args.out, lambda fh: fh.write(html), inputs=inputs)
    print(f"wrote {args.out} ({os.path.getsize(args.out) / 1e6:.1f} MB)")
    return 0


def _robot(args) -> int:
    import os

    import numpy as np

    from drillrivet.application.api import resolve_robot, robot_module
    from drillrivet.foundation.errors import OptionError
    from drillrivet.io.files import check_target, read_csv_numbers, write_atomic
    from drillrivet.runtime.targets import validate_targets

    if args.pose is not None and args.point is not None:
        raise OptionError("--pose", "give a tool pose (--pose) or a hole (--point/--normal), not both")
    inputs = [args.machine, args.holes]
    check_target(args.out, inputs)             # refused before any work
    robot = resolve_robot(args.machine)
    inputs += [robot.source, _urdf_of(args.machine)]
    check_target(args.out, inputs)
    robot_module(robot)          # derived first if needed: a StructureError as `derive` gives it
    holes = None
    if args.holes is not None:
        data, _ = read_csv_numbers(args.holes, HOLE_COLUMNS)
        if not len(data):
            raise OptionError("--holes", f"{args.holes}: no holes")
        validate_targets(data[:, :3], data[:, 3:], batch=True)
        holes = (data[:, :3], data[:, 3:] / np.linalg.norm(data[:, 3:], axis=1, keepdims=True))
    target = None
    if args.pose is not None:
        from drillrivet.runtime.robot import quaternion_matrix, solve_pose

        sol = solve_pose(args.pose[3:], args.pose[:3], robot, None, all_branches=True)
        q = np.array([sol.q[j] for j in robot.joints])
        # the pose is the tool frame: its z is the drill axis
        target = (np.array(args.pose[:3], float), quaternion_matrix(args.pose[3:])[:, 2])
        what = f"tool pose, branch {sol.branch} ({sol.label})"
    elif args.point is not None or holes is not None:
        from drillrivet.runtime.drilling import solve_drilling

        if args.point is not None:
            validate_targets(np.array([args.point], float), np.array([args.normal], float), batch=False)
            point = np.array(args.point, float)
            normal = np.array(args.normal, float) / np.linalg.norm(args.normal)
        else:
            point, normal = holes[0][0], holes[1][0]
        ch = solve_drilling(point, normal, robot, criterion=args.criterion)
        q = np.array([ch.q[j] for j in robot.joints])
        target = (point, normal)
        what = f"hole, roll {ch.roll_deg:.1f} deg, branch {ch.branch} ({args.criterion} {ch.value:.4g})"
    else:
        q = np.zeros(robot.n)
        what = "zero pose"
    from drillrivet.optimization.view_robot import robot_view_html

    title = f"{robot.name} at the {what}"
    html = robot_view_html(robot, q, holes=holes, target=target, title=title)
    write_atomic(args.out, lambda fh: fh.write(html), inputs=inputs)
    print(f"wrote {args.out} ({os.path.getsize(args.out) / 1e6:.1f} MB): {title}; q = "
          f"({', '.join(f'{v:.3f}' for v in np.degrees(q))}) deg")
    return 0


def _urdf_of(machine) -> str | None:
    """The URDF a robot's task YAML names (an input the page may not overwrite), or None."""
    from pathlib import Path

    from drillrivet.models.fields import parse_yaml, read_text

    if not Path(machine).is_file():
        return None
    text, src = read_text(machine, "")
    d = parse_yaml(text, src)
    u = d.get("urdf") if isinstance(d, dict) else None
    return str(Path(machine).parent / u) if isinstance(u, str) else None
