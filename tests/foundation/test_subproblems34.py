"""Subproblems 3 and 4 (float and sympy forms): IK-Geo's published vectors, random exact and
least-squares instances (IK-Geo triad: generator, solver, error), a brute-force oracle, and the
symbolic lemma that the root formulas satisfy their equations identically."""

import csv
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from drillrivet.models.robot import _rot as rot_batch
from drillrivet.foundation.subproblems import (EXACT_TOL, rot, sp3, sp3_error, sp3_random, sp4, sp4_error, sp4_random)
from drillrivet.symbolic.subproblems import sp3 as sp3_sym
from drillrivet.symbolic.subproblems import sp4 as sp4_sym
from drillrivet.symbolic.subproblems import sp4_terms

DATA = Path(__file__).parents[1] / "data" / "ikgeo"
N = 1000
GRID = np.linspace(-np.pi, np.pi, 4001)


def _rows(name):
    with open(DATA / name, newline="") as fh:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(fh)]


def _has(thetas, theta, tol=1e-9):
    return any(abs(np.angle(np.exp(1j * (t - theta)))) < tol for (t,) in thetas)


def test_sp3_ikgeo_published_vectors():
    rows = _rows("sp_3.csv")
    assert len(rows) == 10
    for r in rows:
        p1 = np.array([r["p1_1"], r["p1_2"], r["p1_3"]])
        p2 = np.array([r["p2_1"], r["p2_2"], r["p2_3"]])
        k = np.array([r["k_1"], r["k_2"], r["k_3"]])
        sol = sp3(p1, p2, k, r["d"])
        assert not sol.least_squares and _has(sol.thetas, r["theta"])
        assert all(sp3_error(p1, p2, k, r["d"], t) < 1e-12 for (t,) in sol.thetas)


def test_sp4_ikgeo_published_vectors():
    rows = _rows("sp_4.csv")
    assert len(rows) == 10
    for r in rows:
        p = np.array([r["p_1"], r["p_2"], r["p_3"]])
        k = np.array([r["k_1"], r["k_2"], r["k_3"]])
        h = np.array([r["h_1"], r["h_2"], r["h_3"]])
        sol = sp4(h, p, k, r["d"])
        assert not sol.least_squares and _has(sol.thetas, r["theta"])
        assert all(sp4_error(h, p, k, r["d"], t) < 1e-12 for (t,) in sol.thetas)


def _plane(h, p, k, d, t):
    """h . R(k, t) p - d on an array of t (batch Rodrigues of models.robot, another code path)."""
    return np.einsum("i,...ij,j->...", h, rot_batch(k, t), p) - d


def _sphere(p1, p2, k, d, t):
    return np.linalg.norm(np.einsum("...ij,j->...i", rot_batch(k, t), p1) - p2, axis=-1) - d


def _roots_by_grid(f):
    """Every sign change of f on a fine grid, refined by bisection (an independent solver)."""
    v = f(GRID)
    out = []
    for i in np.nonzero(np.sign(v[:-1]) != np.sign(v[1:]))[0]:
        a, b = GRID[i], GRID[i + 1]
        for _ in range(60):
            m = 0.5 * (a + b)
            a, b = (a, m) if np.sign(f(a)) != np.sign(f(m)) else (m, b)
        out.append(0.5 * (a + b))
    return out


def test_sp4_random_exact_every_root():
    rng = np.random.default_rng(41)
    for _ in range(N):
        h, p, k, d, theta = sp4_random(rng, exact=True)
        sol = sp4(h, p, k, d)
        assert not sol.least_squares and _has(sol.thetas, theta, 1e-7)
        assert all(sp4_error(h, p, k, d, t) < 1e-10 for (t,) in sol.thetas)
    for _ in range(100):      # every root: against the roots found by bisection
        h, p, k, d, theta = sp4_random(rng, exact=True)
        roots = _roots_by_grid(lambda t: _plane(h, p, k, d, t))
        sol = sp4(h, p, k, d)
        assert len(roots) in (0, 2) or len(sol.thetas) == len(roots)
        for t in roots:
            assert _has(sol.thetas, t, 1e-6)


def test_sp3_random_exact_every_root():
    rng = np.random.default_rng(31)
    for _ in range(N):
        p1, p2, k, d, theta = sp3_random(rng, exact=True)
        sol = sp3(p1, p2, k, d)
        assert not sol.least_squares and _has(sol.thetas, theta, 1e-7)
        assert all(sp3_error(p1, p2, k, d, t) < 1e-10 for (t,) in sol.thetas)
    for _ in range(100):
        p1, p2, k, d, _ = sp3_random(rng, exact=True)
        roots = _roots_by_grid(lambda t: _sphere(p1, p2, k, d, t))
        sol = sp3(p1, p2, k, d)
        for t in roots:
            assert _has(sol.thetas, t, 1e-6)


