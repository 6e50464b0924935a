"""Research and verification variants of the calibration, kept out of the production path.

* :func:`scipy_optimum`: the reference optimum of the benchmark, ``scipy.optimize.least_squares``
  (Levenberg-Marquardt, analytic Jacobian, tangent chart at the start), beam by beam, on exact
  planes.
* :func:`first_version`: the program of drillrivet's first calibration: one symbolic
  sum-of-squares ``Expression`` per beam differentiated by Drake, started at the nominal
  values, no preconditioning, the direction either in a tangent chart (``"tangent"``) or held
  unit by a constraint (``"unit-norm"``). ``benchmarks/calib_bench.py`` times it beside the
  production program (:mod:`drillrivet.calibration.program`) to show what the closed-form
  start, the whitening and the analytic cost are worth; ``tests/calibration/test_calibration.py`` checks
  that both reach the same optimum.
"""

from __future__ import annotations

import time

import numpy as np

from drillrivet.calibration.beams import reading_jacobian, tangent_basis

FORMULATIONS = ("tangent", "unit-norm")


def scipy_optimum(planes, L, o0, u0):
    """Reference optimum by ``scipy.optimize.least_squares`` (Levenberg-Marquardt, analytic
    Jacobian, tangent chart at the start), beam by beam: (origins, directions)."""
    from scipy.optimize import least_squares

    P = np.asarray(planes, float)
    origins, directions = [], []
    for i in range(len(o0)):
        E = tangent_basis(u0[i])

        def unpack(x, i=i, E=E):
            w = u0[i] + E.T @ x[3:]
            return x[:3], w / np.linalg.norm(w)

        def fun(x, i=i):
            p, u = unpack(x)
            return (P[:, 3] - P[:, :3] @ p) / (P[:, :3] @ u) - L[:, i]

        def jac(x, i=i, E=E):
            p, u = unpack(x)
            Ju = reading_jacobian(p, u, P, tangent_basis(u))
            # chain rule from the tangent coordinates at u0 to the tilts at u
            w = u0[i] + E.T @ x[3:]
            nw = np.linalg.norm(w)
            dudx = (np.eye(3) - np.outer(u, u)) @ E.T / nw
            return np.hstack([Ju[:, :3], Ju[:, 3:] @ tangent_basis(u) @ dudx])

        sol = least_squares(fun, np.r_[o0[i], 0.0, 0.0], jac=jac, method="lm",
                            xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=10000)
        p, u = unpack(sol.x)
        origins.append(p)
        directions.append(u)
    return np.array(origins), np.array(directions)


def first_version(planes, L, nominal, *, formulation: str = "tangent", solver: str = "snopt"):
    """Solve the first version's program; returns ``(origins, directions, status, solve_s)``."""
    import pydrake.symbolic as sym
    from pydrake.solvers import MathematicalProgram

    from drillrivet.calibration.beams import as_beams
    from drillrivet.calibration.program import _solver

    if formulation not in FORMULATIONS:
        raise ValueError(f"unknown formulation {formulation!r}")
    P, L = np.asarray(planes, float), np.asarray(L, float)
    o, u, _ = as_beams(nominal)
    E = tangent_basis(u).reshape(-1, 2, 3)
    n, d = P[:, :3], P[:, 3]
    prog = MathematicalProgram()
    beams = []
    with np.errstate(all="ignore"):   # numpy's FP-flag check misfires on symbolic objects
        for i in range(len(o)):
            p = prog.NewContinuousVariables(3, f"p{i}")
            prog.SetInitialGuess(p, o[i])
            if formulation == "unit-norm":
                w = prog.NewContinuousVariables(3, f"u{i}")
                prog.AddConstraint(w.dot(w) == 1.0)
                prog.SetInitialGuess(w, u[i])
                cos = n @ w
            else:
                w = prog.NewContinuousVariables(2, f"t{i}")
                prog.SetInitialGuess(w, np.zeros(2))
                cos = (n @ u[i] + (n @ E[i].T) @ w) / sym.sqrt(1.0 + w.dot(w))
            beams.append((p, w))
            r = L[:, i] - (d - n @ p) / cos
            prog.AddCost(r.dot(r))
    s, opts = _solver(solver)
    t0 = time.perf_counter()
    result = s.Solve(prog, None, opts)
    elapsed = time.perf_counter() - t0
    status = str(result.get_solution_result()).split(".")[-1]
    origins, directions = [], []
    for i, (p, w) in enumerate(beams):
        origins.append(result.GetSolution(p))
        v = result.GetSolution(w)
        v = v if formulation == "unit-norm" else u[i] + E[i].T @ v
        directions.append(v / np.linalg.norm(v))
    return np.array(origins), np.array(directions), status, elapsed
