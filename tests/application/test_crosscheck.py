"""Workspace-wide cross-check of the closed form against Drake, and ``drillrivet crosscheck``."""

import json

import numpy as np
import pytest

from drillrivet.application import crosscheck as cc
from drillrivet.cli.main import main
from drillrivet.application.api import solve
from drillrivet.models.machine import AXES, load_machine, shipped_machines
from drillrivet.optimization.targets import sample_targets


@pytest.fixture(scope="module")
def report():
    # What it must show (1), at >= 100 samples: every case, both branches
    return cc.crosscheck(samples=100, seed=2026)


def test_no_failures_and_every_axis_within_1e6(report):
    assert report.failures == 0, {k: c.failure_reasons for k, c in report.cases.items()}
    mx = report.max_abs_diff()
    assert set(mx) == set(AXES)
    for axis, v in mx.items():
        assert v is not None and v < 1e-6, axis
    assert report.within_tolerance() and report.ok


def test_every_case_ran_on_every_target(report):
    n = report.samples
    assert report.cases["serial"].solves == n
    assert report.cases["pogo"].solves == n
    assert report.cases["zero-start"].solves == n
    assert report.cases["wide"].solves == 2 * n        # both branches feasible with wide limits


def test_both_branches_exercised_and_agree(report):
    wide = report.cases["wide"].summary()
    assert wide["branches_found"] == {"+1": report.samples, "-1": report.samples}
    assert wide["branch_agreement"] == 2 * report.samples
    for k in ("serial", "pogo", "zero-start"):
        s = report.cases[k].summary()
        assert s["branches_found"] == {"+1": report.samples, "-1": 0}   # the only feasible one
        assert s["unmatched_branch"] == 0
    ms = report.multistart
    assert ms["mismatch"] == 0 and ms["found_none"] == 0
    assert ms["found"]["+1"] == report.samples and ms["found"]["-1"] > 0


def test_json_summary_keys(report):
    d = report.as_dict()
    assert d["samples"] == 100 and d["failures"] == 0
    assert set(d["max_abs_diff"]) == set(AXES)
    assert {"closed_form", "drake"} <= set(d["median_time_s"])
    assert d["median_time_s"]["closed_form"] > 0 and d["median_time_s"]["drake"] > 0
    assert d["solver"] == "SNOPT"
    json.dumps(d)                                          # serialisable


def test_sampling_is_seeded_reachable_and_inside_the_shrunk_box(machine):
    a = sample_targets(machine, 30, seed=4, shrink=cc.SHRINK)
    b = sample_targets(machine, 30, seed=4, shrink=cc.SHRINK)
    c = sample_targets(machine, 30, seed=5, shrink=cc.SHRINK)
    assert np.array_equal(a.points, b.points) and np.array_equal(a.normals, b.normals)
    assert not np.allclose(a.points, c.points)
    assert a.drawn == ("X", "Y2", "A2", "Z", "B")          # the main task's joints
    for j in a.drawn:
        lo, hi = machine.joints[j].limits
        mid, half = (lo + hi) / 2, (hi - lo) / 2 * cc.SHRINK
        assert np.all(np.abs(a.values[j] - mid) <= half)
    # the closed form recovers the drawn joints (with these limits the only feasible branch)
    for i in range(30):
        sol = solve(a.points[i], a.normals[i], machine)
        assert sol.branch == 1
        for j in machine.joints:
            assert sol.q[j] == pytest.approx(a.values[j][i], abs=1e-8), j


def test_cli_json(capsys):
    rc = main(["crosscheck", "--samples", "3", "--seed", "1", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert d["samples"] == 3 and d["failures"] == 0
    assert set(d["max_abs_diff"]) == set(AXES)
    assert {"closed_form", "drake"} <= set(d["median_time_s"])


def test_cli_text_and_formulations(capsys):
    assert main(["crosscheck", "--samples", "2", "--no-pogo", "--no-wide"]) == 0
    out = capsys.readouterr().out
    assert "PASS" in out and "SNOPT" in out and "pogo" not in out.split("axis")[0]
    assert main(["crosscheck", "--samples", "3", "--formulations"]) == 0
    out = capsys.readouterr().out
    assert "points" in out and "angle" in out


def test_cli_bad_samples_is_refused_by_the_parser(capsys):
    with pytest.raises(SystemExit) as e:
        main(["crosscheck", "--samples", "0"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.strip().splitlines()[-1] == ("drillrivet crosscheck: error: argument --samples: "
                                            "must be a positive integer, got '0'")


SHIPPED = sorted(n for n in shipped_machines() if n != "seed000")


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_machine_cross_checks_without_failures(name):
    """What it must show (per shipped machine, test size): 0 failures, both branches, every axis
    within 1e-6 mm / 1e-6 deg (the 200-target runs are in the branch's report)."""
    report = cc.crosscheck(samples=30, seed=1, machine=name, multistart=False)   # lean: no multi-start
    assert report.failures == 0, {k: c.failure_reasons for k, c in report.cases.items()}
    assert report.within_tolerance(), report.max_abs_diff()
    assert set(report.max_abs_diff()) == set(load_machine(name).axes)
    ex = report.branches_exercised()
    assert ex["+1"] > 0 and ex["-1"] > 0
    assert "pogo" not in report.cases                       # no support columns
    wide = report.cases["wide"].summary()
    assert wide["branch_agreement"] == wide["solves"] == 60


def test_cli_crosscheck_by_shipped_name(capsys):
    assert main(["crosscheck", "--machine", "xyzbc", "--samples", "2", "--no-wide", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["machine"] == load_machine("xyzbc").name and d["failures"] == 0
    assert list(d["max_abs_diff"]) == ["X", "Y", "Z", "B", "C"]
    assert main(["crosscheck", "--machine", "no-such-machine", "--samples", "2"]) == 1
    assert capsys.readouterr().err.count("\n") == 1
