"""The same figures of two checkouts on the same host, side by side: this one and a git revision.

Hosts differ (a session's shared host ran session 5's commit 2x slower than the host it was
measured on), so an absolute target (``solve_pose`` <= 60 us, ``solve_drilling`` <= 3 ms) is
read against an earlier commit measured on the host of the day. The revision is checked out
into a temporary git worktree; each checkout's figures come from a fresh process with
``PYTHONPATH`` on it (the installed environment otherwise), alternated ``--rounds`` times:
``drillrivet.solve`` one pose (best of 7 x 1000), ``solve_pose`` on the IRB 6640 (200 poses,
every branch, CPU ``thread_time``), ``solve_drilling`` on report 05's 200-hole panel (CPU).

Run with ``python -m benchmarks.versions_bench REV [--rounds 2]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

CHILD = r'''
import json, statistics, time
import drillrivet
from benchmarks import ik_bench
from benchmarks.robot_bench import poses
from benchmarks.drilling_bench import K_DIAG
from drillrivet.application.api import solve_pose
from drillrivet.models.robot import load_robot
from drillrivet.reports.robot_study import drilling_robot, panel, serpentine
from drillrivet.runtime.drilling import solve_drilling

def cpu(fn, reps):
    fn()
    out = []
    for _ in range(reps):
        c0 = time.thread_time(); fn(); out.append(time.thread_time() - c0)
    return min(out), statistics.median(out)

res = {"root": drillrivet.__file__}
res["solve_us"] = ik_bench.single(7)["api"].min * 1e6
robot = load_robot("irb6640")
_, R, p = poses(robot, 200)
b, m = cpu(lambda: [solve_pose(R[i], p[i], robot) for i in range(200)], 7)
res["solve_pose_us"] = [b / 200 * 1e6, m / 200 * 1e6]
rob = drilling_robot()
P, N = panel(200, seed=0)
o = serpentine(P)
P, N = P[o], N[o]
b, m = cpu(lambda: [solve_drilling(x, a, rob, stiffness=K_DIAG, thrust_n=200.0) for x, a in zip(P, N)], 3)
res["solve_drilling_ms"] = [b / 200 * 1e3, m / 200 * 1e3]
print(json.dumps(res))
'''


def figures(root: Path) -> dict:
    """One fresh process's figures with ``root`` first on the path."""
    env = dict(os.environ, PYTHONPATH=str(root))
    out = subprocess.run([sys.executable, "-c", CHILD], cwd=root, env=env, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.versions_bench", description=__doc__.split("\n")[0])
    ap.add_argument("rev", help="the git revision to set beside this checkout (e.g. 4504d28)")
    ap.add_argument("--rounds", type=int, default=2, help="alternations of the two (default 2)")
    args = ap.parse_args(argv)
    here = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        other = Path(tmp) / "rev"
        r = subprocess.run(["git", "-C", str(here), "worktree", "add", "--detach", str(other), args.rev],
                           capture_output=True, text=True)
        if r.returncode != 0:
            print(f"versions_bench: error: cannot check out {args.rev!r}: {r.stderr.strip()}", file=sys.stderr)
            return 1
        try:
            rows = {args.rev: [], "this checkout": []}
            for _ in range(args.rounds):
                rows[args.rev].append(figures(other))
                rows["this checkout"].append(figures(here))
        finally:
            subprocess.run(["git", "-C", str(here), "worktree", "remove", "--force", str(other)],
                           capture_output=True)
    print(f"{'checkout':16s} {'solve us (best)':>16s} {'solve_pose us CPU':>18s} {'solve_drilling ms CPU':>22s}")
    for name, rs in rows.items():
        for f in rs:
            print(f"{name:16s} {f['solve_us']:16.1f} {f['solve_pose_us'][0]:18.1f} {f['solve_drilling_ms'][0]:22.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
