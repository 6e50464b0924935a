"""Rangefinder self-calibration as one nonlinear least-squares problem in Drake.

Data: K datum-plane poses ``[a, b, c, d]`` (unit normal, sensor-head frame) and the K x N
readings of N beams. Model (Eq. 17-19, corrected): ``L_ki = (d_k - n_k . p_i) / (n_k . u_i)``.
:func:`calibrate` minimises ``sum_ki (L_ki_measured - L_ki(p_i, u_i))^2`` over all origins
``p_i`` and unit directions ``u_i`` in one :class:`pydrake.solvers.MathematicalProgram` solved
by SNOPT (default) or IPOPT.

Identifiability (5 parameters per beam, not 6)
----------------------------------------------
The seed parameterises a beam by ``(x, y, z, m, n, q)`` with an un-normalised direction; its
reading ``|m| |d - n.p| / |n . m|`` (Eq. 18-19) does not change when ``(m, n, q)`` is scaled, so
``(0, 0, 0, m, n, q)`` is in the null space of every row of the 6x6 Newton matrix of Eq. (21):
the system is singular for *every* set of planes. What readings on known planes determine is
the origin (3) and the direction's two angles: with ``u(t) = (u + t1 e1 + t2 e2)/|...|``

    dL/dp = -n / (n . u),        dL/dt_j = -L (n . e_j) / (n . u).

Moving the origin along the beam, ``p -> p + s u``, changes *every* reading by ``-s``; with
absolute readings (known zero point) this is seen, so the origin's position along the beam is
identifiable. It is lost only if each rangefinder's zero is re-set (an unknown reading offset
``c``: ``(p + s u, c + s)`` gives the same readings, see ``tests/test_calibration.py``).

The 5-column Jacobian of a beam loses rank when

* there are fewer than 5 plane poses (rank <= K);
* the normals do not span 3-D (all normals orthogonal to some ``v``: moving ``p`` along ``v``
  is invisible; rank <= 4);
* the poses are pure translations of one plane (all normals equal; rank <= 2);
* all planes pass through one point of the beam (the readings are then all equal and
  rotating the beam about that point is invisible; rank 3).

:func:`check_design` tests these before solving and raises
:class:`drillrivet.errors.DesignNotIdentifiableError` naming what is lacking and the rank.

Covariance
----------
Per beam, ``sigma^2 (J^T J)^-1`` on ``(x, y, z, tilt1, tilt2)`` (mm, rad) where ``J`` is the
K x 5 Jacobian at the optimum with the tilts about the result's ``bases`` (orthonormal, orthogonal
to the direction). ``sigma`` is the given reading noise or else the pooled residual RMS with
``N (K - 5)`` degrees of freedom (no covariance for K = 5 without ``sigma``).

How the solve is made fast (measured)
-------------------------------------
The program is still one ``MathematicalProgram`` minimised by SNOPT (or IPOPT) over the exact
residuals; what changed is what the solver is given. ``cProfile`` of the first version (symbolic
cost from the nominal start) put 92-97 % of the time in ``Solve`` itself (4 beams x 15 poses:
65 of 71 ms per call; 8 x 40: 490 of 507 ms), with program construction 3 / 12 ms and the checks
and covariances 2 / 3 ms. SNOPT's quasi-Newton method needed 187 / 281 cost evaluations: it
starts from an identity Hessian while the true one (``J^T J``, columns in mm/mm and mm/rad,
lateral origin and tilt correlated up to 0.94) has a condition number of 1e4-2.6e4. Three
levers, each measured with the other two in place (``benchmarks/calib_bench.py``, same data):

* ``start="closed-form"`` (:func:`closed_form_start`): multiplied by ``n . u`` the model is
  linear in ``(p, u)``; the algebraic fit starts 0.02 mm / 0.04 deg from the optimum instead of
  3 mm / 5 deg (the solver still does the nonlinear fit). Without it: 65 / 115 evaluations.
* ``precondition=True`` (:func:`_whitening`): the variables are ``z = R ((p, t) - start)``
  with ``J = Q R`` at the start, so the Gauss-Newton Hessian in ``z`` is the identity the
  solver starts from. Without it: 99 / 142 evaluations.
* ``cost="analytic"`` (:class:`_ReadingCost`): one Python cost for all beams with the analytic
  gradient, residuals written relative to the start without cancellation, instead of one
  symbolic ``Expression`` per beam (the reverse of the usual advice: here Drake's symbolic
  evaluation with autodiff is the slower one). With the same start and variables the symbolic
  program takes 4-6 / 16 ms to build and 4.4 / 23 ms to solve, against 0.2-0.5 / 0.4 and
  1.3 / 1.8 ms. The cancellation-free residuals matter for IPOPT: on the plain form, whose
  value near the optimum is only good to ~1e-12 relative, its line search stalled (> 50
  evaluations, up to 400) in 19 of 30 whitened solves, against 0 of 30.

With all three: 9 evaluations, median 2.6 ms per ``calibrate`` call on 4 x 15 and 3.7 ms on
8 x 40, against 6.2 / 13.6 ms for ``scipy.optimize.least_squares`` (LM, analytic Jacobian, beam
by beam) on the same data and start, 0.41x / 0.27x; the first version took 62 / 497 ms. The
optimum is the same to 5e-8 mm (that is scipy's stopping point: the Gauss-Newton step it leaves
is 4.5e-8 mm, against < 2e-10 mm here). Separate per-beam programs were not needed: the whitened
block-diagonal program converges for all beams together. The first version's program remains
available as ``calibrate(..., cost="symbolic", start="nominal", precondition=False)``.

Example
-------
>>> import numpy as np
>>> from drillrivet.calibration.example import design_planes
>>> from drillrivet.calibration.beams import readings
>>> from drillrivet.models.rig import load_rig
>>> rig = load_rig()
>>> planes = design_planes()
>>> L = readings(rig.origins, rig.directions, planes)
>>> res = calibrate(planes, L, (rig.origins + 1.0, rig.directions))
>>> bool(np.abs(res.origins - rig.origins).max() < 1e-6), res.rank.tolist()
(True, [5, 5, 5, 5])
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from drillrivet.calibration.beams import (MIN_INCIDENCE, as_planes, reading_jacobian, readings,
                                          tangent_basis)
from drillrivet.errors import (ConvergenceError, DesignNotIdentifiableError, MeasurementError)
from drillrivet.models.rig import Rig, rig_from_arrays

FORMULATIONS = ("unit-norm", "tangent")
SOLVERS = ("snopt", "ipopt")
COSTS = ("analytic", "symbolic")
STARTS = ("closed-form", "nominal")
#: relative singular-value tolerance of every rank decision (column-normalised matrices)
RANK_TOL = 1e-8
#: a solution is accepted when the Gauss-Newton step left from it is below these (mm, rad) or
#: below STEP_TOL_STD standard deviations of the parameter (statistically negligible)
STEP_TOL_MM = 1e-7
STEP_TOL_RAD = 1e-9
STEP_TOL_STD = 1e-3


@dataclass(frozen=True)
class CalibrationResult:
    """Calibrated beams (mm, radians) with their uncertainty and the solver's diagnostics.

    ``covariances[i]`` is the 5x5 covariance of ``(x, y, z, tilt1, tilt2)`` of beam ``i``
    (mm, rad) with tilts about ``bases[i]``; ``None`` when no reading noise is known and K = 5.
    ``residuals`` (K, N) are measured minus model readings (mm); ``rank`` and ``condition``
    are those of each beam's K x 5 Jacobian at the optimum (columns in mm/mm and mm/rad);
    ``step`` (N, 5) is the Gauss-Newton step still left at the returned point (mm, rad), the
    check that the solver reached the optimum.
    """

    names: tuple[str, ...]
    origins: np.ndarray
    directions: np.ndarray
    bases: np.ndarray
    covariances: np.ndarray | None
    sigma: float | None
    sigma_source: str
    residuals: np.ndarray
    rank: np.ndarray
    condition: np.ndarray
    solver: str
    formulation: str
    status: str
    solve_time: float
    step: np.ndarray
    planes: np.ndarray = field(repr=False)
    jacobians: np.ndarray = field(repr=False)
    datum_plane: np.ndarray | None = field(default=None, repr=False)
    #: the nominal rig's mounting on the effector (not calibrated: carried to :meth:`to_rig`)
    mounting: object = field(default=None, repr=False)

    @property
    def std(self) -> np.ndarray | None:
        """(N, 5) standard deviations (mm, mm, mm, rad, rad), or ``None``."""
        if self.covariances is None:
            return None
        return np.sqrt(np.einsum("nii->ni", self.covariances))

    @property
    def rms(self) -> float:
        """RMS residual over all readings (mm)."""
        return float(np.sqrt(np.mean(self.residuals ** 2)))

    def to_rig(self, name: str = "calibrated") -> Rig:
        """The calibrated rig (with covariances and reading sigma when known)."""
        rig = rig_from_arrays(self.origins, self.directions, self.names, name=name,
                              calibration={"solver": self.solver, "formulation": self.formulation,
                                           "planes": int(len(self.planes)),
                                           "rms_mm": self.rms, "sigma_source": self.sigma_source},
                              **({"datum_plane": self.datum_plane}
                                 if self.datum_plane is not None else {}),
                              **({"reading_sigma": self.sigma} if self.sigma else {}))
        if self.mounting is not None:
            rig = replace(rig, mounting=self.mounting)
        if self.covariances is None:
            return rig
        beams = tuple(replace(b, covariance=c, basis=e)
                      for b, c, e in zip(rig.beams, self.covariances, self.bases))
        return replace(rig, beams=beams)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (mm, degrees)."""
        std = self.std
        out = {"solver": self.solver, "formulation": self.formulation, "status": self.status,
               "solve_time_s": self.solve_time, "planes": int(len(self.planes)),
               "rms_mm": self.rms, "sigma_mm": self.sigma, "sigma_source": self.sigma_source,
               "beams": []}
        for i, name in enumerate(self.names):
            b = {"name": name, "origin": self.origins[i].tolist(),
                 "direction": self.directions[i].tolist(),
                 "jacobian_rank": int(self.rank[i]), "condition": float(self.condition[i]),
                 "residuals_mm": self.residuals[:, i].tolist()}
            if std is not None:
                b["std_origin_mm"] = std[i, :3].tolist()
                b["std_tilt_deg"] = np.degrees(std[i, 3:]).tolist()
            out["beams"].append(b)
        return out


