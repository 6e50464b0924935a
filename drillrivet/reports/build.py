"""Execute the notebooks and write the reports: ``make report`` runs ``python -m drillrivet.reports.build``.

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

from drillrivet.reports.document import INJECTED_TAG, PARAMETERS_TAG, cell_tags, parameter_names, prepare, write

#: reports are written under the current directory (``make report`` runs at the repository root)
REPORTS = Path("reports")


def notebooks_dir() -> Path:
    """The notebooks' folder: package data of ``drillrivet.notebooks`` (importlib.resources)."""
    from importlib import resources
    return Path(str(resources.files("drillrivet.notebooks")))


def notebook_paths() -> list[Path]:
    return sorted(p for p in notebooks_dir().glob("[0-9][0-9]_*.py"))



#: small sizes for the test suite and ``--quick``: notebook stem -> values injected after its
#: cell tagged ``parameters`` (every name must be assigned in that cell)
QUICK_PARAMETERS: dict[str, dict] = {
    "01_closed_form_ik": {"CROSSCHECK_SAMPLES": 25, "MAP_TILT_A": 61, "MAP_TILT_B": 41},
    "02_rangefinder_calibration": {"SWEEP_POINTS": 12, "SWEEP_AXES": 24, "DESIGN_TILTS": 11,
                                   "MC_TRIALS": 40, "LOOP_TRIALS": 40, "POLICY_TRIALS": 30},
    "03_noise_to_perpendicularity": {"MC_TRIALS": 60, "SIGMAS": 20, "SURFACE_TILTS": 6,
                                     "MAP_TILTS": 13, "MAP_OFFSETS": 11, "MAX_POSES": 13,
                                     "POSE_STEP": 2, "OPT_GRID": 5},
    "04_curved_skins": {"CURVE_RADII": 4, "BEAMS": [3, 4, 8], "SLANTS": [0.0, 15.0],
                        "SPOT_RADII": [20.0, 60.0]},
    "05_robotic_drilling": {"PANEL_HOLES": 12, "POSES": 40, "ADJUST_TRIALS": 30},
}

QUICK_PARAMETERS["gallery_machine"] = {"GRID_A": 19, "GRID_B": 19}

#: the gallery notebook, run once per shipped machine into reports/gallery_NAME.html
GALLERY = "gallery_machine"
#: the gallery notebook of a robot (one page per shipped robot)
GALLERY_ROBOT = "gallery_robot"


def jobs() -> list[tuple[Path, str, dict]]:
    """(notebook, report stem, parameters) of every report: the numbered notebooks, then the
    gallery page of every shipped machine and of every shipped robot."""
    from drillrivet.models.machine import shipped_machines
    from drillrivet.models.robot import shipped_robots

    out = [(p, p.stem, {}) for p in notebook_paths()]
    gallery = notebooks_dir() / f"{GALLERY}.py"
    if gallery.exists():
        out += [(gallery, f"gallery_{name}", {"MACHINE": name}) for name in shipped_machines()]
    robots = notebooks_dir() / f"{GALLERY_ROBOT}.py"
    if robots.exists():
        out += [(robots, f"gallery_{name}", {"ROBOT": name}) for name in shipped_robots()]
    return out


