"""``drillrivet calibrate``: self-calibrate a rangefinder rig from readings on datum planes.

    drillrivet calibrate MEAS.csv --rig NOMINAL.yaml --out CALIBRATED.yaml [--json]
    drillrivet calibrate MEAS.csv --points POINTS.csv --rig NOMINAL.yaml --out CALIBRATED.yaml
    drillrivet calibrate --demo [--noise 0.01] [--seed 1] [--json]

MEAS.csv has the header ``a,b,c,d,L1,...,LN`` (one exact datum-plane pose per row, unit
normal, mm) or, with ``--points``, ``pose,L1,...,LN`` (an integer pose label per row);
POINTS.csv has the header ``pose,x,y,z``: the points measured on each datum plane (mm,
sensor-head frame), estimated together with the beams. The L columns follow the rig's beam
order. The output rig holds the calibrated origins and directions (toward the surface), the
reading sigma and each beam's 5x5 covariance (mm, deg). Without --sigma the reading noise is
estimated from the residuals and printed with its degrees of freedom and 95 % chi-square
interval, but the nominal rig's reading_sigma is kept (for the covariances and in the output
rig) unless --adopt-estimated-sigma. A calibration whose residuals fail the
goodness-of-fit test (chi-square against the given --sigma or the rig's reading_sigma) exits 1
and writes nothing, unless --accept-poor-fit. ``--demo`` runs seed 001's example and prints the
calibrated table beside the seed's Table 1, the normals with calibrated and nominal values, and
the verdict on the seed's "1 deg" claim.
"""

from __future__ import annotations

import argparse


def add_parser(subparsers) -> None:
    from drillrivet.cli.commands.options import nonneg_float, nonneg_int, positive_float

    p = subparsers.add_parser(
        "calibrate", help="calibrate rangefinder origins and directions from datum planes",
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="\n\n".join(__doc__.split("\n\n")[1:]))
    p.add_argument("measurements", nargs="?", metavar="MEAS.csv", help="measurement CSV")
    p.add_argument("--rig", metavar="NOMINAL.yaml", help="nominal rig description")
    p.add_argument("--out", metavar="CALIBRATED.yaml", help="calibrated rig to write")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--demo", action="store_true", help="run seed 001's example")
    p.add_argument("--noise", type=nonneg_float, default=None, metavar="MM",
                   help="--demo: reading noise in mm (default 0.01, assumed)")
    p.add_argument("--seed", type=nonneg_int, default=1, help="--demo: random seed (default 1)")
    p.add_argument("--sigma", type=positive_float, default=None, metavar="MM",
                   help="known reading noise in mm (default: estimated from the residuals)")
    p.add_argument("--adopt-estimated-sigma", action="store_true",
                   help="without --sigma: use the noise estimated from the residuals instead of "
                        "the nominal rig's reading_sigma (default: report the estimate, keep the "
                        "nominal)")
    p.add_argument("--points", metavar="POINTS.csv",
                   help="points measured on each datum plane (pose,x,y,z); MEAS.csv is then "
                        "pose,L1,...,LN")
    p.add_argument("--point-sigma", type=positive_float, default=None, metavar="MM",
                   help="known noise of the datum-plane points in mm (default: estimated)")
    p.add_argument("--outliers", choices=("none", "seed", "ksigma", "ransac"), default="none",
                   help="outlier policy of the datum-plane fits (default none)")
    p.add_argument("--accept-poor-fit", action="store_true",
                   help="write the result even if it fails the goodness-of-fit test")
    p.add_argument("--solver", choices=("snopt", "ipopt"), default="snopt")
    p.set_defaults(run=run, _parser=p)


def _fmt(v, nd=4) -> str:
    return "(" + ", ".join(f"{x:.{nd}f}" for x in v) + ")"


def _summary(res) -> str:
    std = res.std_mm_deg
    lines = [f"calibrated {len(res.names)} beams from {len(res.planes)} datum-plane poses "
             f"({'planes estimated from points' if res.inliers is not None else 'exact planes'}): "
             f"{res.solver}, {res.status}, {1e3 * res.solve_time:.1f} ms, "
             f"RMS residual {res.rms:.4g} mm, sigma {res.sigma if res.sigma else float('nan'):.4g}"
             f" mm ({res.sigma_source})",
             f"{'beam':6s} {'origin mm':>30s} {'direction (toward surface)':>30s} "
             f"{'std origin mm':>24s} {'std tilt deg':>16s} rank cond"]
    for i, name in enumerate(res.names):
        so = _fmt(std[i, :3], 4) if std is not None else "-"
        st = _fmt(std[i, 3:], 4) if std is not None else "-"
        lines.append(f"{name:6s} {_fmt(res.origins[i]):>30s} {_fmt(res.directions[i], 6):>30s} "
                     f"{so:>24s} {st:>16s} {res.rank[i]:4d} {res.condition[i]:.3g}")
    if res.inliers is not None:
        lines.append(f"datum planes (point sigma {res.point_sigma or float('nan'):.4g} mm):")
        for k, pose in enumerate(res.poses):
            sd = "" if res.plane_std is None else f"  std {_fmt(res.plane_std[k], 6)}"
            n_in = int(res.inliers[k].sum())
            lines.append(f"  pose {pose:>4s} {_fmt(res.planes[k], 6)}{sd}  points "
                         f"{n_in}/{res.inliers[k].size}")
    lines.append(res.fit.describe())
    if res.sigma_estimate is not None:
        lines.append(res.sigma_estimate.describe())
    return "\n".join(lines)


