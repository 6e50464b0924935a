"""One derivation per structure (issue 26): ``python -m benchmarks.structure_bench [--variants N]``.

Twenty calibrated variants of xyzac (A and C turned 1 mrad about seeded random normals): CPU
time of ``derive`` for each, the first paying the structure's derivation and the others only its
instantiation, against the machine-by-machine derivation of the measured path
(``_derive(..., structure=False)``, what ``derive`` did before); the first use (derive + render
+ printed check) and ``drillrivet derive``'s numeric proof; the module's size against the
nominal xyzac's; and the instantiated module's answers against the machine-by-machine one's on
10^4 FK images (both roots), worst difference in mm and rad.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import time

import numpy as np


def _tilt(v, angle, rng):
    v = np.asarray(v, float) / np.linalg.norm(v)
    n = np.cross(v, rng.normal(size=3))
    n /= np.linalg.norm(n)
    K = np.array([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
    return (np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K) @ v


def variants(n: int, mrad: float = 1e-3):
    from drillrivet.models.machine import load_machine
    m0 = load_machine("xyzac")
    out = []
    for seed in range(n):
        rng = np.random.default_rng(1000 + seed)
        joints = dict(m0.joints)
        for j in ("A", "C"):
            joints[j] = dataclasses.replace(joints[j], axis=_tilt(joints[j].axis, mrad, rng))
        out.append(m0.replace(joints=joints, name=f"xyzac-calibrated-{seed}"))
    return out


def _main_exact(v):
    """``chains.exact`` as it was before this branch (nsimplify and sympy's simplify on every
    measured component): to time the measured path of main as it was."""
    import sympy as sp
    from drillrivet.symbolic.chains import _SURDS, MAX_DENOMINATOR, measured
    rational = sp.Matrix([sp.nsimplify(float(x), rational=True) for x in v])
    if all(x.is_Integer for x in rational):
        return rational
    if all(x.q <= MAX_DENOMINATOR for x in rational) and (rational.T * rational)[0] == 1:
        return rational
    surd = sp.Matrix([sp.nsimplify(float(x), _SURDS, tolerance=1e-12) for x in v])
    if sp.simplify((surd.T * surd)[0] - 1) == 0:
        return surd
    return measured(v)


def _cpu(f):
    t = time.process_time()
    r = f()
    return time.process_time() - t, r


def _equality(m, new, old, n=10_000, seed=3):
    from drillrivet.runtime.fk import forward
    from drillrivet.symbolic.codegen import render
    from drillrivet.symbolic.printed_check import load_printed
    rng = np.random.default_rng(seed)
    q = {j: (rng.uniform(-2.5, 2.5, n) if m.joints[j].revolute else rng.uniform(-300, 300, n))
         for j in m.joints if j not in m.locked}
    pose = forward(m, q)
    a, b = load_printed(render(m, new)), load_printed(render(m, old))
    p = m.flat_parameters()
    worst = {"mm": 0.0, "rad": 0.0}
    for s in (1.0, -1.0):
        ra = a.inverse(p, *pose.point.T, *pose.normal.T, s)
        rb = b.inverse(p, *pose.point.T, *pose.normal.T, s)
        for k in new.outputs:
            d = np.asarray(ra[k] - rb[k], float)
            kind = "rad" if m.joints[k].revolute else "mm"
            if kind == "rad":
                d = np.remainder(d + math.pi, 2 * math.pi) - math.pi
            worst[kind] = max(worst[kind], float(np.nanmax(np.abs(d))))
    return worst


def run(n_variants: int = 20, legacy: int = 5) -> dict:
    from drillrivet.models.machine import load_machine
    from drillrivet.symbolic import structure
    from drillrivet.symbolic.codegen import render
    from drillrivet.symbolic.derive import _derive, derive
    from drillrivet.symbolic.printed_check import check_printed
    from drillrivet.symbolic.proof import prove

    ms = variants(n_variants)
    derive(load_machine("xyzbc"))          # sympy's own first-call costs, outside the figures
    structure._CACHE.clear()
    new = [_cpu(lambda m=m: derive(m)) for m in ms]
    old = [_cpu(lambda m=m: _derive(m, ["direction"], structure=False)) for m in ms[:legacy]]
    from drillrivet.symbolic import chains
    fast_exact, chains.exact = chains.exact, _main_exact
    try:
        main = [_cpu(lambda m=m: _derive(m, ["direction"], structure=False))[0] for m in ms[:legacy]]
    finally:
        chains.exact = fast_exact
    t_new_rest = [t for t, _ in new[1:]]
    out = {"variants": n_variants,
           "structure_first_s": new[0][0],
           "instantiate_median_s": statistics.median(t_new_rest),
           "instantiate_min_max_s": (min(t_new_rest), max(t_new_rest)),
           "legacy_median_s": statistics.median(t for t, _ in old),
           "legacy_min_max_s": (min(t for t, _ in old), max(t for t, _ in old)),
           "main_median_s": statistics.median(main), "main_min_max_s": (min(main), max(main))}
    m, d_new = ms[1], new[1][1]
    t_r, text = _cpu(lambda: render(m, d_new))
    t_c, _ = _cpu(lambda: check_printed(d_new, text))
    t_p, checks = _cpu(lambda: prove(derivation=d_new))
    out["first_use_instantiated_s"] = new[1][0] + t_r + t_c
    out["render_s"], out["printed_check_s"], out["numeric_proof_s"] = t_r, t_c, t_p
    out["numeric_proof_ok"] = all(c.ok for c in checks)
    d_old = old[1][1]
    t_r2, text2 = _cpu(lambda: render(m, d_old))
    t_c2, _ = _cpu(lambda: check_printed(d_old, text2))
    out["first_use_legacy_s"] = old[1][0] + t_r2 + t_c2
    nominal = render(load_machine("xyzac"))
    out["module_bytes"] = len(text.encode())
    out["legacy_module_bytes"] = len(text2.encode())
    out["nominal_module_bytes"] = len(nominal.encode())
    out["size_ratio"] = len(text) / len(nominal)
    out["equality_worst"] = _equality(m, d_new, d_old)
    return out


def random_machines(n: int = 30) -> dict:
    """derive of the float-axis machines of :func:`benchmarks.derivation_bench.random_descriptions`
    (its exact 45-degree ones left out): one structure per split, the first machine of each
    split pays it; against the machine-by-machine derivation (with main's chains.exact)."""
    import tempfile
    from pathlib import Path

    import yaml

    from benchmarks.derivation_bench import random_descriptions
    from drillrivet.models.machine import load_machine
    from drillrivet.symbolic import chains, structure
    from drillrivet.symbolic.derive import _derive, derive

    ms = []
    with tempfile.TemporaryDirectory() as tmp:
        for desc in random_descriptions(n):
            p = Path(tmp) / f"{desc['name']}.yaml"
            p.write_text(yaml.safe_dump(desc, sort_keys=False))
            m = load_machine(p)
            if chains.SymbolicMachine(m).measured:
                ms.append(m)
    structure._CACHE.clear()
    new, first, keys = [], [], set()
    for m in ms:
        key = structure.structure_key(m)
        t, _ = _cpu(lambda m=m: derive(m))
        (new if key in keys else first).append(t)
        keys.add(key)
    fast_exact, chains.exact = chains.exact, _main_exact
    try:
        old = [_cpu(lambda m=m: _derive(m, ["direction"], structure=False))[0] for m in ms]
    finally:
        chains.exact = fast_exact
    return {"machines": len(ms), "structures": len(keys), "first": first, "instantiated": new, "main": old}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.structure_bench", description=__doc__.splitlines()[0])
    ap.add_argument("--variants", type=int, default=20)
    ap.add_argument("--legacy", type=int, default=5, help="variants derived machine by machine (default 5)")
    args = ap.parse_args(argv)
    import os
    r = run(args.variants, args.legacy)
    print(f"load average {os.getloadavg()[0]:.2f}; CPU seconds (time.process_time)")
    print(f"derive, {r['variants']} calibrated xyzac variants: first (structure + instantiation) "
          f"{r['structure_first_s']:.3f} s; the other {r['variants'] - 1} (instantiation) median "
          f"{r['instantiate_median_s']:.3f} s [{r['instantiate_min_max_s'][0]:.3f}, {r['instantiate_min_max_s'][1]:.3f}]")
    print(f"derive machine by machine (the measured path before): median {r['legacy_median_s']:.3f} s "
          f"[{r['legacy_min_max_s'][0]:.3f}, {r['legacy_min_max_s'][1]:.3f}]; "
          f"ratio {r['legacy_median_s'] / r['instantiate_median_s']:.1f}x; with main's chains.exact (main's "
          f"path as it was) median {r['main_median_s']:.3f} s [{r['main_min_max_s'][0]:.3f}, "
          f"{r['main_min_max_s'][1]:.3f}]: {r['main_median_s'] / r['instantiate_median_s']:.1f}x")
    print(f"first use (derive + render + printed check): instantiated {r['first_use_instantiated_s']:.3f} s, "
          f"machine by machine {r['first_use_legacy_s']:.3f} s (render {r['render_s']:.3f} s, printed check "
          f"{r['printed_check_s']:.3f} s); numeric proof {r['numeric_proof_s']:.3f} s (ok: {r['numeric_proof_ok']})")
    print(f"module: {r['module_bytes']} bytes (machine by machine {r['legacy_module_bytes']}), nominal xyzac "
          f"{r['nominal_module_bytes']}: {r['size_ratio']:.2f}x")
    rm = random_machines()

    def mmm(ts):
        return f"{min(ts):.3f} / {statistics.median(ts):.3f} / {max(ts):.3f} s"
    print(f"random float-axis machines ({rm['machines']} of derivation_bench.random_descriptions(30), "
          f"{rm['structures']} structures): derive min / median / max: first of each structure "
          f"{mmm(rm['first'])}, the others (instantiation) {mmm(rm['instantiated'])}; machine by machine "
          f"with main's chains.exact {mmm(rm['main'])}")
    w = r["equality_worst"]
    print(f"instantiated vs machine-by-machine module, 10^4 FK images x 2 roots: worst {w['mm']:.2e} mm, "
          f"{w['rad']:.2e} rad")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
