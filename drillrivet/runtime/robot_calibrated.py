"""Calibrated kinematics (issue 21): the nominal closed form seeds Newton steps on the exact model.

A robot with identified deviations (:mod:`drillrivet.models.robot_deviations`) carries the
identified ``H``, ``P``: its exact forward kinematics is the product of exponentials of those
(:func:`drillrivet.models.robot.forward_pose`), which no closed form of the families solves (the
wrist no longer meets in a point, axes 2 and 3 are no longer parallel). The nominal robot's
generated module gives one seed per branch; :func:`refine` takes every seed of every pose to
the exact model's solution by damped Gauss-Newton steps on the 6-D pose error

    e = (p_target - p(q)  [mm],  log(R_target R(q)^T)  [rad, base frame]),   J dq = e,
    (or (J^T W J + lambda I) dq = J^T W e,  W = diag(1, 1, 1, L^2, L^2, L^2),  L = 1000 mm),

with ``J`` the analytic geometric Jacobian of the exact PoE chain at the TCP: J is square, so
the step is Newton's ``J dq = e``; only where some J of the batch is exactly singular the damped
normal equations above (``lambda`` = :data:`DAMPING` L^2) are solved instead. A step is clipped
to :data:`MAX_STEP_RAD`. Every pose x branch is one row of a vectorised iteration; a row stops
when its residual is within :data:`TOL_MM` and :data:`TOL_RAD` (``converged``) or when it stalls
(after :data:`STALL_AFTER` steps its error falls by less than :data:`STALL_RATIO` per step),
turns non-finite or reaches :data:`MAX_ITER` steps (not converged). Every row carries its
residual at the returned q: a branch that did not converge is reported so (``converged``
False, shown as a least-squares branch by :func:`drillrivet.runtime.robot.solve_pose`: never
feasible), never as an answer.

:func:`calibrated_module` wraps the nominal module in the generated modules' interface
(``inverse_all(p, R, t) -> Q, LS, SING`` with ``LS = not converged``), which is what
:func:`drillrivet.runtime.robot.robot_module` returns for a robot with deviations: ``solve_pose``,
``solve_pose_batch`` and ``solve_drilling`` then run on the exact model unchanged (their
verification, limits and selection use the identified ``H``, ``P``). ``SING`` flags a converged
answer with ``|sin q5| <`` :data:`SING_SIN` (the generated modules' rule; the exact model's
singular set is near, not on, the nominal one); there Newton keeps the seed's q4 where only
q4 + q6 is well determined.

numpy only.

Example
-------
>>> from drillrivet.models.robot import load_robot, forward_pose
>>> from drillrivet.models.robot_deviations import random_deviations
>>> robot = random_deviations(load_robot("irb6640"), sigma_mm=0.1, sigma_mrad=0.1, seed=1)
>>> q = np.radians([10, 20, 30, 40, 50, 60])
>>> R, p = forward_pose(robot, q)
>>> sol = solve_calibrated(robot, R[None], p[None])
>>> k = int(np.argmin(np.abs(sol.Q[0] - q).max(axis=1)))
>>> bool(sol.converged[0, k]), bool(np.abs(sol.Q[0, k] - q).max() < 1e-9), bool(sol.res_mm[0, k] < 1e-9)
(True, True, True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drillrivet.runtime.robot_jacobian import Chain, chain, fk_jac, fk_jac_blocks

__all__ = ["TOL_MM", "TOL_RAD", "MAX_ITER", "MAX_STEP_RAD", "DAMPING", "Refined", "refine",
           "solve_calibrated", "calibrated_module", "CalibratedModule", "nominal_error", "pose_error"]

#: a row has converged when its TCP is within TOL_MM and its rotation within TOL_RAD of the pose
TOL_MM = 1e-10
TOL_RAD = 1e-12
#: the most Newton steps per row
MAX_ITER = 30
#: a row stalls (not converged) when, after STALL_AFTER steps, a step reduces its error by less
#: than the factor STALL_RATIO
STALL_AFTER = 3
STALL_RATIO = 0.5
#: a row whose error (mm + L rad) was below this is checked without a Jacobian first
NEAR_MM = 1e-4
#: a step's largest joint change (rad); a longer step is scaled down
MAX_STEP_RAD = 0.5
#: the damping lambda of the normal equations, relative to L^2
DAMPING = 1e-12
#: a converged answer with |sin q5| below this is flagged singular (the generated modules' rule)
SING_SIN = 1e-6
#: the length (mm) that weighs the rotation error against the position error
LENGTH_MM = 1000.0


# the chain and its Jacobian: drillrivet.runtime.robot_jacobian (also the drilling criteria's)
_Chain = Chain
_chain = chain
_fk_jac = fk_jac
_fk_jac_blocks = fk_jac_blocks


def _log_error(R_t: np.ndarray, R: np.ndarray) -> np.ndarray:
    """The rotation vector (M, 3) of R_t R^T (base frame, rad)."""
    E = R_t @ np.swapaxes(R, 1, 2)
    v = 0.5 * np.stack([E[:, 2, 1] - E[:, 1, 2], E[:, 0, 2] - E[:, 2, 0], E[:, 1, 0] - E[:, 0, 1]], axis=1)
    s = np.linalg.norm(v, axis=1)
    cth = 0.5 * (E[:, 0, 0] + E[:, 1, 1] + E[:, 2, 2] - 1.0)
    th = np.arctan2(s, cth)
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where(s > 1e-300, th / np.where(s > 1e-300, s, 1.0), 1.0)
    return v * f[:, None]


def pose_error(robot, Q, R_t, p_t) -> tuple[np.ndarray, np.ndarray]:
    """(mm, rad) of the exact model at joint vectors Q (M, n) against poses (M, 3, 3), (M, 3)."""
    R, p, _ = _fk_jac(_chain(robot), np.atleast_2d(np.asarray(Q, float)), False)
    return np.linalg.norm(np.asarray(p_t) - p, axis=1), np.linalg.norm(_log_error(np.asarray(R_t), R), axis=1)


@dataclass(frozen=True)
class Refined:
    """Newton on the exact model, per pose x branch: ``Q`` (N, B, n) rad (the last iterate),
    ``seed`` (N, B, n) the nominal closed form's, ``converged`` (N, B), ``res_mm`` / ``res_rad``
    (N, B) the exact model's residual at ``Q``, ``iterations`` (N, B) steps taken,
    ``seed_ls`` (N, B) the nominal closed form's least-squares flags."""

    Q: np.ndarray
    seed: np.ndarray
    converged: np.ndarray
    res_mm: np.ndarray
    res_rad: np.ndarray
    iterations: np.ndarray
    seed_ls: np.ndarray

    @property
    def step_rad(self) -> np.ndarray:
        """(N, B) the largest joint change from the seed (how far Newton went)."""
        return np.abs(self.Q - self.seed).max(axis=2)


