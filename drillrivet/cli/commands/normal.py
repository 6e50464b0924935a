"""``drillrivet normal``: measure a surface normal from one reading per beam.

    drillrivet normal --rig RIG.yaml --distances L1 ... LN [--radius R | --curvature K1 K2 D1X D1Y D1Z
                      | --fit-curvature] [--sigma MM] [--alpha A] [--json]

The rig may be a nominal description or the output of ``drillrivet calibrate`` (whose
covariances then enter the uncertainty). Without curvature the normal is that of the plane
through the beam spots (seed 001); on a curved skin pass the curvature at the tool point
(``--radius`` for a sphere, ``--curvature`` for principal curvatures in 1/mm and the direction of
K1 in the head frame; k > 0 where the skin bends away from the rangefinders) or let it be fitted
(``--fit-curvature``: 5 or more beams). The normal and the point are those where the tool axis
(from the rig's mounting) meets the skin. With 5 or more beams a single faulty reading is
isolated and excluded; with 4 a fault is detected and reported as an error (exit 1).
"""

from __future__ import annotations

import argparse


def add_curvature_options(p) -> None:
    """The mutually exclusive ``--curvature`` / ``--radius`` / ``--fit-curvature`` options."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("--curvature", nargs=5, type=float, metavar=("K1", "K2", "D1X", "D1Y", "D1Z"),
                   help="principal curvatures at the tool point (1/mm; > 0 bending away from the "
                        "rangefinders) and the direction of K1 in the sensor-head frame")
    g.add_argument("--radius", type=float, metavar="MM",
                   help="a spherical skin of this radius at the tool point (mm; > 0 convex)")
    g.add_argument("--fit-curvature", action="store_true",
                   help="fit the curvature from the readings (isotropic with 5-6 beams, full with 7+)")


def curvature_from_args(args):
    """The ``curvature=`` argument of :func:`drillrivet.calibration.measure_normal`."""
    if getattr(args, "fit_curvature", False):
        return "fit"
    if getattr(args, "radius", None) is not None:
        return {"radius": args.radius}
    if getattr(args, "curvature", None) is not None:
        k1, k2, *d1 = args.curvature
        return {"k1": k1, "k2": k2, "d1": d1}
    return None


def add_parser(subparsers) -> None:
    from drillrivet.cli.commands.options import finite_float, positive_float, probability

    p = subparsers.add_parser(
        "normal", help="surface normal from rangefinder readings",
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="\n\n".join(__doc__.split("\n\n")[1:]))
    p.add_argument("--rig", required=True, metavar="RIG.yaml", help="rig description")
    p.add_argument("--distances", required=True, nargs="+", type=finite_float, metavar="L",
                   help="one reading per beam, mm, in the rig's beam order")
    p.add_argument("--sigma", type=positive_float, default=None, metavar="MM",
                   help="reading noise in mm (default: the rig's reading_sigma)")
    p.add_argument("--alpha", type=probability, default=1e-3,
                   help="false-alarm probability of the fault test (default 1e-3)")
    add_curvature_options(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(run=run)


def run(args) -> int:
    import json
    import sys
    import warnings

    from drillrivet.calibration.normal import measure_normal
    from drillrivet.models.rig import load_rig

    rig = load_rig(args.rig)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = measure_normal(rig, args.distances, sigma=args.sigma, alpha=args.alpha,
                           curvature=curvature_from_args(args))
    for w in caught:
        print(f"drillrivet normal: warning: {w.message}", file=sys.stderr)
    if args.json:
        print(json.dumps(m.to_dict(), indent=2, allow_nan=False))
        return 0
    n, q = m.normal, m.point
    from drillrivet.calibration.normal import tool_line

    where = "tool axis" if tool_line(rig) is not None else "mean beam line"
    print(f"normal ({n[0]:.6f}, {n[1]:.6f}, {n[2]:.6f})  (toward the rangefinders; at the {where}'s "
          f"surface point ({q[0]:.4f}, {q[1]:.4f}, {q[2]:.4f}) mm)")
    if m.model == "plane":
        print(f"surface model: plane n.x = {m.d:.4f} mm (no curvature given)")
    else:
        c = m.curvature
        std = (f" +- {c.std_k1:.3g}" if c.std_k1 is not None else "")
        radius = (f", radius {c.radius_mm:.6g} mm" + (f" +- {c.std_radius_mm:.3g}" if c.std_radius_mm else "")
                  if c.radius_mm is not None else "")
        if c.k1 == c.k2 == c.kn:
            print(f"surface model: sphere (curvature {c.source}): k {c.k1:.6g}{std} 1/mm{radius}")
        else:
            kn = f", kn {c.kn:.6g} 1/mm" if c.kn else ""
            print(f"surface model: osculating paraboloid (curvature {c.source}): k1 {c.k1:.6g}{std} "
                  f"1/mm, k2 {c.k2:.6g} 1/mm{kn}, d1 ({c.d1[0]:.4f}, {c.d1[1]:.4f}, {c.d1[2]:.4f})")
    if m.uncertainty_deg is None:
        print("uncertainty unknown (no reading noise: pass --sigma)")
    else:
        print(f"uncertainty {m.uncertainty_deg:.4f} deg RMS (reading sigma {m.sigma:g} mm"
              f"{', with calibration covariance' if rig.covariances is not None else ''}"
              f"{', with the fitted curvature' if m.model in ('isotropic', 'full') else ''})")
    for name, p, r, used in zip(m.names, m.points, m.residuals, m.used):
        flag = "" if used else "   EXCLUDED (faulty reading)"
        print(f"  {name:6s} point ({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f})  residual {r:+.4f} mm{flag}")
    if m.statistic is not None:
        print(f"fault test: chi-square {m.statistic:.3g} <= {m.threshold:.3g} ({m.dof} dof)"
              + (f"; isolated and excluded {', '.join(m.excluded)}" if m.excluded else ""))
    elif m.sigma is None:
        print("fault test: skipped (reading noise unknown)")
    else:
        print(f"fault test: not possible ({len(m.names)} beams, {m.model} model: no redundancy)")
    return 0