@pytest.mark.parametrize("which", ["sp3", "sp4"])
def test_least_squares_flagged_and_optimal(which):
    rng = np.random.default_rng(7 if which == "sp3" else 8)
    for _ in range(N):
        if which == "sp3":
            p1, p2, k, d, none = sp3_random(rng, exact=False)
            sol, err = sp3(p1, p2, k, d), (lambda t: sp3_error(p1, p2, k, d, t))
            brute = np.abs(_sphere(p1, p2, k, d, GRID)).min()
        else:
            h, p, k, d, none = sp4_random(rng, exact=False)
            sol, err = sp4(h, p, k, d), (lambda t: sp4_error(h, p, k, d, t))
            brute = np.abs(_plane(h, p, k, d, GRID)).min()
        assert none is None and sol.least_squares and len(sol.thetas) == 1
        (t,), = sol.thetas
        assert np.isfinite(t) and err(t) <= brute + 1e-12


def test_sympy_forms_equal_float_forms():
    rng = np.random.default_rng(5)
    hs, ps, ks = (sp.Matrix(sp.symbols(f"{n}1:4", real=True)) for n in "hpk")
    d = sp.Symbol("d", real=True)
    f4 = sp.lambdify((*hs, *ps, *ks, d), [t for (t,) in sp4_sym(hs, ps, ks, d).thetas])
    f3 = sp.lambdify((*hs, *ps, *ks, d), [t for (t,) in sp3_sym(ps, hs, ks, d).thetas])
    for _ in range(200):
        h, p, k, dd, _ = sp4_random(rng, exact=True)
        got = f4(*h, *p, *k, dd)
        assert all(_has(sp4(h, p, k, dd).thetas, g, 1e-9) for g in got)
        p1, p2, k, dd, _ = sp3_random(rng, exact=True)
        got = f3(*p2, *p1, *k, dd)
        assert all(_has(sp3(p1, p2, k, dd).thetas, g, 1e-9) for g in got)


def test_sp4_lemma_symbolic():
    """For any h, p and unit k: h . R(k, theta) p = (h.k)(k.p) + b cos + a sin (Rodrigues), and
    the root formulas give a sin + b cos = c identically and sin^2 + cos^2 = 1 exactly when
    xi^2 = a^2 + b^2 - c^2 (the discriminant condition xi real)."""
    h = sp.Matrix(sp.symbols("h1:4", real=True))
    p = sp.Matrix(sp.symbols("p1:4", real=True))
    k1, k2, k3 = sp.symbols("k1:4", real=True)
    k = sp.Matrix([k1, k2, k3])
    d, th, xi, s = sp.symbols("d theta xi s", real=True)
    K = sp.Matrix([[0, -k3, k2], [k3, 0, -k1], [-k2, k1, 0]])
    R = sp.eye(3) + sp.sin(th) * K + (1 - sp.cos(th)) * K * K
    a, b, c = sp4_terms(h, p, k, d)
    lhs = (h.T * R * p)[0] - d
    form = a * sp.sin(th) + b * sp.cos(th) - c
    unit = {k3**2: 1 - k1**2 - k2**2}
    assert sp.expand(sp.expand(lhs - form).subs(unit)) == 0
    A, B, Cc = sp.symbols("a b c", real=True)      # the lemma holds for any a, b, c
    rho2 = A**2 + B**2
    S = (Cc * A + s * xi * B) / rho2
    C = (Cc * B - s * xi * A) / rho2
    assert sp.cancel(A * S + B * C - Cc) == 0
    num = sp.expand(sp.numer(sp.together(S**2 + C**2 - 1)))
    assert sp.expand(num.subs({s**2: 1}).subs({xi**2: rho2 - Cc**2})) == 0
    # perturbed formula: the lemma fails
    assert sp.cancel(A * S + B * (C + xi / rho2) - Cc) != 0


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_vec = st.lists(st.floats(-10, 10, allow_nan=False), min_size=3, max_size=3).map(np.array)


@settings(max_examples=300, deadline=None)
@given(h=_vec, p=_vec, k=_vec, d=st.floats(-20, 20, allow_nan=False))
def test_sp4_law_every_answer_exact_or_flagged_optimal(h, p, k, d):
    """The law: each returned angle solves h . R p = d exactly, or it is flagged least squares and
    no angle of a fine grid does better; never NaN."""
    if np.linalg.norm(k) < 1e-3 or np.linalg.norm(h) < 1e-3:
        return
    k = k / np.linalg.norm(k)
    sol = sp4(h, p, k, d)
    scale = max(np.linalg.norm(h) * np.linalg.norm(p), abs(d), 1.0)
    for (t,) in sol.thetas:
        assert np.isfinite(t)
        if not sol.least_squares:
            assert sp4_error(h, p, k, d, t) <= 1e-6 * scale
        else:
            # a degenerate instance (h . R p constant within EXACT_TOL * scale) returns angle 0:
            # its error is within 2 EXACT_TOL * scale of the best (hypothesis found |p| = 5e-10)
            assert sp4_error(h, p, k, d, t) <= np.abs(_plane(h, p, k, d, GRID)).min() + \
                (1e-9 + 2 * EXACT_TOL) * scale
