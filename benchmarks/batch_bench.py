"""Batch files end to end against their I/O floor, memory, and the readers/writers compared.

Every figure of one size is measured in the same run, interleaved repeat by repeat (the
machine is shared: interleaving keeps the ratios fair when its load changes):

- floor: pyarrow reads the input CSV (6 columns) and writes an 11-column CSV of the solved
  values (the same shapes and the same doubles as ``drillrivet ik --batch`` writes);
- end to end: ``drillrivet ik --batch IN --out OUT`` (the CLI's ``main`` in this process);
- peak RSS: the same command in a fresh process (``resource.getrusage(RUSAGE_CHILDREN)``);
- readers: numpy ``loadtxt`` against pyarrow ``read_csv``; writers: numpy ``savetxt`` with
  ``%r``-equivalent formatting (``repr`` round trip) against pyarrow ``write_csv``;
- solve_batch / kernel (:func:`api_over_kernel`): ``solve_batch`` against the bare kernel
  (``kernel_batch``) at 10^5 targets, both evaluating the same generated ``inverse_into``
  (checked before timing: the same function, the principal branch's doubles equal).
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

from benchmarks.common import Timing

HEADER = "x,y,z,dx,dy,dz\n"


def write_input(path: str, n: int, seed: int = 6) -> int:
    """An n-row batch file (points to 1 um, normals to 9 decimals, like a CAD export),
    generated on the fly in blocks of 10^5 rows (10^7 rows never sit in memory)."""
    from benchmarks.ik_bench import targets

    _, P, O = targets(min(n, 200_000), seed)
    P, O = np.round(P, 3), O
    base = min(n, 100_000)
    lines = [f"{p[0]:.3f},{p[1]:.3f},{p[2]:.3f},{o[0]:.9f},{o[1]:.9f},{o[2]:.9f}\n"
             for p, o in zip(P[:base], O[:base])]
    block = "".join(lines).encode()
    with open(path, "wb") as fh:
        fh.write(HEADER.encode())
        left = n
        while left > 0:
            k = min(left, base)
            fh.write(block if k == base else b"".join(x.encode() for x in lines[:k]))
            left -= k
    return os.path.getsize(path)


def _interleaved(fns: dict, repeats: int, clock=time.perf_counter) -> dict[str, Timing]:
    import statistics

    for f in fns.values():
        f()
    samples = {k: [] for k in fns}
    for _ in range(repeats):
        for k, f in fns.items():
            t = clock()
            f()
            samples[k].append(clock() - t)
    return {k: Timing(statistics.median(v), min(v), max(v), repeats) for k, v in samples.items()}


def _cli(args: list[str]) -> None:
    import contextlib
    import io

    from drillrivet.cli.main import main

    with contextlib.redirect_stderr(io.StringIO()):
        rc = main(args)
    if rc != 0:
        raise RuntimeError(f"drillrivet {' '.join(args)} exited {rc}")


def _rss_fresh(args: list[str]) -> dict:
    """Peak RSS of one command, measured by a fresh wrapper process (its own RUSAGE_CHILDREN)."""
    code = ("import resource, subprocess, sys, time, json\n"
            "t = time.perf_counter()\n"
            "r = subprocess.run([sys.executable, '-m', 'drillrivet', *sys.argv[1:]], capture_output=True)\n"
            "w = time.perf_counter() - t\n"
            "print(json.dumps({'rc': r.returncode, 'wall_s': w, "
            "'peak_rss_mb': resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024}))\n")
    import json

    r = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, check=True)
    out = json.loads(r.stdout)
    if out["rc"] not in (0, 3):
        raise RuntimeError(f"drillrivet {' '.join(args)} exited {out['rc']}")
    return out


def end_to_end(n: int, repeats: int, workdir: str, big: int | None = None) -> dict:
    """The CLI against the pyarrow floor at n rows (CSV and Parquet), RSS, and n vs ``big``."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    from drillrivet.models.machine import AXES

    fin = os.path.join(workdir, "in.csv")
    size = write_input(fin, n)
    fout = os.path.join(workdir, "out.csv")
    _cli(["ik", "--batch", fin, "--out", fout])
    solved = pacsv.read_csv(fout)            # the values the CLI wrote: the floor writes the same
    assert solved.column_names == list(AXES)
    floor_out = os.path.join(workdir, "floor.csv")
    fpq = os.path.join(workdir, "in.parquet")
    pq.write_table(pacsv.read_csv(fin), fpq)
    fpq_out = os.path.join(workdir, "out.parquet")

    def floor():
        pacsv.read_csv(fin)
        pacsv.write_csv(solved, floor_out)

    def floor_pq():
        pq.read_table(fpq)
        pq.write_table(solved, fpq_out + ".floor")

    def e2e():
        _cli(["ik", "--batch", fin, "--out", fout])

    def e2e_pq():
        _cli(["ik", "--batch", fpq, "--out", fpq_out])

    t = _interleaved({"floor": floor, "e2e": e2e, "floor_parquet": floor_pq, "e2e_parquet": e2e_pq},
                     repeats)
    rss = _rss_fresh(["ik", "--batch", fin, "--out", fout])
    out = {"N": n, "input_mb": size / 1e6, "output_mb": os.path.getsize(fout) / 1e6,
           "timings": t, "rss": rss}
    for f in (floor_out, fpq_out + ".floor"):
        os.unlink(f)
    if big:
        fbig = os.path.join(workdir, "big.csv")
        write_input(fbig, big)
        os.unlink(fout)
        out["big"] = {"N": big, **_rss_fresh(["ik", "--batch", fbig, "--out", fout])}
        out["big"]["small_wall_s"] = rss["wall_s"]
        os.unlink(fbig)
    os.unlink(fout)
    return out


