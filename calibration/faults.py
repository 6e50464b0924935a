"""Fault isolation of a redundant surface fit, one piece for the plane and the curved paths of
:func:`drillrivet.calibration.normal.measure_normal`.

A fit with redundant beams is tested by a chi-square statistic of its perpendicular residuals
(``1 - alpha`` quantile); above it, each beam is left out in turn and the exclusions that make
the others consistent are collected: exactly one isolates the faulty beam, none or several
cannot (the error message says which). Residuals in mm.
"""

from __future__ import annotations

import numpy as np

__all__ = ["plane_statistic", "leave_one_out", "residual_text", "not_isolated"]


def plane_statistic(Q, normal, d, Cq):
    """Chi-square statistic of the perpendicular residuals of a plane fit, its degrees of
    freedom and the residuals (mm)."""
    m = len(Q)
    s = Q @ normal - d
    X = Q - Q.mean(axis=0)
    basis = np.linalg.svd(X, full_matrices=False)[2][:2]        # in-plane directions
    A = np.c_[np.ones(m), X @ basis.T]
    H = A @ np.linalg.pinv(A)
    R = np.eye(m) - H
    v = np.einsum("i,nij,j->n", normal, Cq, normal)
    S = R @ np.diag(v) @ R
    T = float(s @ np.linalg.pinv(S, rcond=1e-10, hermitian=True) @ s)
    return T, m - 3, s


def leave_one_out(n: int, fit, threshold: float, *, skip: tuple = ()):
    """Leave each of ``n`` beams out in turn: ``fit(keep)`` -> (statistic, result) on the others
    (a boolean mask); an exclusion passes if its statistic is at most ``threshold``. A fit that
    raises one of ``skip`` counts as not passing. Returns (passing indices, {index: result})."""
    passing, fits = [], {}
    for j in range(n):
        keep = np.arange(n) != j
        try:
            statistic, result = fit(keep)
        except skip:
            continue
        if statistic <= threshold:
            passing.append(j)
            fits[j] = result
    return passing, fits


def residual_text(names, s) -> str:
    """The perpendicular residuals (mm) of every beam, as an error message names them."""
    return "Perpendicular residuals (mm): " + ", ".join(f"{k} {v:+.4g}" for k, v in zip(names, s))


def not_isolated(passing, names, none_consistent: str) -> str:
    """Why no single beam is isolated: ``none_consistent`` when no exclusion passes, else the
    beams whose exclusion each gives a consistent fit."""
    if not passing:
        return none_consistent
    return ("the faulty reading cannot be isolated (excluding any of "
            + ", ".join(names[j] for j in passing) + " gives a consistent fit)")
