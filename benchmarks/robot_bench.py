"""Six-axis robot figures: the closed-form batch kernel (every branch) against EAIK and ik-geo per
call, ``solve_pose`` single call, and Drake's InverseKinematics beside them.

Per shipped robot, on the same seeded random poses (joints uniform inside the limits):

* kernel: the generated ``inverse_all`` over N poses at once (every branch, no validation), time
  per pose;
* EAIK 1.2.2 (``HPRobot.IK``, one call per pose, every solution) and ik-geo 1.0.3
  (``Robot.<family>(H, P).get_ik``, one call per pose) -- optional peers
  (``pip install drillrivet[robots-peers]``), skipped with a note when absent;
* ``drillrivet.solve_pose``: one call (validation, every branch verified by FK, selection), and
  its fast path ``all_branches=False``;
* Drake: ``optimization.robot_ik.solve_pose_ik`` from a perturbed generating q (warm) and from
  the zero pose (cold), with the number of failures.

Run with ``python -m benchmarks`` (or ``python -m benchmarks.robot_bench``).
"""

from __future__ import annotations

import math
import time

import numpy as np

from benchmarks.common import timeit

ROBOTS = ("irb6640", "kr_quantec", "ur5")
#: the issue's targets: kernel <= 0.75x EAIK per call; solve_pose <= 60 us
KERNEL_VS_EAIK = 0.75
SOLVE_POSE_US = 60.0


def poses(robot, n: int, seed: int = 20):
    from drillrivet.models.robot import forward_pose

    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -math.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, math.pi)
    q = rng.uniform(lo, hi, (n, robot.n))
    R, p = forward_pose(robot, q)
    return q, R, p


def _flange(robot, R, p):
    """Flange poses (metres) of tool poses (mm): what EAIK and ik-geo solve for."""
    Rf = R @ robot.R_NT.T
    pf = p - np.einsum("nij,j->ni", Rf, robot.p_NT)
    return Rf, pf / 1000.0


def _per_call(fn, items, repeats: int):
    """Seconds per call of fn(item) over the items, median of repeats."""
    def loop():
        for it in items:
            fn(it)
    t = timeit(loop, repeats=repeats)
    k = len(items)
    return type(t)(t.median / k, t.min / k, t.max / k, t.repeats)


def _cpu_per_call(fn, items, repeats: int) -> float:
    """The best CPU time (``time.thread_time``) per call of fn(item) over the items: on a loaded
    host the steadier figure beside the wall time."""
    best = float("inf")
    for _ in range(max(repeats, 3)):
        t = time.thread_time()
        for it in items:
            fn(it)
        best = min(best, (time.thread_time() - t) / len(items))
    return best


def eaik_per_call(robot, R, p, repeats):
    try:
        from eaik.IK_HP import HPRobot
    except ImportError:
        return None
    peer = HPRobot(robot.H, robot.P / 1000.0)
    Rf, pf = _flange(robot, R, p)
    Ts = []
    for i in range(len(R)):
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = Rf[i], pf[i]
        Ts.append(T)
    return _per_call(peer.IK, Ts, repeats)


def ikgeo_per_call(robot, family: str, R, p, repeats):
    try:
        import ik_geo
    except ImportError:
        return None
    make = {"spherical_two_parallel": "spherical_two_parallel",
            "three_parallel": "three_parallel_two_intersecting",
            "three_parallel_two_intersecting": "three_parallel_two_intersecting"}.get(family)
    if make is None:
        return None
    peer = getattr(ik_geo.Robot, make)((robot.H).tolist(), (robot.P / 1000.0).tolist())
    Rf, pf = _flange(robot, R, p)
    items = [(Rf[i].T.tolist(), pf[i].tolist()) for i in range(len(R))]    # ik-geo: columns
    return _per_call(lambda a: peer.get_ik(*a), items, repeats)


def drake(robot, q, R, p, n: int):
    from drillrivet.optimization import robot_ik as rik

    rp = rik.robot_plant(robot)
    rng = np.random.default_rng(3)
    warm, cold, fails = [], [], {"warm": 0, "cold": 0}
    for i in range(n):
        s = rik.solve_pose_ik(rp, R[i], p[i], guess=rik.perturbed(rp, q[i], rng, 3.0))
        warm.append(s.time_s)
        fails["warm"] += not s.success
        s = rik.solve_pose_ik(rp, R[i], p[i])
        cold.append(s.time_s)
        fails["cold"] += not s.success
    return float(np.median(warm)), float(np.median(cold)), fails