def _run_file(args) -> int:
    import json
    import sys
    from pathlib import Path

    from drillrivet.calibration.calibrate import calibrate
    from drillrivet.calibration import measurements as M
    from drillrivet.foundation.errors import InputFileError
    from drillrivet.io.files import check_distinct
    from drillrivet.models.rig import load_rig

    check_distinct(args.out, (args.measurements, args.rig, args.points))
    rig = load_rig(args.rig)
    opts = {"solver": args.solver, "sigma": args.sigma, "point_sigma": args.point_sigma,
            "outliers": args.outliers, "accept_poor_fit": args.accept_poor_fit,
            "adopt_estimated_sigma": args.adopt_estimated_sigma}
    if M.is_pose_form(args.measurements):
        if not args.points:
            raise InputFileError(args.measurements, "the pose,L1,... form needs --points "
                                 "POINTS.csv (the points measured on each datum plane)", 1)
        poses, L, _ = M.read_pose_readings(args.measurements, len(rig))
        datum = M.read_points(args.points, poses)
        res = calibrate(datum, L, rig, poses=poses, **opts)
    else:
        if args.points:
            raise InputFileError(args.measurements, "--points needs the header pose,L1,... "
                                 "(this file gives exact planes a,b,c,d)", 1)
        datum, L, lines = M.read_measurements(args.measurements, len(rig), lines=True)
        res = calibrate(datum, L, rig, poses=[f"{k} (line {n})" for k, n in enumerate(lines)],
                        **opts)
    out = res.to_rig(name=f"{rig.name}-calibrated")
    header = (f"Calibrated by `drillrivet calibrate {Path(args.measurements).name}` from the "
              f"nominal rig {rig.source}.\nmm and degrees; directions point from the origin toward "
              "the surface.\ncovariance: (x, y, z, tilt1, tilt2) in mm and deg, tilts about "
              "direction_basis.")
    if res.sigma_estimate is not None:
        header += f"\n{res.sigma_estimate.describe()}."
    if res.fit.passed is False:
        header += f"\nACCEPTED DESPITE A POOR FIT (--accept-poor-fit): {res.fit.describe()}"
    out.dump(args.out, header=header)
    if res.fit.passed is False:
        print(f"warning: {res.fit.describe()}; written anyway (--accept-poor-fit)",
              file=sys.stderr)
    if args.json:
        d = res.to_dict()
        d["out"] = str(args.out)
        print(json.dumps(d, indent=2, allow_nan=False))
    else:
        print(_summary(res))
        print(f"wrote {args.out}")
    return 0


