"""The generated six-axis robot modules against EAIK in one process (CPU time,
``time.process_time``; best of 5 repeats): ``python -m benchmarks.robot_kernel_bench``.

inverse_all over N poses, every branch (us per pose), inverse_one (one pose, Python floats,
us per call) and EAIK's ``HPRobot.IK`` per call on the same poses (its own H, P: no tool
frame, the same arm). EAIK is a benchmark-only dependency (``pip install eaik==1.2.2``).
"""

from __future__ import annotations

import sys
import time

import numpy as np


def _cpu(f, reps: int) -> float:
    best = float("inf")
    for _ in range(5):
        t0 = time.process_time()
        for _ in range(reps):
            f()
        best = min(best, (time.process_time() - t0) / reps)
    return best


def run(names=("irb6640", "kr_quantec", "ur5"), n: int = 1000) -> list[dict]:
    from drillrivet.models.robot import forward_pose, load_robot
    from drillrivet.runtime.robot_modules import find_robot_module, robot_parameters

    try:
        from eaik.IK_HP import HPRobot
    except ImportError:
        HPRobot = None
    rows = []
    for name in names:
        r = load_robot(name)
        mod, p = find_robot_module(r), robot_parameters(r)
        q = np.random.default_rng(0).uniform(-np.pi, np.pi, (n, 6))
        R, t = forward_pose(r, q)
        row = {"robot": name, "inverse_all_us": _cpu(lambda: mod.inverse_all(p, R, t), 10) / n * 1e6}

        def one():
            for i in range(200):
                mod.inverse_one(p, R[i], t[i])
        row["inverse_one_us"] = _cpu(one, 2) / 200 * 1e6
        if HPRobot is not None:
            e = HPRobot(np.asarray(r.H, float), np.asarray(r.P, float))
            T = np.zeros((200, 4, 4))
            T[:, :3, :3], T[:, :3, 3], T[:, 3, 3] = R[:200], t[:200], 1.0

            def eaik():
                for i in range(200):
                    e.IK(T[i])
            row["eaik_us"] = _cpu(eaik, 3) / 200 * 1e6
            row["ratio"] = row["inverse_all_us"] / row["eaik_us"]
        rows.append(row)
    return rows


def main() -> int:
    for row in run():
        extra = f", EAIK IK {row['eaik_us']:.2f} us/call, ratio {row['ratio']:.2f}" if "eaik_us" in row else \
            " (EAIK not installed)"
        print(f"{row['robot']}: inverse_all {row['inverse_all_us']:.2f} us/pose, inverse_one "
              f"{row['inverse_one_us']:.1f} us{extra}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
