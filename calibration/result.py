"""The result of a rangefinder calibration (:func:`drillrivet.calibration.calibrate.calibrate`):
the calibrated beams with their uncertainty, the datum planes, the goodness of fit and the
reading noise estimated from the residuals (:class:`SigmaEstimate`).

Units: mm and radians inside; :attr:`CalibrationResult.std_mm_deg`, :meth:`CalibrationResult.to_dict`
and the table of ``_repr_html_`` give tilts in degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from drillrivet.calibration.goodness import FitTest
from drillrivet.models.rig import Rig, rig_from_arrays

__all__ = ["CalibrationResult", "SigmaEstimate"]

_TO_USER = np.array([1.0, 1.0, 1.0, 180 / math.pi, 180 / math.pi])

@dataclass(frozen=True)
class SigmaEstimate:
    """The reading noise estimated from the residuals (mm): ``value`` from ``dof`` degrees of
    freedom, its two-sided ``level`` chi-square confidence interval ``(low, high)`` (mm), and
    whether it was ``adopted`` (else the nominal ``reading_sigma`` was kept).

    >>> e = SigmaEstimate.of(0.0072, 11, adopted=False, nominal=0.01)
    >>> [round(v, 4) for v in e.interval]
    [0.0051, 0.0122]
    """

    value: float
    dof: int
    interval: tuple[float, float]
    level: float
    adopted: bool
    nominal: float | None

    @classmethod
    def of(cls, value: float, dof: int, *, adopted: bool, nominal: float | None,
           level: float = 0.95) -> "SigmaEstimate":
        from scipy.stats import chi2

        a = (1 - level) / 2
        lo = value * math.sqrt(dof / chi2.ppf(1 - a, dof))
        hi = value * math.sqrt(dof / chi2.ppf(a, dof))
        return cls(float(value), int(dof), (float(lo), float(hi)), level, adopted, nominal)

    def describe(self) -> str:
        est = (f"reading sigma estimated from the residuals: {self.value:.4g} mm ({self.dof} "
               f"degrees of freedom, {100 * self.level:g} % chi-square interval "
               f"{self.interval[0]:.4g}-{self.interval[1]:.4g} mm)")
        if self.adopted:
            how = ("adopted (adopt_estimated_sigma)" if self.nominal is not None
                   else "used: the nominal rig gives no reading_sigma")
            return f"{est}; {how}"
        return (f"{est}; NOT adopted: the nominal reading_sigma {self.nominal:g} mm is kept "
                f"(adopt_estimated_sigma=True / --adopt-estimated-sigma to use the estimate)")

    def to_dict(self) -> dict[str, Any]:
        return {"value_mm": self.value, "dof": self.dof, "interval_mm": list(self.interval),
                "level": self.level, "adopted": self.adopted, "nominal_mm": self.nominal}


@dataclass(frozen=True)
class CalibrationResult:
    """Calibrated beams (mm, radians) with their uncertainty, the datum planes and diagnostics.

    ``covariances[i]``: 5x5 covariance of ``(x, y, z, tilt1, tilt2)`` of beam ``i`` (mm, rad)
    with tilts about ``bases[i]``; ``None`` when no noise is known and nothing is left over.
    ``residuals`` (K, N): measured minus model readings (mm); ``rank``/``condition``: of each
    beam's K x 5 reading Jacobian at the optimum; ``step`` (N, 5): the Gauss-Newton step still
    left (mm, rad). ``planes`` (K, 4): the datum planes used (estimated from points when given,
    ``plane_std`` their standard deviations, ``inliers`` the points kept per pose).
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
    status: str
    solve_time: float
    step: np.ndarray
    planes: np.ndarray = field(repr=False)
    jacobians: np.ndarray = field(repr=False)
    fit: FitTest = field(repr=False)
    poses: tuple[str, ...] = field(repr=False)
    plane_std: np.ndarray | None = field(default=None, repr=False)
    point_sigma: float | None = None
    inliers: tuple | None = field(default=None, repr=False)
    datum_plane: np.ndarray | None = field(default=None, repr=False)
    #: the nominal rig's mounting on the effector (not calibrated: carried to :meth:`to_rig`)
    mounting: object = field(default=None, repr=False)
    #: the noise estimated from the residuals when no ``sigma`` was given (``None`` otherwise)
    sigma_estimate: SigmaEstimate | None = field(default=None, repr=False)

    @property
    def std_mm_deg(self) -> np.ndarray | None:
        """(N, 5) standard deviations of ``(x, y, z, tilt1, tilt2)`` in mm, mm, mm, deg, deg
        (the units of :meth:`to_dict`), or ``None``."""
        if self.covariances is None:
            return None
        return np.sqrt(np.einsum("nii->ni", self.covariances)) * _TO_USER

    def to_frame(self):
        """The beams as a pandas DataFrame (index: beam names): origin ``x_mm, y_mm, z_mm``,
        direction ``ux, uy, uz`` (toward the surface), and their standard deviations
        ``std_x_mm, std_y_mm, std_z_mm, std_tilt1_deg, std_tilt2_deg`` (tilts about
        ``bases``; NaN without a covariance), ``rank`` and ``condition``."""
        import pandas as pd

        std = self.std_mm_deg
        std = np.full((len(self.names), 5), np.nan) if std is None else std
        cols = {"x_mm": self.origins[:, 0], "y_mm": self.origins[:, 1], "z_mm": self.origins[:, 2],
                "ux": self.directions[:, 0], "uy": self.directions[:, 1], "uz": self.directions[:, 2],
                "std_x_mm": std[:, 0], "std_y_mm": std[:, 1], "std_z_mm": std[:, 2],
                "std_tilt1_deg": std[:, 3], "std_tilt2_deg": std[:, 4],
                "rank": np.asarray(self.rank), "condition": np.asarray(self.condition)}
        return pd.DataFrame(cols, index=pd.Index(list(self.names), name="beam"))

    def _summary(self) -> str:
        sig = "unknown" if self.sigma is None else f"{self.sigma:.4g} mm ({self.sigma_source})"
        est = ("" if self.sigma_estimate is None else
               f", estimated {self.sigma_estimate.value:.4g} mm from {self.sigma_estimate.dof} dof"
               + ("" if self.sigma_estimate.adopted else " (not adopted)"))
        fit = {True: "passed", False: "FAILED", None: "not tested"}[self.fit.passed]
        return (f"{len(self.names)} beams, {len(self.poses)} poses, RMS residual {self.rms:.4g} mm, "
                f"sigma {sig}{est}, goodness of fit {fit}")

    def __repr__(self) -> str:
        return f"CalibrationResult({self._summary()})"

    def _repr_html_(self) -> str:
        from drillrivet.foundation.display import html_table, num, vec

        std = self.std_mm_deg
        rows = []
        for i, n in enumerate(self.names):
            rows.append((n, vec(self.origins[i], 4), vec(self.directions[i], 6),
                         "-" if std is None else vec(std[i, :3], 4),
                         "-" if std is None else vec(std[i, 3:], 4), int(self.rank[i]),
                         num(self.condition[i], 1)))
        return html_table(rows, ["beam", "origin (mm)", "direction", "std origin (mm)",
                                 "std tilt (deg)", "rank", "condition"], self._summary())

    @property
    def rms(self) -> float:
        """RMS residual over all readings (mm)."""
        return float(np.sqrt(np.mean(self.residuals ** 2)))

    def to_rig(self, name: str = "calibrated") -> Rig:
        """The calibrated rig (with covariances and reading sigma when known: the given one, the
        nominal rig's, or the estimate when adopted; the estimate is in ``notes['calibration']``)."""
        info = {"solver": self.solver, "planes": int(len(self.planes)), "rms_mm": self.rms,
                "sigma_source": self.sigma_source,
                "datum": "points" if self.inliers is not None else "planes"}
        if self.sigma_estimate is not None:
            e = self.sigma_estimate
            info.update(sigma_estimate_mm=e.value, sigma_estimate_dof=e.dof,
                        sigma_estimate_interval_mm=list(e.interval),
                        sigma_estimate_adopted=e.adopted)
        if self.fit.passed is not None:
            info.update(fit_statistic=float(self.fit.statistic), fit_dof=float(self.fit.dof),
                        fit_threshold=float(self.fit.threshold), fit_passed=bool(self.fit.passed))
        rig = rig_from_arrays(self.origins, self.directions, self.names, name=name,
                              calibration=info,
                              **({"datum_plane": self.datum_plane}
                                 if self.datum_plane is not None else {}),
                              **({"reading_sigma": self.sigma} if self.sigma else {}))
        if self.mounting is not None:
            rig = replace(rig, mounting=self.mounting)
        if self.covariances is None:
            return rig
        return rig.with_covariances(self.covariances, self.bases)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (mm, degrees)."""
        std = self.std_mm_deg
        f = self.fit
        out = {"solver": self.solver, "status": self.status, "solve_time_s": self.solve_time,
               "datum": "points" if self.inliers is not None else "planes",
               "rms_mm": self.rms, "sigma_mm": self.sigma, "sigma_source": self.sigma_source,
               "point_sigma_mm": self.point_sigma,
               "sigma_estimate": (None if self.sigma_estimate is None
                                  else self.sigma_estimate.to_dict()),
               "fit": {"passed": f.passed, "statistic": f.statistic, "threshold": f.threshold,
                       "dof": f.dof, "alpha": f.alpha, "sigma_mm": f.sigma_mm,
                       "sigma_source": f.sigma_source, "worst_beam": f.beam, "worst_pose": f.pose,
                       "worst_residual_mm": f.residual_mm},
               "planes": [], "beams": []}
        for k, pose in enumerate(self.poses):
            p = {"pose": pose, "plane": self.planes[k].tolist()}
            if self.plane_std is not None:
                p["plane_std"] = self.plane_std[k].tolist()
            if self.inliers is not None:
                p["points_used"] = int(np.count_nonzero(self.inliers[k]))
                p["points_rejected"] = int(np.size(self.inliers[k]) - p["points_used"])
            out["planes"].append(p)
        for i, name in enumerate(self.names):
            b = {"name": name, "origin": self.origins[i].tolist(),
                 "direction": self.directions[i].tolist(),
                 "jacobian_rank": int(self.rank[i]), "condition": float(self.condition[i]),
                 "residuals_mm": self.residuals[:, i].tolist()}
            if std is not None:
                b["std_origin_mm"] = std[i, :3].tolist()
                b["std_tilt_deg"] = std[i, 3:].tolist()
            out["beams"].append(b)
        return out
