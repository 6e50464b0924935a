"""The closed form against Drake's InverseKinematics, for any machine (application layer).

This is the one place that imports both methods: the closed-form runtime (``drillrivet.solve``)
and the independent Drake side (``drillrivet.optimization``), which knows no closed form.

Sampling (:func:`drillrivet.optimization.targets.sample_targets`). The joints of the main task
are drawn uniformly from the description's limits shrunk to ``SHRINK`` of each range about its
centre (``numpy.random.default_rng(seed)``); the target is the Drake plant's forward kinematics
of that pose (the tool point and tool axis in the work frame). Draws with a dependent axis (the
opposed tool's joints, the support columns) outside its limits are redrawn. So every target is
reachable, and neither method chose it.

Cases, each over the same targets (:func:`crosscheck`):

``serial``      serial work chain, description limits, started from each feasible closed-form
                branch with every coordinate perturbed (uniform +-``PERTURB_MM`` /
                +-``PERTURB_DEG``, clipped to the limits);
``pogo``        (machines with support columns) the same with the closed-chain plant (column
                heights read from the column joints of the plant, not computed);
``wide``        serial, on a copy of the machine with wide limits
                (:func:`drillrivet.application.workspace.wide_limits`), where
                both branches of the closed form are feasible: each is solved from its own
                perturbed guess;
``zero-start``  serial, description limits, started from the zero pose (no closed-form input at
                all); where SNOPT ends in a local minimum there (a joint on its limit, the tool
                off the target: it happens on the table-table machines), restarted from seeded
                random poses inside the limits, at most ``MULTISTART`` starts in all (the
                restarts are counted and reported); the branch Drake lands on is compared with
                the closed form's;
``multistart``  wide limits, :func:`drillrivet.optimization.ik_starts.solve_branches` with
                ``MULTISTART`` starts (zero pose, then random poses): which of the closed
                form's feasible branches it finds on its own (reported, not a failure).

A Drake solution's branch is the closed-form branch nearest to it (largest axis difference,
rotary differences wrapped to +-180 deg); it *agrees* if that difference is within
``TOL_MM`` / ``TOL_DEG``. A *failure* is a solve of the first four cases that Drake does not
accept (solver success and every condition met by forward kinematics, see
``optimization.ik_program``), or a target the closed form finds no feasible branch for.
Differences are Drake minus closed form per axis (mm, degrees).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from drillrivet.foundation.errors import DrillrivetError
from drillrivet.application.workspace import wide_limits

__all__ = ["CASES", "SHRINK", "PERTURB_MM", "PERTURB_DEG", "TOL_MM", "TOL_DEG", "MULTISTART",
           "wide_limits", "closed_form_branches", "crosscheck", "CaseResult", "CrosscheckReport",
           "formulations", "table2_report", "table2_methods"]

SHRINK = 0.8
PERTURB_MM = 50.0
PERTURB_DEG = 5.0
TOL_MM = 1e-6
TOL_DEG = 1e-6
MULTISTART = 8
CASES = ("serial", "pogo", "wide", "zero-start")


def closed_form_branches(P, n, machine) -> dict[int, dict]:
    """Closed-form branches of one target: label -> {'feasible', 'axes' (mm, deg), 'values' (mm,
    rad)}; {} if the closed form rejects every branch."""
    from drillrivet import solve

    try:
        sol = solve(P, n, machine=machine)
    except DrillrivetError:
        return {}
    out = {}
    for b in sol.branches:
        out[b.branch] = {"feasible": bool(b.feasible), "axes": dict(b.axes),
                         "values": _joint_values(machine, b.axes)}
    return out


def _joint_values(machine, axes: Mapping[str, float]) -> dict[str, float]:
    """The joints among reported axes, in mm / rad (an unreported joint is left out: 0 in a guess)."""
    return {k: (float(np.radians(v)) if machine.is_rotary(k) else float(v)) for k, v in axes.items()
            if k in machine.joints}


def _diff(rotary: bool, drake: float, cf: float) -> float:
    d = drake - cf
    if rotary:
        d = (d + 180.0) % 360.0 - 180.0
    return d


def _max_diff(machine, a: Mapping[str, float], b: Mapping[str, float]) -> float:
    return max(abs(_diff(machine.is_rotary(k), a[k], b[k])) for k in machine.axes)


def _within(machine, a, b) -> bool:
    return all(abs(_diff(machine.is_rotary(k), a[k], b[k])) <= (TOL_DEG if machine.is_rotary(k) else TOL_MM)
               for k in machine.axes)


def _nearest(machine, axes: Mapping[str, float], branches: Mapping[int, dict]) -> int | None:
    if not branches:
        return None
    return min(branches, key=lambda b: _max_diff(machine, axes, branches[b]["axes"]))


@dataclass
class CaseResult:
    """One case: per-solve differences to the closed form, branches, failures, times."""

    name: str
    description: str
    axes: tuple[str, ...]
    solves: int = 0
    failures: int = 0
    failure_reasons: list[str] = field(default_factory=list)
    diffs: dict[str, list[float]] = field(default_factory=dict)
    branch_requested: list[int] = field(default_factory=list)
    branch_found: list[int] = field(default_factory=list)
    times_s: list[float] = field(default_factory=list)
    solver_times_s: list[float] = field(default_factory=list)
    unmatched: int = 0        # zero-start: accepted, but on a branch the closed form rejects
    restarted: int = 0        # zero-start: targets that needed restarts from random poses

    def __post_init__(self):
        self.diffs = {a: [] for a in self.axes}

    def fail(self, reason: str) -> None:
        self.failures += 1
        if len(self.failure_reasons) < 5:
            self.failure_reasons.append(reason)

    def add(self, machine, sol, branches: Mapping[int, dict], requested: int | None):
        """Record a Drake solve against the closed form's branches (all, feasible or not)."""
        self.solves += 1
        self.times_s.append(sol.time_s)
        self.solver_times_s.append(sol.solve_time_s)
        if not sol.success:
            self.fail(sol.reason)
            return
        found = _nearest(machine, sol.axes, branches)
        self.branch_found.append(found)
        self.branch_requested.append(requested if requested is not None else found)
        ref = branches.get(found)
        if ref is None or not ref["feasible"]:
            self.unmatched += 1
            return
        for a in self.axes:
            self.diffs[a].append(abs(_diff(machine.is_rotary(a), sol.axes[a], ref["axes"][a])))

    def summary(self) -> dict:
        n_cmp = len(self.diffs[self.axes[0]]) if self.axes else 0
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
            "restarted": self.restarted,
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
    axes: tuple[str, ...]
    rotary: tuple[str, ...]
    closed_form_failures: int = 0
    near_singular_redrawn: int = 0
    limits_redrawn: int = 0

    @property
    def failures(self) -> int:
        return sum(c.failures for c in self.cases.values()) + self.closed_form_failures

    def max_abs_diff(self) -> dict[str, float | None]:
        out = {}
        for a in self.axes:
            vals = [max(c.diffs[a]) for c in self.cases.values() if c.diffs[a]]
            out[a] = max(vals) if vals else None
        return out

    def median_abs_diff(self) -> dict[str, float | None]:
        out = {}
        for a in self.axes:
            vals = [v for c in self.cases.values() for v in c.diffs[a]]
            out[a] = float(np.median(vals)) if vals else None
        return out

    def within_tolerance(self) -> bool:
        for a, v in self.max_abs_diff().items():
            if v is None or v > (TOL_DEG if a in self.rotary else TOL_MM):
                return False
        return True

    def branches_exercised(self) -> dict[str, int]:
        out = {"+1": 0, "-1": 0}
        for c in self.cases.values():
            for b in c.branch_found:
                if b in (1, -1):
                    out[f"{b:+d}"] += 1
        return out

    @property
    def ok(self) -> bool:
        return self.failures == 0 and self.within_tolerance()

    def as_dict(self) -> dict:
        from drillrivet.optimization import ik_program as dik

        serial = self.cases.get("serial")
        return {
            "samples": self.samples,
            "seed": self.seed,
            "machine": self.machine,
            "axes": list(self.axes),
            "solver": dik.SOLVER_NAME,
            "tolerances": dict(dik.TOLERANCES),
            "acceptance": {"position_mm": dik.POSITION_TOL_MM, "angle_rad": dik.ANGLE_TOL_RAD},
            "comparison_tolerance": {"mm": TOL_MM, "deg": TOL_DEG},
            "failures": self.failures,
            "closed_form_failures": self.closed_form_failures,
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
            "sampling": {"joints": "tool and work chains", "shrink": SHRINK,
                         "redrawn": {"near_singular": self.near_singular_redrawn,
                                     "dependent_outside_limits": self.limits_redrawn},
                         "perturbation": {"mm": PERTURB_MM, "deg": PERTURB_DEG}},
        }


