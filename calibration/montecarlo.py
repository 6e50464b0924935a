"""Monte Carlo of the calibration estimator and the measured normal against the Cramér-Rao bound.

Run ``python -m drillrivet.calibration.montecarlo [--trials 1000] [--sigma 0.01] [--seed 0]``.
Each trial adds Gaussian noise (``sigma`` mm) to the readings of seed 001's rig (Table 1) on the
example's datum-plane design, calibrates from the nominal rig with :func:`calibrate` (Drake),
then measures the normal of the theoretical datum plane from fresh noisy readings with the
calibrated rig. The RMS errors are compared with

* per parameter: ``sqrt(diag(sigma^2 (J^T J)^-1))`` with ``J`` the K x 5 Jacobian at the truth
  (origin x, y, z in mm; tilts in rad about ``tangent_basis`` of the true direction);
* the normal: the first-order RMS angle ``sqrt(trace Sigma_n)`` from the reading noise and the
  calibration CRB (the same propagation :func:`measure_normal` reports as ``uncertainty_deg``).

Example
-------
>>> out = run(trials=5, seed=3)
>>> out["ratio"].shape, out["trials"]
((4, 5), 5)
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from drillrivet.calibration.beams import reading_jacobian, readings, tangent_basis
from drillrivet.calibration.example import angle_deg, design_planes, nominal_rig, true_rig

PARAM_LABELS = ("x mm", "y mm", "z mm", "tilt1 deg", "tilt2 deg")


def crb(rig, planes, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-beam CRB covariances (N, 5, 5) (mm, rad) and the bases (N, 2, 3) they refer to."""
    E = tangent_basis(np.array(rig.directions))
    C = []
    for i in range(len(rig)):
        J = reading_jacobian(rig.origins[i], rig.directions[i], planes, E[i])
        C.append(sigma ** 2 * np.linalg.inv(J.T @ J))
    return np.array(C), E


def normal_crb_deg(rig, surface, sigma: float, cov: np.ndarray, bases: np.ndarray) -> float:
    """First-order RMS angle (deg) of the normal measured on ``surface`` with calibration
    covariances ``cov`` and reading noise ``sigma``."""
    from drillrivet.calibration.normal import _point_covariances, normal_gradients

    o, u = np.array(rig.origins), np.array(rig.directions)
    L = readings(o, u, np.asarray(surface)[None])[0]
    Q = o + L[:, None] * u
    G = normal_gradients(Q, np.asarray(surface)[:3])
    Cq = _point_covariances(o, u, L, cov, bases, sigma)
    Cn = np.einsum("nij,njk,nlk->il", G, Cq, G)
    return math.degrees(math.sqrt(np.trace(Cn)))


def run(trials: int = 1000, sigma: float = 0.01, seed: int = 0, formulation: str = "tangent",
        solver: str = "snopt", progress: bool = False) -> dict:
    """The Monte Carlo; returns RMS errors, the CRB and their ratios (mm, degrees)."""
    from drillrivet.calibration.calibrate import calibrate
    from drillrivet.calibration.normal import measure_normal

    truth, nominal = true_rig(), nominal_rig()
    planes = design_planes(truth)
    surface = np.array(truth.datum_plane)
    C, E = crb(truth, planes, sigma)
    L0 = readings(truth.origins, truth.directions, planes)
    Ls0 = readings(truth.origins, truth.directions, surface[None])[0]
    rng = np.random.default_rng(seed)
    err = np.zeros((trials, len(truth), 5))
    nerr = np.zeros(trials)
    reported = np.zeros(trials)
    it = range(trials)
    if progress:
        from tqdm import tqdm
        it = tqdm(it, file=sys.stderr, desc="trials")
    for t in it:
        L = L0 + rng.normal(0.0, sigma, L0.shape)
        res = calibrate(planes, L, nominal, formulation=formulation, solver=solver)
        err[t, :, :3] = res.origins - truth.origins
        err[t, :, 3:] = np.einsum("nkj,nj->nk", E, res.directions - truth.directions)
        m = measure_normal(res, Ls0 + rng.normal(0.0, sigma, Ls0.shape), sigma=sigma,
                           check=False)
        nerr[t] = angle_deg(m.normal, surface[:3])
        reported[t] = m.uncertainty_deg
    to_user = np.array([1, 1, 1, 180 / math.pi, 180 / math.pi])
    mc_rms = np.sqrt(np.mean(err ** 2, axis=0)) * to_user
    bound = np.sqrt(np.einsum("nii->ni", C)) * to_user
    n_crb = normal_crb_deg(truth, surface, sigma, C, E)
    n_rms = float(np.sqrt(np.mean(nerr ** 2)))
    return {"trials": trials, "sigma_mm": sigma, "seed": seed, "names": truth.names,
            "mc_rms": mc_rms, "crb": bound, "ratio": mc_rms / bound,
            "normal_rms_deg": n_rms, "normal_crb_deg": n_crb, "normal_ratio": n_rms / n_crb,
            "normal_reported_mean_deg": float(np.mean(reported)),
            "planes": len(planes)}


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


