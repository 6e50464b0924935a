"""Timing harness: repeated runs, median with min and max, and the machine they ran on."""

from __future__ import annotations

import os
import platform
import statistics
import time
from dataclasses import dataclass
from typing import Callable


@dataclass
class Timing:
    median: float
    min: float
    max: float
    repeats: int

    def as_dict(self) -> dict:
        return {"median_s": self.median, "min_s": self.min, "max_s": self.max, "repeats": self.repeats}


def timeit(fn: Callable[[], object], repeats: int = 7, number: int = 1, warmup: int = 1) -> Timing:
    """Seconds per call of ``fn``: each repeat times ``number`` calls; median/min/max over repeats."""
    for _ in range(warmup):
        fn()
    samples = []
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter() - t) / number)
    return Timing(statistics.median(samples), min(samples), max(samples), repeats)


def pin_to_one_core() -> int | None:
    """Run this process on one core (single-core figures); returns the core or None."""
    try:
        core = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {core})
        return core
    except (AttributeError, OSError):
        return None


def machine_info() -> dict:
    import numpy as np

    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        from importlib.metadata import version
        drake = version("drake")
    except Exception:  # noqa: BLE001 - drake not installed
        drake = "not installed"
    blas = "unknown"
    try:
        cfg = np.show_config(mode="dicts")
        b = cfg.get("Build Dependencies", {}).get("blas", {})
        blas = f"{b.get('name', '?')} {b.get('version', '')}".strip()
    except Exception:  # noqa: BLE001 - older numpy
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "numpy": np.__version__, "drake": drake, "blas": blas,
            "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE", "")}
