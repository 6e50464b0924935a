"""Rangefinder self-calibration as one nonlinear least-squares problem in Drake.

Data: K datum-plane poses ``[a, b, c, d]`` (unit normal, sensor-head frame) and the K x N
readings of N beams. Model (Eq. 17-19, corrected): ``L_ki = (d_k - n_k . p_i) / (n_k . u_i)``.
:func:`calibrate` minimises ``sum_ki (L_ki_measured - L_ki(p_i, u_i))^2`` over all origins
``p_i`` and unit directions ``u_i`` in one :class:`pydrake.solvers.MathematicalProgram`.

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
    ranks = [_rank_cond(reading_jacobian(o[i], u[i], P))[0] for i in range(len(o))]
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


def _add_beams(prog, n, d, L, o0, u0, formulation, beams) -> None:
    """Variables, unit-norm constraints and one sum-of-squares cost per beam."""
    import pydrake.symbolic as sym

    for i in range(len(o0)):
        p = prog.NewContinuousVariables(3, f"p{i}")
        prog.SetInitialGuess(p, o0[i])
        if formulation == "unit-norm":
            w = prog.NewContinuousVariables(3, f"u{i}")
            prog.AddConstraint(w.dot(w) == 1.0)
            prog.SetInitialGuess(w, u0[i])
            cos = n @ w
            beams.append((p, w, None))
        else:
            t = prog.NewContinuousVariables(2, f"t{i}")
            prog.SetInitialGuess(t, np.zeros(2))
            E = tangent_basis(u0[i])
            cos = (n @ u0[i] + (n @ E.T) @ t) / sym.sqrt(1.0 + t.dot(t))
            beams.append((p, t, E))
        r = L[:, i] - (d - n @ p) / cos
        prog.AddCost(r.dot(r))


def build_program(planes: np.ndarray, L: np.ndarray, o0: np.ndarray, u0: np.ndarray,
                  formulation: str):
    """The MathematicalProgram: per beam, origin variables and either a 3-vector direction with
    ``u . u = 1`` (``"unit-norm"``) or 2 tangent-plane coordinates at the nominal direction,
    ``u = (u0 + E^T t) / sqrt(1 + t . t)`` (``"tangent"``); one symbolic sum-of-squares cost
    per beam. Returns ``(prog, extract)`` where ``extract(result)`` gives (origins, directions).
    """
    from pydrake.solvers import MathematicalProgram

    if formulation not in FORMULATIONS:
        raise MeasurementError(f"unknown formulation {formulation!r} "
                               f"(known: {', '.join(FORMULATIONS)})")
    prog = MathematicalProgram()
    n, d = planes[:, :3], planes[:, 3]
    beams = []
    with np.errstate(all="ignore"):     # numpy's FP-flag check misfires on symbolic objects
        _add_beams(prog, n, d, L, o0, u0, formulation, beams)

    def extract(result):
        origins, directions = [], []
        for i, (p, v, E) in enumerate(beams):
            origins.append(result.GetSolution(p))
            w = result.GetSolution(v)
            w = w if E is None else u0[i] + E.T @ w
            directions.append(w / np.linalg.norm(w))
        return np.array(origins), np.array(directions)

    return prog, extract


def calibrate(planes, distances, nominal, *, formulation: str = "tangent",
              solver: str = "snopt", sigma: float | None = None,
              check: bool = True) -> CalibrationResult:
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

    Returns
    -------
    CalibrationResult

    Examples
    --------
    See the module docstring.
    """
    P = as_planes(planes)
    o0, u0, names, datum = _nominal(nominal)
    L = _distances(distances, len(P), len(o0))
    if sigma is not None and not (np.isfinite(sigma) and sigma > 0):
        raise MeasurementError(f"sigma must be a positive reading noise in mm, got {sigma!r}")
    if check:
        check_design(P, L, nominal)
    s, opts = _solver(solver)
    prog, extract = build_program(P, L, o0, u0, formulation)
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
    bases = tangent_basis(directions)
    resid = L - readings(origins, directions, P, check=False)
    if not np.all(np.isfinite(resid)):
        raise ConvergenceError(f"{solver} returned beams parallel to a datum plane ({status})")
    J = np.array([reading_jacobian(origins[i], directions[i], P, bases[i]) for i in range(N)])
    rc = [_rank_cond(J[i]) for i in range(N)]
    rank = np.array([r for r, _ in rc])
    cond = np.array([c for _, c in rc])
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
    inv = np.array([np.linalg.inv(J[i].T @ J[i]) for i in range(N)])
    step = np.array([np.linalg.lstsq(J[i], resid[:, i], rcond=None)[0] for i in range(N)])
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
                             cond, solver, formulation, status, elapsed, step, P, J, datum)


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

