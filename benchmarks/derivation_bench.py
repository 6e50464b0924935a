"""Time of the symbolic derivation + proof + code generation + printed check per machine (fresh
process each repeat, sympy import included): target <= 20 s per machine."""

from __future__ import annotations

import subprocess
import sys
import time

CODE = ("from drillrivet.models.machine import load_machine; "
        "from drillrivet.symbolic.derive import derive; "
        "from drillrivet.symbolic.proof import prove; "
        "from drillrivet.symbolic.codegen import render; "
        "m = load_machine({name!r}); d = derive(m); "
        "from drillrivet.symbolic.printed_check import check_printed; "
        "assert all(c.ok for c in prove(derivation=d)); check_printed(d, render(m, d))")

#: the shipped machines (short names of drillrivet.models.machine.shipped_machines())
MACHINES = ("seed000", "xyzac", "xyzbc", "headhead", "headtable")


def derivation(repeats: int, machines=("seed000",)) -> dict:
    """{'median_s', 'min_s', 'max_s', 'repeats'} of seed 000 (the first machine) and
    ``per_machine``: the same for every machine of ``machines``."""
    per = {}
    for name in machines:
        samples = []
        for _ in range(repeats):
            t = time.perf_counter()
            subprocess.run([sys.executable, "-c", CODE.format(name=name)], check=True)
            samples.append(time.perf_counter() - t)
        samples.sort()
        per[name] = {"median_s": samples[len(samples) // 2], "min_s": samples[0], "max_s": samples[-1],
                     "repeats": repeats}
    first = per[machines[0]]
    return {**first, "per_machine": per}


# --------------------------------------------------------------------------------------------
# derive + prove per machine over the shipped machines and random ones of the class (issue 26)

def random_descriptions(n: int = 30, seed: int = 26) -> list[dict]:
    """``n`` machine descriptions of the class: X, Y, Z and two revolute joints split over the
    tool and work chains (all three splits), axes random, nominal 1 mrad off (calibrated),
    45-degree nutating or non-orthogonal; seeded."""
    import numpy as np

    rng = np.random.default_rng(seed)

    def unit(v):
        return np.asarray(v, float) / np.linalg.norm(v)

    def tilt(v, a):
        v = unit(v)
        k = unit(np.cross(v, rng.normal(size=3)))
        return v * np.cos(a) + np.cross(k, v) * np.sin(a) + k * (k @ v) * (1 - np.cos(a))

    out = []
    for i in range(n):
        kind = i // 3 % 4
        if kind == 0:
            axes = [unit(rng.normal(size=3)), unit(rng.normal(size=3))]
        elif kind == 1:
            axes = [tilt([1, 0, 0], 1e-3), tilt([0, 0, 1], 1e-3)]
        split = ("tool-tool", "work-work", "tool-work")[i % 3]
        if kind == 2:       # a C + B45 nutating head; a B45 head or table with a C (in the class on every split)
            z, b45 = np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.5 ** 0.5, 0.5 ** 0.5])
            axes = [z, b45] if split == "tool-tool" else [b45, z]
        elif kind == 3:
            a = unit(rng.normal(size=3))
            axes = [a, tilt(a, rng.uniform(0.3, 1.3))]
        tool, work = ["X", "Y", "Z"], []
        (tool if split != "work-work" else work).append("R1")
        (tool if split == "tool-tool" else work).append("R2")
        joints = {a: {"type": "prismatic", "axis": list(map(float, np.eye(3)[k])), "limits": [-1e5, 1e5]}
                  for k, a in enumerate("XYZ")}
        for j, w in zip(("R1", "R2"), axes):
            joints[j] = {"type": "revolute", "axis": [float(x) for x in w], "point": f"{j}_p",
                         "limits": [-360, 360]}
        pts = {k: [float(x) for x in rng.uniform(-80, 80, 3).round(3)] for k in ("R1_p", "R2_p", "T_tip", "O_w")}
        out.append({"name": f"random-{i}-{split}", "points": pts, "joints": joints, "tool_chain": tool,
                    "work_chain": work, "tool": {"point": "T_tip", "axis": [0.0, 0.0, 1.0]},
                    "work": {"origin": "O_w"}})
    return out


