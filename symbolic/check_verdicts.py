"""Verdicts: holds (symbolic or numeric), holds on a subset, fails with the largest
difference, a counterexample and a diagnosis."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from drillrivet.symbolic.check_diagnosis import compared, diagnose
from drillrivet.symbolic.check_eval import BoundFormula, angle_diff, branch_text, env_at, fmt_expr, numeric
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
    branches: tuple = ()              # the branches checked (a robot's sign tuples)

    def as_dict(self) -> dict:
        f = self.formula
        finite = self.max_abs_diff is not None and math.isfinite(self.max_abs_diff)
        d = {"id": f.id, ("axis" if f.axis else "output"): f.target, "verdict": self.verdict,
             "max_abs_diff": self.max_abs_diff if finite else None, "counterexample": self.counterexample,
             "diagnosis": self.diagnosis, "method": self.method, "subset": self.subset,
             "unit": self.unit,
             "branch": [list(s) if isinstance(s, tuple) else s for s in (self.branches or f.branches)], "example_diff": self.example_diff,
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
    kind: str = "machine"             # 'machine' | 'robot'

    @property
    def exit_code(self) -> int:
        """0 when every formula holds, 3 otherwise."""
        return 0 if all(r.verdict == "holds" for r in self.results) else 3

    def as_dict(self) -> dict:
        out = {"machine": self.machine, "source": self.source,
               "formulas": [r.as_dict() for r in self.results]}
        if self.kind != "machine":
            out["kind"] = self.kind
        return out


HALF_SPACES = [(k, sgn) for k in ("dx", "dy", "dz") for sgn in (1, -1)]


def check_one(b: BoundFormula, targets: Targets, cache: dict, symbolic: bool) -> FormulaResult:
    f, cm = b.f, b.cm
    num = numeric(cm)
    n = len(targets)
    unit_free = f.output and ("axis" in f.output or (cm.kind == "robot" and f.output[0] == "R"))
    unit = "rad" if b.angle else ("1" if unit_free else "mm")
    per: dict = {}
    for s in b.branches:
        env = env_at(targets, num, s, cache)
        P, T = b.printed(env, n), b.reference(env, num)
        d = angle_diff(P, T, b.angle)
        bad = ~np.isfinite(d) | (np.abs(np.nan_to_num(d, nan=np.inf)) > TOL)
        per[s] = {"env": env, "P": P, "T": T, "d": d, "bad": bad}
    ex = np.nonzero(targets.kind == "example")[0]
    s0 = b.branches[0]
    example_diff = float(np.abs(per[s0]["d"][ex[0]])) if len(ex) else None
    example = (float(per[s0]["P"][ex[0]]), float(per[s0]["T"][ex[0]])) if len(ex) else None
    holds = {s: not r["bad"].any() for s, r in per.items()}
    if cm.kind == "robot":       # the derivation's step (its program's terms are not the paper's)
        reference = (cm.references or {}).get(f.axis) if f.axis else "the forward kinematics (PoE)"
    else:
        reference = fmt_expr(sp.expand(compared(b, s0, per[s0]["env"])[1]))
    res = FormulaResult(f, "fails", None, unit=unit, example_diff=example_diff, example=example,
                        reference=reference,
                        samples=int(np.sum(targets.kind == "reachable")), branches=b.branches)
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
        res.verdict = "holds on a subset"
        res.subset = f"branch{'es' if len(good) > 1 else ''} {', '.join(map(branch_text, good))} only"
        s_bad = [s for s, h in holds.items() if not h][0]
        res.diagnosis = (f"on branch {branch_text(s_bad)}: "
                         + (diagnose(b, targets, per[s_bad], s_bad, cache) or "no class applies"))
        res.counterexample = _counterexample(targets, per[s_bad], s_bad, b.angle)
        return res
    s = s0
    r = per[s]
    for k, sgn in (HALF_SPACES if cm.kind == "machine" else ()):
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
    diags: dict[str, list] = {}       # diagnosis -> the branches it is found on
    for s in b.branches:
        if per[s]["bad"].any():
            dg = diagnose(b, targets, per[s], s, cache)
            if dg:
                diags.setdefault(dg, []).append(s)
    if len(diags) == 1 and len(next(iter(diags.values()))) == len(b.branches):
        res.diagnosis = next(iter(diags))         # the same on every branch checked
    else:
        res.diagnosis = "; ".join(f"branch {', '.join(map(branch_text, ss))}: {dg}"
                                  for dg, ss in diags.items()) or None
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
    out = {"branch": list(s) if isinstance(s, tuple) else s, "kind": str(targets.kind[i]),
           "printed": num(r["P"][i]), "derived": num(r["T"][i]), "diff": num(r["d"][i])}
    if "px" in v:
        out.update(point=[num(v[k][i]) for k in ("px", "py", "pz")],
                   normal=[num(v[k][i]) for k in ("dx", "dy", "dz")])
    else:                       # a robot: the pose, and the joint values it is the FK image of
        out.update(position=[num(v[k][i]) for k in ("tx", "ty", "tz")],
                   rotation=[[num(v[f"R{a}{c}"][i]) for c in range(3)] for a in range(3)])
    if targets.joints is not None:
        out["joints_deg"] = {j: num(math.degrees(q[i])) for j, q in targets.joints.items()}
    return out
