"""The robots' Drake cross-check (issue 20): ``drillrivet crosscheck --machine ROBOT`` per robot.

Two tables, for each shipped robot (irb6640, kr_quantec, ur5):

* the cross-check itself (:func:`drillrivet.application.robot_crosscheck.robot_crosscheck`,
  per seed, ``--seeds``, default 0): Drake solves, failures, generating joints missed by the closed form, the largest
  |Drake - closed form| of a matched solution, how many matches needed a conditioned tolerance,
  the median Drake time per solve and the wall time of the run;
* stage 3 (``robot_ik.refine_pose``) on and off, side by side on the same poses and guesses
  (the cross-check's starts from each feasible branch perturbed, the two variants alternated
  solve by solve, so both see the same load): solves not accepted, accepted but matched to no
  branch within ``ROBOT_TOL_DEG``, the largest residual (mm) and median time per solve, wall
  and CPU (``time.process_time``: on a loaded host the wall time also counts the others).

Run with ``python -m benchmarks.robot_crosscheck_bench [--samples N] [--compare M] [--seeds S ...]``
(defaults 1000, 200 and 0; ``--quick``: 100 and 30; e.g. ``--seeds 0 1 2 3 4 --compare 0``).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

ROBOTS = ("irb6640", "kr_quantec", "ur5")


def crosscheck_row(name: str, samples: int, seed: int = 0) -> dict:
    from drillrivet.application.robot_crosscheck import robot_crosscheck

    t0, c0 = time.perf_counter(), time.process_time()
    rep = robot_crosscheck(samples, seed, name)
    d = rep.as_dict()
    return {"robot": name, "samples": samples, "solves": rep.solves, "failures": rep.failures,
            "generating_missed": rep.generating_missed, "max_abs_diff_deg": rep.max_abs_diff_deg,
            "conditioned_matches": rep.conditioned, "drake_median_ms": d["median_time_s"]["drake"] * 1e3,
            "wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0,
            "failure_reasons": rep.failure_reasons}


def compare_refine(name: str, samples: int, seed: int = 0) -> dict:
    """Stage 3 off and on, alternated on the cross-check's starts from the feasible branches."""
    from drillrivet.application.api import resolve_robot
    from drillrivet.application.robot_crosscheck import ROBOT_TOL_DEG, robot_samples
    from drillrivet.application.robot_crosscheck import _wrapped_deg
    from drillrivet.optimization import robot_ik as rik

    robot = resolve_robot(name)
    rp = rik.robot_plant(robot)
    out = {v: {"wall": [], "cpu": [], "rejected": 0, "unmatched": 0, "max_res_mm": 0.0} for v in (False, True)}
    for smp in robot_samples(samples, seed, robot, rp):
        for g in (smp.guesses or {}).values():
            for refine in (False, True):
                c0 = time.process_time()
                ds = rik.solve_pose_ik(rp, smp.R, smp.p, guess=g, refine=refine)
                o = out[refine]
                o["cpu"].append(time.process_time() - c0)
                o["wall"].append(ds.time_s)
                if not ds.success:
                    o["rejected"] += 1
                    continue
                o["max_res_mm"] = max(o["max_res_mm"], ds.position_error_mm)
                if min(_wrapped_deg(ds.q, q) for q in smp.branches.values()) > ROBOT_TOL_DEG:
                    o["unmatched"] += 1
    return {"robot": name, "samples": samples,
            **{("refined" if v else "snopt_only"): {"solves": len(o["wall"]), "rejected": o["rejected"],
                                                     "unmatched_at_floor": o["unmatched"],
                                                     "max_position_error_mm": o["max_res_mm"],
                                                     "median_wall_ms": float(np.median(o["wall"]) * 1e3),
                                                     "median_cpu_ms": float(np.median(o["cpu"]) * 1e3)}
               for v, o in out.items()}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.robot_crosscheck_bench")
    ap.add_argument("--samples", type=int, default=None)
    ap.add_argument("--compare", type=int, default=None)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--robots", nargs="+", default=list(ROBOTS))
    ap.add_argument("--seeds", nargs="+", type=int, default=[0])
    a = ap.parse_args(argv)
    samples = a.samples or (100 if a.quick else 1000)
    compare = a.compare if a.compare is not None else (30 if a.quick else 200)
    with open("/proc/loadavg") as f:
        print(f"load average at start: {f.read().split()[:3]}", flush=True)
    print(f"\ncross-check, {samples} poses per seed")
    print(f"{'robot':11s} {'seed':>4s} {'solves':>7s} {'failures':>8s} {'missed':>6s} {'max diff deg':>12s} "
          f"{'conditioned':>11s} {'Drake ms':>8s} {'wall s':>7s} {'cpu s':>7s}")
    failed = 0
    for name in a.robots:
        for seed in a.seeds:
            r = crosscheck_row(name, samples, seed)
            failed += r["failures"] + r["generating_missed"]
            print(f"{name:11s} {seed:4d} {r['solves']:7d} {r['failures']:8d} {r['generating_missed']:6d} "
                  f"{r['max_abs_diff_deg']:12.2g} {r['conditioned_matches']:11d} {r['drake_median_ms']:8.2f} "
                  f"{r['wall_s']:7.1f} {r['cpu_s']:7.1f}", flush=True)
            for why in r["failure_reasons"]:
                print(f"    {why}")
    if compare:
        print(f"\nstage 3 off / on, the same {compare} poses and guesses (from each feasible branch perturbed)")
        print(f"{'robot':11s} {'variant':10s} {'solves':>7s} {'rejected':>8s} {'unmatched':>9s} "
              f"{'max res mm':>10s} {'wall ms':>8s} {'cpu ms':>7s}")
        for name in a.robots:
            r = compare_refine(name, compare)
            for v in ("snopt_only", "refined"):
                o = r[v]
                print(f"{name:11s} {v:10s} {o['solves']:7d} {o['rejected']:8d} {o['unmatched_at_floor']:9d} "
                      f"{o['max_position_error_mm']:10.2g} {o['median_wall_ms']:8.2f} {o['median_cpu_ms']:7.2f}",
                      flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
