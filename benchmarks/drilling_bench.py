"""Robotic drilling figures (issue 21): the 5-D drilling task on an IRB 6640 with report 05's
offset drilling end effector, on report 05's 200-hole panel (holes in a serpentine order: rows
of the panel's height, alternately left to right and back, as a drilling program visits them).

* ``solve_drilling`` per target: the 1-degree roll sweep over every branch (one batch of
  360 x 8 closed-form solves), the criterion (lateral deflection under the thrust) of every
  admissible candidate vectorised, Brent around the best sample; target <= 3 ms. Wall and CPU
  (``time.process_time``) are both given: on a loaded host the wall time counts other processes;
* ``solve_drilling_panel`` per target (the panel's sweeps in blocks of holes + the programme);
* the panel's total joint motion (range-normalised: 1 = one joint across its whole range, and
  in degrees summed over joints) of the dynamic programme against the hole-by-hole choice
  (``solve_drilling`` at each hole alone, and each hole's best on the programme's grid), with
  the median and largest deflection of each;
* the coaxial shortcut: a spindle on A6's axis, ``solve_drilling`` direct against the sweep;
* Drake's ``InverseKinematics`` of the drilling task seeded from ``solve_drilling``'s choice
  and from the panel's (optional: pydrake): the largest TCP distance to the hole and to the
  choice (mm), the largest joint change.

Run with ``python -m benchmarks.drilling_bench [--quick|--tiny]`` (also in ``python -m benchmarks``).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time

import numpy as np

MS_PER_TARGET = 3.0
K_DIAG = (5e6, 5e6, 3e6, 1e6, 1e6, 5e5)
R_COAX = np.column_stack([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])


def _times(fn, repeats: int):
    """(wall, cpu) seconds per call: median over repeats (one warm-up call)."""
    fn()
    w, c = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        w.append(time.perf_counter() - t0)
        c.append(time.process_time() - c0)
    return statistics.median(w), statistics.median(c), min(w), min(c)


def figures(quick: bool = False, tiny: bool = False) -> dict:
    from drillrivet.reports.robot_study import drilling_robot, panel, serpentine
    from drillrivet.runtime.drilling import solve_drilling
    from drillrivet.runtime.drilling_panel import joint_motion, solve_drilling_panel

    n = 20 if tiny else 200
    reps = 1 if tiny else 3
    robot = drilling_robot()
    P, N = panel(n, seed=0)
    order = serpentine(P)
    P, N = P[order], N[order]
    opts = {"stiffness": K_DIAG, "thrust_n": 200.0}
    out: dict = {"N": n, "loadavg_1min": os.getloadavg()[0]}

    sols = []

    def each():
        sols.clear()
        sols.extend(solve_drilling(p, a, robot, **opts) for p, a in zip(P, N))

    w, c, wmin, cmin = _times(each, reps)
    out["solve_drilling_ms"] = {"wall": w / n * 1e3, "cpu": c / n * 1e3, "wall_min": wmin / n * 1e3,
                                "cpu_min": cmin / n * 1e3}
    dp = []

    def run_panel():
        dp[:] = [solve_drilling_panel(P, N, robot, weight=0.1, **opts)]

    w, c, wmin, cmin = _times(run_panel, reps)
    out["panel_ms"] = {"wall": w / n * 1e3, "cpu": c / n * 1e3, "wall_min": wmin / n * 1e3, "cpu_min": cmin / n * 1e3}
    dp = dp[0]
    hole = solve_drilling_panel(P, N, robot, method="hole", **opts)
    q_each = np.array([list(s.q.values()) for s in sols])
    v_each = np.array([s.value for s in sols])

    def motion(q):
        d = np.abs(np.diff(q, axis=0))
        return float(joint_motion(robot, q).sum()), float(np.degrees(d).sum())

    out["motion"] = {
        "dp": motion(dp.q), "hole_by_hole": motion(q_each), "hole_grid": motion(hole.q),
        "deflection_mm": {"dp": (float(np.median(dp.value)), float(dp.value.max())),
                          "hole_by_hole": (float(np.median(v_each)), float(v_each.max())),
                          "hole_grid": (float(np.median(hole.value)), float(hole.value.max()))},
        "weight": 0.1, "roll_step_deg": 5.0}
    from drillrivet.models.robot import forward_pose

    coax = robot.replace(R_NT=R_COAX, p_NT=np.array([150.0, 0.0, 0.0]))
    m = min(n, 50)
    rng = np.random.default_rng(7)                  # holes the spindle reaches: FK of joints inside half the limits
    qc = rng.uniform(coax.lower * 0.5, coax.upper * 0.5, (4 * m, coax.n))
    qc = qc[np.abs(np.sin(qc[:, 4])) > 0.2][:m]                   # away from the wrist singularity
    Rc, Pc = forward_pose(coax, qc)
    Nc = Rc[:, :, 2]
    w_d, c_d, _, _ = _times(lambda: [solve_drilling(p, a, coax, **opts) for p, a in zip(Pc, Nc)], reps)
    w_s, c_s, _, _ = _times(lambda: [solve_drilling(p, a, coax, direct=False, **opts) for p, a in zip(Pc, Nc)], reps)
    d_vals = np.array([solve_drilling(p, a, coax, **opts).value for p, a in zip(Pc, Nc)])
    s_vals = np.array([solve_drilling(p, a, coax, direct=False, **opts).value for p, a in zip(Pc, Nc)])
    out["coaxial"] = {"direct_ms_cpu": c_d / m * 1e3, "sweep_ms_cpu": c_s / m * 1e3,
                      "direct_ms_wall": w_d / m * 1e3, "sweep_ms_wall": w_s / m * 1e3,
                      "max_rel_diff": float(np.max(np.abs(d_vals - s_vals) / s_vals))}
    out["drake"] = _drake(robot, P, N, dp.q) if not tiny else None
    out["drake_each"] = _drake(robot, P, N, q_each) if not tiny else None
    return out


def _drake(robot, P, N, Q):
    try:
        from drillrivet.optimization.robot_drilling_ik import solve_drilling_ik
        from drillrivet.optimization.robot_ik import robot_plant
    except ImportError:
        return None
    rp = robot_plant(robot)
    worst_hole, worst_choice, worst_q, fails, ts = 0.0, 0.0, 0.0, 0, []
    for p, a, q in zip(P, N, Q):
        s = solve_drilling_ik(rp, p, a, guess=q)
        ts.append(s.time_s)
        if not s.success:
            fails += 1
            continue
        worst_hole = max(worst_hole, s.position_error_mm)
        worst_choice = max(worst_choice, float(np.linalg.norm(rp.tool_pose(s.q)[1] - rp.tool_pose(q)[1])))
        worst_q = max(worst_q, float(np.abs(s.q - q).max()))
    return {"max_mm_to_hole": worst_hole, "max_mm_to_choice": worst_choice, "max_dq_rad": worst_q,
            "failures": fails, "median_ms": statistics.median(ts) * 1e3}


def add_rows(out: dict, row, quick: bool, tiny: bool) -> None:
    """Print the rows through ``row`` and store the figures in ``out['drilling']``."""
    f = figures(quick, tiny)
    n = f["N"]
    s = f["solve_drilling_ms"]
    row(f"solve_drilling per target (1 deg sweep + Brent), N={n}", f"{s['cpu']:.2f} ms CPU",
        f"wall {s['wall']:.2f} ms (min {s['wall_min']:.2f}); target <= {MS_PER_TARGET:g} ms; "
        f"load {f['loadavg_1min']:.1f}")
    s = f["panel_ms"]
    row(f"solve_drilling_panel per target (5 deg grid + DP), N={n}", f"{s['cpu']:.2f} ms CPU",
        f"wall {s['wall']:.2f} ms (min {s['wall_min']:.2f})")
    mo = f["motion"]
    dfl = mo["deflection_mm"]
    for key, what in (("dp", "dynamic programme (weight 0.1)"), ("hole_by_hole", "hole by hole (solve_drilling)"),
                      ("hole_grid", "hole by hole (the DP's 5 deg grid)")):
        row(f"panel joint motion, {what}", f"{mo[key][0]:.2f} ranges",
            f"{mo[key][1]:.0f} deg summed; deflection median {dfl[key][0]:.4f} mm, max {dfl[key][1]:.4f} mm")
    co = f["coaxial"]
    row("coaxial spindle: solve_drilling direct | swept", f"{co['direct_ms_cpu']:.2f} | {co['sweep_ms_cpu']:.2f} ms CPU",
        f"largest relative difference of the deflection {co['max_rel_diff']:.1e}")
    for key, what in (("drake_each", "solve_drilling's choice"), ("drake", "the panel's choice")):
        dk = f[key]
        if dk is not None:
            row(f"Drake 5-D IK seeded from {what}, N={n}", f"{dk['max_mm_to_choice']:.1e} mm",
                f"to the hole {dk['max_mm_to_hole']:.1e} mm; largest joint change {dk['max_dq_rad']:.1e} rad; "
                f"failures {dk['failures']}; {dk['median_ms']:.1f} ms per solve")
    out["drilling"] = f


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.drilling_bench")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--tiny", action="store_true")
    a = ap.parse_args(argv)
    out: dict = {}

    def row(name, value, note=""):
        print(f"  {name:60s} {value:>24s}  {note}", flush=True)

    add_rows(out, row, a.quick, a.tiny)
    return 0


if __name__ == "__main__":
    sys.exit(main())
