"""Calibrated kinematics figures (issue 21): the nominal closed form + Newton on the exact model.

An IRB 6640 with seeded Gaussian deviations (every joint's two axis tilts sigma mrad, its point
offset sigma mm per component, the flange point's; sigma = 0.1 and 0.5), 1000 poses = the
exact forward kinematics of joints uniform inside the limits. Per sigma:

* recovered: the fraction of poses where some converged branch equals the generating q within
  1e-6 rad modulo 2 pi (targets 99.5 % and 98 %);
* the largest residual of a converged branch (mm, rad) and the number of branches flagged not
  converged (of them, how many had an exact nominal seed);
* time per pose of :func:`drillrivet.runtime.robot_calibrated.solve_calibrated` over the batch
  (every branch, vectorised; target <= 100 us) and of ``solve_pose_batch`` (validation,
  windings, limits, FK verification and selection on top), beside the nominal kernel alone;
* the nominal closed form's error on the calibrated robot (the generating branch's answer
  through the exact forward kinematics; median / max mm);
* ik-geo 1.0.3 (optional peer, ``pip install ik-geo==1.0.3``): its ``spherical_two_parallel``
  on the nominal H, P and on the calibrated H, P (which breaks its assumptions silently): the
  answer nearest the generating q, its error on the calibrated robot (median / max mm).

Run with ``python -m benchmarks.robot_calibrated_bench [--quick|--tiny]`` (also in
``python -m benchmarks``).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from benchmarks.common import timeit

SIGMAS = (0.1, 0.5)
NEED = {0.1: 0.995, 0.5: 0.98}
US_PER_POSE = 100.0


def _cpu(fn, repeats: int) -> float:
    """CPU seconds (``time.process_time``) per call, median over repeats: on a loaded host the
    wall time also counts the other processes."""
    import statistics
    import time

    out = []
    for _ in range(repeats):
        c = time.process_time()
        fn()
        out.append(time.process_time() - c)
    return statistics.median(out)


def _wrap(a):
    return np.angle(np.exp(1j * np.asarray(a)))


def _ikgeo_errors(robot_exact, H, P, R, p, q):
    """ik-geo's spherical_two_parallel on (H, P): per pose the answer nearest q, its error on the
    exact model (mm); None without ik-geo."""
    try:
        import ik_geo
    except ImportError:
        return None
    from drillrivet.runtime.robot_calibrated import pose_error

    peer = ik_geo.Robot.spherical_two_parallel(np.asarray(H).tolist(), (np.asarray(P) / 1000.0).tolist())
    Rf = R @ robot_exact.R_NT.T
    pf = (p - np.einsum("nij,j->ni", Rf, robot_exact.p_NT)) / 1000.0
    best = np.full_like(q, np.nan)
    for i in range(len(R)):
        sols = peer.get_ik(Rf[i].T.tolist(), pf[i].tolist())
        if sols:
            Q = np.array([s for s, _ in sols])
            best[i] = Q[int(np.argmin(np.abs(_wrap(Q - q[i])).max(axis=1)))]
    ok = np.isfinite(best).all(axis=1)
    e_mm, _ = pose_error(robot_exact, best[ok], R[ok], p[ok])
    return e_mm, int((~ok).sum())


def figures(quick: bool = False, tiny: bool = False) -> dict:
    from drillrivet.models.robot import forward_pose, load_robot
    from drillrivet.models.robot_deviations import random_deviations
    from drillrivet.runtime.robot import kernel_all, solve_pose_batch
    from drillrivet.runtime.robot_calibrated import nominal_error, solve_calibrated

    n = 50 if tiny else 1000
    reps = 1 if tiny else (3 if quick else 7)
    nom = load_robot("irb6640")
    out = {}
    for sigma in SIGMAS:
        robot = random_deviations(nom, sigma_mm=sigma, sigma_mrad=sigma, seed=int(sigma * 100))
        rng = np.random.default_rng(21)
        q = rng.uniform(robot.lower, robot.upper, (n, robot.n))
        R, p = forward_pose(robot, q)
        sol = solve_calibrated(robot, R, p)
        hit = (np.abs(_wrap(sol.Q - q[:, None])).max(axis=2) < 1e-6) & sol.converged
        t_newton = timeit(lambda: solve_calibrated(robot, R, p), repeats=reps)
        c_newton = _cpu(lambda: solve_calibrated(robot, R, p), reps)
        t_batch = timeit(lambda: solve_pose_batch(R, p, robot, errors="mask"), repeats=reps)
        t_kernel = timeit(lambda: kernel_all(nom, R, p), repeats=reps)
        e_nom, _ = nominal_error(robot, R, p, q)
        g_nom = _ikgeo_errors(robot, nom.H, nom.P, R, p, q)
        g_cal = _ikgeo_errors(robot, robot.H, robot.P, R, p, q)
        conv = sol.converged
        out[sigma] = {
            "N": n, "recovered": float(hit.any(axis=1).mean()), "need": NEED[sigma],
            "converged_branches": int(conv.sum()), "branches": int(conv.size),
            "not_converged": int((~conv).sum()), "not_converged_seed_exact": int((~conv & ~sol.seed_ls).sum()),
            "max_res_mm": float(sol.res_mm[conv].max()), "max_res_rad": float(sol.res_rad[conv].max()),
            "median_iterations": float(np.median(sol.iterations[conv])),
            "newton_us_per_pose": t_newton.median / n * 1e6, "newton_min_us": t_newton.min / n * 1e6,
            "newton_cpu_us_per_pose": c_newton / n * 1e6, "loadavg_1min": __import__("os").getloadavg()[0],
            "solve_pose_batch_us_per_pose": t_batch.median / n * 1e6,
            "nominal_kernel_us_per_pose": t_kernel.median / n * 1e6,
            "nominal_err_median_mm": float(np.median(e_nom)), "nominal_err_max_mm": float(e_nom.max()),
            "ikgeo_nominal": None if g_nom is None else {"median_mm": float(np.median(g_nom[0])),
                                                         "max_mm": float(g_nom[0].max()), "none": g_nom[1]},
            "ikgeo_calibrated_hp": None if g_cal is None else {"median_mm": float(np.median(g_cal[0])),
                                                               "max_mm": float(g_cal[0].max()), "none": g_cal[1]},
        }
    return out


def add_rows(out: dict, row, quick: bool, tiny: bool) -> None:
    """Print the rows through ``row`` and store the figures in ``out['robot_calibrated']``."""
    figs = figures(quick, tiny)
    for s, f in figs.items():
        tag = f"calibrated irb6640 sigma {s} mm/mrad"
        row(f"{tag}: recovered, N={f['N']}", f"{100 * f['recovered']:.1f} %", f"target >= {100 * f['need']:g} %")
        row(f"{tag}: converged residual max", f"{f['max_res_mm']:.1e} mm / {f['max_res_rad']:.1e} rad",
            f"flagged not converged: {f['not_converged']} of {f['branches']} branches "
            f"({f['not_converged_seed_exact']} with an exact nominal seed)")
        row(f"{tag}: nominal + Newton, batch", f"{f['newton_us_per_pose']:.1f} us/pose",
            f"min {f['newton_min_us']:.1f}, CPU {f['newton_cpu_us_per_pose']:.1f} (load {f['loadavg_1min']:.1f}); "
            f"target <= {US_PER_POSE:g} us; nominal kernel "
            f"{f['nominal_kernel_us_per_pose']:.1f} us; solve_pose_batch {f['solve_pose_batch_us_per_pose']:.1f} us")
        row(f"{tag}: nominal closed form's error", f"{f['nominal_err_median_mm']:.3f} mm median",
            f"max {f['nominal_err_max_mm']:.3f} mm")
        for key, what in (("ikgeo_nominal", "ik-geo 1.0.3 on nominal H, P"),
                          ("ikgeo_calibrated_hp", "ik-geo 1.0.3 on calibrated H, P")):
            g = f[key]
            if g is None:
                row(f"{tag}: {what}", "absent", "pip install ik-geo==1.0.3")
            else:
                row(f"{tag}: {what}: error", f"{g['median_mm']:.3f} mm median",
                    f"max {g['max_mm']:.3f} mm, no answer on {g['none']} poses, no warning")
    out["robot_calibrated"] = {str(k): v for k, v in figs.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.robot_calibrated_bench")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--tiny", action="store_true")
    a = ap.parse_args(argv)
    out: dict = {}

    def row(name, value, note=""):
        print(f"  {name:60s} {value:>28s}  {note}", flush=True)

    add_rows(out, row, a.quick, a.tiny)
    return 0


if __name__ == "__main__":
    sys.exit(main())
