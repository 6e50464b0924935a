"""``drillrivet crosscheck``: the closed form against Drake's InverseKinematics (mm, degrees).

    drillrivet crosscheck                       # seed 000: 200 seeded targets, every case
    drillrivet crosscheck --machine FILE|NAME   # any machine (a description, or a shipped name)
    drillrivet crosscheck --samples N --seed S --json
    drillrivet crosscheck --formulations        # the IK formulations compared (accuracy, time)
    drillrivet crosscheck --machine irb6640     # a six-axis robot: every branch against Drake

Exit code 0 when Drake solved every target and every axis agrees with the closed form within
1e-6 mm / 1e-6 deg, 1 otherwise. pydrake is imported only when the command runs.
"""

from __future__ import annotations

import sys


def add_parser(sub) -> None:
    from drillrivet.cli.commands.options import MAX_SAMPLES, int_between, nonneg_int

    p = sub.add_parser(
        "crosscheck", help="compare the closed form with Drake's InverseKinematics over the workspace",
        description="Draw N seeded random reachable targets, solve each with the closed form and "
                    "with Drake (serial and, with support columns, closed-chain plant, description "
                    "and wide limits, seeded and from the zero pose) and report per axis the max and median difference, the "
                    "branches, the Drake failures and the median solve times.")
    p.add_argument("--samples", type=int_between(1, MAX_SAMPLES), default=200, metavar="N",
                   help=f"number of targets (default 200, at most {MAX_SAMPLES})")
    p.add_argument("--seed", type=nonneg_int, default=0, metavar="S", help="random seed (default 0)")
    p.add_argument("--machine", metavar="FILE|NAME",
                   help="machine description YAML or a shipped machine's name (default: seed 000)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--no-pogo", action="store_true", help="skip the closed-chain POGO case")
    p.add_argument("--no-wide", action="store_true", help="skip the wide-limit cases (second branch)")
    p.add_argument("--formulations", action="store_true",
                   help="instead: compare the IK formulations (axis constraint, tolerances)")
    p.set_defaults(run=run)


def _fmt(v, unit="") -> str:
    return "      -" if v is None else f"{v:9.2e}{unit}"


def run(args) -> int:
    import json

    from drillrivet.application.api import is_robot
    from drillrivet.models.machine import load_machine

    if args.machine and is_robot(args.machine):
        return _robot(args)

    machine = load_machine(args.machine) if args.machine else load_machine()
    AXES = machine.axes

    from drillrivet.application import crosscheck as cc
    from drillrivet.optimization import ik_program as dik

    if args.formulations:
        study = cc.formulations(args.samples, args.seed, machine)
        if args.json:
            print(json.dumps({"samples": args.samples, "seed": args.seed, "solver": dik.SOLVER_NAME,
                              "formulations": study}, indent=2))
            return 0
        print(f"IK formulations on {args.samples} targets (seed {args.seed}), SNOPT, guesses = closed "
              f"form perturbed by +-{cc.PERTURB_MM:g} mm / +-{cc.PERTURB_DEG:g} deg")
        print(f"{'formulation':20s} {'accepted':>9s} {'axis err: median':>17s} {'max':>9s} "
              f"{'max pos err':>12s} {'max |diff|':>11s} {'median t':>9s}")
        for k, v in study.items():
            print(f"{k:20s} {v['accepted']:4d}/{v['solves']:<4d} {v['median_axis_error_rad']:13.2e} rad "
                  f"{v['max_axis_error_rad']:9.2e} {v['max_position_error_mm']:9.2e} mm "
                  f"{v['max_abs_diff']:11.2e} {v['median_solve_time_s'] * 1e3:6.2f} ms")
        print("(accepted: SNOPT success and every condition within 1e-6 mm / 1e-8 rad; errors and "
              "|diff| (mm or deg, vs the closed form) over all solves, accepted or not)")
        print("(cost = chosen: every tool's point and a second point on its axis as least-squares "
              "costs, tolerances 1e-12; points: the main tool as constraints; see "
              "drillrivet.optimization.ik_program)")
        return 0

    cases = tuple(c for c in cc.CASES if not (args.no_pogo and c == "pogo")
                  and not (args.no_wide and c == "wide"))
    progress = None
    if not args.json and sys.stderr.isatty() and args.samples >= 50:
        from tqdm import tqdm

        def progress(it):
            return tqdm(it, desc="crosscheck", unit="target", file=sys.stderr)
    report = cc.crosscheck(args.samples, args.seed, machine, cases=cases,
                           multistart=not args.no_wide, progress=progress)
    d = report.as_dict()
    if args.json:
        print(json.dumps(d, indent=2))
        return 0 if report.ok else 1

    tol = ", ".join(f"{k} {v:g}" for k, v in dik.TOLERANCES.items())
    print(f"Drake cross-check of the closed form: {args.samples} targets (seed {args.seed}, "
          f"{report.draws} draws), machine {report.machine}")
    print(f"solver {dik.SOLVER_NAME} ({tol}); a solve is accepted at "
          f"{dik.POSITION_TOL_MM:g} mm / {dik.ANGLE_TOL_RAD:g} rad\n")
    print(f"{'case':11s} {'solves':>6s} {'failures':>8s} {'branch +1/-1':>12s} {'agree':>6s} "
          f"{'max|diff|':>9s}  description")
    for k, c in d["cases"].items():
        mx = [v for v in c["max_abs_diff"].values() if v is not None]
        br = f"{c['branches_found']['+1']}/{c['branches_found']['-1']}"
        print(f"{k:11s} {c['solves']:6d} {c['failures']:8d} {br:>12s} {c['branch_agreement']:6d} "
              f"{_fmt(max(mx) if mx else None)}  {c['description']}")
        for r in c["failure_reasons"]:
            print(f"{'':11s} failure: {r}")
        if c["restarted"]:
            print(f"{'':11s} {c['restarted']} targets ended in a local minimum from the zero pose and "
                  f"were restarted from random poses (at most {cc.MULTISTART} starts)")
    if report.closed_form_failures:
        print(f"{'':11s} closed form: no feasible branch for {report.closed_form_failures} targets")
    print(f"\n{'axis':5s} {'unit':4s} {'max|diff|':>9s} {'median|diff|':>12s}   (Drake - closed form, all cases)")
    med = d["median_abs_diff"]
    for a in AXES:
        unit = "deg" if machine.is_rotary(a) else "mm"
        print(f"{a:5s} {unit:4s} {_fmt(d['max_abs_diff'][a])} {_fmt(med[a]):>12s}")
    ex = d["branches_exercised"]
    print(f"\nbranches exercised (accepted Drake solutions): +1: {ex['+1']}, -1: {ex['-1']}")
    if d["multistart"]:
        m = d["multistart"]
        print(f"multi-start ({m['starts']} starts: zero pose + random, wide limits, no closed-form "
              f"input): found every feasible branch for {m['found_all']}/{m['targets']} targets "
              f"(branch +1 {m['found']['+1']}/{m['feasible']['+1']}, -1 {m['found']['-1']}/"
              f"{m['feasible']['-1']}), none for {m['found_none']}, disagreeing with the closed "
              f"form: {m['mismatch']}")
    t = d["median_time_s"]
    extra = ", ".join(f"{k[6:]} {v * 1e3:.2f} ms" for k, v in t.items()
                      if k.startswith("drake_") and k != "drake_solver_only" and v is not None)
    print(f"median time per solve: closed form {t['closed_form'] * 1e3:.3f} ms, Drake "
          f"{t['drake'] * 1e3:.2f} ms (SNOPT alone {t['drake_solver_only'] * 1e3:.2f} ms; {extra})"
          if t["drake"] is not None else f"median time: closed form {t['closed_form'] * 1e3:.3f} ms")
    verdict = "PASS" if report.ok else "FAIL"
    print(f"\n{verdict}: {report.failures} Drake failures; every axis within {cc.TOL_MM:g} mm / "
          f"{cc.TOL_DEG:g} deg: {'yes' if report.within_tolerance() else 'NO'}")
    return 0 if report.ok else 1


