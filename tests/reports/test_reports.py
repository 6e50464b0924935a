"""The report helpers: the branch-reason map agrees with solve()'s own reasons; provenance
names the commit git itself reports; the working point of the reach maps."""

import subprocess

import numpy as np
import pytest

from drillrivet.application.api import solve
from drillrivet.foundation.errors import JointLimitError
from drillrivet.models.machine import load_example, load_machine
from drillrivet.reports.tables import (checkout_root, git_commit, provenance, reason_labels, reason_map,
                                tilted_directions, working_point)


def test_reason_map_names_the_first_axis_solve_rejects():
    machine, ex = load_machine(), load_example()
    a, b = np.array([-50.0, 0.0, 10.0, 40.0]), np.array([-7.0, 0.0, 3.0])
    labels = reason_labels(machine)
    codes = {s: reason_map(machine, ex.point, a, b, s) for s in (1, -1)}
    infeasible = 0
    for i, bi in enumerate(b):
        for j, aj in enumerate(a):
            O = tilted_directions(np.array([aj]), np.array([bi]))[0]
            try:
                branches = {br.branch: br for br in solve(ex.point, O, machine).branches}
            except JointLimitError as exc:                   # no branch feasible (only that)
                assert codes[1][i, j] != 0 and codes[-1][i, j] != 0, (aj, bi, exc)
                infeasible += 1
                continue
            for s in (1, -1):
                br = branches[s]
                assert (codes[s][i, j] == 0) == br.feasible, (aj, bi, s)
                if not br.feasible:
                    assert str(br.reasons[0]).startswith(labels[codes[s][i, j]] + " = "), (br.reasons, aj, bi)
    assert (codes[1] == 0).any() and (codes[1] != 0).any()
    # both kinds of cell were compared: a grid that is all infeasible would test nothing
    assert 0 < infeasible < a.size * b.size


def _git(root, *args) -> str:
    return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True,
                          check=True).stdout.strip()


def test_provenance_names_the_commit_git_reports():
    root = checkout_root()
    p = provenance(machine=load_machine())
    if not (root / ".git").exists():
        assert p["git commit"] == "not a git checkout"
        return
    head = _git(root, "rev-parse", "HEAD")
    dirty = bool(_git(root, "status", "--porcelain", "--untracked-files=no"))
    assert p["git commit"] == head + (" (modified)" if dirty else "")
    assert "sha256" in p["machine"] and p["drake"] != "not installed"


def test_git_commit_of_a_fresh_repository_and_of_none(tmp_path):
    assert git_commit(tmp_path) == "not a git checkout"
    repo = tmp_path / "repo"
    repo.mkdir()
    env = ["-c", "user.name=t", "-c", "user.email=t@example.invalid"]
    subprocess.run(["git", "init", "-q", str(repo)], check=True)
    (repo / "f.txt").write_text("one\n")
    subprocess.run(["git", "-C", str(repo), "add", "f.txt"], check=True)
    subprocess.run(["git", "-C", str(repo), *env, "commit", "-qm", "one"], check=True)
    head = _git(repo, "rev-parse", "HEAD")
    assert len(head) == 40 and git_commit(repo) == head
    (repo / "f.txt").write_text("two\n")
    assert git_commit(repo) == head + " (modified)"
    (repo / "untracked.txt").write_text("x")          # untracked files do not count
    (repo / "f.txt").write_text("one\n")
    assert git_commit(repo) == head


def test_working_point_is_where_the_vertical_tool_reaches_the_work_plus_the_margin():
    """Independent check with solve(): 100 mm above the working point minus the margin the
    vertical target is reachable, 5 mm below it (one search step) it is not."""
    from drillrivet.models.machine import load_machine as load

    for name in ("headhead", "xyzac"):
        m = load(name)
        P = working_point(m, margin_mm=100.0)
        low = P - [0, 0, 100.0]
        assert solve(low, [0, 0, 1], m).axes
        with pytest.raises(JointLimitError):
            solve(low - [0, 0, 5.0], [0, 0, 1], m)
        zero = np.asarray(m.tool_point - m.work_origin, float)
        assert P[:2].tolist() == zero[:2].tolist() and P[2] < zero[2]
