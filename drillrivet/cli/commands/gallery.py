"""``drillrivet gallery``: the gallery page of any machine description.

    drillrivet gallery MACHINE [-p NAME=VALUE ...] [--out DIR]

MACHINE is a description file (YAML or URDF task file, anywhere) or a shipped machine's name;
a six-axis robot (``irb6640``, ``kr_quantec``, ``ur5`` or a ``kind: robot`` file) gets the robot
gallery (``notebooks/gallery_robot.py``: description, family and decomposition, proof, round
trip, the arm).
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
    p.add_argument("machine", metavar="MACHINE", help="a machine or robot description file, or a shipped name")
    add_report_options(p)
    p.set_defaults(run=run)


def run(args) -> int:
    import re
    from pathlib import Path

    from drillrivet.application.api import is_robot
    from drillrivet.reports.build import GALLERY, notebooks_dir, run_report

    where = str(Path(args.machine).resolve()) if Path(args.machine).exists() else args.machine
    if is_robot(args.machine):      # a six-axis robot: notebooks/gallery_robot.py
        from drillrivet.application.api import resolve_robot, robot_module

        machine = resolve_robot(args.machine)
        robot_module(machine)       # a robot no family accepts: derive's one line, before any kernel
        notebook, params = "gallery_robot", {"ROBOT": where, **dict(args.parameter)}
    else:
        from drillrivet.models.machine import load_machine

        machine = load_machine(args.machine)          # a bad description: one line, before any kernel
        notebook, params = GALLERY, {"MACHINE": where, **dict(args.parameter)}
    stem = "gallery_" + (re.sub(r"[^A-Za-z0-9_.-]+", "_", machine.name).strip("._") or "machine")
    html = run_report(notebooks_dir() / f"{notebook}.py", params, Path(args.out), stem=stem,
                      with_code=args.with_code)
    print(f"wrote {html}")
    return 0
