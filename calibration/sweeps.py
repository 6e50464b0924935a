"""Studies over designs, installation errors and outlier policies (deterministic sweeps and
seeded simulations; the Monte Carlo of the calibration is :mod:`drillrivet.calibration.studies`).
"""

from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np

from drillrivet.calibration.angles import QUANTILE, angle_deg
from drillrivet.calibration.beams import tangent_basis
from drillrivet.calibration.design import (DEFAULT_MAX_INCIDENCE_DEG, DEFAULT_READING_RANGE,
                                           design_metrics, feasibility, make_design)

__all__ = ["sweep", "nominal_bias", "installation_error_sweep", "policy_study",
           "printed_loop_study"]


def sweep(rig, n_poses: int, tilts_deg, offsets_mm, sigma: float, *, surfaces=None,
          quantile: float = QUANTILE, reading_range=DEFAULT_READING_RANGE,
          max_incidence_deg: float = DEFAULT_MAX_INCIDENCE_DEG) -> dict[str, np.ndarray]:
    """:func:`design_metrics` of :func:`make_design` over a grid of tilts x offsets.

    Returns arrays (len(tilts), len(offsets)): ``min_rank``, ``max_condition``,
    ``max_condition_scaled``, ``max_origin_std_mm``, ``max_tilt_std_deg``, ``axis_error_deg``
    (worst over ``surfaces``), ``feasible`` (bool, :func:`feasibility`), and the axes.

    >>> g = sweep(None, 10, [0.0, 10.0], [0.0, 5.0], 0.01)
    >>> g["min_rank"].tolist()
    [[1, 2], [5, 5]]
    """
    from drillrivet.calibration.example import true_rig

    rig = rig or true_rig()
    T, O = len(tilts_deg), len(offsets_mm)
    keys = ("min_rank", "max_condition", "max_condition_scaled", "max_origin_std_mm",
            "max_tilt_std_deg", "axis_error_deg", "feasible")
    out = {k: np.zeros((T, O), dtype=bool if k == "feasible" else float) for k in keys}
    for a, t in enumerate(tilts_deg):
        for b, off in enumerate(offsets_mm):
            P = make_design(n_poses, t, off, rig)
            m = design_metrics(rig, P, sigma, quantile=quantile, surfaces=surfaces)
            out["min_rank"][a, b] = m.rank.min()
            out["max_condition"][a, b] = m.condition.max()
            out["max_condition_scaled"][a, b] = m.condition_scaled.max()
            out["max_origin_std_mm"][a, b] = m.param_std[:, :3].max()
            out["max_tilt_std_deg"][a, b] = m.param_std[:, 3:].max()
            out["axis_error_deg"][a, b] = m.axis_error_deg
            out["feasible"][a, b] = feasibility(rig, P, reading_range,
                                                max_incidence_deg)["margin"] >= 0
    out["min_rank"] = out["min_rank"].astype(int)
    out["tilts_deg"] = np.asarray(tilts_deg, float)
    out["offsets_mm"] = np.asarray(offsets_mm, float)
    return out




def nominal_bias(truth, nominal, surface=None) -> np.ndarray:
    """The fixed normal error (rad, a 3-vector in the tangent plane, its norm the angle) of
    measuring ``surface`` (default: the datum plane) with ``nominal`` values instead of the
    ``truth`` (noise-free; :func:`drillrivet.calibration.example.normal_error_nominal`).

    >>> from drillrivet.calibration.example import nominal_rig, true_rig
    >>> round(math.degrees(np.linalg.norm(nominal_bias(true_rig(), nominal_rig()))), 4)
    0.0333
    """
    from drillrivet.calibration.example import normal_error_nominal

    plane = np.asarray(truth.datum_plane if surface is None else surface, float)
    n, _ = normal_error_nominal(truth, nominal, plane)
    n0 = plane[:3] / np.linalg.norm(plane[:3])
    t = n - (n @ n0) * n0
    ang = math.atan2(float(np.linalg.norm(np.cross(n, n0))), float(n @ n0))
    nt = float(np.linalg.norm(t))
    return t * (ang / nt) if nt > 0 else t



