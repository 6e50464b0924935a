"""Closed-form IK figures: batch throughput, copy floor, single-pose latency."""

from __future__ import annotations

import time

import numpy as np

from benchmarks.common import timeit


def targets(n: int, seed: int = 6):
    from drillrivet.models.machine import load_machine
    from drillrivet.application.workspace import sample_targets

    m = load_machine()
    base = min(n, 200_000)
    P, O, _ = sample_targets(m, base, np.random.default_rng(seed))
    reps = -(-n // base)
    return m, np.tile(P, (reps, 1))[:n], np.tile(O, (reps, 1))[:n]


def batch(sizes, repeats: int) -> list[dict]:
    """Poses/s of the generated kernel (kernel_batch, into a preallocated output and allocating
    its own), of solve_batch (allocating its output, and into an earlier result's arrays with
    ``out=``), and the copy floor, interleaved repeat by repeat (fair ratios on a shared
    machine)."""
    from benchmarks.batch_bench import _interleaved
    from drillrivet.application.api import solve_batch
    from drillrivet.application.api import kinematics
    from drillrivet.runtime.solve import kernel_batch as _kernel

    def kernel_batch(P, O, m, s=1, out=None):
        return _kernel(P, O, kinematics(m).machine, s, out)

    rows = []
    for n in sizes:
        m, P, O = targets(n)
        reps = max(3, repeats if n <= 10**6 else 3)
        # output preallocated, as the copy's destination: both measure compute + memory traffic
        buf = np.empty((len(kinematics(m).module.INTO_OUTPUTS), n))
        # memory floor: the same bytes as reading 6 and writing 11 doubles per pose,
        # i.e. a copy of 8.5 doubles per pose (8.5 read + 8.5 written)
        src = np.random.default_rng(0).random(17 * n // 2)
        dst = np.empty_like(src)
        prev = solve_batch(P, O, m)      # out=: its arrays reused, as the kernel's buf
        t = _interleaved({
            "kernel": lambda: kernel_batch(P, O, m, out=buf),
            "kernel_alloc": lambda: kernel_batch(P, O, m),
            "api": lambda: solve_batch(P, O, m),
            "api_out": lambda: solve_batch(P, O, m, out=prev),
            "copy": lambda: np.copyto(dst, src),
        }, reps)
        rows.append({"N": n, **t})
    return rows


def single(repeats: int) -> dict:
    """One pose: drillrivet.solve (validation, closed form, residual check, selection, limits)
    and the generated kernel alone on floats (``inverse``, numpy functions on floats, and
    ``inverse_one``, the one-pose form solve uses); each the best (and median) of ``repeats`` x
    1000 calls (7 x 1000 in the full run). ``machines``: solve on each other shipped machine, a
    reachable non-singular target of its workspace, the machine given by name."""
    from drillrivet import solve
    from drillrivet.generated import seed000_gantry as closed_form
    from drillrivet.models.machine import load_example, load_machine, shipped_machines
    from drillrivet.runtime import residual_one
    from drillrivet.runtime.modules import kinematics

    m, ex = load_machine(), load_example()
    params = kinematics(m).params
    n = ex.normal / np.linalg.norm(ex.normal)
    args = [float(v) for v in (*ex.point, *n)]
    point, normal = ex.point.tolist(), ex.normal.tolist()
    kin = kinematics(m)
    sol = solve(point, normal, m)
    q = {a: sol.q[a] for a in kin.checked}
    api = timeit(lambda: solve(point, normal, m), repeats=repeats, number=1000)
    kernel = timeit(lambda: closed_form.inverse(params, *args, 1.0), repeats=repeats, number=1000)
    g = tuple(params[k] for k in closed_form.PARAMETERS)
    kernel_one = timeit(lambda: closed_form.inverse_one(g, *args, 1.0), repeats=repeats, number=1000)
    chk = residual_one.one_pose_check(kin)
    values = [q[a] for a in chk.checked]
    check = timeit(lambda: chk(values, args[:3], args[3:]), repeats=repeats, number=1000)
    machines, cpu = {}, {}
    for name in shipped_machines():
        if name == "seed000":
            continue
        p_, o_ = _one_target(load_machine(name))
        machines[name] = timeit(lambda: solve(p_, o_, name), repeats=repeats, number=1000)
        cpu[name] = cpu_best(lambda: solve(p_, o_, name), repeats)
    cpu.update(api=cpu_best(lambda: solve(point, normal, m), repeats),
               kernel=cpu_best(lambda: closed_form.inverse(params, *args, 1.0), repeats),
               kernel_one=cpu_best(lambda: closed_form.inverse_one(g, *args, 1.0), repeats),
               check=cpu_best(lambda: chk(values, args[:3], args[3:]), repeats))
    return {"api": api, "kernel": kernel, "kernel_one": kernel_one, "check": check, "machines": machines,
            "cpu": cpu}


def cpu_best(fn, repeats: int, number: int = 1000) -> float:
    """The best CPU time (``time.thread_time``) per call of ``repeats`` x ``number`` calls: on a
    loaded host the steadier figure (wall times include the other processes' slices)."""
    fn()
    best = float("inf")
    for _ in range(repeats):
        t = time.thread_time()
        for _ in range(number):
            fn()
        best = min(best, (time.thread_time() - t) / number)
    return best


def _one_target(m) -> tuple[list, list]:
    """A target of the machine's workspace that solve answers on its one-pose path (not
    singular, feasible, verified)."""
    from drillrivet.application.workspace import sample_targets
    from drillrivet.runtime.modules import kinematics
    from drillrivet.runtime.solve import _solve_one

    P, O, _ = sample_targets(m, 50, np.random.default_rng(7))
    kin = kinematics(m)
    for p, o in zip(P.tolist(), O.tolist()):
        if _solve_one(kin, p, o) is not None:
            return p, o
    raise RuntimeError(f"no one-pose target found for {m.name}")


def check_overhead(n: int, repeats: int) -> dict:
    """solve_batch with and without its forward-kinematics residual check (the check replaced
    by a pass for the measurement only), interleaved; the doubles are the same."""
    import drillrivet.runtime.batch_fused as batch_mod
    from benchmarks.batch_bench import _interleaved
    from drillrivet.application.api import solve_batch

    out = {}
    for name in (None, "xyzac"):
        from drillrivet.models.machine import load_machine
        from drillrivet.application.workspace import sample_targets

        m = load_machine(name) if name else load_machine()
        P, O, _ = sample_targets(m, n, np.random.default_rng(7))
        O = O / np.linalg.norm(O, axis=1)[:, None]
        real = batch_mod._verified

        def without():
            batch_mod._verified = lambda *a: True
            try:
                return solve_batch(P, O, m)
            finally:
                batch_mod._verified = real
        t = _interleaved({"with": lambda: solve_batch(P, O, m), "without": without}, max(3, repeats))
        out[m.name] = t
    return out


def main() -> int:
    """``python -m benchmarks.ik_bench``: the one-pose figures alone (what ``python -m
    benchmarks`` prints in its single-pose section)."""
    s = single(7)

    c = s["cpu"]

    def us(t, k):
        return f"CPU {c[k] * 1e6:6.2f} us; wall best {t.min * 1e6:.2f} us (median {t.median * 1e6:.2f})"
    print(f"  drillrivet.solve, one pose (seed 000)              {us(s['api'], 'api')}  target <= 20 us; "
          f"{c['api'] / c['kernel']:.1f}x the kernel (CPU)")
    print(f"  generated kernel inverse (numpy on floats)         {us(s['kernel'], 'kernel')}")
    print(f"  generated kernel inverse_one (what solve runs)     {us(s['kernel_one'], 'kernel_one')}")
    print(f"  residual check (FK) of one pose                    {us(s['check'], 'check')}")
    for name, t in s["machines"].items():
        print(f"  drillrivet.solve, one pose, machine={name!r:12s}  {us(t, name)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
