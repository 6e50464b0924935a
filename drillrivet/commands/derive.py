"""``drillrivet derive``: derive, prove and generate a machine's closed form.

    drillrivet derive MACHINE.yaml            # writes the module into the cache directory
    drillrivet derive xyzac --out mod.py      # a shipped machine, module written elsewhere
    drillrivet derive MACHINE.yaml --no-proof
"""

from __future__ import annotations

import argparse


def add_parser(sub) -> None:
    p = sub.add_parser(
        "derive", help="derive, prove and generate the closed form of a machine",
        description="Decide the decomposition of a machine description (or URDF task YAML), derive "
                    "its closed-form inverse kinematics with sympy, prove FK(IK) = id symbolically "
                    "(both roots, the singular form, support heights, opposed tool) and write the "
                    "numpy module into the cache directory (DRILLRIVET_CACHE overrides it); the "
                    "runtime then uses it without sympy.",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("machine", metavar="MACHINE", help="description YAML, or a shipped machine's name")
    p.add_argument("--out", metavar="MODULE.py", help="write the module here instead of the cache")
    p.add_argument("--no-proof", action="store_true", help="skip the symbolic proof")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def run(args) -> int:
    import json
    import time
    from pathlib import Path

    from drillrivet.errors import DrillrivetError
    from drillrivet.models.machine import resolve_machine
    from drillrivet.symbolic.codegen import generate
    from drillrivet.symbolic.proof import prove

    m = resolve_machine(args.machine)
    t0 = time.perf_counter()
    path, d = generate(m, Path(args.out) if args.out else None)
    t1 = time.perf_counter()
    checks = [] if args.no_proof else prove(derivation=d)
    t2 = time.perf_counter()
    failed = [c for c in checks if not c.ok]
    if args.json:
        print(json.dumps({"machine": m.name, "module": str(path), "structure_key": m.structure_key(),
                          "decomposition": d.decomposition, "outputs": list(d.outputs),
                          "free_axis": d.singular.free,
                          "compatibility": [str(e) for e in d.compatibility],
                          "proof": None if args.no_proof else {"checks": len(checks), "failed": len(failed)},
                          "time_s": {"derive_generate": t1 - t0, "proof": t2 - t1}}, indent=2))
    else:
        print(f"machine: {m.name} (structure {m.structure_key()})")
        print("decomposition:")
        for line in d.decomposition:
            print(f"  - {line}")
        if not args.no_proof and d.sm.measured:
            print(f"proof (numeric: measured axis directions): {len(checks) - len(failed)} of "
                  f"{len(checks)} residuals within {checks[0].tol:g} over FK images of random joint "
                  "values (2 forms x 2 roots + the singular form)")
        elif not args.no_proof:
            print(f"proof: {len(checks) - len(failed)} of {len(checks)} residuals simplify to 0 "
                  f"(2 forms x 2 roots + the singular form, both half-spaces)")
        print(f"wrote {path} ({t1 - t0:.1f} s derivation + generation, {t2 - t1:.1f} s proof)")
    if failed:
        raise DrillrivetError(f"proof failed: {failed[0].name} ({failed[0].form}, s={failed[0].branch}) "
                              f"residual {list(failed[0].residual)}")
    return 0