def installation_error_sweep(truth=None, shifts_mm=(0.1,), tilts_deg=(0.5,),
                             axes: int = 72) -> dict[str, np.ndarray]:
    """Normal error (deg, noise-free, on the datum plane) of measuring with the nominal
    values when the truth differs by one installation error: LR4's zero point off by
    ``shifts_mm`` along the datum normal (worse sign), or LR3 tilted by ``tilts_deg`` (worst of
    ``axes`` tilt axes) — the two errors seed 001 states. Returns ``shift_error_deg`` and
    ``tilt_error_deg`` arrays.

    >>> r = installation_error_sweep(None, [0.1], [0.5])
    >>> round(float(r["shift_error_deg"][0]), 4), round(float(r["tilt_error_deg"][0]), 4)
    (0.0322, 0.0095)
    """
    from scipy.spatial.transform import Rotation

    from drillrivet.calibration.example import normal_error_nominal, true_rig

    truth = truth or true_rig()
    n0 = np.array(truth.datum_plane[:3])
    o, u = np.array(truth.origins), np.array(truth.directions)
    E = tangent_basis(u[2])
    shift = []
    for s in shifts_mm:
        worst = 0.0
        for sgn in (1.0, -1.0):
            o_nom = o.copy()
            o_nom[3] = o[3] + sgn * s * n0
            worst = max(worst, normal_error_nominal(truth, truth.with_geometry(o_nom, u))[1])
        shift.append(worst)
    tilt = []
    for t in tilts_deg:
        worst = 0.0
        for k in range(axes):
            a = 2 * math.pi * k / axes
            u_nom = u.copy()
            u_nom[2] = Rotation.from_rotvec(math.radians(t) * (math.cos(a) * E[0] + math.sin(a) * E[1])).apply(u[2])
            worst = max(worst, normal_error_nominal(truth, truth.with_geometry(o, u_nom))[1])
        tilt.append(worst)
    return {"shifts_mm": np.asarray(shifts_mm, float), "shift_error_deg": np.array(shift),
            "tilts_deg": np.asarray(tilts_deg, float), "tilt_error_deg": np.array(tilt)}