def refine(robot, R, t, Q0, *, tol_mm: float = TOL_MM, tol_rad: float = TOL_RAD,
           max_iter: int = MAX_ITER, chain: _Chain | None = None):
    """Newton steps on the exact model from seeds ``Q0`` (N, B, n) for poses R (N, 3, 3),
    t (N, 3) mm (the tool frame in the base). -> (Q, converged, res_mm, res_rad, iterations),
    each (N, B[, n])."""
    c = chain or _chain(robot)
    Q0 = np.asarray(Q0, float)
    N, B, n = Q0.shape
    M = N * B
    Q = Q0.reshape(M, n).copy()
    RT = np.repeat(np.asarray(R, float), B, axis=0)
    PT = np.repeat(np.asarray(t, float), B, axis=0)
    conv = np.zeros(M, bool)
    res_mm = np.full(M, np.inf)
    res_rad = np.full(M, np.inf)
    iters = np.zeros(M, np.int64)
    prev = np.full(M, np.inf)
    act = np.flatnonzero(np.isfinite(Q).all(axis=1))
    L2 = LENGTH_MM * LENGTH_MM
    lam = DAMPING * L2 * np.eye(n)
    for it in range(max_iter + 1):
        if not act.size:
            break
        # rows whose last error was tiny most likely converge now: no Jacobian for them
        near = prev[act] < NEAR_MM
        e_p = np.empty((act.size, 3))
        e_w = np.empty((act.size, 3))
        J = np.zeros((act.size, 6, n))
        for sel, jac in ((near, False), (~near, True)):
            if sel.any():
                rows = act[sel]
                R_T, p_T, Js = _fk_jac_blocks(c, Q[rows], jac)
                e_p[sel] = PT[rows] - p_T
                e_w[sel] = _log_error(RT[rows], R_T)
                if jac:
                    J[sel] = Js
        emm = np.sqrt(np.einsum("mi,mi->m", e_p, e_p))
        erad = np.sqrt(np.einsum("mi,mi->m", e_w, e_w))
        res_mm[act], res_rad[act] = emm, erad
        done = (emm <= tol_mm) & (erad <= tol_rad)
        err = emm + LENGTH_MM * erad
        bad = ~np.isfinite(err) | (it == max_iter)
        if it >= STALL_AFTER:
            bad |= err > STALL_RATIO * prev[act]
        conv[act[done]] = True
        prev[act] = err
        keep = ~done & ~bad
        redo = keep & near            # expected to converge, did not: its Jacobian now
        if redo.any():
            J[redo] = _fk_jac_blocks(c, Q[act[redo]], True)[2]
        act = act[keep]
        if not act.size:
            break
        Jk = J[keep]
        e = np.concatenate([e_p[keep], e_w[keep]], axis=1)
        try:                        # J is square: the Newton step itself
            dq = np.linalg.solve(Jk, e[..., None])[..., 0]
        except np.linalg.LinAlgError:       # an exactly singular J in the batch: damped steps
            Jt = np.swapaxes(Jk, 1, 2)
            A = Jt[:, :, :3] @ Jk[:, :3] + L2 * (Jt[:, :, 3:] @ Jk[:, 3:]) + lam
            b = Jt[:, :, :3] @ e[:, :3, None] + L2 * (Jt[:, :, 3:] @ e[:, 3:, None])
            dq = np.linalg.solve(A, b)[..., 0]
        big = np.abs(dq).max(axis=1)
        scale = np.where(big > MAX_STEP_RAD, MAX_STEP_RAD / np.maximum(big, 1e-300), 1.0)
        Q[act] += dq * scale[:, None]
        iters[act] += 1
    shape = (N, B)
    return Q.reshape(N, B, n), conv.reshape(shape), res_mm.reshape(shape), res_rad.reshape(shape), iters.reshape(shape)


