"""Workspace-wide comparison of the closed form (``drillrivet.ik``) with Drake's IK.

Sampling (:func:`sample_targets`). Joint values of the lower chain and the bracket (X, Y2, A2,
Z, B) are drawn uniformly from the description's limits shrunk to ``SHRINK`` of each range about
its centre (``numpy.random.default_rng(seed)``); the target is the numeric forward kinematics of
that pose (``drillrivet.kinematics.forward``, independent of the closed form and of Drake): the
bucking-bar point and the lower tool axis in the bracket frame. A draw is kept only if the
closed form's principal branch keeps every axis inside its limits (upper chain and POGO
columns included), so every target is reachable; the rest are redrawn
(:func:`drillrivet.workspace.sample_targets`, drawn in batches).

Cases, each over the same targets (:func:`crosscheck`):

``serial``      serial bracket, description limits, started from each feasible closed-form
                branch with every coordinate perturbed (uniform +-``PERTURB_MM`` /
                +-``PERTURB_DEG``, clipped to the limits);
``pogo``        the same with the closed-chain POGO bracket (column heights read from the
                column joints of the plant, not computed);
``wide``        serial bracket on a copy of the machine with wide limits (:func:`wide_limits`),
                where both branches of the closed form are feasible: each is solved from its
                own perturbed guess;
``zero-start``  serial bracket, description limits, started from the zero pose (no closed-form
                input at all); the branch Drake lands on is compared with the closed form's;
``multistart``  wide limits, :func:`drillrivet.optimization.ik_program.solve_branches` with
                ``MULTISTART`` starts (zero pose, then random poses): which of the closed
                form's feasible branches it finds on its own (reported, not a failure).

A Drake *failure* is a solve of the first four cases that is not accepted (see
``ik_program``: solver success and every IK condition met by forward kinematics). Differences
are Drake minus closed form per axis (mm, degrees; rotary differences wrapped to +-180 deg).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from drillrivet.errors import DrillrivetError
from drillrivet.ik import default_machine
from drillrivet.ik import solve as closed_form_solve
from drillrivet.models.machine import AXES, Machine
from drillrivet.workspace import INDEPENDENT, wide_limits
from drillrivet.workspace import sample_targets as workspace_targets
from drillrivet.optimization import ik_program as dik

SHRINK = 0.8
SAMPLED_JOINTS = INDEPENDENT                  # X, Y2, A2, Z, B
PERTURB_MM = 50.0
PERTURB_DEG = 5.0
TOL_MM = 1e-6
TOL_DEG = 1e-6
MULTISTART = 8
CASES = ("serial", "pogo", "wide", "zero-start")
ROTARY = ("A1", "A2", "B")


@dataclass(frozen=True)
class Targets:
    points: np.ndarray        # (N, 3) mm, bracket frame
    normals: np.ndarray       # (N, 3) unit
    drawn: dict[str, np.ndarray]   # the drawn joint values (mm, rad)
    draws: int                # draws made (accepted + rejected)


def sample_targets(machine: Machine, n: int, seed: int = 0, shrink: float = SHRINK) -> Targets:
    """``n`` reachable targets from joint values drawn inside the shrunk limits (see module doc;
    :func:`drillrivet.workspace.sample_targets`)."""
    if n < 1:
        raise DrillrivetError(f"samples must be at least 1, got {n}")
    stats: dict = {}
    P, O, q = workspace_targets(machine, n, np.random.default_rng(seed), shrink=shrink, stats=stats)
    return Targets(P, O, {j: q[j] for j in SAMPLED_JOINTS}, stats["draws"])


def _diff(axis: str, drake: float, cf: float) -> float:
    d = drake - cf
    if axis in ROTARY:
        d = (d + 180.0) % 360.0 - 180.0
    return d


@dataclass
class CaseResult:
    """One case: per-solve differences to the closed form, branches, failures, times."""

    name: str
    description: str
    solves: int = 0
    failures: int = 0
    failure_reasons: list[str] = field(default_factory=list)
    diffs: dict[str, list[float]] = field(default_factory=lambda: {a: [] for a in AXES})
    branch_requested: list[int] = field(default_factory=list)
    branch_found: list[int] = field(default_factory=list)
    times_s: list[float] = field(default_factory=list)
    solver_times_s: list[float] = field(default_factory=list)
    unmatched: int = 0        # zero-start: accepted, but on a branch the closed form rejects

    def add(self, sol: dik.DrakeSolution, cf_axes: Mapping[str, float] | None, requested: int | None):
        self.solves += 1
        self.times_s.append(sol.time_s)
        self.solver_times_s.append(sol.solve_time_s)
        if not sol.success:
            self.failures += 1
            if len(self.failure_reasons) < 5:
                self.failure_reasons.append(sol.reason)
            return
        self.branch_found.append(sol.branch)
        self.branch_requested.append(requested if requested is not None else sol.branch)
        if cf_axes is None:
            self.unmatched += 1
            return
        for a in AXES:
            self.diffs[a].append(abs(_diff(a, sol.axes[a], cf_axes[a])))

    def summary(self) -> dict:
        n_cmp = len(self.diffs[AXES[0]])
        agree = sum(r == f for r, f in zip(self.branch_requested, self.branch_found))
        return {
            "description": self.description,
            "solves": self.solves,
            "failures": self.failures,
            "failure_reasons": self.failure_reasons,
            "compared": n_cmp,
            "max_abs_diff": {a: (max(v) if v else None) for a, v in self.diffs.items()},
            "median_abs_diff": {a: (float(np.median(v)) if v else None) for a, v in self.diffs.items()},
            "branches_requested": {f"{b:+d}": self.branch_requested.count(b) for b in (1, -1)},
            "branches_found": {f"{b:+d}": self.branch_found.count(b) for b in (1, -1)},
            "branch_agreement": agree,
            "unmatched_branch": self.unmatched,
            "median_time_s": float(np.median(self.times_s)) if self.times_s else None,
            "median_solver_time_s": float(np.median(self.solver_times_s)) if self.solver_times_s else None,
        }


@dataclass
class CrosscheckReport:
    samples: int
    seed: int
    draws: int
    cases: dict[str, CaseResult]
    closed_form_times_s: list[float]
    multistart: dict
    machine: str

    @property
    def failures(self) -> int:
        return sum(c.failures for c in self.cases.values())

    def max_abs_diff(self) -> dict[str, float | None]:
        out = {}
        for a in AXES:
            vals = [max(c.diffs[a]) for c in self.cases.values() if c.diffs[a]]
            out[a] = max(vals) if vals else None
        return out

    def median_abs_diff(self) -> dict[str, float | None]:
        out = {}
        for a in AXES:
            vals = [v for c in self.cases.values() for v in c.diffs[a]]
            out[a] = float(np.median(vals)) if vals else None
        return out

    def within_tolerance(self) -> bool:
        for a, v in self.max_abs_diff().items():
            if v is None or v > (TOL_DEG if a in ROTARY else TOL_MM):
                return False
        return True

    def branches_exercised(self) -> dict[str, int]:
        out = {"+1": 0, "-1": 0}
        for c in self.cases.values():
            for b in c.branch_found:
                out[f"{b:+d}"] += 1
        return out

    @property
    def ok(self) -> bool:
        return self.failures == 0 and self.within_tolerance()

    def as_dict(self) -> dict:
        serial = self.cases.get("serial")
        return {
            "samples": self.samples,
            "seed": self.seed,
            "machine": self.machine,
            "solver": dik.SOLVER_NAME,
            "tolerances": dict(dik.TOLERANCES),
            "acceptance": {"position_mm": dik.POSITION_TOL_MM, "angle_rad": dik.ANGLE_TOL_RAD},
            "comparison_tolerance": {"mm": TOL_MM, "deg": TOL_DEG},
            "failures": self.failures,
            "within_tolerance": self.within_tolerance(),
            "ok": self.ok,
            "max_abs_diff": self.max_abs_diff(),
            "median_abs_diff": self.median_abs_diff(),
            "branches_exercised": self.branches_exercised(),
            "median_time_s": {
                "closed_form": float(np.median(self.closed_form_times_s)),
                "drake": serial.summary()["median_time_s"] if serial else None,
                "drake_solver_only": serial.summary()["median_solver_time_s"] if serial else None,
                **{f"drake_{k}": c.summary()["median_time_s"] for k, c in self.cases.items()
                   if k != "serial"},
            },
            "draws": self.draws,
            "cases": {k: c.summary() for k, c in self.cases.items()},
            "multistart": self.multistart,
            "sampling": {"joints": list(SAMPLED_JOINTS), "shrink": SHRINK,
                         "perturbation": {"mm": PERTURB_MM, "deg": PERTURB_DEG}},
        }


def _feasible_branches(sol) -> dict[int, dict[str, float]]:
    return {b.branch: b.axes for b in sol.branches if b.feasible}


def crosscheck(samples: int = 200, seed: int = 0, machine: Machine | None = None,
               cases: tuple[str, ...] = CASES, multistart: bool = True,
               progress=None) -> CrosscheckReport:
    """Solve ``samples`` seeded targets with the closed form and with Drake (see module doc)."""
    machine = machine or default_machine()
    unknown = [c for c in cases if c not in CASES]
    if unknown:
        raise DrillrivetError(f"unknown cases {unknown} (known: {', '.join(CASES)})")
    targets = sample_targets(machine, samples, seed)
    wide = wide_limits(machine) if ("wide" in cases or multistart) else None
    plants = {}
    if "serial" in cases or "zero-start" in cases:
        plants["serial"] = dik.machine_plant(machine, "serial")
    if "pogo" in cases:
        plants["pogo"] = dik.machine_plant(machine, "pogo")
    if wide is not None:
        plants["wide"] = dik.machine_plant(wide, "serial")
    descr = {
        "serial": "serial bracket, description limits, from each feasible closed-form branch perturbed",
        "pogo": "closed-chain POGO bracket, description limits, from each feasible branch perturbed",
        "wide": "serial bracket, wide limits (both branches feasible), from each branch perturbed",
        "zero-start": "serial bracket, description limits, from the zero pose (no closed-form input)",
    }
    results = {c: CaseResult(c, descr[c]) for c in cases}
    rng = np.random.default_rng([seed, 1])
    cf_times = []
    ms = {"starts": MULTISTART, "targets": 0, "found_all": 0, "found_none": 0,
          "found": {"+1": 0, "-1": 0}, "feasible": {"+1": 0, "-1": 0}, "mismatch": 0}
    it = range(samples)
    if progress is not None:
        it = progress(it)
    for i in it:
        P, n = targets.points[i], targets.normals[i]
        t0 = time.perf_counter()
        cf = closed_form_solve(P, n, machine)
        cf_times.append(time.perf_counter() - t0)
        feas = _feasible_branches(cf)
        for case in ("serial", "pogo"):
            if case in cases:
                mp = plants[case]
                for b, axes in feas.items():
                    guess = dik.guess_from_axes(axes, degrees=True)
                    q0 = dik.perturbed_q(mp, guess, rng, PERTURB_MM, PERTURB_DEG)
                    results[case].add(dik.solve_ik(P, n, plant=mp, guess_q=q0), axes, b)
        if "zero-start" in cases:
            sol = dik.solve_ik(P, n, plant=plants["serial"], guess_q=plants["serial"].positions({}))
            results["zero-start"].add(sol, feas.get(sol.branch), None)
        if wide is not None:
            cfw = closed_form_solve(P, n, wide)
            feas_w = _feasible_branches(cfw)
            if "wide" in cases:
                mp = plants["wide"]
                for b, axes in feas_w.items():
                    guess = dik.guess_from_axes(axes, degrees=True)
                    q0 = dik.perturbed_q(mp, guess, rng, PERTURB_MM, PERTURB_DEG)
                    results["wide"].add(dik.solve_ik(P, n, plant=mp, guess_q=q0), axes, b)
            if multistart:
                bs = dik.solve_branches(P, n, starts=MULTISTART, seed=seed * 100003 + i,
                                        plant=plants["wide"])
                ms["targets"] += 1
                for b in feas_w:
                    ms["feasible"][f"{b:+d}"] += 1
                for b, s in bs.found.items():
                    ms["found"][f"{b:+d}"] += 1
                    ref = feas_w.get(b)
                    if ref is None or any(abs(_diff(a, s.axes[a], ref[a])) >
                                          (TOL_DEG if a in ROTARY else TOL_MM) for a in AXES):
                        ms["mismatch"] += 1
                ms["found_all"] += set(bs.found) == set(feas_w)
                ms["found_none"] += bs.none_found
    return CrosscheckReport(samples, seed, targets.draws, results, cf_times, ms if multistart else {},
                            machine.name)
