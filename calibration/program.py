"""The calibration's one nonlinear least-squares program in Drake, over beams and datum planes.

Parameters, in a chart about the start ``(p_s, u_s, n_s, d_s)``: per beam ``x_i = (dp, t)``
with ``p = p_s + dp``, ``u = (u_s + E^T t) / |...|`` (``E`` = :func:`tangent_basis` of
``u_s``); per datum plane, when its points are given, ``y_k = (s, dd)`` with
``n = (n_s + F^T s) / |...|``, ``d = d_s + dd``. Residuals (mm, a reading's scale):

* every reading, ``L_ki - (d_k - n_k . p_i) / (n_k . u_i)`` (Eq. 17-19, corrected);
* every inlier point ``X`` measured on plane ``k``, ``w_p (n_k . X - d_k)`` with
  ``w_p = sigma / sigma_p`` (reading noise over point noise), so the sum of squares over
  ``sigma^2`` is the negative log-likelihood.

With exact planes there are no plane parameters and no point rows: the same program.
:func:`residuals` gives the residual vector and its analytic Jacobian; :func:`solve` minimises
``0.5 |r|^2`` with SNOPT (default) or IPOPT in whitened variables ``z = R (x - x_s)``
(``J = Q R`` at the start), so the Gauss-Newton Hessian in ``z`` is the identity the
quasi-Newton solvers start from (they then converge in a few iterations instead of ~100,
docs/seed001.md).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from drillrivet.calibration.beams import MIN_INCIDENCE, tangent_basis
from drillrivet.foundation.errors import ConvergenceError, MeasurementError

__all__ = ["SOLVERS", "Problem", "residuals", "solve", "whitening", "hat_diagonal",
           "closed_form_start"]

SOLVERS = ("snopt", "ipopt")


@dataclass(frozen=True)
class Problem:
    """Data and chart of one calibration: readings ``L`` (K, N), the start (``o``, ``u`` (N, 3),
    ``planes`` (K, 4)), and, when the planes are estimated, ``points`` (K arrays (M_k, 3), the
    inliers) with the point weight ``w_p`` (sigma / sigma_p)."""

    L: np.ndarray
    o: np.ndarray
    u: np.ndarray
    planes: np.ndarray
    points: tuple | None = None
    w_p: float = 1.0

    @property
    def free_planes(self) -> bool:
        return self.points is not None

    @property
    def size(self) -> int:
        K, N = self.L.shape
        return 5 * N + (3 * K if self.free_planes else 0)

    def recentred(self, o, u, planes) -> "Problem":
        """The same data in the chart about another point."""
        return Problem(self.L, o, u, planes, self.points, self.w_p)


def _chart(v0, t):
    """Unit vectors ``(v0 + B^T t) / |...|`` and their derivatives (n, 3, 2) w.r.t. ``t``."""
    B = tangent_basis(v0).reshape(-1, 2, 3)
    w = v0 + np.einsum("nt,ntj->nj", t, B)
    nw = np.linalg.norm(w, axis=1)
    v = w / nw[:, None]
    D = np.einsum("nij,ntj->nit", np.eye(3)[None] - np.einsum("ni,nj->nij", v, v), B)
    return v, D / nw[:, None, None]


def unpack(pb: Problem, x: np.ndarray):
    """``(origins, directions, planes, dU, dN)`` at chart coordinates ``x``."""
    K, N = pb.L.shape
    xb = x[:5 * N].reshape(N, 5)
    o = pb.o + xb[:, :3]
    u, dU = _chart(pb.u, xb[:, 3:])
    if not pb.free_planes:
        return o, u, pb.planes, dU, None
    y = x[5 * N:].reshape(K, 3)
    n, dN = _chart(pb.planes[:, :3], y[:, :2])
    return o, u, np.c_[n, pb.planes[:, 3] + y[:, 2]], dU, dN


def residuals(pb: Problem, x: np.ndarray, jacobian: bool = True):
    """Residual vector (readings row-major (K, N), then each plane's points) and, with
    ``jacobian``, its analytic Jacobian (R, size)."""
    K, N = pb.L.shape
    o, u, P, dU, dN = unpack(pb, x)
    n, d = P[:, :3], P[:, 3]
    c = n @ u.T                                            # (K, N)
    ell = (d[:, None] - n @ o.T) / c
    r = [(pb.L - ell).ravel()]
    if pb.free_planes:
        r += [pb.w_p * (X @ n[k] - d[k]) for k, X in enumerate(pb.points)]
    r = np.concatenate(r)
    if not jacobian:
        return r, None
    J = np.zeros((len(r), pb.size))
    rows = np.arange(K * N).reshape(K, N)
    cols = 5 * np.arange(N)
    for j in range(3):
        J[rows, cols[None, :] + j] = n[:, j:j + 1] / c
    nDu = np.einsum("kj,njt->knt", n, dU)                  # (K, N, 2)
    for j in range(2):
        J[rows, cols[None, :] + 3 + j] = ell / c * nDu[:, :, j]
    if pb.free_planes:
        Q = o[None, :, :] + ell[:, :, None] * u[None, :, :]          # (K, N, 3)
        QDn = np.einsum("knj,kjt->knt", Q, dN)
        pc = 5 * N + 3 * np.arange(K)
        for j in range(2):
            J[rows, pc[:, None] + j] = QDn[:, :, j] / c
        J[rows, pc[:, None] + 2] = -1.0 / c
        start = K * N
        for k, X in enumerate(pb.points):
            m = len(X)
            J[start:start + m, pc[k]:pc[k] + 2] = pb.w_p * X @ dN[k]
            J[start:start + m, pc[k] + 2] = -pb.w_p
            start += m
    return r, J


class _Cost:
    """``0.5 |r(x_s + M z)|^2`` with its analytic gradient, for ``MathematicalProgram.AddCost``."""

    def __init__(self, pb: Problem, M: np.ndarray):
        self.pb, self.M, self.evaluations = pb, M, 0

    def __call__(self, z):
        from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue

        self.evaluations += 1
        ad = z.dtype == object
        zv = ExtractValue(z)[:, 0] if ad else np.asarray(z, float)
        with np.errstate(all="ignore"):
            r, J = residuals(self.pb, self.M @ zv, jacobian=ad)
        val = 0.5 * float(r @ r)
        if not np.isfinite(val):
            val = 1e300
        if not ad:
            return val
        g = self.M.T @ (J.T @ r)
        if not np.all(np.isfinite(g)):
            g = np.zeros_like(zv)
        return AutoDiffXd(val, g @ ExtractGradient(z))


def _solver(name: str):
    from pydrake.solvers import IpoptSolver, SnoptSolver, SolverOptions

    opts = SolverOptions()
    if name == "snopt":
        s = SnoptSolver()
        opts.SetOption(SnoptSolver.id(), "Major optimality tolerance", 1e-10)
        opts.SetOption(SnoptSolver.id(), "Major feasibility tolerance", 1e-12)
    elif name == "ipopt":
        s = IpoptSolver()
        opts.SetOption(IpoptSolver.id(), "tol", 1e-12)
        opts.SetOption(IpoptSolver.id(), "limited_memory_max_history", 50)
        opts.SetOption(IpoptSolver.id(), "print_level", 0)
    else:
        raise MeasurementError(f"unknown solver {name!r} (known: {', '.join(SOLVERS)})")
    if not (s.available() and s.enabled()):
        raise ConvergenceError(f"solver {name} is not available in this pydrake build",
                               solver=name, status="unavailable")
    return s, opts


def whitening(J: np.ndarray) -> np.ndarray:
    """``M = R^-1`` with ``R^T R = J^T J`` (Cholesky; the ``R`` of ``J = Q R``), or the
    identity if ``J`` is rank-deficient. (Small square LAPACK calls on ``J^T J``: a QR or SVD of
    the tall ``J`` was 10x slower under OpenBLAS threading on a loaded 2-core machine.)"""
    try:
        C = np.linalg.cholesky(J.T @ J)
        d = np.diag(C)
        if np.all(np.isfinite(C)) and d.min() > 1e-6 * d.max():
            return np.linalg.inv(C).T
    except np.linalg.LinAlgError:
        pass
    R = np.linalg.qr(J, mode="r")                          # ill-conditioned: the slow, sure way
    if R.shape[0] < R.shape[1]:                            # fewer residuals than parameters
        return np.eye(J.shape[1])
    s = np.linalg.svd(R, compute_uv=False)
    if not (np.all(np.isfinite(R)) and s[-1] > 1e-12 * s[0]):
        return np.eye(J.shape[1])
    return np.linalg.inv(R)


def hat_diagonal(J: np.ndarray, inv: np.ndarray) -> np.ndarray:
    """Diagonal of the hat matrix ``J (J^T J)^-1 J^T`` given ``inv = (J^T J)^-1``."""
    return np.einsum("ij,jk,ik->i", J, inv, J)


def solve(pb: Problem, solver: str = "snopt"):
    """Minimise the program from its chart's origin; returns ``(origins, directions, planes,
    status, solve_time_s, evaluations)``. ``solve_time_s`` is the Drake ``Solve`` call alone."""
    from pydrake.solvers import MathematicalProgram

    s, opts = _solver(solver)
    with np.errstate(all="ignore"):
        _, J0 = residuals(pb, np.zeros(pb.size))
    M = whitening(J0)
    prog = MathematicalProgram()
    z = prog.NewContinuousVariables(pb.size, "z")
    prog.SetInitialGuess(z, np.zeros(pb.size))
    cost = _Cost(pb, M)
    prog.AddCost(cost, z, description="calibration residuals (analytic gradient)")
    t0 = time.perf_counter()
    result = s.Solve(prog, None, opts)
    elapsed = time.perf_counter() - t0
    status = str(result.get_solution_result()).split(".")[-1]
    if solver == "snopt":
        status += f" (info {result.get_solver_details().info})"
    x = M @ result.GetSolution(z)
    if not np.all(np.isfinite(x)):
        raise ConvergenceError(f"{solver} returned a non-finite point ({status})",
                               solver=solver, status=status)
    o, u, P, _, _ = unpack(pb, x)
    return o, u, P, status, elapsed, cost.evaluations


def _lstsq_batch(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least squares of a stack, ``A`` (N, K, m), ``b`` (N, K), on column-normalised ``A``
    by SVD; returns the solutions (N, m) and the singular values (N, m)."""
    cn = np.linalg.norm(A, axis=1, keepdims=True)
    cn = np.where(cn > 0, cn, 1.0)
    U, S, Vt = np.linalg.svd(A / cn, full_matrices=False)
    x = np.einsum("nji,nj->ni", Vt, np.einsum("nki,nk->ni", U, b) / S)
    return x / cn[:, 0, :], S


