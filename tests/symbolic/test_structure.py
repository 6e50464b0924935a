"""One derivation per structure (issue 26): a measured or calibrated machine reuses the
derivation of its nominal structure, its axis values put in at the last step
(symbolic/structure.py, symbolic/structure_instantiate.py).

Checked here against independent computations: the structure's formulas proven symbolically at
each shipped machine's nominal axes (symbolic.proof's exact branch), the instantiated modules
against the machine-by-machine derivation of the measured path (kept callable as
``_derive(..., structure=False)``) on 10^4 targets, and every answer of calibrated variants by
the description's own forward kinematics (tests/random_machines.py's PoE).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
import yaml

from drillrivet.models.machine import load_machine
from drillrivet.symbolic.derive import TARGET_NORMAL, _derive, derive
from drillrivet.symbolic.structure import derive_structure, structure_key
from drillrivet.symbolic.structure_instantiate import instantiate
from tests.random_machines import PoE, cli_batch_rows, description, tilt, unit, write

POS_TOL, DIR_TOL = 1e-6, 1e-9


def _xyzac_variant(tmp_path, seed, mrad=1e-3):
    """xyzac with its A and C axes turned by ``mrad`` about random normals (seeded)."""
    from importlib import resources
    d = yaml.safe_load((resources.files("drillrivet.models") / "data" / "xyzac_machine.yaml").read_text())
    rng = np.random.default_rng(seed)
    d["name"] = f"xyzac-calibrated-{seed}"
    for j in ("A", "C"):
        d["joints"][j]["axis"] = [float(x) for x in tilt(d["joints"][j]["axis"], mrad, rng)]
    return d, load_machine(write(d, tmp_path / f"xyzac_cal_{seed}.yaml"))


def _module(m, d):
    from drillrivet.symbolic.codegen import render
    from drillrivet.symbolic.printed_check import load_printed
    return load_printed(render(m, d))


def test_structure_key_is_the_structure_not_the_axes(tmp_path):
    nominal = load_machine("xyzac")
    variants = [_xyzac_variant(tmp_path, seed)[1] for seed in (1, 2)]
    assert structure_key(variants[0]) == structure_key(variants[1]) == structure_key(nominal)
    assert structure_key(load_machine("xyzbc")) != structure_key(nominal)
    sd = derive_structure(variants[0])
    assert derive_structure(variants[1]) is sd            # derived once, reused
    # the structure's derivation holds no number of any machine's axes: symbols only
    exprs = [e for _, e in sd.assignments] + [sd.singular_angle, *sd.N, *sd.b]
    assert not any(e.atoms(sp.Float) for e in exprs)
    axis_syms = {s for syms in sd.ssm.directions().values() for s in syms[0]}
    assert axis_syms <= set().union(*(e.free_symbols for e in exprs))


def _unit_abs(e):
    """|d^2 - 1| = 1 - d^2 for a component d of the unit normal (sympy does not assume |d| <= 1)."""
    for t in TARGET_NORMAL:
        e = e.subs(sp.Abs(t**2 - 1), 1 - t**2)
    return e


@pytest.mark.parametrize("name", ["xyzac", "xyzbc", "headhead", "headtable", "seed000"])
def test_structure_derivation_proved_symbolically_at_nominal_axes(name):
    """The formulas a measured machine is instantiated from, at its nominal (exact) axes, go
    through the symbolic proof (FK(IK) - target simplifies to 0, both roots, both half-spaces,
    both forms and the singular form): the derived form is proven, not only sampled."""
    from drillrivet.symbolic.proof import _simplify, prove
    m = load_machine(name)
    d = instantiate(derive_structure(m), m)
    assert not d.sm.measured                     # exact numbers put in: the symbolic branch
    checks = prove(derivation=d)
    assert len(checks) >= 20
    bad = [c for c in checks if not c.ok]
    for c in bad:                                # seed000: 8 residuals need |dy| <= 1
        assert all(_simplify(_unit_abs(e)) == 0 for e in c.residual), (c.name, c.form, list(c.residual))


def _targets(desc, n, rng, rev=2.5):
    """FK images of random joint values (revolute ones within +-rev rad)."""
    fk = PoE(desc)
    P, O = np.empty((n, 3)), np.empty((n, 3))
    for i in range(n):
        q = {j: (rng.uniform(-rev, rev) if jt["type"] == "revolute" else rng.uniform(-300, 300))
             for j, jt in desc["joints"].items()}
        P[i], O[i] = fk.target(q)
    return P, O


def _compare(m, new, old, P, O, rotary):
    """The instantiated module's answers against the machine-by-machine derivation's: every
    output of both branches and of the singular form (mm within 1e-9, rad within 1e-12)."""
    a, b = _module(m, new), _module(m, old)
    p = m.flat_parameters()
    worst = {"mm": 0.0, "rad": 0.0}
    args = (p, *P.T, *O.T)
    for s in (1.0, -1.0):
        ra, rb = a.inverse(*args, s), b.inverse(*args, s)
        for k in new.outputs:
            diff = np.asarray(ra[k] - rb[k], float)
            if k in rotary:
                diff = np.remainder(diff + math.pi, 2 * math.pi) - math.pi
            worst["rad" if k in rotary else "mm"] = max(worst["rad" if k in rotary else "mm"],
                                                       float(np.nanmax(np.abs(diff))))
            assert np.isfinite(ra[k]).sum() == np.isfinite(rb[k]).sum()
    vec = np.asarray(a.FREE_VECTOR, float)
    assert np.allclose(vec, b.FREE_VECTOR, atol=1e-15) and a.FREE_REACHABLE == b.FREE_REACHABLE
    free = np.random.default_rng(0).uniform(-math.pi, math.pi, len(P))
    for sigma in a.FREE_REACHABLE:
        Os = np.broadcast_to(sigma * vec / np.linalg.norm(vec), P.shape)
        ra = a.inverse_singular(p, *P.T, *Os.T, free)
        rb = b.inverse_singular(p, *P.T, *Os.T, free)
        for k in ra:
            if k in new.outputs:
                diff = np.asarray(ra[k] - rb[k], float)
                if k in rotary:
                    diff = np.remainder(diff + math.pi, 2 * math.pi) - math.pi
                assert float(np.max(np.abs(diff))) <= (1e-12 if k in rotary else 1e-9), k
    assert worst["mm"] <= 1e-9 and worst["rad"] <= 1e-12, worst
    return worst


def test_calibrated_xyzac_equals_the_machine_by_machine_derivation(tmp_path):
    desc, m = _xyzac_variant(tmp_path, 7)
    new, old = derive(m), _derive(m, ["direction"], structure=False)
    assert [str(v) for v, _ in new.algebraic if str(v) in m.joints] == \
        [str(v) for v, _ in old.algebraic if str(v) in m.joints]
    P, O = _targets(desc, 10_000, np.random.default_rng(3))
    _compare(m, new, old, P, O, {"A", "C"})


@pytest.mark.parametrize("split", ["tool-tool", "work-work", "tool-work"])
def test_random_float_axes_equal_the_machine_by_machine_derivation(split, tmp_path):
    desc, path, rng = _random_split(split, tmp_path)
    m = load_machine(path)
    new, old = derive(m), _derive(m, ["direction"], structure=False)
    P, O = _targets(desc, 2000, rng)
    _compare(m, new, old, P, O, {"R1", "R2"})


def test_exact_surd_axis_beside_a_measured_one(tmp_path):
    """A B45 axis (exact sqrt(2)/2 components) in the same machine as a calibrated C: the exact
    numbers enter the compiled coefficients beside the Floats."""
    rng = np.random.default_rng(31)
    b45 = np.array([0.0, math.sqrt(0.5), math.sqrt(0.5)])
    desc = description("mixed", "tool-work", [b45, tilt([0, 0, 1], 1e-3, rng)], rng)
    m = load_machine(write(desc, tmp_path / "mixed.yaml"))
    new, old = derive(m), _derive(m, ["direction"], structure=False)
    assert new.sm.axes["R1"][1] == sp.sqrt(2) / 2 and new.sm.measured
    P, O = _targets(desc, 2000, rng)
    _compare(m, new, old, P, O, {"R1", "R2"})


def test_calibrated_seed000_equals_the_machine_by_machine_derivation():
    """The opposed tool (its compatibility condition) and the support columns, instantiated."""
    import dataclasses
    m0 = load_machine("seed000")
    rng = np.random.default_rng(5)
    joints = dict(m0.joints)
    for j in ("B", "A2", "A1"):
        joints[j] = dataclasses.replace(joints[j], axis=np.array(tilt(joints[j].axis, 1e-3, rng)))
    m = m0.replace(joints=joints)
    new, old = derive(m), _derive(m, ["direction"], structure=False)
    assert len(new.compatibility) == len(old.compatibility) == 1
    env = {sp.Symbol(k, real=True): v for k, v in m.flat_parameters().items()}
    env.update({sp.Symbol(k, positive=True): v for k, v in m.flat_parameters().items()})
    for A1, A2 in ((0.1, -0.2), (1.0, 0.5)):
        at = {**env, sp.Symbol("A1", real=True): A1, sp.Symbol("A2", real=True): A2}
        assert abs(float(new.compatibility[0].subs(at)) - float(old.compatibility[0].subs(at))) < 1e-9
    from drillrivet.runtime.fk import forward as fk
    q = {j: np.array([0.1, -0.2, 0.3]) if m.joints[j].revolute else np.array([10.0, -20.0, 30.0])
         for j in m.joints if j not in m.locked}
    pose = fk(m, q)
    _compare(m, new, old, pose.point, pose.normal, {"A1", "A2", "B"})


def test_calibrated_variants_solve_by_their_own_fk(tmp_path):
    """Variants of one structure (the first derives it, the others reuse it): solve and
    solve_batch reproduced by the description's FK within 1e-6 mm / 1e-9."""
    from drillrivet.application import api
    sds = set()
    for seed in (11, 12, 13):
        desc, m = _xyzac_variant(tmp_path, seed)
        sds.add(id(derive_structure(m)))
        fk = PoE(desc)
        P, O = _targets(desc, 30, np.random.default_rng(seed), rev=1.9)   # A within [-115, 115] deg
        out = api.solve_batch(P, O, m)
        for i in range(len(P)):
            q = {a: float(out.axes[a][i]) for a in out.axes}
            q = {a: math.radians(v) if a in ("A", "C") else v for a, v in q.items()}
            P2, O2 = fk.target(q)
            assert np.abs(P2 - P[i]).max() <= POS_TOL and np.abs(O2 - O[i]).max() <= DIR_TOL
        sol = api.solve(P[0], O[0], m)
        q = {a: math.radians(v) if a in ("A", "C") else v for a, v in sol.axes.items()}
        P2, O2 = fk.target(q)
        assert np.abs(P2 - P[0]).max() <= POS_TOL and np.abs(O2 - O[0]).max() <= DIR_TOL
    assert len(sds) == 1