def _run_demo(args) -> int:
    import json

    from drillrivet.calibration import example as ex

    noise = ex.DEMO_NOISE if args.noise is None else args.noise
    if not noise >= 0:
        args._parser.error("--noise must be >= 0")
    if args.seed < 0:
        args._parser.error(f"--seed must be >= 0, got {args.seed}")
    rep = ex.reproduce(noise=noise, seed=args.seed, solver=args.solver)
    exact = rep if noise == 0 else ex.reproduce(noise=0.0, solver=args.solver)
    verdict = ex.verdict_numbers()
    reproducible, verdict_text = ex.verdict(verdict)
    cal = rep["calibration"]
    if args.json:
        d = {"noise_mm": noise, "seed": args.seed, "calibration": cal.to_dict(),
             "table1": {k: {"origin": list(o), "mnq": list(m)} for k, (o, m) in ex.TABLE1.items()},
             "normal_calibrated": rep["normal_calibrated"].tolist(),
             "normal_calibrated_uncertainty_deg": rep["normal_calibrated_uncertainty_deg"],
             "calibrated_normal_error_deg": rep["calibrated_normal_error_deg"],
             "normal_nominal": rep["normal_nominal"].tolist(),
             "nominal_normal_error_deg": rep["nominal_normal_error_deg"],
             "noise_free_max_origin_error_mm": exact["calibrated_max_origin_error_mm"],
             "noise_free_max_direction_error_deg": exact["calibrated_max_direction_error_deg"],
             "verdict": verdict, "reproducible": reproducible}
        print(json.dumps(d, indent=2, allow_nan=False))
        return 0
    std = cal.std_mm_deg
    P = rep["planes"]
    print("Seed 001 example, rebuilt (docs/seed001.md): truth = Table 1, nominal = design intent "
          "(LR4 origin 0.1 mm farther from the datum plane, LR3 parallel to the others).")
    print(f"Datum-plane design: {len(P)} poses (datum plane at -10/0/+10 mm; tilted "
          f"{ex.DESIGN_TILT_DEG:g} deg about 4 axes at -10/+10 mm); readings "
          f"{rep['readings'].min():.1f}-{rep['readings'].max():.1f} mm; reading noise "
          f"{noise:g} mm (assumed), seed {args.seed}; {cal.solver}, "
          f"{1e3 * cal.solve_time:.1f} ms.")
    print()
    print("Calibrated rig beside Table 1. Directions in the seed's sign (m, n, q) = -u; "
          "this project stores u (toward the surface).")
    print(f"{'beam':5s} {'':10s} {'x':>9s} {'y':>9s} {'z':>9s}   {'m':>7s} {'n':>7s} {'q':>7s}")
    for i, name in enumerate(cal.names):
        o_t, m_t = ex.TABLE1[name]
        mnq = -cal.directions[i]
        print(f"{name:5s} {'calibrated':10s} {cal.origins[i][0]:9.3f} {cal.origins[i][1]:9.3f} "
              f"{cal.origins[i][2]:9.3f}   {mnq[0]:7.4f} {mnq[1]:7.4f} {mnq[2]:7.4f}")
        if std is not None:
            print(f"{'':5s} {'+- 1 sigma':10s} {std[i][0]:9.3f} {std[i][1]:9.3f} {std[i][2]:9.3f}"
                  f"   tilt std {std[i][3]:.3f}, {std[i][4]:.3f} deg")
        print(f"{'':5s} {'Table 1':10s} {o_t[0]:9.2f} {o_t[1]:9.2f} {o_t[2]:9.2f}   "
              f"{m_t[0]:7.3f} {m_t[1]:7.3f} {m_t[2]:7.3f}")
    print(f"max |calibrated - Table 1|: origin {rep['calibrated_max_origin_error_mm']:.4g} mm, "
          f"direction {rep['calibrated_max_direction_error_deg']:.4g} deg "
          f"(noise-free: {exact['calibrated_max_origin_error_mm']:.2g} mm, "
          f"{exact['calibrated_max_direction_error_deg']:.2g} deg)")
    print()
    n0 = P[0, :3]
    print(f"Normal of the theoretical datum plane {_fmt(n0, 6)} measured from 4 readings:")
    print(f"  calibrated values: {_fmt(rep['normal_calibrated'], 6)}  error "
          f"{rep['calibrated_normal_error_deg']:.4f} deg, uncertainty "
          f"{rep['normal_calibrated_uncertainty_deg']:.4f} deg  (seed prints "
          f"{_fmt(ex.PRINTED_NORMAL_CALIBRATED, 3)})")
    print(f"  nominal values:    {_fmt(rep['normal_nominal'], 6)}  error "
          f"{rep['nominal_normal_error_deg']:.4f} deg  (seed prints "
          f"{_fmt(ex.PRINTED_NORMAL_NOMINAL, 3)}, {verdict['printed_nominal_error_deg']:.3f} deg off)")
    print()
    ratio = verdict["printed_nominal_error_deg"] / verdict["worst_both_deg"]
    where = (f"{ratio:.0f}x below" if ratio > 1 else f"{1 / ratio:.2g}x") + " the printed"
    print(f"Verdict on 'about 1 deg if uncalibrated': {verdict_text} from the stated installation "
          f"errors (their worst case {'reaches' if reproducible else 'stays below'} "
          f"{100 * ex.REPRODUCED_SHARE:g} % of the printed error).")
    print(f"  noise-free, nominal values: {verdict['nominal_normal_error_deg']:.4f} deg; worst "
          f"case over LR3's tilt axis and LR4's sign: {verdict['worst_both_deg']:.4f} deg "
          f"(LR4 0.1 mm alone {verdict['worst_shift_only_deg']:.4f}, LR3 0.5 deg alone "
          f"{verdict['worst_tilt_only_deg']:.4f}), {where} "
          f"{verdict['printed_nominal_error_deg']:.3f} deg.")
    print(f"  1 deg would need LR4's origin {verdict['shift_for_1deg_mm']:.2f} mm off, or LR3 "
          f"tilted {verdict['tilt_for_1deg_deg']:.1f} deg.")
    return 0


def run(args) -> int:
    if args.demo:
        if args.measurements or args.out:
            args._parser.error("--demo takes no MEAS.csv and no --out")
        return _run_demo(args)
    missing = [n for n, v in (("MEAS.csv", args.measurements), ("--rig", args.rig),
                              ("--out", args.out)) if not v]
    if missing:
        args._parser.error(f"missing {', '.join(missing)} (or use --demo)")
    return _run_file(args)
