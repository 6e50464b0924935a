"""``drillrivet derive``: derive, prove and generate a machine's closed form.

    drillrivet derive MACHINE.yaml            # writes the module into the cache directory
    drillrivet derive xyzac --out mod.py      # a shipped machine, module written elsewhere
    drillrivet derive MACHINE.yaml --no-proof
    drillrivet derive --machine irb6640       # a six-axis robot: its family and decomposition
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
    p.add_argument("machine", metavar="MACHINE", nargs="?", default=None,
                   help="description YAML, or a shipped machine's or robot's name")
    p.add_argument("--machine", dest="machine_opt", metavar="MACHINE", default=None,
                   help="the same as MACHINE (a robot YAML with kind: robot too)")
    p.add_argument("--out", metavar="MODULE.py", help="write the module here instead of the cache")
    p.add_argument("--no-proof", action="store_true", help="skip the symbolic proof")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def run(args) -> int:
    import json
    import time
    from pathlib import Path

    from drillrivet.foundation.errors import DrillrivetError
    from drillrivet.models.machine import resolve_machine
    from drillrivet.symbolic.codegen import generate
    from drillrivet.symbolic.proof import prove

    source = args.machine_opt if args.machine_opt is not None else args.machine
    if source is None:
        raise DrillrivetError("give a machine or robot (MACHINE or --machine)")
    from drillrivet.models.robot import is_robot_source
    if is_robot_source(source):
        return _run_robot(args, source)
    m = resolve_machine(source)
    if args.out:        # never over the description or its URDF, refused before the derivation
        from drillrivet.io.files import check_target

        check_target(args.out, [getattr(m, "source", None), getattr(m, "urdf", None)])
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


def _run_robot(args, source) -> int:
    """A six-axis robot: classify, derive, prove (stepwise) and generate through its family."""
    import json
    import time
    from pathlib import Path

    from drillrivet.foundation.errors import DrillrivetError
    from drillrivet.models.robot import load_robot
    from drillrivet.symbolic.families import classify

    r = load_robot(source)
    if args.out:        # never over the description, refused before the derivation
        from drillrivet.io.files import check_target

        check_target(args.out, [getattr(r, "source", None)])
    t0 = time.perf_counter()
    fam = classify(r)
    d = fam.derive(r)
    path, d = fam.generate(r, Path(args.out) if args.out else None, derivation=d)
    t1 = time.perf_counter()
    checks = [] if args.no_proof else fam.prove(r, d)
    t2 = time.perf_counter()
    failed = [c for c in checks if not c.ok]
    key = r.canonical().structure_key()
    if args.json:
        print(json.dumps({"robot": r.name, "family": fam.name, "module": str(path), "structure_key": key,
                          "decomposition": d.summary, "steps": d.decomposition, "singular": d.singular,
                          "branches": [list(b) for b in d.branches],
                          "proof": None if args.no_proof else {"checks": len(checks), "failed": len(failed)},
                          "time_s": {"derive_generate": t1 - t0, "proof": t2 - t1}}, indent=2))
    else:
        print(f"robot: {r.name} (structure {key})")
        print(f"family: {fam.name}")
        print(f"decomposition: {d.summary}")
        for line in d.decomposition:
            print(f"  - {line}")
        print("singular sets:")
        for line in d.singular:
            print(f"  - {line}")
        if not args.no_proof:
            print(f"proof: {len(checks) - len(failed)} of {len(checks)} checks simplify to 0 "
                  f"(subproblem lemmas for each of {len(d.branches)} branches, each step at the "
                  "generating joints, structure identities)")
        print(f"wrote {path} ({t1 - t0:.1f} s derivation + generation, {t2 - t1:.1f} s proof)")
    if failed:
        raise DrillrivetError(f"proof failed: {failed[0].name} (branch {failed[0].branch})")
    return 0
