"""Execute the notebooks and write the reports: ``make report`` runs ``python -m drillrivet.reporting``.

Each ``notebooks/NN_name.py`` (jupytext percent format) is executed with nbclient in a fresh
kernel; ``reports/NN_name.ipynb`` (with outputs) and ``reports/NN_name.html`` (plots embedded)
are written. A failing cell stops the run with the notebook's name and a nonzero exit code.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"
REPORTS = ROOT / "reports"


def notebook_paths() -> list[Path]:
    return sorted(p for p in NOTEBOOKS.glob("[0-9][0-9]_*.py"))


def execute(path: Path, timeout: int = 900, quick: bool = False):
    """Run a percent-format notebook; returns the executed nbformat notebook."""
    import jupytext
    from nbclient import NotebookClient

    nb = jupytext.read(path)
    env_before = os.environ.get("DRILLRIVET_QUICK")
    if quick:
        os.environ["DRILLRIVET_QUICK"] = "1"
    try:
        NotebookClient(nb, timeout=timeout, kernel_name="python3",
                       resources={"metadata": {"path": str(path.parent)}}).execute()
    finally:
        if quick:
            if env_before is None:
                os.environ.pop("DRILLRIVET_QUICK", None)
            else:
                os.environ["DRILLRIVET_QUICK"] = env_before
    return nb


def write(nb, stem: str, outdir: Path = REPORTS) -> tuple[Path, Path]:
    import nbformat
    from nbconvert import HTMLExporter

    outdir.mkdir(parents=True, exist_ok=True)
    ipynb, html = outdir / f"{stem}.ipynb", outdir / f"{stem}.html"
    nbformat.write(nb, ipynb)
    body, _ = HTMLExporter().from_notebook_node(nb)
    html.write_text(body)
    return ipynb, html


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m drillrivet.reporting", description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="notebook stems to run (default: all)")
    ap.add_argument("--out", type=Path, default=REPORTS)
    ap.add_argument("--quick", action="store_true", help="small sample sizes (as in the tests)")
    args = ap.parse_args(argv)
    from nbclient.exceptions import CellExecutionError

    paths = [p for p in notebook_paths() if not args.names or p.stem in args.names]
    for p in paths:
        t = time.perf_counter()
        print(f"running {p.name} ...", file=sys.stderr)
        try:
            nb = execute(p, quick=args.quick)
        except CellExecutionError as exc:
            print(f"{p.name}: a cell failed:\n{exc}", file=sys.stderr)
            return 1
        ipynb, html = write(nb, p.stem, args.out)
        print(f"  -> {html.relative_to(ROOT) if html.is_relative_to(ROOT) else html} "
              f"({time.perf_counter() - t:.1f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
