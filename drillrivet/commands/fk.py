"""``drillrivet fk``: Drake forward kinematics of the machine (mm, degrees).

    drillrivet fk --table2 [--json]     # seed 000's Table 2 beside Drake's FK of Table 1 and of
                                        # the closed form, with the rounding bounds
    drillrivet fk --axes AXES.json [--point X Y Z] [--json]
                                        # world tool tip, bucking bar (and rivet point) for axis
                                        # values {X, Y1, Y2, Z5, A1, A2 and B or Z1..Z4}

pydrake is imported only when the command runs.
"""

from __future__ import annotations


def add_parser(sub) -> None:
    p = sub.add_parser(
        "fk", help="Drake forward kinematics; --table2: seed 000's Table 2 comparison",
        description="World coordinates of the upper tool tip, the lower bucking bar and the rivet "
                    "point from axis values, computed with the Drake plant built from the machine "
                    "description. --table2 compares them with seed 000's Table 2.")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--table2", action="store_true", help="seed 000's Table 2 comparison")
    g.add_argument("--axes", metavar="AXES.json",
                   help="axis values {axis: value} in mm / deg: X, Y1, Y2, Z5, A1, A2 and either "
                        "Z and B (serial bracket) or Z1..Z4 (POGO columns)")
    p.add_argument("--point", nargs=3, type=float, metavar=("X", "Y", "Z"),
                   help="with --axes: a bracket-frame point (mm) to report in world coordinates")
    p.add_argument("--machine", metavar="FILE", help="machine description YAML (default: seed 000)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def run(args) -> int:
    import json

    from drillrivet.models.machine import load_machine

    machine = load_machine(args.machine) if args.machine else None
    from drillrivet.optimization import table2 as t2

    if args.table2:
        report = t2.table2_report(machine)
        if args.json:
            print(json.dumps(report.as_dict(), indent=2))
        else:
            print(report.text())
        return 0

    from drillrivet.io import read_current

    axes = read_current(args.axes)
    res = t2.forward_axes(axes, machine=machine, point=args.point)
    if args.json:
        print(json.dumps({k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in res.items()},
                         indent=2))
        return 0
    for k, v in res.items():
        if hasattr(v, "tolist"):
            print(f"{k:12s} " + "  ".join(f"{x:12.6f}" for x in v))
        else:
            print(f"{k:12s} {v}")
    return 0