def policy_study(fractions=(0.0, 0.1, 0.2, 0.4), n_points: int = 100, trials: int = 200,
                 noise: float = 0.01, outlier_mm=(0.1, 2.0), patch_mm: float = 100.0,
                 seed: int = 0, policies=("none", "seed", "ksigma", "ransac"),
                 progress: bool = False) -> list[dict]:
    """The plane-fit outlier policies (:func:`drillrivet.calibration.planes.fit_plane`) on clean
    and contaminated data.

    Each trial: ``n_points`` uniform on a ``patch_mm`` square, Gaussian perpendicular noise
    ``noise`` (mm); a fraction of them moved off the plane by a uniform ``outlier_mm`` range with
    random sign; every policy fits the same points. One row per (fraction, policy): median and
    95th percentile of the normal's error (deg, over fits that succeed), share of fits that fail
    (``DegenerateFitError``), median points kept, and the mean share of outliers kept and of good
    points dropped.

    >>> rows = policy_study(fractions=(0.0,), trials=5)
    >>> [(r["policy"], r["failed"] > 0) for r in rows][:2]
    [('none', False), ('seed', True)]
    """
    from tqdm import tqdm

    from drillrivet.calibration.planes import fit_plane
    from drillrivet.foundation.errors import DegenerateFitError

    rng = np.random.default_rng(seed)
    rows = []
    total = len(fractions) * trials
    bar = tqdm(total=total, file=sys.stderr, desc="outlier policies", disable=not progress)
    for frac in fractions:
        res = {p: {"err": [], "failed": 0, "kept": [], "out_kept": [], "good_lost": []}
               for p in policies}
        m = int(round(frac * n_points))
        for t in range(trials):
            pts = np.c_[rng.uniform(-patch_mm / 2, patch_mm / 2, (n_points, 2)),
                        rng.normal(0.0, noise, n_points)]
            bad = np.zeros(n_points, bool)
            bad[rng.choice(n_points, m, replace=False)] = True
            pts[bad, 2] += rng.choice([-1.0, 1.0], m) * rng.uniform(*outlier_mm, m)
            for p in policies:
                kw = {"seed": t} if p == "ransac" else {}
                try:
                    f = fit_plane(pts, p, **kw)
                except DegenerateFitError:
                    res[p]["failed"] += 1
                    continue
                res[p]["err"].append(angle_deg(f.normal, [0, 0, 1.0]) if f.normal[2] > 0
                                     else angle_deg(-f.normal, [0, 0, 1.0]))
                res[p]["kept"].append(f.n_inliers)
                res[p]["out_kept"].append(float(np.mean(f.inliers[bad])) if m else 0.0)
                res[p]["good_lost"].append(float(np.mean(~f.inliers[~bad])))
            bar.update()
        for p in policies:
            r = res[p]
            ok = len(r["err"]) > 0
            rows.append({"outliers": frac, "policy": p,
                         "median error (deg)": float(np.median(r["err"])) if ok else math.nan,
                         "p95 error (deg)": float(np.quantile(r["err"], 0.95)) if ok else math.nan,
                         "failed": r["failed"] / trials,
                         "median kept": float(np.median(r["kept"])) if ok else 0.0,
                         "outliers kept": float(np.mean(r["out_kept"])) if ok else math.nan,
                         "good points dropped": float(np.mean(r["good_lost"])) if ok else math.nan,
                         "errors_deg": np.array(r["err"])})
    bar.close()
    return rows


def printed_loop_study(n_points: int = 100, trials: int = 200, noise: float = 0.01,
                       seed: int = 0) -> dict[str, float]:
    """How the seed's printed Eq. (16) loop behaves on clean Gaussian data (no outliers).

    Points uniform on a 100 x 100 mm patch with Gaussian perpendicular noise; returns the
    fraction of trials that end in an error (< 3 points left), the median number of points
    kept (runs that end without error), the median number of rounds until the loop stops or
    fails (all runs), the mean first-round drop fraction, and the median kept by the k = 3
    conventional policy.
    """
    from drillrivet.calibration.planes import fit_plane, fit_plane_eigen, plane_residuals
    from drillrivet.foundation.errors import DegenerateFitError

    rng = np.random.default_rng(seed)
    failed, kept, rounds, first, conv_kept = 0, [], [], [], []
    for _ in range(trials):
        pts = np.c_[rng.uniform(-50, 50, (n_points, 2)), rng.normal(0, noise, n_points)]
        nrm, d, _ = fit_plane_eigen(pts)                 # first round, as printed
        di = np.abs(plane_residuals(np.r_[nrm, d], pts))
        first.append(float(np.mean(di > 2 * np.std(di, ddof=1))))
        try:
            f = fit_plane(pts, "seed")
            kept.append(f.n_inliers)
            rounds.append(f.rounds)
        except DegenerateFitError as exc:
            failed += 1
            rounds.append(exc.rounds)
        conv_kept.append(fit_plane(pts, "ksigma").n_inliers)
    return {"n_points": n_points, "trials": trials,
            "error_fraction": failed / trials,
            "median_kept": float(np.median(kept)) if kept else 0.0,
            "max_kept": float(np.max(kept)) if kept else 0.0,
            "median_rounds": float(np.median(rounds)) if rounds else 0.0,
            "first_round_drop": float(np.mean(first)),
            "ksigma_median_kept": float(np.median(conv_kept))}
