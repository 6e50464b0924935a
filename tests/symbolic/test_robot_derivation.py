"""Six-axis robots: the stepwise symbolic proof per branch (and its failure on a perturbed
derivation), the committed generated modules (fresh; equal to the sympy program; every
generating q recovered from an independent FK with residual <= 1e-8 mm / 1e-11 rad), least
squares and the wrist singularity flagged."""

import numpy as np
import pytest
import sympy as sp
from scipy.spatial.transform import Rotation

from drillrivet.models.robot import load_robot, shipped_robots
from drillrivet.runtime.robot_modules import find_robot_module, robot_parameters
from drillrivet.symbolic.families import classify
from drillrivet.symbolic.families.codegen6r import shipped_texts
from drillrivet.symbolic.families.proof6r import prove_robot
from drillrivet.symbolic.families.sixr import POSE_R, POSE_T, SG, derive_robot

ROBOTS = sorted(shipped_robots())


def _fk_oracle(robot, q):
    """An independent FK: 4x4 transforms about the joint lines (points, not offsets), with
    scipy's rotation vectors; the tool frame last. q (N, 6) -> R (N, 3, 3), p (N, 3)."""
    pts = np.cumsum(robot.P[:-1], axis=0)
    flange = robot.P.sum(axis=0)
    out_R, out_p = [], []
    for qi in q:
        T = np.eye(4)
        for h, c, a in zip(robot.H, pts, qi):
            M = np.eye(4)
            M[:3, :3] = Rotation.from_rotvec(h * a).as_matrix()
            M[:3, 3] = c - M[:3, :3] @ c
            T = T @ M
        N = np.eye(4)
        N[:3, 3] = flange
        N[:3, :3] = robot.R_NT
        N[:3, 3] += robot.p_NT
        Tt = T @ N
        out_R.append(Tt[:3, :3])
        out_p.append(Tt[:3, 3])
    return np.array(out_R), np.array(out_p)


@pytest.fixture(scope="module")
def derivations():
    return {n: derive_robot(load_robot(n)) for n in ROBOTS}


@pytest.mark.parametrize("name", ROBOTS)
def test_proof_every_branch(name, derivations):
    d = derivations[name]
    checks = prove_robot(d)
    failed = [c.name for c in checks if not c.ok]
    assert not failed
    branches = {c.branch for c in checks if c.branch is not None}
    assert branches == set(d.branches) and len(d.branches) == 8
    assert sum(c.name.startswith("reduction") for c in checks) == len(d.program.steps)


@pytest.mark.parametrize("target, change", [
    ("b1", lambda e: e + sp.Rational(1, 1000)),             # a coefficient of q1's equation
    ("p05_z", lambda e: e + 1),                              # the wrist point off by 1 mm
    ("q3", lambda e: sp.atan2(e.args[0], -e.args[1])),      # the cosine of the elbow root flipped
    ("v6_x", lambda e: -e),                                  # q6's target vector
])
def test_perturbed_derivation_fails_the_proof(target, change):
    d = derive_robot(load_robot("ur5"))
    A = d.program.assignments
    i = [str(s) for s, _ in A].index(target)
    A[i] = (A[i][0], change(A[i][1]))
    assert any(not c.ok for c in prove_robot(d))


def test_generated_modules_are_fresh():
    for path, text in shipped_texts().items():
        assert path.read_text() == text, f"{path} is stale: run python -m drillrivet.symbolic.families.codegen6r"


@pytest.mark.parametrize("name", ROBOTS)
def test_module_equals_the_sympy_program(name, derivations):
    """The printed module against the sympy expressions, each lambdified and evaluated in order
    (every branch at once: signs (8, 1), poses (1, 20))."""
    d = derivations[name]
    r = load_robot(name)
    mod = find_robot_module(r)
    params = robot_parameters(r)
    rng = np.random.default_rng(11)
    q = rng.uniform(-np.pi, np.pi, (20, 6))
    R, t = _fk_oracle(r, q)
    Q, LS, _ = mod.inverse_all(params, R, t)
    fns = {"Sqrt0": lambda x: np.sqrt(np.maximum(x, 0.0)), "Where": np.where}
    signs = np.array(d.branches, float)
    e = {str(s): signs[:, i, None] for i, s in enumerate(SG)}
    e.update(params)
    e.update({str(POSE_R[i, j]): R[None, :, i, j] for i in range(3) for j in range(3)})
    e.update({str(s): t[None, :, i] for i, s in enumerate(POSE_T)})
    e["free"] = np.zeros((1, len(q)), bool)
    for sym, expr in d.program.assignments:
        syms = sorted(expr.free_symbols, key=str)
        e[str(sym)] = sp.lambdify(syms, expr, modules=[fns, "numpy"])(*[e[str(s)] for s in syms])
    got = np.stack([np.broadcast_to(e[f"q{i}"], (8, len(q))) for i in range(1, 7)], axis=-1)
    assert np.allclose(got.transpose(1, 0, 2), Q, atol=1e-12, rtol=0)