def figures(quick: bool = False, tiny: bool = False) -> dict:
    from drillrivet.application.api import robot_module, solve_pose
    from drillrivet.models.robot import load_robot
    from drillrivet.runtime.robot import kernel_all

    n = 50 if tiny else (300 if quick else 1000)
    reps = 1 if tiny else (3 if quick else 7)
    out = {}
    for name in (ROBOTS[:1] if tiny else ROBOTS):
        robot = load_robot(name)
        mod = robot_module(robot)
        q, R, p = poses(robot, n)
        k = timeit(lambda: kernel_all(robot, R, p, mod), repeats=reps)
        kernel = type(k)(k.median / n, k.min / n, k.max / n, k.repeats)
        single = _per_call(lambda i: solve_pose(R[i], p[i], robot), range(min(n, 200)), reps)
        fast = _per_call(lambda i: solve_pose(R[i], p[i], robot, all_branches=False), range(min(n, 200)), reps)
        cpu = {ab: _cpu_per_call(lambda i: solve_pose(R[i], p[i], robot, all_branches=ab), range(min(n, 200)), reps)
               for ab in (True, False)}
        e = eaik_per_call(robot, R, p, reps)
        g = ikgeo_per_call(robot, getattr(mod, "FAMILY", ""), R, p, reps)
        t0 = time.perf_counter()
        warm, cold, fails = drake(robot, q, R, p, 3 if tiny else (10 if quick else 50))
        out[name] = {"N": n, "kernel_per_pose": kernel, "solve_pose": single, "solve_pose_fast": fast,
                     "solve_pose_cpu": cpu[True], "solve_pose_fast_cpu": cpu[False], "eaik": e, "ikgeo": g,
                     "drake_warm_s": warm, "drake_cold_s": cold,
                     "drake_failures": fails, "drake_wall_s": time.perf_counter() - t0}
    return out


def _us(t) -> str:
    return f"{t.median * 1e6:.2f} us [{t.min * 1e6:.2f}, {t.max * 1e6:.2f}]"


def add_rows(out: dict, row, quick: bool, tiny: bool) -> None:
    """Print the robot rows through ``row`` and store the figures in ``out['robots']``
    (the one line ``benchmarks/__main__.py`` calls)."""
    figs = figures(quick, tiny)
    store = {}
    for name, f in figs.items():
        k, e, g = f["kernel_per_pose"], f["eaik"], f["ikgeo"]
        row(f"robot {name}: kernel, every branch, N={f['N']}", f"{k.median * 1e6:.2f} us/pose", _us(k))
        if e is not None:
            row(f"robot {name}: EAIK 1.2.2 IK, one call", f"{e.median * 1e6:.2f} us", _us(e))
            row(f"robot {name}: kernel / EAIK per call", f"{k.median / e.median:.2f}x",
                f"target <= {KERNEL_VS_EAIK}x")
        else:
            row(f"robot {name}: EAIK", "absent", "pip install drillrivet[robots-peers]")
        if g is not None:
            row(f"robot {name}: ik-geo 1.0.3 get_ik, one call", f"{g.median * 1e6:.2f} us", _us(g))
        row(f"robot {name}: solve_pose, one call (every branch)", f"{f['solve_pose'].median * 1e6:.1f} us",
            f"{_us(f['solve_pose'])}; target <= {SOLVE_POSE_US:g} us")
        row(f"robot {name}: solve_pose(all_branches=False)", f"{f['solve_pose_fast'].median * 1e6:.1f} us",
            _us(f["solve_pose_fast"]))
        row(f"robot {name}: solve_pose CPU time (thread_time), best",
            f"{f['solve_pose_cpu'] * 1e6:.1f} | {f['solve_pose_fast_cpu'] * 1e6:.1f} us",
            f"every branch | all_branches=False; target <= {SOLVE_POSE_US:g} us")
        row(f"robot {name}: Drake IK warm | cold (zero pose)",
            f"{f['drake_warm_s'] * 1e3:.2f} | {f['drake_cold_s'] * 1e3:.2f} ms",
            f"failures warm {f['drake_failures']['warm']}, cold {f['drake_failures']['cold']}")
        store[name] = {
            "N": f["N"], "kernel_us_per_pose": k.median * 1e6,
            "eaik_us_per_call": None if e is None else e.median * 1e6,
            "ikgeo_us_per_call": None if g is None else g.median * 1e6,
            "kernel_vs_eaik": None if e is None else k.median / e.median,
            "solve_pose_us": f["solve_pose"].median * 1e6, "solve_pose_fast_us": f["solve_pose_fast"].median * 1e6,
            "solve_pose_cpu_us": f["solve_pose_cpu"] * 1e6, "solve_pose_fast_cpu_us": f["solve_pose_fast_cpu"] * 1e6,
            "drake_warm_ms": f["drake_warm_s"] * 1e3, "drake_cold_ms": f["drake_cold_s"] * 1e3,
            "drake_failures": f["drake_failures"]}
    out["robots"] = store


def main() -> int:
    def row(name, value, note=""):
        print(f"  {name:52s} {value:>34s}  {note}", flush=True)
    out: dict = {}
    add_rows(out, row, quick=True, tiny=False)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
