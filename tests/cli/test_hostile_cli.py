"""Hostile CLI options (issue 12): bad values are refused by the parser (exit 2, one error
line naming the option) or are an OptionError (exit 1); --normalize; the lazy public API."""

import json
import subprocess
import sys

import numpy as np
import pytest

from drillrivet.cli.main import main
from drillrivet.foundation.errors import OptionError


def run(capsys, *args):
    try:
        rc = main(list(args))
    except SystemExit as exc:   # argparse refuses the value
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize("args, option, match", [
    (["calibrate", "--demo", "--seed", "-1"], "--seed", "must be a non-negative integer, got '-1'"),
    (["crosscheck", "--seed", "-1"], "--seed", "must be a non-negative integer"),
    (["crosscheck", "--samples", "0"], "--samples", "must be a positive integer, got '0'"),
    (["crosscheck", "--samples", "1e3"], "--samples", "must be a positive integer"),
    (["calibrate", "--demo", "--noise", "-0.1"], "--noise", "must be >= 0"),
    (["calibrate", "--demo", "--noise", "nan"], "--noise", "must be finite"),
    (["calibrate", "m.csv", "--sigma", "0"], "--sigma", "must be > 0, got '0'"),
    (["normal", "--rig", "r.yaml", "--distances", "1", "2", "3", "--sigma", "0"], "--sigma", "must be > 0"),
    (["normal", "--rig", "r.yaml", "--distances", "1e200", "2", "3"], "--distances", "is too large"),
    (["normal", "--rig", "r.yaml", "--distances", "1", "2", "3", "--alpha", "1"], "--alpha", "must be in (0, 1)"),
    (["adjust", "--distances", "1", "--point", "0", "0", "inf", "--current", "c.json"], "--point", "must be finite"),
    (["adjust", "--distances", "1", "--point", "0", "0", "0", "--current", "c.json", "--sigma", "-1"],
     "--sigma", "must be > 0"),
])
def test_parser_refuses_bad_option_values(capsys, args, option, match):
    rc, out, err = run(capsys, *args)
    assert rc == 2 and out == ""
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"drillrivet {args[0]}: error: argument {option}") and match in last
    assert "Traceback" not in err


def test_negative_seed_refused_before_any_work():
    r = subprocess.run([sys.executable, "-m", "drillrivet", "calibrate", "--demo", "--seed", "-1"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "argument --seed: must be a non-negative integer" in r.stderr
    assert r.stdout == ""


@pytest.mark.parametrize("args, option", [
    (["ik", "--normal", "0", "0", "1"], "--point"),
    (["ik", "--batch", "x.csv"], "--batch"),
    (["ik", "--out", "x.csv"], "--out"),
    (["ik", "--batch", "x.csv", "--out", "y.csv", "--point", "0", "0", "0", "--normal", "0", "0", "1"],
     "--batch"),
])
def test_option_combinations_are_option_errors(capsys, args, option):
    from drillrivet.cli.main import build_parser

    ns = build_parser().parse_args(args)
    with pytest.raises(OptionError) as e:
        ns.run(ns)
    assert e.value.option == option
    rc, _, err = run(capsys, *args)
    assert rc == 1 and err.startswith("drillrivet ik: error: ") and len(err.splitlines()) == 1


# --- --normalize ---------------------------------------------------------------------------

NEAR = ["0.050025", "-0.200102", "0.9784"]   # norm 0.999905: off by 9.5e-5


def test_normalize_accepts_a_normal_off_by_up_to_1e_3_with_a_warning(capsys):
    rc, _, err = run(capsys, "ik", "--point", "-2900", "600", "500", "--normal", *NEAR)
    assert rc == 1 and "expected a unit vector (within 1e-06; --normalize" in err   # strict by default
    rc, out, err = run(capsys, "ik", "--point", "-2900", "600", "500", "--normal", *NEAR,
                       "--normalize", "--json")
    assert rc == 0 and "warning: normalised 1 normal(s)" in err and "norm 0.999904931" in err
    n = np.array(NEAR, float)
    rc2, out2, _ = run(capsys, "ik", "--point", "-2900", "600", "500", "--normal",
                       *map(repr, (n / np.linalg.norm(n)).tolist()), "--json")
    assert json.loads(out) == pytest.approx(json.loads(out2), abs=1e-9)
    far = ["0.050025", "-0.200102", "0.9770"]   # norm 0.9986: off by 1.4e-3 > 1e-3
    rc, _, err = run(capsys, "ik", "--point", "-2900", "600", "500", "--normal", *far, "--normalize")
    assert rc == 1 and "expected a unit vector" in err


def test_normalize_in_a_batch_names_the_worst_line(capsys, tmp_path):
    fin, fout = tmp_path / "in.csv", tmp_path / "out.csv"
    fin.write_text("x,y,z,dx,dy,dz\n-2900,600,500,0.050025,-0.200102,0.978497\n"
                   "-2900,600,500,0.050025,-0.200102,0.9784\n")
    rc, _, err = run(capsys, "ik", "--batch", str(fin), "--out", str(fout))
    assert rc == 1 and "line 3" in err and not fout.exists()
    rc, _, err = run(capsys, "ik", "--batch", str(fin), "--out", str(fout), "--normalize")
    assert rc == 0 and "worst: line 3, norm 0.999904931" in err
    assert len(fout.read_text().splitlines()) == 3


# --- the lazy public API -------------------------------------------------------------------

def test_dir_shows_the_api_without_importing_it():
    code = ("import sys, drillrivet\nd = dir(drillrivet)\n"
            "print(all(n in d for n in drillrivet.__all__), 'solve' in d, 'JointLimitError' in d,"
            " 'drillrivet.application.api' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.stdout.split() == ["True", "True", "True", "False"], r.stderr


def test_every_name_in_all_resolves():
    import drillrivet

    for name in drillrivet.__all__:
        assert getattr(drillrivet, name) is not None
    ns = {}
    exec("from drillrivet import *", ns)
    assert {"solve", "solve_batch", "forward", "DrillrivetError"} <= set(ns)
    with pytest.raises(AttributeError):
        drillrivet.no_such_thing


def test_api_normalize_true_accepts_up_to_1e_3_with_a_warning(example):
    import warnings

    import drillrivet
    from drillrivet.foundation.errors import InvalidTargetError, NormalizedWarning

    n = np.array(example.normal) * (1 + 5e-4)
    with pytest.raises(InvalidTargetError, match="expected a unit vector \\(within 1e-06"):
        drillrivet.solve(example.point, n)
    with pytest.warns(NormalizedWarning, match="normalised"):
        sol = drillrivet.solve(example.point, n, normalize=True)
    assert sol.axes == pytest.approx(drillrivet.solve(example.point, example.normal).axes, abs=1e-9)
    with pytest.warns(NormalizedWarning, match="target 1: normal has norm"):
        b = drillrivet.solve_batch([example.point] * 2, [example.normal, n], normalize=True)
    assert np.allclose(b.as_array()[0], b.as_array()[1], atol=1e-9)
    with pytest.raises(InvalidTargetError, match="within 0.001"):
        drillrivet.solve(example.point, np.array(example.normal) * 1.002, normalize=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # a unit normal: no warning
        drillrivet.solve(example.point, example.normal, normalize=True)