_DESCR = {
    "serial": "serial bracket, description limits, from each feasible closed-form branch perturbed",
    "pogo": "closed-chain POGO bracket, description limits, from each feasible branch perturbed",
    "wide": "serial bracket, wide limits (both branches feasible), from each branch perturbed",
    "zero-start": "serial bracket, description limits, from the zero pose (no closed-form input)",
}


def crosscheck(samples: int = 200, seed: int = 0, machine=None, *, cases: tuple[str, ...] = CASES,
               multistart: bool = True, progress=None) -> CrosscheckReport:
    """Solve ``samples`` seeded targets with the closed form and with Drake (see module doc).

    ``machine``: a Machine, a file, a shipped machine's name, or None (seed 000's). The
    ``pogo`` case runs only for a machine with support columns.
    """
    from drillrivet.models.machine import resolve_machine
    from drillrivet.optimization import ik_program as dik, ik_starts
    from drillrivet.optimization.targets import sample_targets

    machine = resolve_machine(machine)
    unknown = [c for c in cases if c not in CASES]
    if unknown:
        raise DrillrivetError(f"unknown cases {unknown} (known: {', '.join(CASES)})")
    if not machine.columns:
        cases = tuple(c for c in cases if c != "pogo")
    targets = sample_targets(machine, samples, seed, shrink=SHRINK)
    wide = wide_limits(machine) if ("wide" in cases or multistart) else None
    plants = {}
    if "serial" in cases or "zero-start" in cases:
        plants["serial"] = dik.machine_plant(machine, "serial")
    if "pogo" in cases:
        plants["pogo"] = dik.machine_plant(machine, "pogo")
    if wide is not None:
        plants["wide"] = dik.machine_plant(wide, "serial")
    axes = tuple(machine.axes)
    results = {c: CaseResult(c, _DESCR[c], axes) for c in cases}
    rng = np.random.default_rng([seed, 1])
    cf_times = []
    cf_fail = 0
    ms = {"starts": MULTISTART, "targets": 0, "found_all": 0, "found_none": 0,
          "found": {"+1": 0, "-1": 0}, "feasible": {"+1": 0, "-1": 0}, "mismatch": 0}
    it = range(samples)
    if progress is not None:
        it = progress(it)
    for i in it:
        P, n = targets.points[i], targets.directions[i]
        t0 = time.perf_counter()
        cf = closed_form_branches(P, n, machine)
        cf_times.append(time.perf_counter() - t0)
        feas = {b: v for b, v in cf.items() if v["feasible"]}
        if not feas:
            cf_fail += 1
        for case in ("serial", "pogo"):
            if case in cases:
                mp = plants[case]
                for b, br in feas.items():
                    q0 = ik_starts.perturbed_q(mp, br["values"], rng, PERTURB_MM, PERTURB_DEG)
                    results[case].add(machine, dik.solve_ik(P, n, plant=mp, guess_q=q0), cf, b)
        if "zero-start" in cases:
            mp = plants["serial"]
            sol = dik.solve_ik(P, n, plant=mp, guess_q=mp.positions({}))
            if not sol.success:
                results["zero-start"].restarted += 1
                r_rng = np.random.default_rng([seed, 2, i])
                for _ in range(MULTISTART - 1):
                    sol = dik.solve_ik(P, n, plant=mp, guess_q=ik_starts.random_q(mp, r_rng))
                    if sol.success:
                        break
            results["zero-start"].add(machine, sol, cf, None)
        if wide is not None:
            cfw = closed_form_branches(P, n, wide)
            feas_w = {b: v for b, v in cfw.items() if v["feasible"]}
            if "wide" in cases:
                mp = plants["wide"]
                for b, br in feas_w.items():
                    q0 = ik_starts.perturbed_q(mp, br["values"], rng, PERTURB_MM, PERTURB_DEG)
                    results["wide"].add(wide, dik.solve_ik(P, n, plant=mp, guess_q=q0), cfw, b)
            if multistart:
                bs = ik_starts.solve_branches(P, n, starts=MULTISTART, seed=seed * 100003 + i,
                                              plant=plants["wide"])
                ms["targets"] += 1
                for b in feas_w:
                    ms["feasible"][f"{b:+d}"] += 1
                got = set()
                for s in bs.found:
                    b = _nearest(wide, s.axes, feas_w)
                    if b is None or not _within(wide, s.axes, feas_w[b]["axes"]):
                        ms["mismatch"] += 1
                        continue
                    if b not in got:
                        got.add(b)
                        ms["found"][f"{b:+d}"] += 1
                ms["found_all"] += got == set(feas_w)
                ms["found_none"] += bs.none_found
    return CrosscheckReport(samples, seed, targets.draws, results, cf_times, ms if multistart else {},
                            machine.name, axes, tuple(a for a in axes if machine.is_rotary(a)), cf_fail,
                            targets.near_singular, targets.rejected)


