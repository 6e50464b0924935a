"""``drillrivet check``: a paper's printed formulas (PRINTED.yaml) verified against the derivation.

    drillrivet check docs/printed/seed000.yaml [--machine FILE] [--json] [--out REPORT.md|REPORT.html]
    drillrivet check docs/printed/ur5.yaml      # a six-axis robot's closed form (Hawkins' UR5)

Exit code 0 when every formula holds, 3 when any fails or holds only on a subset, 1 on bad input
(unknown symbol, unknown axis, syntax error: named with the formula's id). sympy is imported
only when the command runs.
"""

from __future__ import annotations


def add_parser(sub) -> None:
    from drillrivet.cli.commands.options import MAX_SAMPLES, int_between

    p = sub.add_parser(
        "check", help="verify a paper's printed formulas (PRINTED.yaml) against the derivation",
        description="Check each printed formula of PRINTED.yaml (an IK formula for an axis, or an FK "
                    "formula for a tool point or axis component) against the machine's derivation: "
                    "holds, holds on a subset, or fails with the largest difference, a counterexample "
                    "target and a diagnosis. Exit 0: all hold; 3: some do not; 1: bad input.")
    p.add_argument("printed", metavar="PRINTED.yaml", help="the formulas (see docs/printed/seed000.yaml)")
    p.add_argument("--machine", metavar="FILE", help="machine or robot description (default: the file's 'machine')")
    p.add_argument("--json", action="store_true", help="print one JSON object {formulas: [...]}")
    p.add_argument("--out", metavar="REPORT", help="also write a report: .md (Markdown) or .html")
    p.add_argument("--samples", type=int_between(1000, MAX_SAMPLES), default=1000,
                   help="random reachable targets, and as many over the sphere of normals "
                        f"(1000 to {MAX_SAMPLES})")
    p.set_defaults(run=run)


def run(args) -> int:
    from drillrivet.foundation.errors import InputFileError
    from drillrivet.io.files import check_target, write_atomic
    from drillrivet.symbolic import check as ck

    if args.out and not args.out.lower().endswith((".md", ".html", ".htm")):
        raise InputFileError(args.out, "the report must end in .md or .html")
    inputs = [args.printed, args.machine]
    if args.out:
        check_target(args.out, inputs)          # before the (slow) check
    machine = ck.resolve_machine(args.machine) if args.machine else None
    result = ck.check_formulas(args.printed, machine=machine, samples=args.samples)
    if args.out:
        m = machine if machine is not None else None
        inputs += [getattr(m, "source", None), getattr(m, "urdf", None)]
        body = ck.html_report(result) if args.out.lower().endswith((".html", ".htm")) else ck.markdown(result)
        write_atomic(args.out, lambda fh: fh.write(body), inputs=inputs)
    print(ck.as_json(result) if args.json else ck.text_table(result), end="" if not args.json else "\n")
    return result.exit_code
