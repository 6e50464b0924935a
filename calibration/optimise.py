"""Design optimisation: the fewest datum-plane poses that meet a drilling-axis target.

:func:`optimise_design` minimises, for each number of poses, the worst drilling-axis error
quantile (:func:`drillrivet.calibration.design.design_metrics`) over a set of surfaces
(default :func:`drillrivet.calibration.design.envelope`) with respect to the tilt and offset
of the design family (:func:`drillrivet.calibration.design.make_design`), subject to the
rangefinders' limits (:func:`drillrivet.calibration.design.feasibility`): a scan of the
feasible region, then SLSQP. It recommends the fewest poses that meet the target.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from typing import Iterable

import numpy as np

from drillrivet.calibration.angles import QUANTILE
from drillrivet.calibration.beams import readings
from drillrivet.calibration.design import (DEFAULT_MAX_INCIDENCE_DEG, DEFAULT_READING_RANGE,
                                           PERPENDICULARITY_DEG, DesignMetrics, design_metrics,
                                           envelope, feasibility, make_design, surfaces_of)

__all__ = ["DesignChoice", "DesignStudy", "optimise_design"]


@dataclass(frozen=True)
class DesignChoice:
    """The best design found for one number of poses (mm, degrees)."""

    n_poses: int
    tilt_deg: float
    offset_mm: float
    planes: np.ndarray = field(repr=False)
    metrics: DesignMetrics = field(repr=False)
    feasibility: dict = field(repr=False)

    @property
    def axis_error_deg(self) -> float:
        return self.metrics.axis_error_deg


@dataclass(frozen=True)
class DesignStudy:
    """Result of :func:`optimise_design`: one :class:`DesignChoice` per number of poses that
    has a feasible identifiable design, the recommendation (fewest poses meeting the target,
    ``None`` if none does) and the setting."""

    choices: list
    recommended: DesignChoice | None
    target_deg: float
    sigma_mm: float
    quantile: float
    floor_deg: float
    surfaces: np.ndarray
    reading_range: tuple
    max_incidence_deg: float

    def scaled_error_deg(self, choice: DesignChoice, sigma_mm: float) -> float:
        """``choice``'s objective at another reading noise (the first-order error is
        proportional to sigma, and so the optimal designs do not depend on it)."""
        return choice.axis_error_deg * sigma_mm / self.sigma_mm

    def recommend_for(self, sigma_mm: float, target_deg: float | None = None):
        """The fewest-pose choice meeting ``target_deg`` (default: the study's) at reading noise
        ``sigma_mm``, or ``None``."""
        target = self.target_deg if target_deg is None else target_deg
        return next((c for c in self.choices if self.scaled_error_deg(c, sigma_mm) <= target),
                    None)

    def rows(self) -> list[dict]:
        """One row per number of poses for :func:`drillrivet.reports.notebook.table`."""
        q = f"p{100 * self.quantile:g}"
        return [{"poses": c.n_poses, "tilt (deg)": c.tilt_deg, "offset (mm)": c.offset_mm,
                 "readings (mm)": f"{c.feasibility['min_reading_mm']:.1f}-"
                                  f"{c.feasibility['max_reading_mm']:.1f}",
                 "max condition": float(c.metrics.condition.max()),
                 "max tilt std (deg)": float(c.metrics.param_std[:, 3:].max()),
                 f"worst axis error {q} (deg)": c.axis_error_deg,
                 "meets target": "yes" if c.axis_error_deg <= self.target_deg else "no"}
                for c in self.choices]


def _margins(rig, P, reading_range, max_incidence_deg) -> np.ndarray:
    o, u = np.array(rig.origins), np.array(rig.directions)
    L = readings(o, u, P, check=False).ravel()
    inc = np.degrees(np.arccos(np.clip(np.abs(P[:, :3] @ u.T), -1.0, 1.0))).ravel()
    lo, hi = reading_range
    return np.r_[L - lo, hi - L, max_incidence_deg - inc]


def optimise_design(rig, sigma: float, target_deg: float = PERPENDICULARITY_DEG, *,
                    n_poses: Iterable[int] = range(6, 25), quantile: float = QUANTILE,
                    surfaces=None, reading_range=DEFAULT_READING_RANGE,
                    max_incidence_deg: float = DEFAULT_MAX_INCIDENCE_DEG,
                    max_tilt_deg: float = 30.0, max_offset_mm: float = 25.0, grid: int = 11,
                    starts: int = 3, progress: bool = False) -> DesignStudy:
    """Minimise the worst drilling-axis error quantile over (tilt, offset) for each number of
    poses, and recommend the fewest poses that meet ``target_deg``.

    Objective: the largest, over ``surfaces`` (default :func:`envelope` of ``rig``), ``quantile``
    (default 95 %) of the angle between the measured and the true normal, first order, from the
    design's CRB plus the reading noise ``sigma`` (mm) of the measurement
    (:func:`design_metrics`). Constraints (:func:`feasibility`): every calibration reading in
    ``reading_range`` (mm) and every beam within ``max_incidence_deg`` of the plate normal.
    Method, for each K: a scan of ``grid`` tilts in ``(0, t_max]`` (``t_max`` the largest feasible
    tilt, at most ``max_tilt_deg``) times ``grid`` offsets from 0 to the largest feasible one at
    that tilt (at most ``max_offset_mm``), then SLSQP (scipy) from the ``starts`` best scanned
    points; the best feasible result is kept.

    Returns
    -------
    DesignStudy

    Examples
    --------
    >>> from drillrivet.calibration.example import true_rig
    >>> s = optimise_design(true_rig(), 0.01, 0.5, n_poses=[6], grid=5)
    >>> c = s.recommended
    >>> c.n_poses, c.feasibility["margin"] >= -1e-6, c.axis_error_deg < 0.5
    (6, True, True)
    """
    from scipy.optimize import brentq, minimize
    from tqdm import tqdm

    S = envelope(rig) if surfaces is None else surfaces_of(rig, surfaces)
    scale = np.array([max_tilt_deg, max_offset_mm])
    choices = []
    for K in tqdm(list(n_poses), file=sys.stderr, desc="design (poses)", disable=not progress):
        def design(z, K=K):
            return make_design(K, z[0] * scale[0], z[1] * scale[1], rig)

        def margin(z):
            return float(np.min(_margins(rig, design(z), reading_range, max_incidence_deg)))

        def value(z):
            return design_metrics(rig, design(z), sigma, quantile=quantile,
                                  surfaces=S).axis_error_deg

        # scan the feasible region: tilts up to the largest feasible one, and for each tilt
        # offsets from 0 to the largest feasible one (the readings spread monotonically with
        # tilt and offset, so both limits are roots of the margin)
        scanned = []
        if margin((0.0, 0.0)) < 0:
            continue
        t_top = 1.0 if margin((1.0, 0.0)) >= 0 else brentq(lambda t: margin((t, 0.0)), 0.0, 1.0,
                                                           xtol=1e-9)
        for t in np.linspace(0.0, t_top, grid + 1)[1:]:     # tilt 0 is never identifiable
            if margin((t, 0.0)) < 0:
                continue
            top = 1.0 if margin((t, 1.0)) >= 0 else brentq(lambda o: margin((t, o)), 0.0, 1.0,
                                                           xtol=1e-9)
            for o in np.linspace(0.0, top, grid):
                v = value((t, o))
                if math.isfinite(v):
                    scanned.append((v, (t, o)))
        if not scanned:
            continue
        scanned.sort()
        v0, z0 = scanned[0][0], np.array(scanned[0][1])
        best_v, best_z = v0, z0
        for _, start in scanned[:starts]:                 # SLSQP from the best scanned points
            sol = minimize(lambda z: (value(z) / v0 if math.isfinite(value(z)) else 1e6),
                           np.array(start), method="SLSQP", bounds=[(0, 1), (0, 1)],
                           constraints=[{"type": "ineq", "fun": lambda z: _margins(
                               rig, design(z), reading_range, max_incidence_deg) / 10.0}],
                           options={"ftol": 1e-10, "maxiter": 100, "eps": 1e-6})
            if margin(sol.x) >= -1e-6 and value(sol.x) < best_v:
                best_v, best_z = value(sol.x), sol.x
        P = design(best_z)
        choices.append(DesignChoice(K, float(best_z[0] * scale[0]), float(best_z[1] * scale[1]),
                                    P, design_metrics(rig, P, sigma, quantile=quantile, surfaces=S),
                                    feasibility(rig, P, reading_range, max_incidence_deg)))
    floor = choices[0].metrics.floor_max_deg if choices else math.nan
    rec = next((c for c in choices if c.axis_error_deg <= target_deg), None)
    return DesignStudy(choices, rec, float(target_deg), float(sigma), quantile, floor, S,
                       tuple(reading_range), float(max_incidence_deg))


