"""``drillrivet adjust``: rangefinder readings at the current axes -> axis commands (mm, deg)."""

from __future__ import annotations


def add_parser(sub) -> None:
    from drillrivet.cli.commands.options import finite_float, positive_float

    p = sub.add_parser(
        "adjust", help="posture adjustment: readings of the rig's rangefinders -> axis commands",
        description="Measure the surface normal from the rangefinders of a rig mounted on the machine "
                    "(mounting: effector: upper on seed 000, or link: NAME of any machine's tool chain) "
                    "at the current axes, carry it into the work frame by the forward kinematics, and "
                    "solve the closed-form IK for the rivet point; the normal's uncertainty (reading "
                    "noise and calibration covariance) is carried to the axes.")
    p.add_argument("--rig", metavar="RIG.yaml", help="rig description with its mounting (default: seed 001's)")
    p.add_argument("--distances", nargs="+", type=finite_float, required=True, metavar="L",
                   help="one reading per beam, in the rig's beam order (mm)")
    p.add_argument("--point", nargs=3, type=finite_float, metavar=("X", "Y", "Z"),
                   help="rivet point in the work frame (seed 000: the bracket frame; mm); required "
                        "for a machine; a robot's default: where the current tool axis meets the surface")
    p.add_argument("--current", required=True, metavar="AXES.json",
                   help="current axes {axis: value} (mm, deg): seed 000 X, Y1, Z5, A1 and Z1-Z4 at "
                        "least; a link: mounting every joint of the tool and work chains")
    p.add_argument("--machine", metavar="NAME|FILE",
                   help="shipped machine name (xyzac, headhead, ...) or description file "
                        "(YAML or URDF task YAML; default: seed 000)")
    p.add_argument("--sigma", type=positive_float, help="reading noise (mm) instead of the rig's")
    from drillrivet.runtime.drilling import CRITERIA
    p.add_argument("--criterion", choices=CRITERIA, default=None,
                   help="a robot's roll choice (default: current, the nearest to the current joints)")
    p.add_argument("--stiffness", nargs="+", type=positive_float, metavar="K",
                   help="a robot's joint stiffness diagonal (N m / rad) for --criterion deflection")
    p.add_argument("--thrust", type=positive_float, default=200.0, metavar="N",
                   help="a robot's drilling thrust (N) for --criterion deflection (default 200)")
    from drillrivet.cli.commands.normal import add_curvature_options
    add_curvature_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def run(args) -> int:
    import json

    from drillrivet.application.adjust import adjust
    from drillrivet.io.files import read_current
    from drillrivet.models.machine import load_machine, resolve_machine
    from drillrivet.models.rig import load_rig
    from drillrivet.reports.tables import unit

    from drillrivet.application.api import is_robot
    from drillrivet.cli.commands.normal import curvature_from_args

    rig = load_rig(args.rig)
    current = read_current(args.current)
    kw = {"sigma": args.sigma} if args.sigma is not None else {}
    if args.machine and is_robot(args.machine):
        return _run_robot(args, rig, current, curvature_from_args(args), kw)
    if args.criterion is not None or args.stiffness is not None:
        from drillrivet.foundation.errors import OptionError
        raise OptionError("--criterion", "the roll criterion and stiffness are a six-axis robot's "
                                         "(--machine irb6640, a robot file)")
    if args.point is None:
        from drillrivet.foundation.errors import OptionError
        raise OptionError("--point", "required for a machine (the rivet point in the work frame, mm)")
    machine = load_machine(args.machine) if args.machine else None
    adj = adjust(rig, args.distances, args.point, current, machine,
                 curvature=curvature_from_args(args), **kw)
    if args.json:
        print(json.dumps(adj.to_dict(), indent=2, allow_nan=False))
        return 0
    n = adj.normal
    unc = ("unknown (no reading noise)" if adj.uncertainty_deg is None
           else f"{adj.uncertainty_deg:.4f} deg (RMS)")
    frame = "bracket frame" if adj.direction is None else "work frame"
    print(f"measured normal ({frame}): ({n[0]:.6f}, {n[1]:.6f}, {n[2]:.6f}), uncertainty {unc}")
    if adj.direction is not None and float(adj.direction @ n) < 0:
        print("target direction: the inward normal (this description's tool axis points into the work)")
    c = adj.measurement.curvature
    if c is not None:
        fitted = f" (fitted, std {c.std_k1:.3g})" if c.std_k1 is not None else ""
        print(f"surface: curvature k1 {c.k1:.6g} 1/mm{fitted}, k2 {c.k2:.6g} 1/mm at the tool axis")
    if adj.measurement.excluded:
        print(f"excluded faulty reading: {', '.join(adj.measurement.excluded)}")
    elif adj.measurement.fault_detected:
        print("warning: a faulty reading was detected but could not be isolated")
    print(f"branch {adj.solution.branch:+d}\n")
    print(f"{'axis':5s} {'unit':4s} {'command':>14s} {'current':>14s} {'1 sigma':>10s}")
    m = resolve_machine(machine)
    for a in m.axes:
        cur = f"{current[a]:14.4f}" if a in current else f"{'':>14s}"
        sd = f"{adj.std[a]:10.4f}" if adj.std[a] is not None else f"{'n/a':>10s}"
        print(f"{a:5s} {unit(a, m):4s} {adj.axes[a]:14.4f} {cur} {sd}")
    return 0


def _run_robot(args, rig, current, curvature, kw) -> int:
    """A six-axis robot: the drilling task at the measured hole (drillrivet.application.robot_adjust)."""
    import json

    from drillrivet.application.api import resolve_robot
    from drillrivet.application.robot_adjust import adjust_robot

    robot = resolve_robot(args.machine)
    adj = adjust_robot(rig, args.distances, current, robot, point=args.point,
                       criterion=args.criterion or "current", stiffness=args.stiffness,
                       thrust_n=args.thrust, curvature=curvature, **kw)
    if args.json:
        print(json.dumps(adj.to_dict(), indent=2, allow_nan=False))
        return 0
    n, p, d = adj.normal, adj.point, adj.drilling
    unc = ("unknown (no reading noise)" if adj.uncertainty_deg is None
           else f"{adj.uncertainty_deg:.4f} deg (RMS)")
    print(f"measured normal (base frame): ({n[0]:.6f}, {n[1]:.6f}, {n[2]:.6f}), uncertainty {unc}")
    print(f"hole (base frame, mm): ({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f})")
    if float(adj.direction @ n) < 0:
        print("drill axis: the inward normal (this robot's tool axis points into the work)")
    if adj.measurement.excluded:
        print(f"excluded faulty reading: {', '.join(adj.measurement.excluded)}")
    print(f"roll {d.roll_deg:.4f} deg, branch {d.branch} ({d.label}), {d.criterion} {d.value:.6g}\n")
    print(f"{'joint':5s} {'unit':4s} {'command':>14s} {'current':>14s} {'1 sigma':>10s}")
    for j in robot.joints:
        cur = f"{current[j]:14.4f}" if j in current else f"{'':>14s}"
        sd = f"{adj.std[j]:10.4f}" if adj.std[j] is not None else f"{'n/a':>10s}"
        print(f"{j:5s} {'deg':4s} {adj.joints[j]:14.4f} {cur} {sd}")
    return 0
