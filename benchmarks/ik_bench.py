"""Closed-form IK figures: batch throughput, copy floor, single-pose latency."""

from __future__ import annotations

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
    and the generated kernel alone on floats; each the best (and median) of ``repeats`` x 1000
    calls (7 x 1000 in the full run)."""
    from drillrivet import solve
    from drillrivet.generated import seed000_gantry as closed_form
    from drillrivet.application.api import kinematics
    from drillrivet.models.machine import load_example, load_machine
    from drillrivet.runtime import residual
    from drillrivet.runtime.modules import kinematics

    m, ex = load_machine(), load_example()
    params = kinematics(m).params
    n = ex.normal / np.linalg.norm(ex.normal)
    args = [float(v) for v in (*ex.point, *n)]
    point, normal = ex.point.tolist(), ex.normal.tolist()
    kin = kinematics(m)
    sol = solve(point, normal, m)
    q = {a: sol.q[a] for a in kin.checked}
    plan = residual.plan_of(kin)
    api = timeit(lambda: solve(point, normal, m), repeats=repeats, number=1000)
    kernel = timeit(lambda: closed_form.inverse(params, *args, 1.0), repeats=repeats, number=1000)
    check = timeit(lambda: residual.check_line(plan, q, args[:3], args[3:]), repeats=repeats, number=1000)
    return {"api": api, "kernel": kernel, "check": check}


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