def _robot(args) -> int:
    """``crosscheck --machine ROBOT``: Drake's InverseKinematics against every closed-form branch."""
    import json

    from drillrivet.application import robot_crosscheck as cc
    from drillrivet.application.api import resolve_robot, robot_module
    from drillrivet.foundation.errors import OptionError
    from drillrivet.optimization import robot_ik as rik

    if args.formulations:
        raise OptionError("--formulations", "--formulations compares the five-axis IK formulations; "
                          "not for a robot")
    robot = resolve_robot(args.machine)
    robot_module(robot)           # a robot the closed form refuses is refused here, with its reason
    progress = None
    if not args.json and sys.stderr.isatty() and args.samples >= 50:
        from tqdm import tqdm

        def progress(it):
            return tqdm(it, desc="crosscheck", unit="pose", file=sys.stderr)
    rep = cc.robot_crosscheck(args.samples, args.seed, robot, progress=progress)
    d = rep.as_dict()
    if args.json:
        print(json.dumps(d, indent=2))
        return 0 if rep.ok else 1
    print(f"Drake cross-check of the closed form: {args.samples} poses (seed {args.seed}), robot {robot.name}")
    print(f"SNOPT ({', '.join(f'{k} {v:g}' for k, v in rik.TOLERANCES.items())}); a solve is accepted at "
          f"{rik.POSITION_TOL_MM:g} mm / {rik.ANGLE_TOL_RAD:g} rad; a solution equals a branch within "
          f"max({cc.ROBOT_TOL_DEG:g} deg, {cc.MATCH_SAFETY:g} (|r_Drake| + |r_branch|) / sigma_min) (modulo 360)\n")
    print(f"solves: {rep.solves} ({rep.from_branch} from each feasible branch perturbed by "
          f"+-{cc.ROBOT_PERTURB_DEG:g} deg, {rep.from_zero} from the zero pose; {rep.restarted} of those "
          f"restarted from random poses, at most {cc.ROBOT_MULTISTART} starts)")
    print(f"failures: {rep.failures}; generating joints missed by the closed form: {rep.generating_missed}")
    for r in rep.failure_reasons:
        print(f"  failure: {r}")
    print(f"max |Drake - closed form| over matched solutions: {rep.max_abs_diff_deg:.3g} deg "
          f"({rep.beyond_1e6_deg} beyond 1e-6 deg; {rep.conditioned} matched within a conditioned tolerance, "
          f"the largest {rep.max_tolerance_deg:.3g} deg)")
    ex = ", ".join(f"{k}: {v}" for k, v in d["branches_exercised"].items())
    print(f"branches exercised (Drake solutions per closed-form branch): {ex}")
    t = d["median_time_s"]
    if t["drake"] is not None:
        print(f"median time per solve: closed form {t['closed_form'] * 1e3:.3f} ms (every branch), "
              f"Drake {t['drake'] * 1e3:.2f} ms")
    print(f"\n{'PASS' if rep.ok else 'FAIL'}: {rep.failures} failures in {rep.solves} Drake solves")
    return 0 if rep.ok else 1