@pytest.mark.parametrize("name", ROBOTS)
def test_every_generating_q_recovered(name):
    r = load_robot(name)
    mod = find_robot_module(r)
    assert mod.MACHINE == r.name and mod.FAMILY == classify(r).name
    rng = np.random.default_rng(20)
    q = rng.uniform(-np.pi, np.pi, (1000, 6))
    R, t = _fk_oracle(r, q)
    Q, LS, SING = mod.inverse_all(robot_parameters(r), R, t)
    assert Q.shape == (1000, 8, 6) and LS.shape == SING.shape == (1000, 8)
    assert np.isfinite(Q).all()
    wrapped = np.angle(np.exp(1j * (Q - q[:, None, :])))
    dist = np.linalg.norm(wrapped, axis=-1)
    best = dist.argmin(axis=1)
    assert dist.min(axis=1).max() < 1e-9                      # every generating q is a branch
    assert not LS[np.arange(1000), best].any()
    Rq, tq = _fk_oracle(r, Q.reshape(-1, 6))
    exact = ~LS.reshape(-1)
    ep = np.linalg.norm(tq - np.repeat(t, 8, axis=0), axis=-1)[exact]
    Rerr = np.einsum("nji,njk->nik", Rq, np.repeat(R, 8, axis=0))[exact]
    ang = Rotation.from_matrix(Rerr).magnitude()
    assert ep.max() <= 1e-8 and ang.max() <= 1e-11


@pytest.mark.parametrize("name", ROBOTS)
def test_unreachable_pose_is_least_squares_not_nan(name):
    r = load_robot(name)
    mod = find_robot_module(r)
    Q, LS, _ = mod.inverse_all(robot_parameters(r), np.eye(3), [1e5, 0, 0])
    assert LS.all() and np.isfinite(Q).all()


@pytest.mark.parametrize("name", ROBOTS)
def test_wrist_singularity_flagged(name):
    r = load_robot(name)
    mod = find_robot_module(r)
    q = np.array([0.3, 0.2, -0.4, 0.7, 0.0, -0.5])
    R, t = _fk_oracle(r, q[None])
    Q, LS, SING = mod.inverse_all(robot_parameters(r), R[0], t[0])
    assert SING.any()
    Rq, tq = _fk_oracle(r, Q[SING & ~LS])
    if mod.FAMILY.startswith("spherical"):      # q4 + q6 from an exact SP1: full accuracy
        assert np.abs(tq - t[0]).max() < 1e-8 and np.abs(Rq - R[0]).max() < 1e-11
    else:   # three parallel: q5's subproblem 4 is a tangent there, good to ~sqrt(eps) (stated)
        assert np.abs(tq - t[0]).max() < 1e-5 and np.abs(Rq - R[0]).max() < 1e-7
    if mod.FAMILY.startswith("spherical"):      # exactly singular here: q4 = 0, q6 carries q4 + q6
        assert np.all(Q[SING][:, 3] == 0.0)


@pytest.mark.parametrize("name", ROBOTS)
def test_other_link_lengths_reuse_the_structures_module(name):
    """Geometry is a parameter: the committed module of a structure solves a robot with other
    (random) offsets of the same zero pattern and tool frames."""
    base = load_robot(name).canonical()
    rng = np.random.default_rng(30)
    for _ in range(5):
        P = np.where(base.P != 0, base.P * rng.uniform(0.5, 1.5, base.P.shape), 0.0)
        tool = Rotation.random(random_state=rng).as_matrix()
        r = base.replace(P=P, R_NT=tool, p_NT=rng.uniform(-100, 100, 3))
        assert r.canonical().structure_key() == base.structure_key()
        mod = find_robot_module(r)
        q = rng.uniform(-np.pi, np.pi, (200, 6))
        R, t = _fk_oracle(r, q)
        Q, LS, _ = mod.inverse_all(robot_parameters(r), R, t)
        wrapped = np.angle(np.exp(1j * (Q - q[:, None, :])))
        # 1e-6 rad: a random geometry has poses near a singularity where the joints are
        # ill-conditioned (the FK residual stays small; that is what the test above bounds)
        assert np.linalg.norm(wrapped, axis=-1).min(axis=1).max() < 1e-6
        Rq, tq = _fk_oracle(r, Q[~LS])
        assert np.abs(tq - np.repeat(t[:, None], 8, axis=1)[~LS]).max() < 1e-8


@pytest.mark.parametrize("name", ROBOTS)
def test_single_pose_form_equals_batch_form(name):
    r = load_robot(name)
    mod = find_robot_module(r)
    p = robot_parameters(r)
    rng = np.random.default_rng(40)
    q = rng.uniform(-np.pi, np.pi, (100, 6))
    q[0, 4] = 0.0                                    # a singular pose among them
    R, t = _fk_oracle(r, q)
    Qa, La, Sa = mod.inverse_all(p, R, t)
    for i in range(len(q)):
        Q1, L1, S1 = mod.inverse_one(p, R[i], t[i])
        assert np.allclose(Q1, Qa[i], atol=1e-12, rtol=0)
        assert np.array_equal(L1, La[i]) and np.array_equal(S1, Sa[i])
    Q1, L1, _ = mod.inverse_one(p, np.eye(3), [1e5, 0, 0])      # unreachable: LS, finite
    assert np.asarray(L1).all() and np.isfinite(Q1).all()