def _nominal(nominal) -> tuple[np.ndarray, np.ndarray, tuple[str, ...], np.ndarray | None]:
    if isinstance(nominal, (Rig, CalibrationResult)):
        return (np.array(nominal.origins), np.array(nominal.directions), nominal.names,
                nominal.datum_plane)
    try:
        o, u = nominal
    except (TypeError, ValueError):
        raise MeasurementError("nominal: expected a Rig or a pair (origins, directions)") from None
    o, u = np.asarray(o, float), np.asarray(u, float)
    if o.ndim != 2 or o.shape[1] != 3 or u.shape != o.shape:
        raise MeasurementError(f"nominal: expected two (N, 3) arrays, got {o.shape}, {u.shape}")
    if not (np.all(np.isfinite(o)) and np.all(np.isfinite(u))):
        raise MeasurementError("nominal: origins and directions must be finite")
    nu = np.linalg.norm(u, axis=1)
    if np.any(nu == 0):
        raise MeasurementError(f"nominal: direction {int(np.argmin(nu))} is zero")
    return o, u / nu[:, None], tuple(f"L{i + 1}" for i in range(len(o))), None


def _distances(distances, K: int, N: int) -> np.ndarray:
    L = np.asarray(distances, dtype=float)
    if L.shape != (K, N):
        raise MeasurementError(f"distances: expected shape (K, N) = ({K}, {N}), got {L.shape}")
    bad = np.argwhere(~np.isfinite(L) | (L <= 0))
    if len(bad):
        k, i = bad[0]
        raise MeasurementError(f"distances[{k}, {i}] = {L[k, i]!r}: a reading must be a "
                               "positive finite number (mm)")
    return L