def per_machine(n_random: int = 30, budget_s: float = 120.0) -> dict:
    """derive + prove + render, each machine in a fresh process (sympy import included):
    {'shipped': {...}, 'random': {...}} with min / median / max (s), the machines over
    ``budget_s`` (stopped there) and the ones outside the class (a StructureError)."""
    import tempfile
    from pathlib import Path

    import yaml

    import resource

    def cpu():
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime

    def one(target: str) -> tuple[str, float]:
        """(status, seconds): the child's CPU time (user + system), which a loaded host does
        not inflate; the wall time is stored in ``wall`` (by machine name, see ``run``)."""
        t, c = time.perf_counter(), cpu()
        try:
            r = subprocess.run([sys.executable, "-c", CODE.format(name=target)], capture_output=True,
                               text=True, timeout=budget_s)
        except subprocess.TimeoutExpired:
            return "over budget", budget_s
        wall[target] = time.perf_counter() - t
        dt = cpu() - c
        if r.returncode != 0:
            return ("outside the class" if "StructureError" in r.stderr else "failed: " +
                    (r.stderr.strip().splitlines() or ["?"])[-1][:120]), dt
        return "ok", dt

    def summary(res: dict) -> dict:
        times = sorted(t for s, t in res.values() if s == "ok")
        mid = times[len(times) // 2] if times else None
        return {"min_s": times[0] if times else None, "median_s": mid, "max_s": times[-1] if times else None,
                "n": len(times), "over_20_s": sorted(k for k, (s, t) in res.items() if s == "ok" and t > 20),
                "not_ok": {k: s for k, (s, t) in res.items() if s != "ok"}, "per_machine": res}

    wall: dict = {}

    def run(name, target):
        res = one(target)
        if target in wall:
            wall[name] = wall.pop(target)
        print(f"  {name}: {res[0]}, {res[1]:.1f} s CPU", file=sys.stderr, flush=True)   # progress
        return res

    shipped = {name: run(name, name) for name in MACHINES}
    rand = {}
    with tempfile.TemporaryDirectory() as tmp:
        for desc in random_descriptions(n_random):
            p = Path(tmp) / f"{desc['name']}.yaml"
            p.write_text(yaml.safe_dump(desc, sort_keys=False))
            rand[desc["name"]] = run(desc["name"], str(p))
    return {"shipped": summary(shipped), "random": summary(rand), "wall_s": wall}


def slowest(res: dict, k: int = 3) -> list[tuple[str, float]]:
    """The ``k`` machines of both groups with the largest CPU times (name, s)."""
    times = [(name, t) for g in ("shipped", "random") for name, (st, t) in res[g]["per_machine"].items()
             if st == "ok"]
    return sorted(times, key=lambda x: -x[1])[:k]


if __name__ == "__main__":        # python -m benchmarks.derivation_bench [N_RANDOM]
    import argparse
    import json
    import os

    ap = argparse.ArgumentParser(prog="python -m benchmarks.derivation_bench",
                                 description="derive + prove + generate + printed check per machine, each "
                                             "in a fresh process: the shipped machines and N random ones")
    ap.add_argument("n_random", nargs="?", type=int, default=30, help="random machines (default 30)")
    n = ap.parse_args().n_random
    load0 = os.getloadavg()
    res = per_machine(n)
    load1 = os.getloadavg()
    for group in ("shipped", "random"):
        s = res[group]
        print(f"{group}: {s['n']} derived and proven; CPU min / median / max "
              f"{s['min_s']:.1f} / {s['median_s']:.1f} / {s['max_s']:.1f} s; over 20 s: "
              f"{', '.join(s['over_20_s']) or 'none'}; not ok: {json.dumps(s['not_ok'])}")
    print("slowest: " + ", ".join(f"{name} {t:.1f} s CPU ({res['wall_s'].get(name, float('nan')):.1f} s wall)"
                                  for name, t in slowest(res)))
    print(f"host load average (1/5/15 min): {' '.join(f'{x:.2f}' for x in load0)} before, "
          f"{' '.join(f'{x:.2f}' for x in load1)} after")
