"""Machines with measured (float) geometry (issue 26): a calibrated xyzac with its axes 1 mrad
off nominal, random-direction machines of every split, nearly parallel axes, the singular
direction reachable only to rounding, YAML's float forms. Every answer is checked by the PoE
forward kinematics of tests/random_machines.py (written from the description, not the engine's).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

from drillrivet.application import api
from drillrivet.foundation.errors import StructureError
from drillrivet.models.machine import load_machine
from tests.random_machines import PoE, SPLITS, angle_diff, cli_batch_rows, description, direction_solutions, \
    rodrigues, tilt, unit, write

POS_TOL, DIR_TOL = 1e-6, 1e-9


def _calibrated(tmp_path, mrad=1e-3):
    from importlib import resources
    text = (resources.files("drillrivet.models") / "data" / "xyzac_machine.yaml").read_text()
    d = yaml.safe_load(text)
    rng = np.random.default_rng(7)
    d["name"] = "xyzac-calibrated"
    for j in ("A", "C"):
        d["joints"][j]["axis"] = [float(x) for x in tilt(d["joints"][j]["axis"], mrad, rng)]
    return d, write(d, tmp_path / "xyzac_cal.yaml")


def _check(fk, sol, P, O):
    q = {a: math.radians(v) if a in ("A", "C", "R1", "R2") else v for a, v in sol.axes.items()}
    P2, O2 = fk.target(q)
    assert np.abs(P2 - P).max() <= POS_TOL and np.abs(O2 - O).max() <= DIR_TOL, (P2 - P, O2 - O)


def _fk_targets(fk, desc, n, rng):
    out = []
    for _ in range(n):
        q = {j: (rng.uniform(-2.5, 2.5) if jt["type"] == "revolute" else rng.uniform(-300, 300))
             for j, jt in desc["joints"].items()}
        out.append((q, *fk.target(q)))
    return out


def test_calibrated_xyzac_solve_batch_cli(tmp_path, capsys):
    desc, path = _calibrated(tmp_path)
    m = load_machine(path)
    fk = PoE(desc)
    rng = np.random.default_rng(1)
    targets = _fk_targets(fk, desc, 40, rng)
    for q, P, O in targets:
        if abs(q["A"]) > math.radians(115):
            continue
        _check(fk, api.solve(P, O, m), P, O)
    Ps = np.array([P for q, P, O in targets if abs(q["A"]) <= math.radians(115)])
    Os = np.array([O for q, P, O in targets if abs(q["A"]) <= math.radians(115)])
    out = api.solve_batch(Ps, Os, m)
    for i in range(len(Ps)):
        q = {a: float(out.axes[a][i]) for a in out.axes}
        q = {a: math.radians(v) if a in ("A", "C") else v for a, v in q.items()}
        P2, O2 = fk.target(q)
        assert np.abs(P2 - Ps[i]).max() <= POS_TOL and np.abs(O2 - Os[i]).max() <= DIR_TOL
    from drillrivet.cli.main import main
    rc = main(["ik", "--machine", str(path), "--point", *map(str, Ps[0]), "--normal", *map(str, Os[0]), "--json"])
    assert rc == 0
    got = json.loads(capsys.readouterr().out)
    q = {a: math.radians(v) if a in ("A", "C") else v for a, v in got.items()}
    P2, O2 = fk.target(q)
    assert np.abs(P2 - Ps[0]).max() <= POS_TOL


def test_calibrated_module_holds_doubles_and_stays_small(tmp_path):
    """No 100-digit integers: the module of the calibrated machine within 2x the nominal one's
    (issue 26: Rodrigues' form of the float rotations, gamma^2 as a quadratic in k2 . O, the
    radicand printed once; measured 12877 / 11078 bytes = 1.16x, its structure's derivation
    instantiated; asserted with a margin at 1.7x)."""
    from drillrivet.symbolic.codegen import render
    _, path = _calibrated(tmp_path)
    text = render(load_machine(path))
    nominal = render(load_machine("xyzac"))
    import re
    assert not re.search(r"\d{25}", text)
    assert len(text) <= 1.7 * len(nominal), (len(text), len(nominal))


def test_nearly_parallel_revolute_axes_refused_with_angle(tmp_path):
    rng = np.random.default_rng(3)
    w = unit(rng.normal(size=3))
    desc = description("nearly-parallel", "work-work", [w, tilt(w, 1e-7, rng)], rng)
    with pytest.raises(StructureError, match=r"revolute axes R1 and R2 are parallel \(angle 1e-07 rad"):
        api.derive_machine(load_machine(write(desc, tmp_path / "p.yaml")))


def test_yaml_float_forms_are_numbers(tmp_path):
    from importlib import resources
    text = (resources.files("drillrivet.models") / "data" / "xyzac_machine.yaml").read_text()
    text = text.replace("limits: [-600, 600]", "limits: [-6.5e2, 6.5e2]").replace(
        "T_tip:    [0.0, 0.0, 650.0]", "T_tip:    [1e-09, 0.0, 6.5e2]").replace("[-500, 500]", "[-5e2, 1e3]")
    p = tmp_path / "floats.yaml"
    p.write_text(text)
    m = load_machine(p)
    assert m.limits("X") == (-650.0, 650.0) and m.limits("Y") == (-500.0, 1000.0)
    assert m.flat_parameters()["T_tip_x"] == 1e-09


def test_singular_direction_reachable_to_rounding_is_solved(tmp_path):
    """u = R(k1, 0.7) k2 in floats: k1.u = k1.k2 only to ~1e-16; O = k2 (the free axis'
    direction) must be solved as singular, not refused as unreachable."""
    rng = np.random.default_rng(11)
    k1, k2 = unit(rng.normal(size=3)), unit(rng.normal(size=3))
    u = rodrigues(k1, 0.7) @ k2
    assert abs(k1 @ u - k1 @ k2) < 1e-15
    desc = description("reach-rounding", "tool-work", [k1, k2], rng, tool_axis=u)
    m = load_machine(write(desc, tmp_path / "r.yaml"))
    kin = api.kinematics(m)
    assert 1 in kin.module.FREE_REACHABLE
    O = np.asarray(kin.module.FREE_VECTOR, float)
    P = np.array([10.0, -20.0, 30.0])
    sol = api.solve(P, O, m)
    assert sol.singular
    _check(PoE(desc), sol, P, O)


def _random_desc(i, rng):
    split = SPLITS[i % 3]
    kind = i // 3 % 4
    if kind == 0:          # random directions
        axes = [unit(rng.normal(size=3)) for _ in range(2)]
    elif kind == 1:        # nominal axes 1 mrad off (calibrated)
        axes = [tilt([1, 0, 0], 1e-3, rng), tilt([0, 0, 1], 1e-3, rng)]
    elif kind == 2:        # 45-degree nutating head (C then B45), DMG-style B45 head with a C
        z, b45 = np.array([0.0, 0.0, 1.0]), np.array([0.0, math.sqrt(0.5), math.sqrt(0.5)])
        axes = [z, b45] if split == "tool-tool" else [b45, z]   # table, nutating table: exact surds
    else:                  # non-orthogonal, measured
        a = unit(rng.normal(size=3))
        axes = [a, tilt(a, rng.uniform(0.3, 1.3), rng)]
    return description(f"random-{i}", split, axes, rng)


def _property(i, tmp_path, near: bool = False):
    rng = np.random.default_rng(100 + i)
    desc = _random_desc(i, rng)
    m = load_machine(write(desc, tmp_path / f"m{i}.yaml"))
    try:
        kin = api.kinematics(m)
    except StructureError as exc:       # e.g. the tool axis along k1: refused, named
        pytest.skip(f"outside the class: {exc}")
    fk = PoE(desc)
    free = np.asarray(kin.module.FREE_VECTOR, float)
    targets = _fk_targets(fk, desc, 8, rng)
    # near-singular: directions 1e-9 ... 1e-3 rad from the free axis' direction (both signs)
    from drillrivet.foundation.errors import InvalidTargetError
    for eps in ((1e-9, 1e-7, 1e-5, 1e-3) if near else ()):
        for sigma in (1, -1):
            O = unit(tilt(sigma * free, eps, rng))
            P = rng.uniform(-100, 100, 3)
            try:
                sol = api.solve(P, O, m)
            except InvalidTargetError:      # refused: then no multistart solution may exist
                assert not direction_solutions(desc, O, starts=24, seed=i), (eps, sigma)
                continue
            assert all(np.isfinite(v) for v in sol.axes.values())
            _check(fk, sol, P, O)
    if near:
        targets = targets + _singular_images(fk, desc, kin, rng) + _half_turn_images(fk, desc, rng)
    for q, P, O in targets:
        sol = api.solve(P, O, m)          # an FK image: reachable, so solved (or a typed error)
        assert all(np.isfinite(v) for v in sol.axes.values())
        _check(fk, sol, P, O)
        if sol.singular:                  # the rule: the free axis keeps its current value (0)
            assert abs(math.remainder(sol.axes[kin.free_axis], 360.0)) <= 1e-9, sol.axes
        if np.linalg.norm(np.cross(O, free)) > 1e-6:
            ours = [v for v in (np.array([b.q["R1"], b.q["R2"]]) for b in sol.branches) if np.isfinite(v).all()]
            theirs = direction_solutions(desc, O, starts=24, seed=i)
            # a double root (the tangent edge of the reachable directions: a 45-degree head at
            # 180 deg) is one solution, known only to ~sqrt(eps) by either side: merged at 1e-3
            tol = 1e-3 if len(_dedupe(ours, 1e-3)) < len(ours) else 1e-5
            assert len(_dedupe(theirs, tol)) == len(_dedupe(ours, tol)), (ours, theirs)


def _singular_images(fk, desc, kin, rng):
    """FK images of joint values 1e-9 ... 1e-3 rad from the singular set: the other rotary
    joint at t* + eps, t* where the tool axis is along the free axis' direction (found here,
    by the test's own FK: a grid, then least squares on |O x k|), the free axis random."""
    from scipy.optimize import least_squares

    free = np.asarray(kin.module.FREE_VECTOR, float)
    other = next(j for j in ("R1", "R2") if j != kin.free_axis)

    def cross(t):
        q = {"X": 0.0, "Y": 0.0, "Z": 0.0, other: float(t[0]), kin.free_axis: 0.3}
        return np.cross(fk.target(q)[1], free)

    roots = []
    for t0 in np.linspace(-math.pi, math.pi, 72, endpoint=False):
        r = least_squares(cross, [t0], xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if np.linalg.norm(r.fun) < 1e-13 and not any(abs(math.remainder(r.x[0] - t, 2 * math.pi)) < 1e-6
                                                       for t in roots):
            roots.append(float(r.x[0]))
    out = []
    for t in roots:
        for eps in (1e-9, 1e-7, 1e-5, 1e-3):
            for sign in (1, -1):
                q = {"X": rng.uniform(-300, 300), "Y": rng.uniform(-300, 300), "Z": rng.uniform(-300, 300),
                     other: t + sign * eps, kin.free_axis: rng.uniform(-3, 3)}
                out.append((q, *fk.target(q)))
    return out


def _half_turn_images(fk, desc, rng):
    """FK images of each rotary joint at 180 deg and 180 deg +- 1e-6 deg (the other random)."""
    out = []
    for j in ("R1", "R2"):
        for deg in (180.0, 180.0 + 1e-6, 180.0 - 1e-6):
            q = {"X": rng.uniform(-300, 300), "Y": rng.uniform(-300, 300), "Z": rng.uniform(-300, 300),
                 "R1": rng.uniform(-2.5, 2.5), "R2": rng.uniform(-2.5, 2.5)}
            q[j] = math.radians(deg)
            out.append((q, *fk.target(q)))
    return out


def _dedupe(vs, tol=1e-5):
    out = []
    for v in vs:
        if not any(np.allclose(angle_diff(v, w), 0, atol=tol) for w in out):
            out.append(v)
    return out


#: the normal suite's sample: every split (tool-tool 3 and 6, work-work 4, tool-work 8 and 11),
#: calibrated, 45-degree (exact surds) and random non-orthogonal axes, with the near-singular set;
#: 3 is the machine whose printed check found no reachable random input (its tool axis 1 mrad
#: from its last rotary axis: a thin band of directions) before the FK-image inputs
FAST = (3, 4, 6, 8, 11)


@pytest.mark.parametrize("i", FAST)
def test_random_machines_fast(i, tmp_path):
    _property(i, tmp_path, near=True)


@pytest.mark.study
@pytest.mark.parametrize("i", [i for i in range(36) if i not in FAST])
def test_random_machines_study(i, tmp_path):
    """The property over 36 random machines (with FAST): random and near-singular targets,
    FK images 1e-9 ... 1e-3 rad from the singular set and at 180 deg +- 1e-6 deg."""
    _property(i, tmp_path, near=True)


def test_calibrated_xyzac_crosscheck_with_drake(tmp_path, capsys):
    """Drake's IK (its own MultibodyPlant of the description) agrees with the measured closed form."""
    pytest.importorskip("pydrake")
    from drillrivet.cli.main import main
    _, path = _calibrated(tmp_path)
    rc = main(["crosscheck", "--machine", str(path), "--samples", "5", "--no-wide", "--no-pogo"])
    out = capsys.readouterr().out
    assert rc == 0 and "PASS: 0 Drake failures" in out, out


@pytest.mark.study
@pytest.mark.parametrize("i", range(36))
def test_random_machines_batch_cli_crosscheck(i, tmp_path, capsys):
    """Issue 26's other entry points on every random machine of the property (36: every split and
    kind): solve_batch, `ik --json`, `ik --batch` (CSV) with every answer through the test's own
    FK (1e-6 mm, 1e-9 rad), and Drake's cross-check (its own MultibodyPlant) with 0 failures."""

    from drillrivet.cli.main import main
    rng = np.random.default_rng(100 + i)
    desc = _random_desc(i, rng)
    path = write(desc, tmp_path / f"m{i}.yaml")
    m = load_machine(path)
    try:
        api.kinematics(m)
    except StructureError as exc:
        pytest.skip(f"outside the class: {exc}")
    fk = PoE(desc)
    targets = _fk_targets(fk, desc, 20, rng)
    P = np.array([t[1] for t in targets])
    O = np.array([t[2] for t in targets])
    out = api.solve_batch(P, O, m)

    def ok(axes, k):
        q = {a: math.radians(v) if a in ("R1", "R2") else v for a, v in axes.items()}
        P2, O2 = fk.target(q)
        return np.abs(P2 - P[k]).max() <= POS_TOL and np.abs(O2 - O[k]).max() <= DIR_TOL

    for k in range(len(P)):
        assert ok({a: float(out.axes[a][k]) for a in out.axes}, k), k
    assert main(["ik", "--machine", str(path), "--point", *(repr(float(x)) for x in P[0]),
                 "--normal", *(repr(float(x)) for x in O[0]), "--json"]) == 0
    assert ok(json.loads(capsys.readouterr().out), 0)
    rc, rows = cli_batch_rows(main, path, P, O, tmp_path)
    assert rc == 0
    capsys.readouterr()
    assert len(rows) == len(P)
    for k, row in enumerate(rows):
        assert ok({a: float(v) for a, v in row.items() if a != "status"}, k), k
    pytest.importorskip("pydrake")
    rc = main(["crosscheck", "--machine", str(path), "--samples", "5", "--no-wide", "--no-pogo"])
    text = capsys.readouterr().out
    assert rc == 0 and "PASS: 0 Drake failures" in text, text