def _rank_cond(J: np.ndarray) -> tuple[int, float]:
    """Rank (relative tolerance on the column-normalised matrix) and raw condition number."""
    cn = np.linalg.norm(J, axis=0)
    rank = _matrix_rank(J / np.where(cn > 0, cn, 1.0))
    sr = np.linalg.svd(J, compute_uv=False)
    cond = float(sr[0] / sr[-1]) if J.shape[0] >= J.shape[1] and sr[-1] > 0 else float("inf")
    return rank, cond


def _matrix_rank(A: np.ndarray) -> int:
    s = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(s > RANK_TOL * s[0])) if s.size and s[0] > 0 else 0


def check_design(planes, distances, nominal) -> None:
    """Raise :class:`DesignNotIdentifiableError` if the design cannot determine the beams.

    Checks, in order: fewer than 5 poses; pure translations of one plane; normals not spanning
    3-D; all planes through one point of a beam (planes concurrent and that beam's readings
    all equal); and, as a catch-all, each beam's Jacobian rank at the nominal values.
    """
    P = as_planes(planes)
    o, u, names, _ = _nominal(nominal)
    L = _distances(distances, len(P), len(o))
    K = len(P)
    cos = P[:, :3] @ u.T
    if np.any(np.abs(cos) < MIN_INCIDENCE):
        k, i = np.argwhere(np.abs(cos) < MIN_INCIDENCE)[0]
        raise MeasurementError(f"nominal beam '{names[i]}' is parallel to plane {k} "
                               f"(n . u = {cos[k, i]:.3g})")
    E = tangent_basis(u).reshape(-1, 2, 3)
    ranks = _rank_cond_batch(_jacobians(o, u, P, E))[0].tolist()
    worst = int(np.argmin(ranks))
    if K < 5:
        raise DesignNotIdentifiableError(
            f"fewer than 5 datum-plane poses ({K} given; each beam has 5 parameters)",
            ranks[worst], beam=None)
    nrank = _matrix_rank(P[:, :3])
    if nrank == 1:
        raise DesignNotIdentifiableError(
            f"the {K} poses are pure translations of one plane (all normals parallel; tilt the "
            "datum plane about two axes)", ranks[worst])
    if nrank == 2:
        v = np.linalg.svd(P[:, :3])[2][-1]
        raise DesignNotIdentifiableError(
            f"the plane normals do not span 3-D (all orthogonal to {np.round(v, 6).tolist()}; "
            "an origin shift along it is invisible)", ranks[worst])
    scale = max(1.0, float(np.max(np.abs(P[:, 3]))))
    aug = np.c_[P[:, :3], -P[:, 3] / scale]
    if _matrix_rank(aug) <= 3:                           # the planes share a point c
        c = np.linalg.lstsq(P[:, :3], P[:, 3], rcond=None)[0]
        for i in range(len(o)):
            spread = float(np.ptp(L[:, i]))
            if spread <= 1e-9 * (1.0 + float(np.max(L[:, i]))):
                through = c - float(np.mean(L[:, i])) * u[i]
                r, _ = _rank_cond(reading_jacobian(through, u[i], P))
                raise DesignNotIdentifiableError(
                    f"all {K} planes pass through one point {np.round(c, 4).tolist()} of the "
                    f"beam (its readings are all {np.mean(L[:, i]):.6g} mm; rotations about that "
                    "point are invisible)", r, beam=names[i])
    for i, r in enumerate(ranks):
        if r < 5:
            raise DesignNotIdentifiableError("the planes do not constrain every parameter at the "
                                             "nominal values", r, beam=names[i])


