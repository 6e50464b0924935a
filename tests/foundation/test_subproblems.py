"""Paden–Kahan subproblems: >= 1000 random instances each, exact and least-squares (IK-Geo triad)."""

import numpy as np
import sympy as sp
from scipy.optimize import minimize

from drillrivet.foundation.subproblems import rot, sp1, sp1_error, sp1_random, sp2, sp2_error, sp2_random
from drillrivet.symbolic.subproblems import sp1 as sp1_sym
from drillrivet.symbolic.subproblems import sp2 as sp2_sym

N = 1000


def test_sp1_exact_random_instances():
    rng = np.random.default_rng(1)
    for _ in range(N):
        p, q, k, theta = sp1_random(rng, exact=True)
        sol = sp1(p, q, k)
        assert not sol.is_ls
        (th,), = sol.thetas
        assert sp1_error(p, q, k, th) < 1e-10
        assert np.isclose(np.cos(th - theta), 1.0, atol=1e-12)


def _sp1_errors(p, q, k, thetas):
    """|rot(k, t) p - q| for every t (Rodrigues' formula written here, vectorised: the brute
    force the solver is judged by)."""
    p, q, k = (np.asarray(v, float) for v in (p, q, k))
    k = k / np.linalg.norm(k)
    t = np.asarray(thetas, float)[:, None]
    r = p * np.cos(t) + np.cross(k, p) * np.sin(t) + k * (k @ p) * (1 - np.cos(t))
    return np.linalg.norm(r - q, axis=1)


def test_sp1_errors_equal_the_error_function():
    rng = np.random.default_rng(12)
    p, q, k, _ = sp1_random(rng, exact=False)
    ts = rng.uniform(-np.pi, np.pi, 20)
    assert np.allclose(_sp1_errors(p, q, k, ts), [sp1_error(p, q, k, t) for t in ts], atol=1e-13)


def test_sp1_least_squares_random_instances():
    rng = np.random.default_rng(2)
    grid = np.linspace(-np.pi, np.pi, 721)
    for _ in range(N):
        p, q, k, _ = sp1_random(rng, exact=False)
        sol = sp1(p, q, k)
        assert sol.is_ls
        (th,), = sol.thetas
        assert np.isfinite(th)
        brute = _sp1_errors(p, q, k, grid).min()
        assert sp1_error(p, q, k, th) <= brute + 1e-12


def test_sp2_exact_random_instances():
    rng = np.random.default_rng(3)
    for _ in range(N):
        p1, p2, k1, k2, (t1, t2) = sp2_random(rng, exact=True)
        sol = sp2(p1, p2, k1, k2)
        assert not sol.is_ls and 1 <= len(sol.thetas) <= 2
        for th in sol.thetas:
            assert sp2_error(p1, p2, k1, k2, *th) < 1e-9
        # the generating pair is among the solutions
        assert min(abs(np.cos(a - t1) - 1) + abs(np.cos(b - t2) - 1) for a, b in sol.thetas) < 1e-9


def test_sp2_least_squares_random_instances():
    rng = np.random.default_rng(4)
    grid = np.linspace(-np.pi, np.pi, 25)
    for i in range(N):
        p1, p2, k1, k2, _ = sp2_random(rng, exact=False)
        sol = sp2(p1, p2, k1, k2)
        assert sol.is_ls and len(sol.thetas) == 1
        th = sol.thetas[0]
        assert np.all(np.isfinite(th))
        err = sp2_error(p1, p2, k1, k2, *th)
        if i % 10 == 0:  # an independent optimiser from the best grid point
            best = min(((a, b) for a in grid for b in grid), key=lambda t: sp2_error(p1, p2, k1, k2, *t))
            res = minimize(lambda t: sp2_error(p1, p2, k1, k2, *t), best, method="Nelder-Mead",
                           options={"xatol": 1e-12, "fatol": 1e-15, "maxiter": 4000})
            assert err <= res.fun + 1e-9
        # first-order optimality: the gradient of the squared error vanishes
        f = lambda a, b: sp2_error(p1, p2, k1, k2, a, b) ** 2
        eps = 1e-6
        g = [(f(th[0] + eps, th[1]) - f(th[0] - eps, th[1])) / (2 * eps),
             (f(th[0], th[1] + eps) - f(th[0], th[1] - eps)) / (2 * eps)]
        assert np.hypot(*g) < 1e-6


def test_sp2_unequal_norms_is_flagged_least_squares():
    k1, k2 = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    p1 = np.array([0, 0, 1.0])
    p2 = 2 * rot(k2, 0.3).T @ rot(k1, 0.2) @ p1
    sol = sp2(p1, p2, k1, k2)
    assert sol.is_ls
    # the directions still match exactly: the least-squares solution for fixed norms
    assert min(sp2_error(p1, p2 / 2, k1, k2, *t) for t in sol.thetas) < 1e-12


def test_degenerate_cases_never_nan():
    k = np.array([0, 0, 1.0])
    sol = sp1(np.array([0, 0, 1.0]), np.array([0, 0, 1.0]), k)   # p on the axis: any angle
    assert sol.degenerate and np.isfinite(sol.thetas[0][0])
    sol = sp2(np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), k, k)  # parallel axes
    assert sol.degenerate and np.all(np.isfinite(sol.thetas[0]))
    assert sp2_error(np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), k, k, *sol.thetas[0]) < 1e-12


def test_symbolic_subproblem_1():
    t = sp.Symbol("t", real=True)
    p = sp.Matrix([1, 0, 0])
    q = sp.Matrix([sp.cos(t), sp.sin(t), 0])
    sol = sp1_sym(p, q, sp.Matrix([0, 0, 1]))
    assert sp.simplify(sp.tan(sol.thetas[0][0]) - sp.tan(t)) == 0


def test_symbolic_subproblem_2_matches_numeric():
    """The paper's Eq. (8) instance: k1 = e_x (A), p1 = e_z (u), k2 = e_y (B), p2 = O."""
    dx, dy, dz = sp.symbols("dx dy dz", real=True)
    sol = sp2_sym(sp.Matrix([0, 0, 1]), sp.Matrix([dx, dy, dz]), sp.Matrix([1, 0, 0]), sp.Matrix([0, 1, 0]))
    assert len(sol.thetas) == 2
    rng = np.random.default_rng(5)
    for _ in range(50):
        O = rng.normal(size=3)
        O /= np.linalg.norm(O)
        subs = dict(zip((dx, dy, dz), O))
        sym = sorted((float(a.subs(subs)), float(b.subs(subs))) for a, b in sol.thetas)
        num = sorted(sp2(np.array([0, 0, 1.0]), O, np.array([1.0, 0, 0]), np.array([0, 1.0, 0])).thetas)
        assert np.allclose(sym, num, atol=1e-12)
        assert bool(sol.exact_if.subs(subs))  # condition for real roots holds for unit O