def closed_form_start(planes, distances, origins, directions
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Starting values from the readings alone, beam by beam, in closed form (no iteration).

    Multiplied by ``n . u`` the model is linear: ``n_k . p + L_k (n_k . w) = d_k`` in
    ``(p, w)``, 6 unknowns and K rows, each weighted by ``1 / |n_k . u_nominal|`` so that it is
    a reading error to first order. Then ``u = w / |w|`` and ``p`` again by linear least
    squares with ``u`` fixed. A beam keeps the given values when K < 6, the 6 columns are
    rank-deficient, the beam would be parallel to a plane or a plane behind it, or the closed
    form fits the readings no better than the given values.

    Returns ``(origins, directions, used)`` with ``used[i]`` true where beam ``i`` took the
    closed-form values.
    """
    P = np.asarray(planes, float)
    L = np.asarray(distances, float)
    o0, u0 = np.array(origins, float), np.array(directions, float)
    n, d = P[:, :3], P[:, 3]
    K, N = L.shape
    if K < 6:
        return o0, u0, np.zeros(N, bool)
    cos0 = n @ u0.T                                       # (K, N)
    with np.errstate(all="ignore"):
        W = (1.0 / np.abs(cos0)).T                        # (N, K) row weights
        W = np.where(np.isfinite(W), W, 0.0)
        nW = n[None, :, :] * W[:, :, None]
        x, S = _lstsq_batch(np.concatenate([nW, L.T[:, :, None] * nW], axis=2), d * W)
        u = x[:, 3:] / np.linalg.norm(x[:, 3:], axis=1, keepdims=True)
        cos = n @ u.T
        p, _ = _lstsq_batch(nW, (d[:, None] - L * cos).T * W)
        Lm = (d[:, None] - n @ p.T) / cos
        Ln = (d[:, None] - n @ o0.T) / cos0
        used = (np.all(np.abs(cos0) >= MIN_INCIDENCE, axis=0) & (S[:, -1] > 1e-8 * S[:, 0])
                & np.all(np.isfinite(x), axis=1) & np.all(np.abs(cos) >= MIN_INCIDENCE, axis=0)
                & np.all(Lm > 0, axis=0)
                & (np.sum((L - Lm) ** 2, axis=0) < np.sum((L - Ln) ** 2, axis=0)))
    return np.where(used[:, None], p, o0), np.where(used[:, None], u, u0), used
