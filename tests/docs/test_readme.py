"""The README's CLI examples are kept current: every fenced block whose first line is
``$ drillrivet ...`` is run in a temporary directory and its printed output compared with the
block.

Rules (also in the README's CLI section):

* a line ``$ CMD`` is a shell command (``bash``, stdout and stderr together, in the block's
  order); the lines up to the next ``$`` line are its expected output;
* a line that is exactly ``...`` stands for any number of lines (also none); ``...`` inside a
  line stands for any text, which is how timings (``... ms``; the measured figures are in
  BENCHMARKS.md) and cache paths are masked;
* ``<!-- readme-test: skip REASON -->`` on the line before a block leaves it unexecuted
  (its inputs cannot be made here, or it is too slow for the test suite); REASON is required.

The input files the examples name (``in.csv``, ``bad.csv``, ``cur.json``, ``axes.json``,
``meas.csv``, ``points.csv``, ``noise.csv``, ``nominal.yaml``, ``a6.json``, ``poses.csv``) are written by :func:`_inputs`; ``models/``, ``tests/data`` and ``docs/printed`` are linked from the
checkout.
"""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
SKIP = re.compile(r"<!--\s*readme-test:\s*skip\s+(\S.*?)\s*-->")


def readme_blocks(text: str):
    """(line number, skip reason or None, block lines) of every ``$ drillrivet`` example."""
    lines = text.splitlines()
    out, i = [], 0
    while i < len(lines):
        if lines[i].strip() == "```" and i + 1 < len(lines) and lines[i + 1].startswith("$ drillrivet"):
            j = next(k for k in range(i + 1, len(lines)) if lines[k].strip() == "```")
            m = SKIP.search(lines[i - 1]) if i else None
            out.append((i + 2, m.group(1) if m else None, lines[i + 1:j]))
            i = j
        i += 1
    return out


def commands(block: list[str]):
    """[(command, expected output lines)] of a block."""
    out = []
    for line in block:
        if line.startswith("$ "):
            out.append((line[2:], []))
        else:
            out[-1][1].append(line)
    return out


def _line_pattern(expected: str) -> re.Pattern:
    return re.compile("".join(".*?" if part == "..." else re.escape(part)
                              for part in re.split(r"(\.\.\.)", expected.rstrip())) + r"\Z")


def matches(expected: list[str], actual: list[str]) -> bool:
    """True if ``actual`` fits ``expected`` with the ellipsis rules of the module docstring.

    >>> matches(["a", "...", "d ... ms"], ["a", "b", "c", "d 3.1 ms"])
    True
    """
    if not expected:
        return not actual
    head, rest = expected[0], expected[1:]
    if head.strip() == "...":
        return any(matches(rest, actual[k:]) for k in range(len(actual) + 1))
    return bool(actual) and bool(_line_pattern(head).match(actual[0].rstrip())) and matches(rest, actual[1:])


def _inputs(where: Path, block: list[str]) -> None:
    """The example input files: seed 000's example targets and current axes, and seed 001's
    simulated calibration (readings with σ = 0.01 mm on the example's 11 datum planes; the
    datum-plane points with σ = 0.02 mm; pure noise, uniform 20–50 mm). A block that calls
    ``--points`` gets ``meas.csv`` in the ``pose,L1,...,LN`` form."""
    import numpy as np

    from drillrivet import solve
    from drillrivet.calibration.example import design_planes, nominal_rig, simulate, true_rig
    from drillrivet.calibration.measurements import write_measurements, write_pose_measurements
    from drillrivet.calibration.studies import design_points
    from drillrivet.models.machine import load_example

    ex = load_example()
    p, o = ex.point, ex.normal
    (where / "in.csv").write_text(
        "x,y,z,dx,dy,dz\n" + f"{p[0]},{p[1]},{p[2]},{o[0]},{o[1]},{o[2]}\n"
        "-2900,600,500,0.050025,-0.200102,0.978497\n")
    (where / "bad.csv").write_text(
        "x,y,z,dx,dy,dz\n" + f"{p[0]},{p[1]},{p[2]},{o[0]},{o[1]},{o[2]}\n" + f"{p[0]},{p[1]},{p[2]},0,1,0\n")
    (where / "cur.json").write_text(json.dumps({"C": 30}))
    (where / "axes.json").write_text(json.dumps(solve(p, o).axes))
    # six-axis robots: A6's current value; two IRB 6640 poses (joints 10..60 and 0, 10, ..., 10 deg) and one out of reach
    (where / "a6.json").write_text(json.dumps({"A6": 180}))
    (where / "poses.csv").write_text(
        "x,y,z,qw,qx,qy,qz\n1527.071545,369.263915,869.599887,0.382118559700,0.541599809169,0.673170341647,"
        "-0.327866961081\n1822.060177,6.030738,1536.344647,0.951021316476,0.170359326711,0.256190977888,"
        "-0.030038945714\n100000,0,0,1,0,0,0\n")
    truth, P = true_rig(), design_planes()
    nominal_rig().dump(where / "nominal.yaml")
    if any("--points" in line for line in block):
        rng = np.random.default_rng(4)
        X = [x + rng.normal(0, 0.02, x.shape) for x in design_points(truth, P, 30, seed=3)]
        write_pose_measurements(where / "meas.csv", where / "points.csv", X,
                                simulate(truth, P, noise=0.01, seed=4), range(1, len(P) + 1))
    else:
        write_measurements(where / "meas.csv", P, simulate(truth, P, noise=0.01, seed=1))
    write_measurements(where / "noise.csv", P, np.random.default_rng(0).uniform(20.0, 50.0, (len(P), 4)))
    for d in ("models", "tests/data", "docs/printed"):
        (where / d).parent.mkdir(parents=True, exist_ok=True)
        (where / d).symlink_to(ROOT / d)


BLOCKS = readme_blocks(README.read_text())


def test_the_readme_has_cli_examples():
    assert len(BLOCKS) >= 10 and sum(reason is None for _, reason, _ in BLOCKS) >= 6


@pytest.mark.parametrize("line,reason,block", BLOCKS, ids=[f"README.md:{b[0]}" for b in BLOCKS])
def test_readme_example_prints_what_it_shows(line, reason, block, tmp_path):
    if reason:
        pytest.skip(f"README.md:{line}: {reason}")
    _inputs(tmp_path, block)
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
               DRILLRIVET_CACHE=str(tmp_path / "cache"), COLUMNS="200")
    for cmd, expected in commands(block):
        r = subprocess.run(["bash", "-c", "exec 2>&1\n" + cmd], cwd=tmp_path, env=env, capture_output=True,
                           text=True, timeout=120)
        actual = r.stdout.splitlines()
        assert matches(expected, actual), (f"README.md:{line}: `$ {cmd}` printed\n" + r.stdout
                                           + "\ninstead of\n" + "\n".join(expected))


def test_the_ellipsis_rules():
    assert matches(["a", "...", "d ... ms"], ["a", "b", "c", "d 3.1 ms"])
    assert matches(["...", "x"], ["x"]) and matches(["a", "..."], ["a"])
    assert not matches(["a", "b"], ["a", "c"]) and not matches(["a"], ["a", "b"])
    assert not matches(["d ... ms"], ["d 3.1 s"])
