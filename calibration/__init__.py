"""drillrivet.calibration: laser-rangefinder self-calibration and surface-normal measurement
(seed 001), posed as nonlinear least squares in Drake's MathematicalProgram.

Public API
----------
calibrate(datum, distances, nominal, options=None, **options)    -> CalibrationResult
    datum: exact planes (K, 4) or the points measured on each pose (K arrays (M_k, 3))
measure_normal(rig, distances)                                   -> NormalMeasurement
fit_plane(points, policy) and fit_plane_eigen / fit_plane_seed_loop / fit_plane_ksigma /
fit_plane_ransac                                                  -> PlaneFit

Modules: ``beams`` (model), ``planes`` (plane fits), ``program`` (the Drake program),
``calibrate`` (and its ``result``), ``identifiability``, ``uncertainty`` (reading noise -> normal uncertainty),
``angles`` (angle statistics), ``design`` (designs and their metrics), ``optimise``,
``studies`` (Monte Carlo and other studies), ``example`` (seed 001's data), ``normal``.
pydrake is imported lazily, inside the functions that solve.
"""

from drillrivet.calibration.calibrate import CalibrationOptions, FitTest, calibrate, check_design
from drillrivet.calibration.normal import measure_normal
from drillrivet.calibration.normal_fit import NormalMeasurement
from drillrivet.calibration.result import CalibrationResult
from drillrivet.calibration.planes import (PlaneFit, fit_plane, fit_plane_eigen,
                                           fit_plane_ksigma, fit_plane_ransac,
                                           fit_plane_seed_loop, plane_residuals)

__all__ = ["calibrate", "check_design", "CalibrationOptions", "CalibrationResult", "FitTest",
           "measure_normal", "NormalMeasurement", "fit_plane", "fit_plane_eigen",
           "fit_plane_seed_loop", "fit_plane_ksigma", "fit_plane_ransac", "plane_residuals",
           "PlaneFit"]