def test_numeric_proof_of_an_instantiated_machine(tmp_path):
    """The measured instantiation: symbolic.proof's numeric check (the description's FK) and
    the printed check (the module against the instantiated assignments in 30 digits)."""
    from drillrivet.symbolic.codegen import render
    from drillrivet.symbolic.printed_check import check_printed
    from drillrivet.symbolic.proof import prove
    _, m = _xyzac_variant(tmp_path, 4)
    d = derive(m)
    assert d.sm.measured
    checks = prove(derivation=d)
    assert checks and all(c.ok and c.tol for c in checks)
    report = check_printed(d, render(m, d))
    assert report.compared > 400 and report.worst < 1e-6


def _random_split(split, tmp_path):
    rng = np.random.default_rng({"tool-tool": 21, "work-work": 22, "tool-work": 23}[split])
    desc = description(f"random-{split}", split, [unit(rng.normal(size=3)) for _ in range(2)], rng)
    return desc, write(desc, tmp_path / f"{split}.yaml"), rng


def _fk_ok(fk, axes, P, O):
    q = {a: math.radians(v) if a in ("R1", "R2") else v for a, v in axes.items()}
    P2, O2 = fk.target(q)
    return np.abs(P2 - P).max() <= POS_TOL and np.abs(O2 - O).max() <= DIR_TOL


