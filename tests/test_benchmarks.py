"""The benchmark script keeps working (no timing is asserted: figures live in BENCHMARKS.md)."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_benchmarks_tiny_run_prints_the_table_and_writes_json(tmp_path):
    out = tmp_path / "b.json"
    r = subprocess.run([sys.executable, "-m", "benchmarks", "--tiny", "--json", str(out)], cwd=ROOT,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("machine: cpu=") and "closed-form kernel" in r.stdout
    d = json.loads(out.read_text())
    for key in ("ik_batch_poses_per_s", "ik_copy_ratio", "ik_single_pose_us", "ik_speedup_vs_drake",
                "calib_ratio_vs_scipy", "calib_optimum_diff_mm", "derivation_s", "batch_file",
                "ik_api_kernel_ratio", "csv_readers_writers_s", "api_over_kernel_same_program"):
        assert key in d, key
    assert set(d["ik_single_pose_us"]) >= {"api", "kernel"}
    assert all(v > 0 for v in d["ik_batch_poses_per_s"].values())
    assert set(d["calib_ratio_vs_scipy"]) == {"4x15", "8x40"}
    assert d["ik_speedup_vs_drake"] > 1 and set(d["ik_speedup_vs_drake_detail"]) == {"api", "kernel_single", "kernel_batch"}
    assert d["calib_optimum_diff_mm"] < 1e-6
    assert all(r["ratio_out"] > 0 for r in d["api_over_kernel_same_program"].values())
    assert d["batch_file"]["peak_rss_mb"] > 0 and d["batch_file"]["ratio_to_floor"] > 0