def _jacobians(origins: np.ndarray, directions: np.ndarray, P: np.ndarray,
               bases: np.ndarray) -> np.ndarray:
    """(N, K, 5) reading Jacobians of all beams at once (:func:`reading_jacobian`, batched)."""
    n = P[:, :3]
    cos = n @ directions.T                                # (K, N)
    L = (P[:, 3:4] - n @ origins.T) / cos
    nE = np.einsum("kj,ntj->nkt", n, bases)               # (N, K, 2)
    return np.concatenate([-n[None, :, :] / cos.T[:, :, None],
                           -(L / cos).T[:, :, None] * nE], axis=2)


def _rank_cond_batch(J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_rank_cond` of each of a stack (N, K, 5) of Jacobians."""
    cn = np.linalg.norm(J, axis=1, keepdims=True)
    s = np.linalg.svd(J / np.where(cn > 0, cn, 1.0), compute_uv=False)
    rank = np.where(s[:, 0] > 0, np.sum(s > RANK_TOL * s[:, :1], axis=1), 0)
    sr = np.linalg.svd(J, compute_uv=False)
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = np.where((J.shape[1] >= J.shape[2]) & (sr[:, -1] > 0), sr[:, 0] / sr[:, -1],
                        np.inf)
    return rank.astype(int), cond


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
        raise ConvergenceError(f"solver {name} is not available in this pydrake build")
    return s, opts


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
        used = (np.all(np.abs(cos0) >= MIN_INCIDENCE, axis=0) & (S[:, -1] > RANK_TOL * S[:, 0])
                & np.all(np.isfinite(x), axis=1) & np.all(np.abs(cos) >= MIN_INCIDENCE, axis=0)
                & np.all(Lm > 0, axis=0)
                & (np.sum((L - Lm) ** 2, axis=0) < np.sum((L - Ln) ** 2, axis=0)))
    return np.where(used[:, None], p, o0), np.where(used[:, None], u, u0), used


def _whitening(P: np.ndarray, o: np.ndarray, u: np.ndarray, E: np.ndarray) -> np.ndarray:
    """(N, 5, 5) ``M = R^-1`` with ``J = Q R`` each beam's reading Jacobian at the start.

    With ``(p, t) = (p_s, 0) + M z`` the Gauss-Newton Hessian of ``0.5 |r|^2`` in ``z`` is the
    identity, which is the quasi-Newton solvers' initial Hessian: they converge in a few
    iterations instead of ~100. A beam whose Jacobian is rank-deficient (or K < 5) gets ``I``.
    """
    N, K = len(o), len(P)
    M = np.tile(np.eye(5), (N, 1, 1))
    if K < 5:
        return M
    with np.errstate(all="ignore"):
        J = _jacobians(o, u, P, E)
    ok = np.all(np.isfinite(J), axis=(1, 2))
    if not ok.any():
        return M
    R = np.linalg.qr(J[ok], mode="r")
    s = np.linalg.svd(R, compute_uv=False)
    for i, Ri, si in zip(np.flatnonzero(ok), R, s):
        if si[-1] > RANK_TOL * si[0]:
            M[i] = np.linalg.inv(Ri)
    return M


class _ReadingCost:
    """``0.5 sum_ki r_ki^2`` over all beams, value and analytic gradient, for ``AddCost``.

    Variables per beam: ``z`` (5; ``(p, t) = (p_s, 0) + M z``) and, for ``"unit-norm"``, ``y``
    with the direction ``w = (1 + y) u_s + E^T t`` held unit by a quadratic constraint
    (``"tangent"``: ``u = (u_s + E^T t) / sqrt(1 + t.t)``). The residuals are evaluated as
    ``r = r_s - (L(x) - L(x_s))`` with the model change written without cancellation, so the
    cost is accurate to rounding *relative to itself* near the optimum (a line search then
    still sees decreases of 1e-17; the plain form is good to ~1e-12 relative there, which
    stalled IPOPT's line search in 19 of 30 solves).
    """

    def __init__(self, P, L, o, u, E, M, formulation):
        n, d = P[:, :3], P[:, 3]
        self.n, self.M, self.N = n, M, len(o)
        self.unit = formulation == "unit-norm"
        self.m = 6 if self.unit else 5
        self.c0 = n @ u.T                                  # (K, N)
        self.num0 = d[:, None] - n @ o.T
        self.L0 = self.num0 / self.c0
        self.r0 = L - self.L0
        self.nE = np.einsum("kj,ntj->knt", n, E)           # (K, N, 2)
        self.evaluations = 0

    def __call__(self, z):
        from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue

        self.evaluations += 1
        ad = z.dtype == object
        zv = (ExtractValue(z)[:, 0] if ad else np.asarray(z, float)).reshape(self.N, self.m)
        x = np.einsum("nij,nj->ni", self.M, zv[:, :5])
        ndp = self.n @ x[:, :3].T                          # n . (p - p_s), (K, N)
        t = x[:, 3:]
        nEt = np.einsum("knt,nt->kn", self.nE, t)
        if self.unit:
            y = zv[:, 5]
            c = self.c0 * (1.0 + y) + nEt                  # n . w
            dL = (-ndp - self.L0 * (self.c0 * y + nEt)) / c
        else:
            tt = np.einsum("nt,nt->n", t, t)
            s = np.sqrt(1.0 + tt)
            c = self.c0 + nEt                              # s (n . u)
            dL = (self.num0 * (tt / (1.0 + s)) - s * ndp - self.L0 * nEt) / c
        r = self.r0 - dL
        val = 0.5 * float(np.sum(r * r))
        if not ad:
            return val
        Lm = self.L0 + dL
        if self.unit:
            gp = (r / c).T @ self.n                        # d val / d p = -sum r dL/dp, (N, 3)
            gt = np.einsum("kn,knt->nt", r * Lm / c, self.nE)
            gy = np.sum(r * Lm * self.c0 / c, axis=0)
        else:
            gp = (r * s / c).T @ self.n
            gt = (-np.sum(r * Lm, axis=0) / (1.0 + tt))[:, None] * t \
                + np.einsum("kn,knt->nt", r * Lm / c, self.nE)
        gz = np.einsum("ni,nij->nj", np.c_[gp, gt], self.M)
        if self.unit:
            gz = np.c_[gz, gy]
        return AutoDiffXd(val, gz.ravel() @ ExtractGradient(z))


def _add_symbolic(prog, P, L, o, u, E, M, formulation):
    """The symbolic-cost program (one sum-of-squares ``Expression`` per beam); with ``M is
    None`` exactly the program of the first version (variables ``p`` and ``t`` or ``w``)."""
    import pydrake.symbolic as sym

    n, d = P[:, :3], P[:, 3]
    unit = formulation == "unit-norm"
    beams = []
    for i in range(len(o)):
        if M is None:
            p = prog.NewContinuousVariables(3, f"p{i}")
            prog.SetInitialGuess(p, o[i])
            if unit:
                w = prog.NewContinuousVariables(3, f"u{i}")
                prog.AddConstraint(w.dot(w) == 1.0)
                prog.SetInitialGuess(w, u[i])
                cos = n @ w
                beams.append(("pw", p, w))
            else:
                t = prog.NewContinuousVariables(2, f"t{i}")
                prog.SetInitialGuess(t, np.zeros(2))
                cos = (n @ u[i] + (n @ E[i].T) @ t) / sym.sqrt(1.0 + t.dot(t))
                beams.append(("pt", p, t))
            scale = 1.0
        else:
            z = prog.NewContinuousVariables(6 if unit else 5, f"z{i}")
            prog.SetInitialGuess(z, np.zeros(len(z)))
            x = M[i] @ z[:5]
            p, t = o[i] + x[:3], x[3:]
            if unit:
                y = z[5]
                prog.AddConstraint(2.0 * y + y * y + t.dot(t) == 0.0)      # |w| = 1
                cos = n @ u[i] * (1.0 + y) + (n @ E[i].T) @ t
            else:
                cos = (n @ u[i] + (n @ E[i].T) @ t) / sym.sqrt(1.0 + t.dot(t))
            beams.append(("z", z, None))
            scale = 0.5
        r = L[:, i] - (d - n @ p) / cos
        prog.AddCost(scale * r.dot(r))
    return beams


def build_program(planes: np.ndarray, L: np.ndarray, o0: np.ndarray, u0: np.ndarray,
                  formulation: str, *, cost: str = "analytic", precondition: bool = True):
    """The MathematicalProgram started at ``(o0, u0)``.

    Per beam, origin variables and either 2 tangent-plane coordinates at ``u0``,
    ``u = (u0 + E^T t) / sqrt(1 + t . t)`` (``"tangent"``, no constraint) or a direction held
    unit by a constraint (``"unit-norm"``). ``cost="analytic"``: one cost over all variables,
    a Python evaluator with the analytic gradient (:class:`_ReadingCost`); ``"symbolic"``:
    one symbolic sum-of-squares ``Expression`` per beam, differentiated by Drake. With
    ``precondition`` the variables are ``z = R ((p, t) - (o0, 0))`` (:func:`_whitening`);
    without it, with ``cost="symbolic"``, the program is exactly the first version's
    (variables ``p`` and ``t``, or ``p`` and ``w`` with ``w . w = 1``).
    Returns ``(prog, extract)`` where ``extract(result)`` gives (origins, directions).
    """
    from pydrake.solvers import MathematicalProgram, QuadraticConstraint

    if formulation not in FORMULATIONS:
        raise MeasurementError(f"unknown formulation {formulation!r} "
                               f"(known: {', '.join(FORMULATIONS)})")
    if cost not in COSTS:
        raise MeasurementError(f"unknown cost {cost!r} (known: {', '.join(COSTS)})")
    P = np.asarray(planes, float)
    o0, u0 = np.asarray(o0, float), np.asarray(u0, float)
    N = len(o0)
    E = tangent_basis(u0).reshape(N, 2, 3)
    M = _whitening(P, o0, u0, E) if precondition else None
    unit = formulation == "unit-norm"
    prog = MathematicalProgram()
    if cost == "symbolic":
        with np.errstate(all="ignore"):  # numpy's FP-flag check misfires on symbolic objects
            beams = _add_symbolic(prog, P, L, o0, u0, E, M, formulation)
    else:
        m = 6 if unit else 5
        Mx = np.tile(np.eye(5), (N, 1, 1)) if M is None else M
        zs = [prog.NewContinuousVariables(m, f"z{i}") for i in range(N)]
        z = np.concatenate(zs)
        prog.SetInitialGuess(z, np.zeros(len(z)))
        evaluator = _ReadingCost(P, L, o0, u0, E, Mx, formulation)
        prog.AddCost(evaluator, z, description="reading residuals (analytic gradient)")
        if unit:                   # (1 + y)^2 + |t|^2 = 1, as 0.5 v'Qv + b'v = 0 on v = (z, y)
            psd = QuadraticConstraint.HessianType.kPositiveSemidefinite
            for i in range(N):
                Q = np.zeros((6, 6))
                Q[:5, :5] = 2.0 * Mx[i, 3:].T @ Mx[i, 3:]
                Q[5, 5] = 2.0
                prog.AddQuadraticConstraint(Q, np.r_[0.0, 0, 0, 0, 0, 2.0], 0.0, 0.0, zs[i],
                                            psd)
        beams = [("z", zi, None) for zi in zs]
        M = Mx

    def extract(result):
        origins, directions = [], []
        for i, (kind, a, b) in enumerate(beams):
            if kind == "z":
                v = result.GetSolution(a)
                x = M[i] @ v[:5]
                origins.append(o0[i] + x[:3])
                w = u0[i] * (1.0 + (v[5] if unit else 0.0)) + E[i].T @ x[3:]
            else:
                origins.append(result.GetSolution(a))
                w = result.GetSolution(b)
                w = w if kind == "pw" else u0[i] + E[i].T @ w
            directions.append(w / np.linalg.norm(w))
        return np.array(origins), np.array(directions)

    return prog, extract


def calibrate(planes, distances, nominal, *, formulation: str = "tangent",
              solver: str = "snopt", sigma: float | None = None, check: bool = True,
              start: str = "closed-form", cost: str = "analytic",
              precondition: bool = True) -> CalibrationResult:
    """Calibrate every beam's origin and direction from readings on known datum planes.

    Parameters
    ----------
    planes : (K, 4) array
        Datum-plane poses ``[a, b, c, d]``, unit normals, sensor-head frame (mm).
    distances : (K, N) array
        Readings of the N beams on each pose (mm), in the nominal rig's beam order.
    nominal : Rig, CalibrationResult or (origins, directions)
        Starting values; (N, 3) arrays in mm, directions toward the surface.
    formulation : {"unit-norm", "tangent"}
        Direction parameterisation (docs/seed001.md has the timings that chose the default).
    solver : {"snopt", "ipopt"}
    sigma : float, optional
        Known reading noise (mm); default: estimated from the residuals.
    check : bool
        Run :func:`check_design` first (default).
    start : {"closed-form", "nominal"}
        Where the solver starts: :func:`closed_form_start` (default; each beam falls back to
        the nominal values where the closed form does not apply or fits worse) or the nominal
        values.
    cost : {"analytic", "symbolic"}
        The cost evaluator (see :func:`build_program`); both reach the same optimum.
    precondition : bool
        Solve in whitened variables (:func:`_whitening`; default).
        ``start="nominal", cost="symbolic", precondition=False`` is the first version.

    Returns
    -------
    CalibrationResult
        ``solve_time`` is the time of the Drake ``Solve`` call alone (s).

    Examples
    --------
    See the module docstring.
    """
    P = as_planes(planes)
    o0, u0, names, datum = _nominal(nominal)
    L = _distances(distances, len(P), len(o0))
    if sigma is not None and not (np.isfinite(sigma) and sigma > 0):
        raise MeasurementError(f"sigma must be a positive reading noise in mm, got {sigma!r}")
    for what, value, known in (("formulation", formulation, FORMULATIONS),
                               ("start", start, STARTS), ("cost", cost, COSTS)):
        if value not in known:
            raise MeasurementError(f"unknown {what} {value!r} (known: {', '.join(known)})")
    if check:
        check_design(P, L, nominal)
    s, opts = _solver(solver)
    if start == "closed-form":
        o0, u0, _ = closed_form_start(P, L, o0, u0)
    prog, extract = build_program(P, L, o0, u0, formulation, cost=cost,
                                  precondition=precondition)
    t0 = time.perf_counter()
    result = s.Solve(prog, None, opts)
    elapsed = time.perf_counter() - t0
    status = str(result.get_solution_result()).split(".")[-1]
    if solver == "snopt":
        status += f" (info {result.get_solver_details().info})"
    origins, directions = extract(result)
    if not (np.all(np.isfinite(origins)) and np.all(np.isfinite(directions))):
        raise ConvergenceError(f"{solver} returned a non-finite point ({status})")

    K, N = L.shape
    bases = tangent_basis(directions).reshape(N, 2, 3)
    resid = L - readings(origins, directions, P, check=False)
    if not np.all(np.isfinite(resid)):
        raise ConvergenceError(f"{solver} returned beams parallel to a datum plane ({status})")
    J = _jacobians(origins, directions, P, bases)
    rank, cond = _rank_cond_batch(J)
    for i in range(N):
        if rank[i] < 5:
            raise DesignNotIdentifiableError("the planes do not constrain every parameter at the "
                                             "optimum", int(rank[i]), beam=names[i])
    if sigma is not None:
        sig, src = float(sigma), "given"
    elif K > 5:
        sig, src = float(np.sqrt(np.sum(resid ** 2) / (N * (K - 5)))), "residuals"
    else:
        sig, src = None, "unknown (K = 5 leaves no residual degrees of freedom)"
    JT = np.transpose(J, (0, 2, 1))
    inv = np.linalg.inv(JT @ J)
    Q, R = np.linalg.qr(J)                                 # the Gauss-Newton step, as lstsq
    step = np.linalg.solve(R, np.einsum("nkj,kn->nj", Q, resid)[:, :, None])[:, :, 0]
    tol = np.tile([STEP_TOL_MM] * 3 + [STEP_TOL_RAD] * 2, (N, 1))
    if sig is not None:
        tol = np.maximum(tol, STEP_TOL_STD * sig * np.sqrt(np.einsum("nii->ni", inv)))
    short = np.argwhere(np.abs(step) > tol)
    if len(short):
        i = int(short[0][0])
        raise ConvergenceError(
            f"{solver} ({formulation}) stopped short of the optimum for beam '{names[i]}': "
            f"status {status}, Gauss-Newton step left {np.abs(step[i, :3]).max():.3g} mm / "
            f"{np.abs(step[i, 3:]).max():.3g} rad")
    cov = None if sig is None else sig ** 2 * inv
    return CalibrationResult(tuple(names), origins, directions, bases, cov, sig, src, resid, rank,
                             cond, solver, formulation, status, elapsed, step, P, J, datum,
                             getattr(nominal, "mounting", None))


def seed_jacobian(origin, mnq, planes) -> np.ndarray:
    """Jacobian (K, 6) of seed 001's readings (Eq. 18-19, un-normalised ``(m, n, q)``) w.r.t.
    ``(x, y, z, m, n, q)``, by forward-mode automatic differentiation in Drake.

    For K = 6 this is the coefficient matrix of the Newton system of Eq. (21).
    """
    from pydrake.forwarddiff import jacobian

    P = np.asarray(planes, float)

    def f(x):
        p, m = x[:3], x[3:]
        cos = P[:, :3] @ m
        t = (P[:, 3] - P[:, :3] @ p) / cos
        q = p[None, :] + t[:, None] * m[None, :] - p[None, :]   # Q - P, Eq. (18)
        return np.array([(q[k] @ q[k]) ** 0.5 for k in range(len(P))])   # Eq. (19)

    return jacobian(f, np.r_[np.asarray(origin, float), np.asarray(mnq, float)])


def beam_jacobian_autodiff(origin, direction, planes, basis=None) -> np.ndarray:
    """The (K, 5) reading Jacobian of :func:`reading_jacobian`, by Drake autodiff (for checks)."""
    from pydrake.forwarddiff import jacobian

    P = np.asarray(planes, float)
    u = np.asarray(direction, float)
    E = tangent_basis(u) if basis is None else np.asarray(basis, float)

    def f(x):
        p, t = x[:3], x[3:]
        w = u + E.T @ t
        w = w / (w @ w) ** 0.5
        return (P[:, 3] - P[:, :3] @ p) / (P[:, :3] @ w)

    return jacobian(f, np.r_[np.asarray(origin, float), 0.0, 0.0])