def execute(path: Path, timeout: int = 900, quick: bool = False, parameters: dict | None = None):
    """Run a percent-format notebook as a report; returns the executed nbformat notebook.

    ``quick`` injects :data:`QUICK_PARAMETERS` for the notebook (small sizes, as in the tests);
    ``parameters`` adds or overrides values (see :func:`prepare`).
    """
    import jupytext
    from nbclient import NotebookClient

    path = Path(path)
    nb = jupytext.read(path)
    values = dict(QUICK_PARAMETERS.get(path.stem, {})) if quick else {}
    values.update(parameters or {})
    has_cell = bool(parameter_names(nb)) or any(PARAMETERS_TAG in cell_tags(c) for c in nb.cells)
    prepare(nb, values if has_cell else None)
    NotebookClient(nb, timeout=timeout, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    return nb


CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync")
#: software WebGL (SwiftShader) for pages that draw with WebGL, e.g. the Meshcat view
WEBGL_FLAGS = ("--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader")


def find_chromium() -> str | None:
    import shutil

    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def screenshot(html: Path, png: Path, size=(1200, 800), budget_ms: int = 8000,
               chromium: str | None = None, webgl: bool = True) -> Path:
    """A PNG of a local HTML page in headless Chromium (no network; software WebGL if asked)."""
    import subprocess
    import tempfile

    chromium = chromium or find_chromium()
    if chromium is None:
        raise FileNotFoundError("no chromium on PATH (Debian: apt-get install chromium)")
    with tempfile.TemporaryDirectory() as profile:
        flags = CHROMIUM_FLAGS + (WEBGL_FLAGS if webgl else ("--disable-gpu",))
        subprocess.run([chromium, *flags, f"--user-data-dir={profile}",
                        f"--window-size={size[0]},{size[1]}", f"--virtual-time-budget={budget_ms}",
                        f"--screenshot={png}", Path(html).resolve().as_uri()],
                       capture_output=True, timeout=180, check=False)
    if not Path(png).exists():
        raise RuntimeError(f"chromium wrote no screenshot of {html}")
    return Path(png)


def write_view(outdir: Path = REPORTS) -> Path:
    """The 3-D view of seed 000's adjustment (Drake Meshcat, self-contained HTML, with the
    structure, panel, labels, legend and time slider of :mod:`drillrivet.optimization.view_scene`)."""
    from drillrivet.optimization.view_scene import write_view as write

    return write(Path(outdir) / "adjustment.html")


def _run_one(path: Path, stem: str, parameters: dict, outdir: Path, quick: bool,
             with_code: bool) -> tuple[str, str | None, float]:
    """Execute and write one report: (html path, error text or None, seconds)."""
    from nbclient.exceptions import CellExecutionError

    t = time.perf_counter()
    try:
        nb = execute(path, quick=quick, parameters=parameters)
    except CellExecutionError as exc:
        return "", f"{stem}: a cell failed:\n{exc}", time.perf_counter() - t
    _, html = write(nb, stem, outdir, with_code=with_code)
    shown = html
    return str(shown), None, time.perf_counter() - t


def _provenance_markdown(path: Path, parameters: dict) -> str:
    import hashlib

    from drillrivet.reports.tables import provenance

    rows = dict(provenance())
    rows["notebook"] = f"{path.name}, sha256 {hashlib.sha256(path.read_bytes()).hexdigest()[:16]}"
    if parameters:
        rows["parameters"] = ", ".join(f"{k} = {v!r}" for k, v in parameters.items())
    esc = lambda v: str(v).replace("|", "\\|")  # noqa: E731
    return "\n".join(["## Provenance", "", "| item | value |", "|---|---|",
                      *(f"| {k} | {esc(v)} |" for k, v in rows.items())])


def run_report(path: Path, parameters: dict | None = None, outdir: Path = REPORTS, *,
               stem: str | None = None, with_code: bool = False, timeout: int = 900) -> Path:
    """Any notebook (percent or light ``.py``, or ``.ipynb``) as a report, as ``make report``
    writes the shipped ones: ``parameters`` injected after its cell tagged ``parameters``,
    Markdown ``{{ expression }}`` rendered, cells tagged ``summary`` first, a provenance table at
    the end (unless the notebook shows one), no code. Writes ``outdir/STEM.html`` and
    ``STEM.ipynb`` (nothing partial: both are rendered before either is written, each by the
    one atomic writer); returns the HTML path. Every failure is a :class:`~drillrivet.foundation.errors.ReportError` naming the notebook (and
    the failing cell)."""
    from drillrivet.foundation.errors import OutputFileError, ReportError

    path = Path(path)
    name = str(path)
    try:
        import jupytext
        import nbformat
        from nbclient import NotebookClient
        from nbclient.exceptions import CellExecutionError
    except ImportError as exc:
        raise ReportError(name, f"reports need the 'report' extra ({exc.name} is not installed: "
                                "pip install 'drillrivet[report]')") from None
    try:
        nb = jupytext.read(path)
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ReportError(name, f"cannot read the notebook: {exc}") from None
    parameters = dict(parameters or {})
    if parameters and not any(PARAMETERS_TAG in cell_tags(c) for c in nb.cells):
        raise ReportError(name, f"-p {next(iter(parameters))}: the notebook has no cell tagged "
                                "'parameters' to inject values after")
    try:
        prepare(nb, parameters)
    except ValueError as exc:
        raise ReportError(name, str(exc)) from None
    client = NotebookClient(nb, timeout=timeout, kernel_name="python3",
                            resources={"metadata": {"path": str(path.resolve().parent)}})
    try:
        client.execute()
    except CellExecutionError as exc:
        own = [c for c in nb.cells if INJECTED_TAG not in cell_tags(c)]     # the notebook's own cells
        cell = next((i + 1 for i, c in enumerate(own) if c.cell_type == "code"
                     and any(o.get("output_type") == "error" for o in c.get("outputs", []))), None)
        raise ReportError(name, f"a cell failed: {exc.ename}: {exc.evalue}", cell) from None
    shown = any("Provenance" in str(o.get("data", {}).get("text/markdown", ""))
                for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []))
    if not shown:
        nb.cells.append(nbformat.v4.new_markdown_cell(_provenance_markdown(path, parameters)))
    stem = stem or path.stem
    outdir = Path(outdir)
    try:
        _, html = write(nb, stem, outdir, with_code=with_code)
    except OSError as exc:              # the folder cannot be made (write_atomic names a file's errors)
        raise OutputFileError(str(outdir), exc.strerror or str(exc)) from None
    return html


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m drillrivet.reports.build", description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="report stems to run (e.g. 01_closed_form_ik, gallery_xyzac, "
                                             "gallery_machine for every gallery page), or 'adjustment' "
                                             "for the 3-D view (default: all)")
    ap.add_argument("--out", type=Path, default=REPORTS)
    ap.add_argument("--quick", action="store_true", help="small sample sizes (as in the tests)")
    ap.add_argument("--with-code", action="store_true",
                    help="keep the code cells in the HTML (collapsed <details> blocks)")
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                    help="notebooks executed at once, each in its own kernel (default: 2)")
    args = ap.parse_args(argv)
    from concurrent.futures import ProcessPoolExecutor

    todo = [j for j in jobs() if not args.names or j[1] in args.names or j[0].stem in args.names]
    # the longest first, so that two jobs finish together
    todo.sort(key=lambda j: -j[0].stat().st_size)
    t0 = time.perf_counter()
    if not args.names or "adjustment" in args.names:
        view = write_view(args.out)
        print(f"  -> {view} (3-D view)", file=sys.stderr)
    failed = False
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = [(j, pool.submit(_run_one, *j, args.out, args.quick, args.with_code)) for j in todo]
        for _, stem, _ in todo:
            print(f"running {stem} ...", file=sys.stderr)
        for j, fut in futures:
            html, error, secs = fut.result()
            if error:
                print(error, file=sys.stderr)
                failed = True
            else:
                print(f"  -> {html} ({secs:.1f} s)", file=sys.stderr)
    print(f"reports written in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