def _nominal_module(robot):
    from drillrivet.models.robot_deviations import nominal_robot
    from drillrivet.runtime.robot_modules import find_robot_module, robot_parameters

    nom = nominal_robot(robot)
    return find_robot_module(nom), robot_parameters(nom)


def _nominal_seeds(robot, R, t, mod=None, params=None):
    """(R (N, 3, 3), t (N, 3), Q0 (N, B, n), LS (N, B)): the nominal closed form's every branch
    of N poses (the seeds of :func:`refine`); ``mod`` None: the robot's nominal module."""
    if mod is None:
        mod, params = _nominal_module(robot)
    R = np.asarray(R, float).reshape(-1, 3, 3)
    t = np.asarray(t, float).reshape(-1, 3)
    with np.errstate(invalid="ignore", divide="ignore"):
        Q0, LS, _ = mod.inverse_all(params, R, t)
    Q0 = np.asarray(Q0, float).reshape(len(R), -1, robot.n)
    return R, t, Q0, np.asarray(LS, bool).reshape(Q0.shape[:2])


def solve_calibrated(robot, R, t, *, mod=None, params=None, **options) -> Refined:
    """Every branch of N poses on the exact model of a robot with deviations: the nominal closed
    form's seed per branch refined by :func:`refine`. R (N, 3, 3), t (N, 3) mm; no validation,
    windings or selection (those are :func:`drillrivet.runtime.robot.solve_pose`'s)."""
    R, t, Q0, LS = _nominal_seeds(robot, R, t, mod, params)
    Q, conv, rmm, rrad, it = refine(robot, R, t, Q0, **options)
    return Refined(Q, Q0, conv, rmm, rrad, it, LS)