def formulations(samples: int, seed: int = 0, machine=None) -> dict[str, dict]:
    """The Drake IK formulations compared on seeded targets, each started from the closed
    form's selected solution perturbed (see ``ik_starts.formulation_study``)."""
    from drillrivet import solve
    from drillrivet.models.machine import resolve_machine
    from drillrivet.optimization import ik_starts
    from drillrivet.optimization.targets import sample_targets

    machine = resolve_machine(machine)
    t = sample_targets(machine, samples, seed, shrink=SHRINK)
    refs = []
    for P, n in zip(t.points, t.directions):
        sol = solve(P, n, machine=machine)
        refs.append((P, n, dict(sol.q)))
    return ik_starts.formulation_study(refs, seed=seed, machine=machine)


def table2_methods():
    """The closed form and the numeric forward kinematics, for ``optimization.table2``."""
    from drillrivet.application.api import forward, solve
    from drillrivet.optimization.table2_bounds import Methods
    from drillrivet.runtime.fk import work_from_columns

    def closed_form(P, n, m):
        return dict(solve(P, n, machine=m).q)

    return Methods(closed_form, forward, work_from_columns)


def table2_report(machine=None, example=None):
    """Seed 000's Table 2 beside Drake's forward kinematics of Table 1 and of the closed form
    (``optimization.table2``; the other methods are passed in from here)."""
    from drillrivet.optimization import table2 as t2

    return t2.table2_report(machine, example, methods=table2_methods())
