"""drillrivet.calibration: laser-rangefinder self-calibration and surface-normal measurement
(seed 001), posed as nonlinear least squares in Drake's MathematicalProgram.

Public API
----------
calibrate(planes, distances, nominal, *, formulation, solver)   -> CalibrationResult
measure_normal(rig, distances)                                   -> NormalMeasurement
fit_plane(points, policy) and fit_plane_eigen / fit_plane_seed_loop / fit_plane_ksigma /
fit_plane_ransac                                                  -> PlaneFit

pydrake is imported lazily, inside the functions that solve.
"""

from drillrivet.calibration.calibrate import CalibrationResult, calibrate, check_design
from drillrivet.calibration.normal import NormalMeasurement, measure_normal
from drillrivet.calibration.planes import (PlaneFit, fit_plane, fit_plane_eigen,
                                           fit_plane_ksigma, fit_plane_ransac,
                                           fit_plane_seed_loop, plane_residuals)

__all__ = ["calibrate", "check_design", "CalibrationResult", "measure_normal",
           "NormalMeasurement", "fit_plane", "fit_plane_eigen", "fit_plane_seed_loop",
           "fit_plane_ksigma", "fit_plane_ransac", "plane_residuals", "PlaneFit"]