class CalibratedModule:
    """A generated module's interface for a robot with deviations: ``inverse_all`` is the nominal
    module's closed form refined on the exact model (``LS`` = not converged, ``SING`` at
    ``|sin q5| <`` :data:`SING_SIN`; ``inverse_one`` the same for one pose);
    every other attribute (BRANCHES, BRANCH_LABELS, WRIST, FAMILY, ...) is the nominal
    module's. ``last`` is not kept: call :func:`solve_calibrated` for the iteration details."""

    CALIBRATED = True

    def __init__(self, robot, nominal_module, nominal_params):
        self.robot = robot
        self.nominal = nominal_module
        self.nominal_params = nominal_params
        self.chain = _chain(robot)
        self.__name__ = f"{getattr(nominal_module, '__name__', 'module')}[calibrated {robot.name}]"

    def __getattr__(self, name):
        return getattr(self.__dict__["nominal"], name)

    def inverse_all(self, p, R, t):
        """As the generated ``inverse_all`` (the geometry ``p`` is not read: the nominal
        parameters seed, the identified H, P refine)."""
        R = np.asarray(R, float)
        single = R.ndim == 2
        sol = solve_calibrated(self.robot, R, t, mod=self.nominal, params=self.nominal_params)
        ls = ~sol.converged
        k = getattr(self.nominal, "WRIST", (3, 4, 5))[1]
        sing = sol.converged & (np.abs(np.sin(sol.Q[..., k])) < SING_SIN)
        if single:
            return sol.Q[0], ls[0], sing[0]
        return sol.Q, ls, sing

    def inverse_one(self, p, R, t):
        """One pose: (Q (B, n), LS (B,), SING (B,)), as :meth:`inverse_all`."""
        return self.inverse_all(p, np.asarray(R, float).reshape(3, 3), np.asarray(t, float).reshape(3))


_CACHE: dict[int, tuple[object, CalibratedModule]] = {}


def calibrated_module(robot) -> CalibratedModule:
    """The :class:`CalibratedModule` of a robot with deviations (found once per Robot object);
    :class:`~drillrivet.foundation.errors.NotDerivedError` if its nominal robot has no module yet."""
    hit = _CACHE.get(id(robot))
    if hit is not None and hit[0] is robot:
        return hit[1]
    mod, params = _nominal_module(robot)
    cm = CalibratedModule(robot, mod, params)
    if len(_CACHE) > 64:
        _CACHE.clear()
    _CACHE[id(robot)] = (robot, cm)
    return cm


def nominal_error(robot, R, t, q_ref=None) -> tuple[np.ndarray, np.ndarray]:
    """The nominal closed form's error on the exact model, per pose (N,) mm and (N,) rad: the
    exact forward kinematics of the nominal answer against the pose. The nominal branch is the
    one nearest ``q_ref`` (N, n) (e.g. the generating joints, modulo 2 pi), (its least-squares
    answer where the nominal robot does not reach), else the exact (non-LS) branch with the
    smallest error (inf where every nominal branch is least squares)."""
    R, t, Q0, LS = _nominal_seeds(robot, R, t)
    N, B = Q0.shape[:2]
    emm, erad = pose_error(robot, Q0.reshape(-1, robot.n), np.repeat(R, B, axis=0), np.repeat(t, B, axis=0))
    ok = ~LS | (q_ref is not None)
    emm = np.where(ok, emm.reshape(N, B), np.inf)
    erad = np.where(ok, erad.reshape(N, B), np.inf)
    if q_ref is None:
        k = np.argmin(emm, axis=1)
    else:
        d = np.angle(np.exp(1j * (Q0 - np.asarray(q_ref, float)[:, None, :])))
        k = np.argmin(np.abs(d).max(axis=2), axis=1)
    return emm[np.arange(N), k], erad[np.arange(N), k]
