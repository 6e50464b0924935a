"""``drillrivet report``: run any notebook as a report (a document: summary first, no code).

    drillrivet report NOTEBOOK.py [-p NAME=VALUE ...] [--out DIR] [--with-code]

The notebook (jupytext ``.py`` or ``.ipynb``) is executed in a fresh kernel in its own folder,
as ``make report`` runs the shipped ones (:func:`drillrivet.reports.build.run_report`): ``-p``
values are injected after its cell tagged ``parameters`` (each name must be assigned there),
Markdown cells quoting ``{{ expression }}`` or ``{{ expression | spec }}`` show the computed
values, cells tagged ``summary`` come first, a provenance table (versions, commit, date, the
notebook's hash, the parameters) ends it unless it shows its own. Writes ``DIR/NAME.html`` and
``DIR/NAME.ipynb`` (default DIR: ``reports``). A failing cell exits 1 naming the cell, and
nothing is written.
"""

from __future__ import annotations

import argparse


def parameter(text: str) -> tuple[str, object]:
    """``NAME=VALUE``: VALUE as a Python literal (number, string, list, ...), else as text.

    >>> parameter("N=12"), parameter("MACHINE=mine.yaml"), parameter("R=[1, 2.5]")
    (('N', 12), ('MACHINE', 'mine.yaml'), ('R', [1, 2.5]))
    """
    import ast

    name, eq, value = text.partition("=")
    name = name.strip()
    if not eq or not name.isidentifier():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE with NAME an identifier, got {text!r}")
    try:
        return name, ast.literal_eval(value.strip())
    except (ValueError, SyntaxError, MemoryError, RecursionError):
        return name, value


def add_report_options(p) -> None:
    p.add_argument("-p", "--parameter", action="append", type=parameter, default=[], metavar="NAME=VALUE",
                   help="a value for a name the notebook's 'parameters' cell assigns (repeatable)")
    p.add_argument("--out", default="reports", metavar="DIR", help="folder of the report (default: reports)")
    p.add_argument("--with-code", action="store_true",
                   help="keep the code cells in the HTML (collapsed <details> blocks)")


def add_parser(sub) -> None:
    p = sub.add_parser(
        "report", help="run a notebook as a report (HTML document: summary first, no code)",
        description="Execute a notebook of your own as a report, as `make report` runs the shipped "
                    "ones: parameters injected, {{ }} placeholders rendered, Summary first, provenance "
                    "at the end, no code.")
    p.add_argument("notebook", metavar="NOTEBOOK.py", help="the notebook (jupytext .py or .ipynb)")
    add_report_options(p)
    p.set_defaults(run=run)


def run(args) -> int:
    from pathlib import Path

    from drillrivet.reports.build import run_report

    html = run_report(Path(args.notebook), dict(args.parameter), Path(args.out), with_code=args.with_code)
    print(f"wrote {html}")
    return 0
