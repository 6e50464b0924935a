"""Laser-tracker points into the sensor-head frame of a rig description.

A rig's beams (``origin``, ``direction``), its ``datum_plane`` and the points of a
calibration (``calibrate``'s point datum) are in the **sensor-head frame** H. A laser tracker
measures in its own frame T. Measure, with the tracker, at least three reference features of
the head whose head-frame coordinates you know (the CAD's fiducial nests, tooling balls),
then every other point measured in the same tracker set-up maps into H with the rigid
transform fitted to those pairs: ``p_H = R_HT p_T + p_HT``.

The fit is the least-squares rotation of the centred pairs (Kabsch, scipy's
``Rotation.align_vectors``) and the translation of the centroids; its RMS residual tells
whether the fiducials were measured (and their CAD coordinates typed) consistently.

Example
-------
>>> import numpy as np
>>> fid_H = np.array([[0, 0, 0], [100, 0, 0], [0, 80, 0], [0, 0, 50.0]])    # fiducials, head frame
>>> c, s = np.cos(np.radians(30)), np.sin(np.radians(30))
>>> R_TH = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])                     # the tracker's view
>>> fid_T = fid_H @ R_TH.T + [1000, 2000, 300]
>>> p_T = np.array([[10, 20, 30.0]]) @ R_TH.T + [1000, 2000, 300]          # a point on a beam
>>> p_H, rms = points_in_head_frame(p_T, fid_T, fid_H)
>>> np.round(p_H, 9).tolist(), rms < 1e-9
([[10.0, 20.0, 30.0]], True)
"""

from __future__ import annotations

import numpy as np

from drillrivet.foundation.errors import MeasurementError

__all__ = ["points_in_head_frame", "head_from_tracker"]


def _points(value, name: str) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3 or len(a) == 0:
        raise MeasurementError(f"{name}: expected an (N, 3) array of points (mm), got shape {a.shape}")
    if not np.isfinite(a).all():
        raise MeasurementError(f"{name}: row {int(np.flatnonzero(~np.isfinite(a).all(axis=1))[0])} "
                               "is not finite")
    return a


def head_from_tracker(fiducials_tracker, fiducials_head) -> tuple[np.ndarray, np.ndarray, float]:
    """The rigid transform from the tracker frame T to the head frame H fitted to fiducial pairs:
    ``(R_HT, p_HT, rms_mm)`` with ``p_H = R_HT @ p_T + p_HT``; ``rms_mm`` is the RMS distance
    between the mapped tracker fiducials and their head-frame coordinates.

    Needs at least 3 non-collinear pairs (row i of one array is the same fiducial as row i of
    the other); raises :class:`~drillrivet.foundation.errors.MeasurementError` otherwise.

    >>> R, p, rms = head_from_tracker([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[5, 0, 0], [6, 0, 0], [5, 1, 0]])
    >>> bool(np.allclose(R, np.eye(3))), np.round(p, 9).tolist(), rms < 1e-12
    (True, [5.0, 0.0, 0.0], True)
    """
    from scipy.spatial.transform import Rotation

    T = _points(fiducials_tracker, "fiducials_tracker")
    H = _points(fiducials_head, "fiducials_head")
    if len(T) != len(H):
        raise MeasurementError(f"fiducials: {len(T)} tracker points but {len(H)} head-frame points "
                               "(row i of each must be the same fiducial)")
    if len(T) < 3:
        raise MeasurementError(f"fiducials: {len(T)} pairs; at least 3 non-collinear ones fix a frame")
    cT, cH = T.mean(axis=0), H.mean(axis=0)
    sv = np.linalg.svd(H - cH, compute_uv=False)
    if sv[1] <= 1e-9 * max(sv[0], 1.0):
        raise MeasurementError("fiducials: the head-frame points are collinear (or coincide): they "
                               "do not fix a rotation about their line")
    rot, _ = Rotation.align_vectors(H - cH, T - cT)
    R = rot.as_matrix()
    p = cH - R @ cT
    rms = float(np.sqrt(np.mean(np.sum((T @ R.T + p - H) ** 2, axis=1))))
    return R, p, rms


def points_in_head_frame(points_tracker, fiducials_tracker, fiducials_head) -> tuple[np.ndarray, float]:
    """Tracker-frame points (N, 3) in the head frame: ``(p_H (N, 3), rms_mm)``, through the rigid
    transform :func:`head_from_tracker` fits to the fiducial pairs (``rms_mm`` its residual).

    >>> p, rms = points_in_head_frame([[1, 2, 3]], [[0, 0, 0], [1, 0, 0], [0, 1, 0]],
    ...                               [[0, 0, 0], [0, 1, 0], [-1, 0, 0]])      # 90 deg about z
    >>> np.round(p, 12).tolist()
    [[-2.0, 1.0, 3.0]]
    """
    R, p, rms = head_from_tracker(fiducials_tracker, fiducials_head)
    return _points(points_tracker, "points_tracker") @ R.T + p, rms
