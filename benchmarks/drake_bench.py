"""Drake InverseKinematics per solve (SNOPT, the cross-check's tolerances), warm and cold,
beside the closed form on the same targets, with the accuracy of each."""

from __future__ import annotations

import statistics
import time

import numpy as np

from benchmarks.common import Timing


def ik_vs_drake(n: int, seed: int = 11) -> dict:
    from drillrivet import solve
    from drillrivet.runtime.fk import forward
    from drillrivet.models.machine import load_machine
    from drillrivet.optimization import ik_program as dik
    from drillrivet.application.workspace import sample_targets

    m = load_machine()
    P, O, _ = sample_targets(m, n, np.random.default_rng(seed))
    mp = dik.machine_plant(m, "serial")
    rng = np.random.default_rng(seed + 1)
    cf_t, warm_t, cold_t = [], [], []
    cf_err, warm_err, cold_err = [], [], []
    failures = {"warm": 0, "cold": 0}
    for p, o in zip(P, O):
        t = time.perf_counter()
        sol = solve(p, o, m)
        cf_t.append(time.perf_counter() - t)
        pose = forward(m, {j: sol.q[j] for j in m.joints})
        cf_err.append(max(np.max(np.abs(pose.point[0] - p)), np.max(np.abs(pose.upper_tip - pose.lower_tip))))
        # warm: from the closed form's branch, every joint perturbed (as in the cross-check)
        guess = {j: sol.q[j] + (rng.uniform(-1, 1) * (np.radians(5) if m.joints[j].revolute else 50.0))
                 for j in m.joints}
        for name, g, times, errs in (("warm", guess, warm_t, warm_err), ("cold", {}, cold_t, cold_err)):
            d = dik.solve_ik(p, o, m, guess=g, plant=mp)
            times.append(d.time_s)
            if not d.success:
                failures[name] += 1
                continue
            errs.append(max(d.residuals.as_dict()[k] for k in d.residuals.as_dict() if k.endswith("_mm")))

    def tm(v):
        return Timing(statistics.median(v), min(v), max(v), len(v))

    return {"closed_form": tm(cf_t), "warm": tm(warm_t), "cold": tm(cold_t),
            "accuracy_mm": {"closed_form": max(cf_err), "warm": max(warm_err) if warm_err else None,
                            "cold": max(cold_err) if cold_err else None},
            "failures": failures, "n": n}
