"""Starts of the Drake program (``optimization.ik_program``): perturbed and random initial
guesses, the seeded multi-start branch search, and the study of the program's formulations.

Units: mm and radians at the edges (``values``); Drake's ``q`` is SI (``optimization.plant``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from drillrivet.optimization.ik_program import FORMULATIONS, SAME_TOL, DrakeSolution, machine_plant, solve_ik
from drillrivet.optimization.plant import MachinePlant
from drillrivet.optimization.urdf_writer import M_PER_MM

__all__ = ["perturbed_q", "random_q", "same_solution", "BranchSearch", "solve_branches",
           "formulation_study"]


def perturbed_q(mp: MachinePlant, values: Mapping[str, float], rng: np.random.Generator,
                linear_mm: float, rotary_deg: float) -> np.ndarray:
    """Drake q of ``values`` (mm, rad) with every coordinate moved by a uniform random amount
    (+-``linear_mm`` on prismatic joints, +-``rotary_deg`` on revolute ones), clipped to the
    limits."""
    q = mp.positions(values)
    plant = mp.plant
    for name in mp.joint_names:
        j = plant.GetJointByName(name)
        amp = math.radians(rotary_deg) if name in mp.revolute else linear_mm * M_PER_MM
        q[j.position_start()] += rng.uniform(-amp, amp)
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    return np.clip(q, lo, hi)


def random_q(mp: MachinePlant, rng: np.random.Generator) -> np.ndarray:
    """A random Drake q inside the joint limits (revolute joints also within +-pi; passive,
    unlimited joints at 0)."""
    plant = mp.plant
    q = np.zeros(plant.num_positions())
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    for name in mp.joint_names:
        i = mp.start(name)
        a, b = lo[i], hi[i]
        if name in mp.revolute:
            a, b = max(a, -math.pi), min(b, math.pi)
        if math.isfinite(a) and math.isfinite(b):
            q[i] = rng.uniform(a, b)
    return q


def same_solution(mp: MachinePlant, a: DrakeSolution, b: DrakeSolution, tol: float = SAME_TOL) -> bool:
    """Whether two solutions have every joint equal (mm, rad; revolute ones modulo 2 pi)."""
    for name in mp.spec.joints:
        d = a.values[name] - b.values[name]
        if mp.spec.joints[name].revolute:
            d = (d + math.pi) % (2 * math.pi) - math.pi
        if abs(d) > tol:
            return False
    return True


@dataclass(frozen=True)
class BranchSearch:
    """The distinct solutions a multi-start found, in the order found, and every attempt."""

    found: list[DrakeSolution]
    attempts: list[DrakeSolution] = field(repr=False)

    @property
    def none_found(self) -> bool:
        return not self.found

    @property
    def message(self) -> str:
        if self.none_found:
            reasons = sorted({a.reason.split(":")[0] for a in self.attempts})
            return (f"Drake found no solution in {len(self.attempts)} starts "
                    f"({'; '.join(reasons)})")
        return f"{len(self.found)} distinct solution(s) found in {len(self.attempts)} starts"


def solve_branches(point, direction, machine=None, *, starts: int = 8, seed: int = 0,
                   bracket: str = "serial", guesses: Sequence[Mapping[str, float]] = (),
                   plant: MachinePlant | None = None) -> BranchSearch:
    """Multi-start Drake IK: each guess in ``guesses`` (mm, rad), then the zero pose, then
    random poses inside the limits (``numpy.random.default_rng(seed)``), ``starts`` in all
    besides ``guesses``. Keeps each distinct accepted solution once (:func:`same_solution`)."""
    mp = plant or machine_plant(machine, bracket)
    rng = np.random.default_rng(seed)
    found: list[DrakeSolution] = []
    attempts: list[DrakeSolution] = []
    q_starts = [mp.positions(dict(g)) for g in guesses]
    if starts > 0:
        q_starts += [mp.positions({})] + [random_q(mp, rng) for _ in range(starts - 1)]
    for q0 in q_starts:
        sol = solve_ik(point, direction, plant=mp, guess_q=q0)
        attempts.append(sol)
        if sol.success and not any(same_solution(mp, sol, f) for f in found):
            found.append(sol)
    return BranchSearch(found, attempts)



def formulation_study(targets: Sequence[tuple[np.ndarray, np.ndarray, Mapping[str, float]]],
                      *, seed: int = 0, linear_mm: float = 50.0, rotary_deg: float = 5.0,
                      machine=None) -> dict[str, dict]:
    """Each formulation on the same targets from the same perturbed guesses.

    ``targets``: (point, direction, reference joint values in mm / rad, e.g. another method's
    solution; the guess is it perturbed). Returns per formulation the number of accepted
    solves, the worst tool-axis error (rad) and position error (mm) of the solver's answer,
    the worst joint difference to the reference (mm / deg, over all solves, accepted or not)
    and the median solve time.
    """
    mp = machine_plant(machine, "serial")
    s = mp.spec
    out = {}
    for form in FORMULATIONS:
        rng = np.random.default_rng(seed)
        ok, ang, pos, diff, times = 0, [], [], [], []
        for P, n, ref in targets:
            q0 = perturbed_q(mp, {k: v for k, v in ref.items() if k in s.joints}, rng,
                             linear_mm, rotary_deg)
            sol = solve_ik(P, n, plant=mp, guess_q=q0, formulation=form)
            times.append(sol.solve_time_s)
            if sol.residuals is None:
                continue
            ok += sol.success
            r = sol.residuals
            ang.append(max(r.tool_angle_rad, r.opposed_angle_rad))
            pos.append(max(r.tool_position_mm, r.opposed_position_mm))
            diff.append(max(abs(_wrap_deg(math.degrees(sol.values[j] - ref[j]))) if s.joints[j].revolute
                            else abs(sol.values[j] - ref[j]) for j in s.joints if j in ref))
        out[form] = {"accepted": ok, "solves": len(targets),
                     "max_axis_error_rad": float(max(ang)) if ang else float("nan"),
                     "median_axis_error_rad": float(np.median(ang)) if ang else float("nan"),
                     "max_position_error_mm": float(max(pos)) if pos else float("nan"),
                     "max_abs_diff": float(max(diff)) if diff else float("nan"),
                     "median_solve_time_s": float(np.median(times))}
    return out


def _wrap_deg(d: float) -> float:
    return (d + 180.0) % 360.0 - 180.0

