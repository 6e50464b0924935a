"""``drillrivet view``: the 3-D view of an adjustment as one self-contained HTML page.

    drillrivet view [--machine FILE] [--point X Y Z --normal DX DY DZ] --out view.html

The Drake plant of the machine (Meshcat) animated from the zero pose to the closed form's
pose for the target (default: seed 000's example), with the gantry rails, the panel, the
normal as an arrow, labels of the joints and frames, a legend and a time slider
(:mod:`drillrivet.optimization.view_scene`). pydrake is imported only when the command runs.
"""

from __future__ import annotations


def add_parser(sub) -> None:
    from drillrivet.cli.commands.options import finite_float

    p = sub.add_parser(
        "view", help="3-D view of an adjustment (self-contained HTML, Drake Meshcat)",
        description="Write the 3-D view of the machine animated from its zero pose to the "
                    "closed form's pose for a target, as one HTML file that needs no server.")
    p.add_argument("--machine", metavar="FILE", help="machine description YAML (default: seed 000)")
    p.add_argument("--point", nargs=3, type=finite_float, metavar=("X", "Y", "Z"),
                   help="rivet point in the bracket frame (mm); default: seed 000's example")
    p.add_argument("--normal", nargs=3, type=float, metavar=("DX", "DY", "DZ"),
                   help="unit surface normal in the bracket frame; default: seed 000's example")
    p.add_argument("--out", required=True, metavar="view.html", help="the HTML file to write")
    p.set_defaults(run=run, _parser=p)


def run(args) -> int:
    import os

    from drillrivet.io.files import check_target

    if (args.point is None) != (args.normal is None):
        args._parser.error("--point and --normal go together")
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
