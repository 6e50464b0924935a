"""The proof's angle-level zero test (symbolic/proof_algebra.py): the reduction modulo
c^2 + s^2 - 1 is the normal form (hypothesis, checked against numeric values on the circle),
a 45-degree work-work machine (exact sqrt(2)/2 axes: issue 26's slowest proof) is proved, and
mutated assignments still make prove() report nonzero residuals."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from drillrivet.symbolic.proof_algebra import circle_reduce, is_zero_on_circles, reduce_on_circles

c1, s1, c2, s2, x = sp.symbols("c1 s1 c2 s2 x", real=True)
PAIRS = [(c1, s1), (c2, s2)]
MONOMIALS = [c1**i * s1**j * c2**k * s2**l * x**m for i in range(3) for j in range(4) for k in range(2)
             for l in range(3) for m in range(2)]


def _poly(coeffs):
    return sp.Add(*(a * mono for a, mono in zip(coeffs, MONOMIALS)))


def _at(e, t1, t2, xv):
    return float(e.subs({c1: math.cos(t1), s1: math.sin(t1), c2: math.cos(t2), s2: math.sin(t2), x: xv}))


coeff_lists = st.lists(st.integers(-3, 3), min_size=len(MONOMIALS), max_size=len(MONOMIALS))


@settings(max_examples=25, deadline=None)
@given(coeff_lists, coeff_lists, st.floats(-3, 3), st.floats(-3, 3), st.floats(-2, 2))
def test_reduction_is_the_normal_form_modulo_the_circles(a, b, t1, t2, xv):
    p, q = _poly(a), _poly(b)
    r = circle_reduce(p, PAIRS)
    # the normal form: degree <= 1 in each s, and p + (ideal element) has the same one
    assert sp.degree(r, s1) <= 1 and sp.degree(r, s2) <= 1
    assert sp.expand(circle_reduce(p + (c1**2 + s1**2 - 1) * q + (c2**2 + s2**2 - 1) * q * x, PAIRS) - r) == 0
    # the same function on the circles (numeric values, not the reduction's algebra)
    assert _at(r, t1, t2, xv) == pytest.approx(_at(p, t1, t2, xv), abs=1e-9 * (1 + abs(_at(p, t1, t2, xv))))


def test_zero_exactly_when_the_function_vanishes_on_the_circles():
    rng = np.random.default_rng(26)
    # identities on the circle: cos^2 + sin^2 = 1, cos 2t = c^2 - s^2 = 2 c^2 - 1, over a denominator
    assert is_zero_on_circles((c1**2 + s1**2 - 1) * x / (1 + x**2), PAIRS)
    assert is_zero_on_circles((c1**2 - s1**2) - (2 * c1**2 - 1), PAIRS)
    assert is_zero_on_circles(s1**4 - c1**4 - (s1**2 - c1**2), PAIRS)
    # not identities: their remainder is not 0, and neither are their values on the circle
    for e in (c1**2 + s1**2, s1 * c2 - c1 * s2, s1**3 + c1 * x):
        rem, den = reduce_on_circles(e, PAIRS)
        assert rem != 0
        t1, t2, xv = rng.uniform(-3, 3, 3)
        assert abs(_at(e, t1, t2, xv)) > 1e-6


# ---------------------------------------------------------------------------------------------
# a B45 table under a C (work-work, exact sqrt(2)/2 axes): random-7 of benchmarks.derivation_bench

@pytest.fixture(scope="module")
def b45(tmp_path_factory):
    import yaml

    from benchmarks.derivation_bench import random_descriptions
    from drillrivet.models.machine import load_machine
    from drillrivet.symbolic.derive import derive
    desc = random_descriptions(8)[7]
    assert desc["work_chain"] == ["R1", "R2"] and desc["joints"]["R1"]["axis"][1] == 0.5 ** 0.5
    path = tmp_path_factory.mktemp("b45") / "b45.yaml"
    path.write_text(yaml.safe_dump(desc, sort_keys=False))
    m = load_machine(str(path))
    return m, derive(m)


def _mutated(d, name, f, forms=("trigonometric", "algebraic")):
    def mut(lst):
        return [(v, f(e) if str(v) == name else e) for v, e in lst]
    return dataclasses.replace(d, assignments=mut(d.assignments) if "trigonometric" in forms else d.assignments,
                               algebraic=mut(d.algebraic) if "algebraic" in forms else d.algebraic)


def _value(m, e, *, sigma):
    """A residual's value at an FK image of random joint values in the half-space sign(dz) =
    ``sigma`` (numeric, the machine's geometry)."""
    from drillrivet.runtime.fk import forward
    rng = np.random.default_rng(7)
    geom = {k: v for k, v in m.flat_parameters().items()}
    for _ in range(1000):
        q = {j: np.array([rng.uniform(-np.pi, np.pi) if m.joints[j].revolute else rng.uniform(-100, 100)])
             for j in m.joints}
        pose = forward(m, q)
        if np.sign(pose.normal[0, 2]) == sigma:
            break
    else:
        raise AssertionError(f"no FK image in the half-space dz {sigma:+d}")
    env = {"px": pose.point[0, 0], "py": pose.point[0, 1], "pz": pose.point[0, 2],
           "dx": pose.normal[0, 0], "dy": pose.normal[0, 1], **geom}
    return complex(e.subs({t: env[str(t)] for t in e.free_symbols}).evalf(30))


@pytest.mark.slow
def test_b45_work_work_is_proved_and_its_point_residual_at_the_angle_level(b45):
    from drillrivet.symbolic.derive import S
    from drillrivet.symbolic.proof import _residuals, prove
    from drillrivet.symbolic.proof_algebra import angle_level
    m, d = b45
    checks = prove(derivation=d)
    assert len(checks) == (4 * 2 + 1) * 2          # O = -k2 is out of reach: one singular half-space
    assert [c for c in checks if not c.ok] == []
    # the tool point's residual is 0 modulo c^2 + s^2 - 1 alone, for either form
    angles = {j for j in m.joints if m.joints[j].revolute}
    point = dict(_residuals(d))["FK(IK) point - P"]
    for lst in (d.assignments, d.algebraic):
        lv = angle_level(lst, s_value=1, angles=angles, substituted={"X", "Y", "Z"}, s_symbol=S)
        assert all(is_zero_on_circles(e.xreplace(lv.subs), lv.pairs) for e in point)
    assert angle_level(d.algebraic, s_value=1, angles=angles, substituted={"X", "Y", "Z"},
                       s_symbol=S).obligations == [(sp.Symbol("cR1", real=True), sp.Symbol("sR1", real=True)),
                                                   (sp.Symbol("cR2", real=True), sp.Symbol("sR2", real=True))]


@pytest.mark.slow
def test_b45_mutated_position_is_reported(b45):
    """Negative control of the angle-level path: X off by 1 mm fails exactly the point
    residuals of both forms, each a residual that is not 0 at a reachable target."""
    from drillrivet.symbolic.proof import prove
    m, d = b45
    bad = [c for c in prove(derivation=_mutated(d, "X", lambda e: e + 1)) if not c.ok]
    assert {(c.form, c.name) for c in bad} == {("trigonometric", "FK(IK) point - P"),
                                              ("algebraic", "FK(IK) point - P")}
    assert len(bad) == 8
    for c in (c for c in bad if c.half_space == 1):     # dz < 0 is out of this machine's reach
        norm = math.sqrt(sum(abs(_value(m, e, sigma=c.half_space))**2 for e in c.residual))
        assert norm == pytest.approx(1.0, rel=1e-9)      # the 1 mm, turned by the work chain


@pytest.mark.slow
def test_b45_mutated_cosine_is_reported(b45):
    """cR1 negated in the algebraic form: cR1^2 + sR1^2 = 1 still holds, so the tool point is
    still right for those (wrong) angles -- but the normal is not, and is reported."""
    from drillrivet.symbolic.proof import prove
    m, d = b45
    bad = [c for c in prove(derivation=_mutated(d, "cR1", lambda e: -e, forms=("algebraic",))) if not c.ok]
    assert {(c.form, c.name) for c in bad} == {("algebraic", "FK(IK) normal - O")}
    assert len(bad) == 4
    for c in (c for c in bad if c.half_space == 1):
        assert max(abs(_value(m, e, sigma=c.half_space)) for e in c.residual) > 1e-3


@pytest.mark.slow
def test_the_proof_is_bounded_with_a_clear_message():
    """Like the derivation, the proof stops at its budget with a typed error naming the machine
    and the step, and restores the previous SIGALRM handler."""
    import signal

    from drillrivet.foundation.errors import DerivationTimeoutError
    from drillrivet.models.machine import load_machine
    from drillrivet.symbolic.derive import derive
    from drillrivet.symbolic.proof import prove
    d = derive(load_machine("headhead"))
    before = signal.getsignal(signal.SIGALRM)
    with pytest.raises(DerivationTimeoutError, match=r"'headhead-gantry' took over 0.001 s \(in the proof step\)"):
        prove(derivation=d, timeout=0.001)
    assert signal.getsignal(signal.SIGALRM) is before
    assert all(c.ok for c in prove(derivation=d, timeout=0))          # 0: unbounded
