"""Seeded sample targets: reachable ones, normals over the whole sphere, the machine's example."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drillrivet.foundation.errors import FormulaError
from drillrivet.symbolic.check_eval import Numeric, numeric
from drillrivet.symbolic.check_model import CheckModel
from drillrivet.symbolic.check_parse import TARGET

__all__ = ["Targets", "sample_targets"]


@dataclass
class Targets:
    """Sample targets: ``reachable`` ones (within every limit on branch +1), ``sphere`` ones
    (normals over the whole sphere) and the machine's example (last, if any)."""

    values: dict[str, np.ndarray]
    kind: np.ndarray                  # 'reachable' | 'sphere' | 'example'
    #: the generating joint values of FK-image targets (a robot's), if known
    joints: dict[str, np.ndarray] | None = None

    def __len__(self) -> int:
        return len(self.kind)


def sample_targets(cm: CheckModel, samples: int = 1000, seed: int = 0) -> Targets:
    """Seeded targets: forward model of uniform joint values within the limits, kept where every
    derived axis is within its limits (reachable), then as many with uniform unit normals."""
    rng = np.random.default_rng(seed)
    num = numeric(cm)
    got: list[dict[str, np.ndarray]] = []
    have = 0
    for _ in range(200):
        m = max(4 * (samples - have), 256)
        q = {}
        for j in cm.independent:
            lo, hi = cm.limits[j]
            c, r = (lo + hi) / 2, (hi - lo) / 2 * 0.98
            q[j] = rng.uniform(c - r, c + r, m)
        t = {k: num.output(f"tool_{'point' if k[0] == 'p' else 'axis'}.{k[1]}", q) for k in TARGET}
        ax = num.derived(t, 1)
        ok = np.ones(m, bool)
        for a, (lo, hi) in cm.limits.items():
            ok &= np.isfinite(ax[a]) & (ax[a] >= lo - 1e-9) & (ax[a] <= hi + 1e-9)
        ok &= _round_trip_ok(num, t)
        got.append({k: v[ok] for k, v in t.items()})
        have += int(ok.sum())
        if have >= samples:
            break
    else:
        raise FormulaError("targets", f"only {have} of {samples} drawn poses were reachable")
    reach = {k: np.concatenate([g[k] for g in got])[:samples] for k in TARGET}
    # normals over the sphere, points in the box of the reachable ones
    sph: dict[str, list] = {k: [] for k in TARGET}
    have = 0
    while have < samples:
        m = 2 * samples
        n = rng.normal(size=(m, 3))
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        t = {k: rng.uniform(reach[k].min() - 100, reach[k].max() + 100, m) for k in ("px", "py", "pz")}
        t.update(dx=n[:, 0], dy=n[:, 1], dz=n[:, 2])
        ok = _round_trip_ok(num, t) & _round_trip_ok(num, t, -1)
        for k in TARGET:
            sph[k].append(t[k][ok])
        have += int(ok.sum())
    values = {k: np.concatenate([reach[k], np.concatenate(sph[k])[:samples]]) for k in TARGET}
    kind = np.array(["reachable"] * samples + ["sphere"] * samples, dtype=object)
    if cm.example is not None:
        P, O = cm.example
        for k, v in zip(TARGET, (*P, *O)):
            values[k] = np.append(values[k], v)
        kind = np.append(kind, "example")
    return Targets(values, kind)


def _round_trip_ok(num: Numeric, t, s: int = 1, tol: float = 1e-10, margin: float = 0.05) -> np.ndarray:
    """Targets the derivation solves well: FK(IK) = target, and not within ``margin`` (relative
    change under a 1e-6 perturbation of the normal) of a singular direction."""
    ax = num.derived(t, s)
    ok = np.ones(len(t["px"]), bool)
    for k in TARGET:
        back = num.output(f"tool_{'point' if k[0] == 'p' else 'axis'}.{k[1]}", ax)
        ok &= np.isfinite(back) & (np.abs(back - t[k]) <= tol * max(1.0, float(np.nanmax(np.abs(t[k])))))
    eps = 1e-6
    t2 = dict(t)
    t2["dx"] = t["dx"] + eps
    ax2 = num.derived(t2, s)
    for a in num.cm.rotary:
        ok &= np.abs(ax2[a] - ax[a]) <= eps / margin
    return ok