@pytest.mark.parametrize("split", ["tool-tool", "work-work", "tool-work"])
def test_random_float_axes_batch_and_cli_by_their_own_fk(split, tmp_path, capsys):
    """solve_batch, `drillrivet ik --json` and `ik --batch` on a random float-axis machine of each
    split (instantiated from its split's structure), every answer through the description's FK."""
    import json

    from drillrivet.application import api
    from drillrivet.cli.main import main
    desc, path, rng = _random_split(split, tmp_path)
    m, fk = load_machine(path), PoE(desc)
    P, O = _targets(desc, 25, rng)
    out = api.solve_batch(P, O, m)
    for i in range(len(P)):
        assert _fk_ok(fk, {a: float(out.axes[a][i]) for a in out.axes}, P[i], O[i])
    assert main(["ik", "--machine", str(path), "--point", *(repr(float(x)) for x in P[0]), "--normal", *(repr(float(x)) for x in O[0]),
                 "--json"]) == 0
    assert _fk_ok(fk, json.loads(capsys.readouterr().out), P[0], O[0])
    rc, rows = cli_batch_rows(main, path, P, O, tmp_path)
    assert rc == 0
    assert len(rows) == len(P)
    for i, row in enumerate(rows):
        assert _fk_ok(fk, {a: float(v) for a, v in row.items() if a != "status"}, P[i], O[i])


def test_random_float_axes_crosscheck_with_drake(tmp_path, capsys):
    """Drake's IK (its own MultibodyPlant of the description) agrees with the instantiated form."""
    pytest.importorskip("pydrake")
    from drillrivet.cli.main import main
    _, path, _ = _random_split("tool-work", tmp_path)
    rc = main(["crosscheck", "--machine", str(path), "--samples", "5", "--no-wide", "--no-pogo"])
    out = capsys.readouterr().out
    assert rc == 0 and "PASS: 0 Drake failures" in out, out
