"""Time of the symbolic derivation + proof + code generation (fresh process each repeat)."""

from __future__ import annotations

import subprocess
import sys
import time

CODE = ("from drillrivet.symbolic.proof import prove; "
        "from drillrivet.symbolic.codegen import render; "
        "assert all(c.ok for c in prove()); render()")


def derivation(repeats: int) -> dict:
    samples = []
    for _ in range(repeats):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", CODE], check=True)
        samples.append(time.perf_counter() - t)
    samples.sort()
    return {"median_s": samples[len(samples) // 2], "min_s": samples[0], "max_s": samples[-1],
            "repeats": repeats}
