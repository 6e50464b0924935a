"""``drillrivet gallery``: the gallery page of any machine description.

    drillrivet gallery MACHINE [-p NAME=VALUE ...] [--out DIR]

MACHINE is a description file (YAML or URDF task file, anywhere) or a shipped machine's name.
Runs the gallery notebook (``notebooks/gallery_machine.py``: the description, the derived
closed form, the symbolic proof, the reachable directions near the work) for it, as
:mod:`drillrivet.cli.commands.report` runs a notebook; writes ``DIR/gallery_NAME.html`` (NAME the
description's ``name``).
"""

from __future__ import annotations

from drillrivet.cli.commands.report import add_report_options


def add_parser(sub) -> None:
    p = sub.add_parser(
        "gallery", help="the gallery page (description, derivation, proof, reach) of a machine",
        description="Write the gallery report of a machine description: its joints, the closed form "
                    "derived from it, the symbolic proof and the directions it reaches near the work.")
    p.add_argument("machine", metavar="MACHINE", help="a machine description file or a shipped machine's name")
    add_report_options(p)
    p.set_defaults(run=run)


def run(args) -> int:
    import re
    from pathlib import Path

    from drillrivet.models.machine import load_machine
    from drillrivet.reports.build import GALLERY, notebooks_dir, run_report

    machine = load_machine(args.machine)          # a bad description: one line, before any kernel
    where = str(Path(args.machine).resolve()) if Path(args.machine).exists() else args.machine
    params = {"MACHINE": where, **dict(args.parameter)}
    stem = "gallery_" + (re.sub(r"[^A-Za-z0-9_.-]+", "_", machine.name).strip("._") or "machine")
    html = run_report(notebooks_dir() / f"{GALLERY}.py", params, Path(args.out), stem=stem,
                      with_code=args.with_code)
    print(f"wrote {html}")
    return 0