def readers_writers(n: int, repeats: int, workdir: str) -> dict[str, Timing]:
    """numpy loadtxt/savetxt against pyarrow read_csv/write_csv on the same n rows."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    fin = os.path.join(workdir, "rw.csv")
    write_input(fin, n)
    data = np.loadtxt(fin, delimiter=",", skiprows=1)
    assert np.array_equal(data, np.column_stack(pacsv.read_csv(fin).columns))
    rng = np.random.default_rng(0)
    vals = rng.normal(size=(n, 11)) * 1000           # full-precision doubles, like the solver's
    table = pa.table([vals[:, k] for k in range(11)], names=[f"c{k}" for k in range(11)])
    fout = os.path.join(workdir, "rw_out.csv")

    def savetxt():
        # '%.17g' is the shortest format numpy offers that round-trips every double
        np.savetxt(fout, vals, fmt="%.17g", delimiter=",")

    t = _interleaved({
        "numpy_loadtxt": lambda: np.loadtxt(fin, delimiter=",", skiprows=1),
        "pyarrow_read_csv": lambda: pacsv.read_csv(fin),
        "numpy_savetxt": savetxt,
        "pyarrow_write_csv": lambda: pacsv.write_csv(table, fout),
    }, repeats)
    os.unlink(fin)
    os.unlink(fout)
    return t


def quoted_csv(n: int, repeats: int, workdir: str) -> dict:
    """CPU time of the batch reader on a CSV as ``write_input`` writes it and on the same
    values as ``pyarrow.csv.write_csv`` (and spreadsheets) write them: a quoted header
    (issue 24: the quoted file must stay on the pyarrow path, ratio <= 1.25)."""
    import statistics

    import pyarrow.csv as pacsv

    from drillrivet.io.batch import BatchReader

    plain = os.path.join(workdir, "plain.csv")
    write_input(plain, n)
    quoted = os.path.join(workdir, "quoted.csv")
    pacsv.write_csv(pacsv.read_csv(plain), quoted)
    with open(quoted, "rb") as fh:
        assert fh.read(4) == b'"x",'
    header = tuple(HEADER.strip().split(","))

    def read(path):
        return sum(len(c.data) for c in BatchReader(path, header))

    assert read(plain) == read(quoted) == n
    cpu = {"unquoted": [], "quoted": []}
    for _ in range(repeats):
        for k, f in (("unquoted", plain), ("quoted", quoted)):
            t = time.process_time()
            read(f)
            cpu[k].append(time.process_time() - t)
    os.unlink(plain)
    os.unlink(quoted)
    med = {k: statistics.median(v) for k, v in cpu.items()}
    return {"N": n, "cpu_s": med, "ratio": med["quoted"] / med["unquoted"]}


def api_over_kernel(n: int = 10**5, repeats: int = 7, machines=("seed000", "xyzac")) -> dict:
    """solve_batch (validation, the closed form, 2 pi-equivalents, limits, residual check,
    selection) over the bare kernel (``kernel_batch``: the closed form alone) on the same n
    targets, interleaved: both into preallocated outputs (``out=``) and both allocating. Both run
    the generated module's ``inverse_into`` (the one three-address form, symbolic/fused.py),
    which is checked first: solve_batch's fused path calls that function, and where it took the
    principal branch its linear axes are the kernel's doubles (rotary ones differ by the 2 pi
    shift ``lo + (v - lo)``, a few ulps)."""
    from drillrivet.application.api import kinematics, solve_batch
    from drillrivet.application.workspace import sample_targets
    from drillrivet.models.machine import load_machine
    from drillrivet.runtime import batch_fused
    from drillrivet.runtime.batch_runtime import _Runtime
    from drillrivet.runtime.solve import kernel_batch

    out = {}
    for short in machines:
        m = load_machine(short)
        kin = kinematics(m)
        mod = kin.module
        P, O, _ = sample_targets(m, min(n, 200_000), np.random.default_rng(6))
        reps = -(-n // len(P))
        P, O = np.tile(P, (reps, 1))[:n], np.tile(O, (reps, 1))[:n]
        # the kernel gets the unit normals solve_batch's validation makes of O (|n|^2 in einsum's
        # order), so both closed forms see the same doubles
        Ok = O / np.sqrt((O[:, 0] * O[:, 0] + O[:, 2] * O[:, 2]) + O[:, 1] * O[:, 1])[:, None]
        (fn, _, _), _ = batch_fused._into(mod, _Runtime.of(kin.machine).checked)
        assert fn is mod.inverse_into, "solve_batch does not run the module's inverse_into"
        buf = np.empty((len(mod.INTO_OUTPUTS), n))
        ker = kernel_batch(P, Ok, kin.machine, out=buf)
        prev = solve_batch(P, O, m)
        principal = prev.branch == 1
        for k, a in enumerate(mod.INTO_OUTPUTS):
            if a in prev.q and a not in kin.rotary:
                assert np.array_equal(prev.q[a][principal], ker[principal, k]), a
        fns = {
            "kernel": lambda: kernel_batch(P, Ok, kin.machine, out=buf),
            "kernel_alloc": lambda: kernel_batch(P, Ok, kin.machine),
            "api": lambda: solve_batch(P, O, m),
            "api_out": lambda: solve_batch(P, O, m, out=prev),
        }
        t = _interleaved(fns, repeats)
        cpu = _interleaved(fns, repeats, clock=time.thread_time)   # steadier on a loaded host
        out[m.name] = {"N": n, "principal": int(principal.sum()), **t,
                       "ratio_out": t["api_out"].median / t["kernel"].median,
                       "ratio_alloc": t["api"].median / t["kernel_alloc"].median,
                       "cpu": cpu, "cpu_ratio_out": cpu["api_out"].median / cpu["kernel"].median}
    return out


def parquet_floor(e: dict) -> float:
    """Parquet -> Parquet end to end over its pyarrow read+write floor (issue 24: <= 1.5)."""
    t = e["timings"]
    return t["e2e_parquet"].median / t["floor_parquet"].median


def run(quick: bool, tiny: bool) -> dict:
    n = 10**3 if tiny else (10**5 if quick else 10**6)
    big = None if (tiny or quick) else 10**7
    reps = 1 if tiny else (3 if quick else 5)
    with tempfile.TemporaryDirectory(prefix="drillrivet-bench-") as d:
        e = end_to_end(n, reps, d, big)
        rw = readers_writers(min(n, 10**5) if not tiny else 10**3, reps, d)
        q = quoted_csv(n, reps, d)
    ak = api_over_kernel(10**3 if tiny else 10**5, 3 if tiny else 7)
    return {"e2e": e, "rw": rw, "quoted_csv": q, "parquet_over_floor": parquet_floor(e), "api_over_kernel": ak}


def print_api_over_kernel(ak: dict) -> None:
    for name, r in ak.items():
        print(f"solve_batch / kernel (the same inverse_into), {name}, N={r['N']:.0e}: "
              f"out= {r['api_out'].median * 1e3:.2f} ms / {r['kernel'].median * 1e3:.2f} ms = {r['ratio_out']:.2f}x; "
              f"allocating {r['api'].median * 1e3:.2f} ms / {r['kernel_alloc'].median * 1e3:.2f} ms = "
              f"{r['ratio_alloc']:.2f}x ({r['principal']} of {r['N']} on the principal branch, "
              "its linear axes the kernel's doubles); CPU time (thread) out= "
              f"{r['cpu']['api_out'].median * 1e3:.2f} ms / {r['cpu']['kernel'].median * 1e3:.2f} ms = "
              f"{r['cpu_ratio_out']:.2f}x")


if __name__ == "__main__":    # python -m benchmarks.batch_bench [--quick|--tiny|--kernel]: issue 24's two ratios
    quick, tiny = "--quick" in sys.argv, "--tiny" in sys.argv
    print_api_over_kernel(api_over_kernel(10**3 if tiny else 10**5, 3 if tiny else 7))
    if "--kernel" in sys.argv:            # only solve_batch / kernel (issue 22)
        sys.exit(0)
    n = 10**3 if tiny else (10**5 if quick else 10**6)
    with tempfile.TemporaryDirectory(prefix="drillrivet-bench-") as d:
        q = quoted_csv(n, 1 if tiny else 3, d)
        e = end_to_end(n, 1 if tiny else 3, d)
    print(f"quoted/unquoted CSV read, N={n:.0e}: CPU {q['cpu_s']['quoted']:.3f} s / "
          f"{q['cpu_s']['unquoted']:.3f} s = {q['ratio']:.2f} (target <= 1.25)")
    print(f"Parquet -> Parquet, N={n:.0e}: {parquet_floor(e):.2f}x its read+write floor (target <= 1.5)")
