"""Closed-form IK figures: batch throughput, copy floor, single-pose latency."""

from __future__ import annotations

import numpy as np

from benchmarks.common import timeit


def targets(n: int, seed: int = 6):
    from drillrivet.models.machine import load_machine
    from drillrivet.workspace import sample_targets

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
    from drillrivet.api import solve_batch
    from drillrivet.ik import kernel_batch

    rows = []
    for n in sizes:
        m, P, O = targets(n)
        reps = max(3, repeats if n <= 10**6 else 3)
        # output preallocated, as the copy's destination: both measure compute + memory traffic
        buf = np.empty((11, n))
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
    from drillrivet import solve
    from drillrivet.generated import seed000_gantry as closed_form
    from drillrivet.ik import check_machine  # the parameters of the generated module
    from drillrivet.models.machine import load_example, load_machine

    m, ex = load_machine(), load_example()
    params = check_machine(m)
    n = ex.normal / np.linalg.norm(ex.normal)
    args = [float(v) for v in (*ex.point, *n)]
    api = timeit(lambda: solve(ex.point, ex.normal, m), repeats=repeats, number=200)
    kernel = timeit(lambda: closed_form.inverse(params, *args, 1.0), repeats=repeats, number=2000)
    return {"api": api, "kernel": kernel}
