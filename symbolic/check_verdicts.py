"""Verdicts: holds (symbolic or numeric), holds on a subset, fails with the largest
difference, a counterexample and a diagnosis."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from drillrivet.symbolic.check_diagnosis import compared, diagnose
from drillrivet.symbolic.check_eval import BoundFormula, angle_diff, env_at, fmt_expr, numeric
from drillrivet.symbolic.check_parse import TOL
from drillrivet.symbolic.check_printed import Formula
from drillrivet.symbolic.check_proof import symbolic_holds
from drillrivet.symbolic.check_targets import Targets

__all__ = ["FormulaResult", "CheckResult", "HALF_SPACES", "check_one"]


@dataclass
class FormulaResult:
    formula: Formula
    verdict: str                      # 'holds' | 'holds on a subset' | 'fails'
    max_abs_diff: float | None
    counterexample: dict | None = None
    diagnosis: str | None = None
    method: str | None = None         # 'symbolic' | 'numeric' (for holds)
    subset: str | None = None
    unit: str = "mm"
    example_diff: float | None = None
    example: tuple[float, float] | None = None   # (printed, derived) at the machine's example
    reference: str | None = None      # the derived formula (the correction)
    samples: int = 0

    def as_dict(self) -> dict:
        f = self.formula
        finite = self.max_abs_diff is not None and math.isfinite(self.max_abs_diff)
        d = {"id": f.id, ("axis" if f.axis else "output"): f.target, "verdict": self.verdict,
             "max_abs_diff": self.max_abs_diff if finite else None, "counterexample": self.counterexample,
             "diagnosis": self.diagnosis, "method": self.method, "subset": self.subset,
             "unit": self.unit, "branch": list(f.branches), "example_diff": self.example_diff,
             "example": [x if math.isfinite(x) else None for x in self.example] if self.example else None,
             "printed": f.printed, "reference": self.reference}
        return d


@dataclass
class CheckResult:
    machine: str
    results: list[FormulaResult]
    text_errata: list = field(default_factory=list)
    source: str | None = None
    title: str | None = None
    samples: int = 0
    has_example: bool = False

    @property
    def exit_code(self) -> int:
        """0 when every formula holds, 3 otherwise."""
        return 0 if all(r.verdict == "holds" for r in self.results) else 3

    def as_dict(self) -> dict:
        return {"machine": self.machine, "source": self.source,
                "formulas": [r.as_dict() for r in self.results]}


HALF_SPACES = [(k, sgn) for k in ("dx", "dy", "dz") for sgn in (1, -1)]


def check_one(b: BoundFormula, targets: Targets, cache: dict, symbolic: bool) -> FormulaResult:
    f, cm = b.f, b.cm
    num = numeric(cm)
    n = len(targets)
    unit = "rad" if b.angle else ("1" if f.output and "axis" in f.output else "mm")
    per: dict[int, dict] = {}
    for s in f.branches:
        env = env_at(targets, num, s, cache)
        P, T = b.printed(env, n), b.reference(env, num)
        d = angle_diff(P, T, b.angle)
        bad = ~np.isfinite(d) | (np.abs(np.nan_to_num(d, nan=np.inf)) > TOL)
        per[s] = {"env": env, "P": P, "T": T, "d": d, "bad": bad}
    ex = np.nonzero(targets.kind == "example")[0]
    s0 = f.branches[0]
    example_diff = float(np.abs(per[s0]["d"][ex[0]])) if len(ex) else None
    example = (float(per[s0]["P"][ex[0]]), float(per[s0]["T"][ex[0]])) if len(ex) else None
    holds = {s: not r["bad"].any() for s, r in per.items()}
    reference = fmt_expr(sp.expand(compared(b, s0, per[s0]["env"])[1]))
    res = FormulaResult(f, "fails", None, unit=unit, example_diff=example_diff, example=example,
                        reference=reference,
                        samples=int(np.sum(targets.kind == "reachable")))
    reach = targets.kind != "sphere"
    pool = reach if any(r["bad"][reach].any() for r in per.values()) else np.ones(n, bool)
    finite = [np.abs(r["d"][pool & np.isfinite(r["d"])]) for r in per.values()]
    res.max_abs_diff = float(max((x.max() for x in finite if len(x)), default=float("nan")))
    if all(holds.values()):
        res.verdict = "holds"
        res.method = "symbolic" if symbolic and symbolic_holds(b) else "numeric"
        return res
    if any(holds.values()):
        good = [s for s, h in holds.items() if h]
        res.verdict, res.subset = "holds on a subset", f"branch {good[0]:+d} only"
        s_bad = [s for s, h in holds.items() if not h][0]
        res.diagnosis = f"on branch {s_bad:+d}: " + (diagnose(b, targets, per[s_bad], s_bad, cache) or "no class applies")
        res.counterexample = _counterexample(targets, per[s_bad], s_bad, b.angle)
        return res
    s = s0
    r = per[s]
    for k, sgn in HALF_SPACES:
        mask = targets.values[k] * sgn > 0
        if mask.sum() >= 50 and not r["bad"][mask].any():
            res.verdict = "holds on a subset"
            res.subset = f"{k} {'>' if sgn > 0 else '<'} 0 (branch {s:+d})"
            res.counterexample = _counterexample(targets, r, s, b.angle)
            res.diagnosis = f"fails where {k} {'<' if sgn > 0 else '>'} 0"
            return res
    if not r["bad"][reach].any():
        res.verdict, res.subset = "holds on a subset", "the reachable targets only"
        res.counterexample = _counterexample(targets, r, s, b.angle)
        res.diagnosis = "fails for normals outside the reachable workspace"
        return res
    res.counterexample = _counterexample(targets, r, s, b.angle)
    diags = []
    for s in f.branches:
        if per[s]["bad"].any():
            dg = diagnose(b, targets, per[s], s, cache)
            if dg:
                diags.append(dg if len(f.branches) == 1 else f"branch {s:+d}: {dg}")
    res.diagnosis = "; ".join(diags) or None
    return res


def _counterexample(targets: Targets, r: dict, s: int, angle: bool) -> dict:
    d = np.abs(np.nan_to_num(r["d"], nan=np.inf))
    reach = targets.kind != "sphere"
    pool = np.nonzero(reach & (d > TOL))[0]
    if not len(pool):
        pool = np.nonzero(d > TOL)[0]
    i = int(pool[np.argmax(d[pool])]) if np.isfinite(d[pool]).any() else int(pool[0])
    v = targets.values

    def num(x):
        x = float(x)
        return x if math.isfinite(x) else None
    return {"point": [num(v[k][i]) for k in ("px", "py", "pz")],
            "normal": [num(v[k][i]) for k in ("dx", "dy", "dz")],
            "branch": s, "kind": str(targets.kind[i]), "printed": num(r["P"][i]),
            "derived": num(r["T"][i]), "diff": num(r["d"][i])}
