"""drillrivet benchmarks: ``python -m benchmarks [--quick] [--json FILE]``.

Prints the machine first, then a table; every figure is the median of repeated runs with min
and max, and each ratio is measured side by side in this one process run.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from benchmarks.common import machine_info, pin_to_one_core


def _fmt_t(t) -> str:
    def f(x):
        return f"{x * 1e6:.1f} us" if x < 1e-3 else (f"{x * 1e3:.2f} ms" if x < 1 else f"{x:.2f} s")
    return f"{f(t.median)} [{f(t.min)}, {f(t.max)}]"


def run(quick: bool, tiny: bool = False) -> dict:
    from benchmarks import derivation_bench, ik_bench

    quick = quick or tiny
    out: dict = {"mode": "tiny" if tiny else ("quick" if quick else "full")}
    out["machine"] = machine_info()
    out["machine"]["pinned_core"] = pin_to_one_core()
    rows = []

    def row(name, value, note=""):
        rows.append((name, value, note))
        print(f"  {name:52s} {value:>34s}  {note}", flush=True)

    print("machine:", ", ".join(f"{k}={v}" for k, v in out["machine"].items()), flush=True)
    print(f"\n  {'figure':52s} {'median [min, max]':>34s}  note")

    # ------------------------------------------------------------------ IK, batch
    sizes = [10**3] if tiny else ([10**3, 10**4, 10**5] if quick else [10**3, 10**4, 10**5, 10**6, 10**7])
    reps = 1 if tiny else (3 if quick else 7)
    batch = ik_bench.batch(sizes, reps)
    out["ik_batch_poses_per_s"] = {}
    out["ik_batch_api_poses_per_s"] = {}
    for r in batch:
        n = r["N"]
        out["ik_batch_poses_per_s"][str(n)] = n / r["kernel"].median
        out["ik_batch_api_poses_per_s"][str(n)] = n / r["api"].median
        row(f"closed-form kernel, N={n:.0e}", f"{n / r['kernel'].median / 1e6:.2f} M poses/s",
            f"{_fmt_t(r['kernel'])}")
        row(f"solve_batch (validation + branch selection), N={n:.0e}",
            f"{n / r['api'].median / 1e6:.2f} M poses/s", f"{_fmt_t(r['api'])}")
        row(f"solve_batch(out=an earlier result), N={n:.0e}",
            f"{n / r['api_out'].median / 1e6:.2f} M poses/s", f"{_fmt_t(r['api_out'])}")
        row(f"copy floor (17 doubles/pose), N={n:.0e}", f"{n / r['copy'].median / 1e6:.2f} M poses/s",
            f"{_fmt_t(r['copy'])}")
        row(f"solve_batch(out=) / kernel(out=), N={n:.0e}",
            f"{r['api_out'].median / r['kernel'].median:.2f}x",
            f"both allocating: {r['api'].median / r['kernel_alloc'].median:.2f}x; solve_batch "
            f"allocating / kernel(out=): {r['api'].median / r['kernel'].median:.2f}x")
    ref = next(r for r in batch if r["N"] == (10**6 if not quick else sizes[-1]))
    out["ik_copy_ratio"] = ref["kernel"].median / ref["copy"].median
    out["ik_copy_ratio_N"] = ref["N"]
    row(f"kernel time / copy time, N={ref['N']:.0e}", f"{out['ik_copy_ratio']:.2f}x", "target <= 3x")
    # like for like: both into preallocated outputs (solve_batch(out=an earlier result),
    # kernel_batch(out=buf)), and both allocating theirs; the mixed pair charges solve_batch
    # the page faults of 15 fresh rows (120 MB at 10^6) that the preallocated kernel never pays
    out["ik_api_kernel_ratio"] = ref["api_out"].median / ref["kernel"].median
    out["ik_api_kernel_alloc_ratio"] = ref["api"].median / ref["kernel_alloc"].median
    out["ik_api_alloc_kernel_ratio"] = ref["api"].median / ref["kernel"].median
    out["ik_api_kernel_ratio_N"] = ref["N"]
    out["ik_batch_api_out_poses_per_s"] = {str(r["N"]): r["N"] / r["api_out"].median for r in batch}
    row(f"solve_batch time / kernel time, N={ref['N']:.0e}", f"{out['ik_api_kernel_ratio']:.2f}x",
        f"target <= 2x (both into preallocated outputs); both allocating "
        f"{out['ik_api_kernel_alloc_ratio']:.2f}x; allocating / preallocated "
        f"{out['ik_api_alloc_kernel_ratio']:.2f}x")

    # ------------------------------------------------------------------ batch files end to end
    from benchmarks import batch_bench

    bb = batch_bench.run(quick, tiny)
    e = bb["e2e"]
    n = e["N"]
    t = e["timings"]
    row(f"batch file floor: pyarrow read 6 + write 11 cols, N={n:.0e}", f"{t['floor'].median:.2f} s",
        f"{_fmt_t(t['floor'])}; in {e['input_mb']:.0f} MB, out {e['output_mb']:.0f} MB")
    row(f"drillrivet ik --batch CSV -> CSV, N={n:.0e}", f"{t['e2e'].median:.2f} s",
        f"{_fmt_t(t['e2e'])}; {t['e2e'].median / t['floor'].median:.2f}x the floor (target <= 1.5x)")
    row(f"batch Parquet floor: pyarrow read + write, N={n:.0e}", f"{t['floor_parquet'].median:.2f} s",
        _fmt_t(t["floor_parquet"]))
    row(f"drillrivet ik --batch Parquet -> Parquet, N={n:.0e}", f"{t['e2e_parquet'].median:.2f} s",
        f"{_fmt_t(t['e2e_parquet'])}; {t['e2e_parquet'].median / t['floor_parquet'].median:.2f}x its floor")
    for name, r in bb["api_over_kernel"].items():   # issue 22: one three-address form for both
        row(f"solve_batch / kernel (same inverse_into), {name}, N={r['N']:.0e}", f"{r['ratio_out']:.2f}x",
            f"both out=: {_fmt_t(r['api_out'])} / {_fmt_t(r['kernel'])}; both allocating {r['ratio_alloc']:.2f}x")
    out["api_over_kernel_same_program"] = {k: {"N": r["N"], "ratio_out": r["ratio_out"], "ratio_alloc": r["ratio_alloc"]}
                                           for k, r in bb["api_over_kernel"].items()}
    q = bb["quoted_csv"]
    row(f"batch reader CPU, quoted / unquoted CSV header, N={q['N']:.0e}", f"{q['ratio']:.2f}x",
        f"{q['cpu_s']['quoted']:.3f} s / {q['cpu_s']['unquoted']:.3f} s; target <= 1.25")
    row(f"Parquet -> Parquet over its floor, N={n:.0e}", f"{bb['parquet_over_floor']:.2f}x", "target <= 1.5x")
    out["quoted_csv"] = {"N": q["N"], "cpu_s": q["cpu_s"], "ratio": q["ratio"]}
    out["parquet_over_floor"] = bb["parquet_over_floor"]
    row(f"peak RSS, drillrivet ik --batch (new process), N={n:.0e}", f"{e['rss']['peak_rss_mb']:.0f} MB",
        f"wall {e['rss']['wall_s']:.2f} s with start-up; target <= 300 MB")
    out["batch_file"] = {
        "N": n, "floor_s": t["floor"].as_dict(), "e2e_s": t["e2e"].as_dict(),
        "ratio_to_floor": t["e2e"].median / t["floor"].median,
        "parquet_floor_s": t["floor_parquet"].as_dict(), "parquet_e2e_s": t["e2e_parquet"].as_dict(),
        "peak_rss_mb": e["rss"]["peak_rss_mb"]}
    if "big" in e:
        b = e["big"]
        lin = (b["wall_s"] / b["N"]) / (b["small_wall_s"] / n)
        row(f"drillrivet ik --batch, N={b['N']:.0e} generated (new process)", f"{b['wall_s']:.2f} s",
            f"peak RSS {b['peak_rss_mb']:.0f} MB (N={n:.0e}: {e['rss']['peak_rss_mb']:.0f} MB); "
            f"time per row {lin:.2f}x that of N={n:.0e}")
        out["batch_file"]["big"] = {**b, "time_per_row_ratio": lin}
    rw = bb["rw"]
    nrw = 10**3 if tiny else 10**5
    row(f"CSV read 6 cols, N={nrw:.0e}: numpy loadtxt | pyarrow",
        f"{rw['numpy_loadtxt'].median * 1e3:.1f} | {rw['pyarrow_read_csv'].median * 1e3:.1f} ms",
        f"pyarrow {rw['numpy_loadtxt'].median / rw['pyarrow_read_csv'].median:.1f}x faster")
    row(f"CSV write 11 cols, N={nrw:.0e}: numpy savetxt %.17g | pyarrow",
        f"{rw['numpy_savetxt'].median * 1e3:.1f} | {rw['pyarrow_write_csv'].median * 1e3:.1f} ms",
        f"pyarrow {rw['numpy_savetxt'].median / rw['pyarrow_write_csv'].median:.1f}x faster (shortest round trip)")
    out["csv_readers_writers_s"] = {k: v.as_dict() for k, v in rw.items()}

    # ------------------------------------------------------------------ IK, single pose
    single = ik_bench.single(reps)
    out["ik_single_pose_us"] = {"api": single["api"].median * 1e6, "kernel": single["kernel"].median * 1e6,
                                "api_best": single["api"].min * 1e6, "kernel_best": single["kernel"].min * 1e6,
                                "check_best": single["check"].min * 1e6}
    row("drillrivet.solve, one pose (best of reps x 1000)", f"{single['api'].min * 1e6:.1f} us",
        f"{_fmt_t(single['api'])}; target <= 20 us; {single['api'].min / single['kernel'].min:.1f}x the kernel")
    row("generated kernel, one pose (floats)", f"{single['kernel'].min * 1e6:.2f} us",
        f"{_fmt_t(single['kernel'])}, target <= 10 us")
    row("generated kernel inverse_one, one pose (what solve runs)", f"{single['kernel_one'].min * 1e6:.2f} us",
        _fmt_t(single["kernel_one"]))
    row("residual check (FK) of one pose (floats)", f"{single['check'].min * 1e6:.2f} us", _fmt_t(single["check"]))
    out["ik_single_pose_us"]["kernel_one_best"] = single["kernel_one"].min * 1e6
    out["ik_single_pose_us"]["machines_best"] = {k: t.min * 1e6 for k, t in single["machines"].items()}
    for name, t in single["machines"].items():
        row(f"drillrivet.solve, one pose, machine={name!r}", f"{t.min * 1e6:.1f} us", f"{_fmt_t(t)}; target <= 20 us")
    cpu = single["cpu"]
    out["ik_single_pose_us"]["cpu_best"] = {k: v * 1e6 for k, v in cpu.items()}
    row("drillrivet.solve, one pose, CPU time (thread_time)", f"{cpu['api'] * 1e6:.1f} us",
        f"kernel inverse {cpu['kernel'] * 1e6:.2f} us, inverse_one {cpu['kernel_one'] * 1e6:.2f} us, check "
        f"{cpu['check'] * 1e6:.2f} us; other machines " + ", ".join(
            f"{k} {v * 1e6:.1f} us" for k, v in cpu.items() if k not in ("api", "kernel", "kernel_one", "check")))
    nchk = 10**3 if tiny else 10**5
    chk = ik_bench.check_overhead(nchk, reps)
    out["ik_check_overhead"] = {}
    for name, t in chk.items():
        ratio = t["with"].median / t["without"].median
        out["ik_check_overhead"][name] = {"N": nchk, "with_s": t["with"].as_dict(), "without_s": t["without"].as_dict(),
                                          "ratio": ratio}
        row(f"solve_batch with / without the FK check, {name}, N={nchk:.0e}", f"{ratio:.2f}x",
            f"with {_fmt_t(t['with'])}, without {_fmt_t(t['without'])}")

    # ------------------------------------------------------------------ Drake IK
    from benchmarks import drake_bench

    dk = drake_bench.ik_vs_drake(3 if tiny else (20 if quick else 200))
    acc = dk["accuracy_mm"]
    row(f"closed form (drillrivet.solve), {dk['n']} targets", f"{dk['closed_form'].median * 1e3:.3f} ms",
        f"{_fmt_t(dk['closed_form'])}; FK residual <= {acc['closed_form']:.1e} mm")
    row("Drake IK, SNOPT 1e-12, warm (perturbed closed-form guess)", f"{dk['warm'].median * 1e3:.3f} ms",
        f"{_fmt_t(dk['warm'])}; residual <= {acc['warm']:.1e} mm; failures {dk['failures']['warm']}")
    row("Drake IK, SNOPT 1e-12, cold (zero pose)", f"{dk['cold'].median * 1e3:.3f} ms",
        f"{_fmt_t(dk['cold'])}; residual <= {acc['cold']:.1e} mm; failures {dk['failures']['cold']}")
    kernel_per_pose = 1.0 / out["ik_batch_poses_per_s"][str(ref["N"])]
    out["ik_speedup_vs_drake_detail"] = {
        "api": dk["warm"].median / dk["closed_form"].median,
        "kernel_single": dk["warm"].median / single["kernel"].median,
        "kernel_batch": dk["warm"].median / kernel_per_pose,
    }
    # the headline: one pose by the generated closed form against one warm Drake solve
    out["ik_speedup_vs_drake"] = out["ik_speedup_vs_drake_detail"]["kernel_single"]
    out["ik_accuracy_mm"] = acc
    out["drake_ik_s"] = {"warm": dk["warm"].as_dict(), "cold": dk["cold"].as_dict(),
                         "failures": dk["failures"]}
    sp = out["ik_speedup_vs_drake_detail"]
    row("speed-up closed form / Drake (warm): solve | kernel | batch",
        f"{sp['api']:.0f}x | {sp['kernel_single']:.0f}x | {sp['kernel_batch']:.0f}x",
        "both below 1e-6 mm (accuracies above)")

    # ------------------------------------------------------------------ calibration
    from benchmarks import calib_bench

    cal = calib_bench.calibration_figures(quick)
    for r in cal["rows"]:
        t = type("T", (), {"median": r["median"], "min": r["min"], "max": r["max"]})
        row(r["name"][:52], f"{r['median'] * 1e3:.2f} ms", f"{_fmt_t(t)} {r['note']}".rstrip())
    for k in ("calib_ratio_vs_scipy", "calib_ratio_vs_scipy_same_start", "calib_ratios",
              "calib_ratio_first_version_vs_scipy",
              "calib_optimum_diff_mm", "calib_optimum_diff_rad"):
        out[k] = cal[k]
    row("calibrate (Drake, default) / scipy LM: 4x15 | 8x40",
        f"{cal['calib_ratio_vs_scipy']['4x15']:.2f}x | {cal['calib_ratio_vs_scipy']['8x40']:.2f}x",
        f"target <= 2x; optimum difference {cal['calib_optimum_diff_mm']:.1e} mm")
    rs = cal["calib_ratio_vs_scipy_same_start"]
    row("calibrate / scipy LM from the same start: 4x15 | 8x40", f"{rs['4x15']:.2f}x | {rs['8x40']:.2f}x",
        "both start from the closed form")

    # ------------------------------------------------------------------ normal measurement
    from benchmarks import normal_bench

    out["normal_s"] = {}
    for r in normal_bench.normal_figures(1 if tiny else (3 if quick else 7)):
        out["normal_s"][r["name"]] = r["timing"].median
        row(r["name"][:52], f"{r['timing'].median * 1e3:.3f} ms",
            f"{_fmt_t(r['timing'])} ({r['ratio_to_seed_plane']:.1f}x the plane fit)")

    # ------------------------------------------------------------------ derivation
    der = derivation_bench.derivation(1 if quick else 3,
                                      ("seed000",) if tiny else derivation_bench.MACHINES)
    out["derivation_s"] = der["median_s"]
    out["derivation_s_per_machine"] = {k: v["median_s"] for k, v in der["per_machine"].items()}
    for name, d in der["per_machine"].items():
        row(f"derivation + proof + code generation, {name} (new process)", f"{d['median_s']:.2f} s",
            f"[{d['min_s']:.2f}, {d['max_s']:.2f}], target <= 20 s")
    __import__("benchmarks.robot_bench").robot_bench.add_rows(out, row, quick, tiny)   # six-axis robots
    __import__("benchmarks.robot_calibrated_bench").robot_calibrated_bench.add_rows(out, row, quick, tiny)  # issue 21
    __import__("benchmarks.drilling_bench").drilling_bench.add_rows(out, row, quick, tiny)  # issue 21: drilling
    out["table"] = [{"figure": a, "value": b, "note": c} for a, b, c in rows]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes, under 60 s")
    ap.add_argument("--tiny", action="store_true", help="smallest sizes (the test suite's smoke test)")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args(argv)
    t = time.perf_counter()
    out = run(args.quick, args.tiny)
    out["wall_s"] = time.perf_counter() - t
    print(f"\n(total {out['wall_s']:.1f} s)")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
