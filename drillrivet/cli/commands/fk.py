"""``drillrivet fk``: Drake forward kinematics of the machine (mm, degrees).

    drillrivet fk --table2 [--json]     # seed 000's Table 2 beside Drake's FK of Table 1 and of
                                        # the closed form, with the rounding bounds
    drillrivet fk --axes AXES.json [--point X Y Z] [--machine FILE|NAME] [--json]
                                        # world tool point and axis, the target in the work
                                        # frame, the opposed tool, the support heights (and a
                                        # work-frame point) for the machine's axis values

pydrake is imported only when the command runs.
"""

from __future__ import annotations


def add_parser(sub) -> None:
    from drillrivet.cli.commands.options import finite_float

    p = sub.add_parser(
        "fk", help="Drake forward kinematics; --table2: seed 000's Table 2 comparison",
        description="Forward kinematics of any machine with the Drake plant built from (or, for a "
                    "URDF description, parsed from) its description: the tool point and axis in "
                    "the world and in the work frame, the opposed tool and the support heights. "
                    "--table2 compares seed 000's with its Table 2.")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--table2", action="store_true", help="seed 000's Table 2 comparison")
    g.add_argument("--axes", metavar="AXES.json",
                   help="axis values {axis: value} in mm / deg: every joint of the machine (seed "
                        "000: X, Y1, Y2, Z5, A1, A2 and either Z and B or the columns Z1..Z4)")
    p.add_argument("--point", nargs=3, type=finite_float, metavar=("X", "Y", "Z"),
                   help="with --axes: a work-frame point (mm) to report in world coordinates")
    p.add_argument("--machine", metavar="FILE|NAME",
                   help="machine description YAML or a shipped machine's name (default: seed 000; "
                        "--table2 is seed 000's)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def _row(k, v) -> str:
    if isinstance(v, dict):
        return f"{k:16s} " + "  ".join(f"{n} {x:.6f}" for n, x in v.items())
    if hasattr(v, "tolist"):
        return f"{k:16s} " + "  ".join(f"{x:12.6f}" for x in v)
    return f"{k:16s} {v}"


def run(args) -> int:
    import json

    from drillrivet.foundation.errors import DrillrivetError
    from drillrivet.models.machine import load_machine

    machine = load_machine(args.machine) if args.machine else None

    if args.table2:
        if machine is not None and machine.name != load_machine().name:
            raise DrillrivetError(f"--table2 is seed 000's Table 2; machine {machine.name!r} has none")
        from drillrivet.application.crosscheck import table2_report

        report = table2_report(machine)
        if args.json:
            print(json.dumps(report.as_dict(), indent=2))
        else:
            print(report.text())
        return 0

    from drillrivet.io.files import read_current
    from drillrivet.optimization.fk import forward_axes

    axes = read_current(args.axes)
    res = forward_axes(axes, machine=machine, point=args.point)
    if args.json:
        print(json.dumps({k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in res.items()},
                         indent=2))
        return 0
    for k, v in res.items():
        print(_row(k, v))
    return 0