def timings(starts: int = 30, sigma: float = 0.01, seed: int = 0, offset_mm: float = 3.0,
            offset_deg: float = 5.0, solvers=("snopt", "ipopt"),
            formulations=("tangent", "unit-norm"), options: dict | None = None) -> list[dict]:
    """Time per ``calibrate`` call and reliability of each formulation x solver on the example
    design (``options``: further keyword arguments of ``calibrate``, e.g. the first version's
    ``cost="symbolic", start="nominal", precondition=False``).

    Each start: fresh noise, a nominal rig ``offset_mm``/``offset_deg`` off the truth in random
    directions. Success = no error and every origin within 1e-6 mm of scipy's optimum.
    """
    import time

    from drillrivet.calibration.calibrate import calibrate
    from drillrivet.errors import DrillrivetError
    from scipy.spatial.transform import Rotation

    truth = true_rig()
    planes = design_planes(truth)
    L0 = readings(truth.origins, truth.directions, planes)
    rng = np.random.default_rng(seed)
    cases = []
    for _ in range(starts):
        L = L0 + rng.normal(0.0, sigma, L0.shape)
        dirs = rng.normal(size=(len(truth), 3))
        o0 = truth.origins + offset_mm * dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
        u0 = []
        for u in truth.directions:
            ax = np.cross(u, rng.normal(size=3))
            u0.append(Rotation.from_rotvec(np.radians(offset_deg) * ax / np.linalg.norm(ax))
                      .apply(np.array(u)))
        u0 = np.array(u0)
        cases.append((L, o0, u0, scipy_optimum(planes, L, o0, u0)[0]))
    rows = []
    for solver in solvers:
        for form in formulations:
            times, ok, errs = [], 0, []
            for L, o0, u0, ref in cases:
                t0 = time.perf_counter()
                try:
                    res = calibrate(planes, L, (o0, u0), formulation=form, solver=solver,
                                    **(options or {}))
                except DrillrivetError as exc:
                    errs.append(type(exc).__name__)
                    times.append(time.perf_counter() - t0)
                    continue
                times.append(time.perf_counter() - t0)
                dev = float(np.abs(res.origins - ref).max())
                ok += dev < 1e-6
                if dev >= 1e-6:
                    errs.append(f"off by {dev:.2g} mm")
            rows.append({"solver": solver, "formulation": form, "starts": starts,
                         "success": ok, "median_ms": 1e3 * float(np.median(times)),
                         "max_ms": 1e3 * float(np.max(times)), "failures": errs,
                         "options": dict(options or {})})
    return rows


def format_timings(rows: list[dict]) -> str:
    lines = [f"{'solver':7s} {'formulation':11s} {'success':>9s} {'median ms':>10s} "
             f"{'max ms':>9s}  failures"]
    for r in rows:
        fails = sorted(set(r["failures"]))
        lines.append(f"{r['solver']:7s} {r['formulation']:11s} {r['success']:4d}/{r['starts']:<4d} "
                     f"{r['median_ms']:10.1f} {r['max_ms']:9.1f}  {', '.join(fails[:3])}")
    return "\n".join(lines)


def format_table(out: dict) -> str:
    """The printed table of :func:`run`."""
    lines = [f"Monte Carlo vs Cramer-Rao bound: {out['trials']} trials, reading noise "
             f"{out['sigma_mm']:g} mm, {out['planes']} datum-plane poses (seed 001 example), "
             f"rng seed {out['seed']}",
             f"{'beam':6s} {'parameter':10s} {'MC RMS':>12s} {'CRB':>12s} {'MC/CRB':>8s}"]
    for i, name in enumerate(out["names"]):
        for k, label in enumerate(PARAM_LABELS):
            lines.append(f"{name:6s} {label:10s} {out['mc_rms'][i, k]:12.6f} "
                         f"{out['crb'][i, k]:12.6f} {out['ratio'][i, k]:8.3f}")
    lines.append(f"{'normal':6s} {'angle deg':10s} {out['normal_rms_deg']:12.6f} "
                 f"{out['normal_crb_deg']:12.6f} {out['normal_ratio']:8.3f}")
    worst = max(float(np.max(np.abs(out["ratio"] - 1))), abs(out["normal_ratio"] - 1))
    lines.append(f"max |MC/CRB - 1| = {worst:.3f}; mean reported uncertainty_deg "
                 f"{out['normal_reported_mean_deg']:.6f}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m drillrivet.calibration.montecarlo",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=1000)
    ap.add_argument("--sigma", type=float, default=0.01, help="reading noise, mm")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--formulation", default="tangent", choices=("unit-norm", "tangent"))
    ap.add_argument("--solver", default="snopt", choices=("snopt", "ipopt"))
    ap.add_argument("--progress", action="store_true", help="progress bar on stderr")
    ap.add_argument("--timings", type=int, default=0, metavar="STARTS",
                    help="instead: time every formulation x solver over STARTS noisy starts "
                         "3 mm / 5 deg off")
    ap.add_argument("--first-version", action="store_true",
                    help="with --timings: the first version's program (symbolic cost from the "
                         "nominal start, no preconditioning)")
    a = ap.parse_args(argv)
    if a.trials < 2 or not a.sigma > 0:
        ap.error("--trials must be >= 2 and --sigma positive")
    if a.timings:
        opts = ({"cost": "symbolic", "start": "nominal", "precondition": False}
                if a.first_version else None)
        print(format_timings(timings(a.timings, a.sigma, a.seed, options=opts)))
        return 0
    print(format_table(run(a.trials, a.sigma, a.seed, a.formulation, a.solver, a.progress)))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
