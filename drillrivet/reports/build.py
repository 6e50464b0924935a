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

#: reports are written under the current directory (``make report`` runs at the repository root)
REPORTS = Path("reports")


def notebooks_dir() -> Path:
    """The notebooks' folder: package data of ``drillrivet.notebooks`` (importlib.resources)."""
    from importlib import resources
    return Path(str(resources.files("drillrivet.notebooks")))


def notebook_paths() -> list[Path]:
    return sorted(p for p in notebooks_dir().glob("[0-9][0-9]_*.py"))


def _cache() -> Path:
    import platformdirs
    return Path(platformdirs.user_cache_dir("drillrivet"))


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


def jobs() -> list[tuple[Path, str, dict]]:
    """(notebook, report stem, parameters) of every report: the numbered notebooks, then the
    gallery page of every shipped machine."""
    from drillrivet.models.machine import shipped_machines

    out = [(p, p.stem, {}) for p in notebook_paths()]
    gallery = notebooks_dir() / f"{GALLERY}.py"
    if gallery.exists():
        out += [(gallery, f"gallery_{name}", {"MACHINE": name}) for name in shipped_machines()]
    return out


#: tags of the cells reporting.py adds or rearranges
TEMPLATE_TAG, INJECTED_TAG, SUMMARY_TAG, PARAMETERS_TAG = ("markdown-template", "injected-parameters",
                                                           "summary", "parameters")


def _tags(cell) -> list[str]:
    return list(cell.get("metadata", {}).get("tags", []))


def parameter_names(nb) -> list[str]:
    """Names assigned in the notebook's cell tagged ``parameters`` (the papermill convention)."""
    import ast

    names: list[str] = []
    for cell in nb.cells:
        if cell.cell_type == "code" and PARAMETERS_TAG in _tags(cell):
            for node in ast.parse(cell.source).body:
                targets = node.targets if isinstance(node, ast.Assign) else (
                    [node.target] if isinstance(node, ast.AnnAssign) else [])
                names += [t.id for t in targets if isinstance(t, ast.Name)]
    return names


def prepare(nb, parameters: dict | None = None):
    """Make a read notebook ready to execute as a report (in place; returns it).

    * ``parameters`` become a cell tagged ``injected-parameters`` right after the cell tagged
      ``parameters`` (a name that cell does not assign is an error: a misspelt size would
      otherwise be ignored silently);
    * a Markdown cell quoting values as ``{{ expression }}`` becomes a code cell (tagged
      ``markdown-template``) that displays it rendered by :func:`drillrivet.reports.notebook.render`
      in the namespace of that point of the notebook.
    """
    import nbformat

    if parameters:
        known = parameter_names(nb)
        unknown = sorted(set(parameters) - set(known))
        if unknown:
            raise ValueError(f"parameters {unknown} are not assigned in the notebook's 'parameters' "
                             f"cell (it assigns {known})")
        at = next(i for i, c in enumerate(nb.cells) if PARAMETERS_TAG in _tags(c))
        src = "# injected by drillrivet.reports.build\n" + "\n".join(f"{k} = {v!r}" for k, v in parameters.items())
        nb.cells.insert(at + 1, nbformat.v4.new_code_cell(src, metadata={"tags": [INJECTED_TAG]}))
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "markdown" and "{{" in cell.source:
            tags = _tags(cell) + [TEMPLATE_TAG]
            src = ("__import__('drillrivet.reports.notebook', fromlist=['render']).render("
                   f"{cell.source!r}, globals())")
            nb.cells[i] = nbformat.v4.new_code_cell(src, metadata={"tags": tags, "template": cell.source})
    return nb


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
    has_cell = bool(parameter_names(nb)) or any(PARAMETERS_TAG in _tags(c) for c in nb.cells)
    prepare(nb, values if has_cell else None)
    NotebookClient(nb, timeout=timeout, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    return nb


def as_document(nb):
    """The executed notebook in reading order: cells tagged ``summary`` right after the title
    cell (they are computed at the end, where their numbers exist, and read first)."""
    import copy

    nb = copy.deepcopy(nb)
    summary = [c for c in nb.cells if SUMMARY_TAG in _tags(c)]
    rest = [c for c in nb.cells if SUMMARY_TAG not in _tags(c)]

    def is_title(c) -> bool:
        text = c.source if c.cell_type == "markdown" else c.get("metadata", {}).get("template", "")
        return text.lstrip().startswith("# ")

    at = next((i + 1 for i, c in enumerate(rest) if is_title(c)), 1)
    nb.cells = rest[:at] + summary + rest[at:]
    return nb


MATHJAX_VERSION = "3.2.2"
MATHJAX_CDN = f"https://cdn.jsdelivr.net/npm/mathjax@{MATHJAX_VERSION}/es5/tex-svg.js"
_MATHJAX_CONFIG = ("<script>window.MathJax = {tex: {inlineMath: [['$', '$'], ['\\\\(', '\\\\)']], "
                   "displayMath: [['$$', '$$'], ['\\\\[', '\\\\]']]}, svg: {fontCache: 'global'}};</script>")


def mathjax_bundle(cache: Path | None = None) -> str | None:
    """MathJax 3's single-file tex-svg bundle, fetched once from the npm registry with
    ``npm pack`` (None when npm is not available: the reports then load it from a CDN)."""
    import shutil
    import subprocess
    import tarfile
    import tempfile

    cache = cache or _cache() / "mathjax"
    target = cache / f"tex-svg-{MATHJAX_VERSION}.js"
    if not target.exists():
        if shutil.which("npm") is None:
            return None
        with tempfile.TemporaryDirectory() as tmp:
            r = subprocess.run(["npm", "pack", f"mathjax@{MATHJAX_VERSION}", "--silent"], cwd=tmp,
                               capture_output=True, text=True, timeout=300)
            tgz = Path(tmp) / f"mathjax-{MATHJAX_VERSION}.tgz"
            if r.returncode != 0 or not tgz.exists():
                return None
            with tarfile.open(tgz) as tf:
                member = tf.extractfile("package/es5/tex-svg.js")
                cache.mkdir(parents=True, exist_ok=True)
                target.write_bytes(member.read())
    return target.read_text()


def _with_mathjax3(body: str) -> str:
    """Replace nbconvert's MathJax 2 (CDN) by MathJax 3, inline when available: self-contained."""
    import re

    body = re.sub(r'<script[^>]*src="[^"]*mathjax[^"]*"[^>]*>\s*</script>', "", body, flags=re.I)
    body = re.sub(r'<script type="text/x-mathjax-config">.*?</script>', "", body, flags=re.S)
    bundle = mathjax_bundle()
    script = (f"<script>{bundle}</script>" if bundle else f'<script src="{MATHJAX_CDN}"></script>')
    return body.replace("</head>", f"{_MATHJAX_CONFIG}\n{script}\n</head>", 1)


def write(nb, stem: str, outdir: Path = REPORTS, with_code: bool = False) -> tuple[Path, Path]:
    """Write ``stem.ipynb`` (executed, in source order) and ``stem.html`` (a document: summary
    first, no code, no prompts, no stderr; ``with_code`` keeps the code cells, each in a
    collapsed ``<details>`` block)."""
    import nbformat
    from nbconvert import HTMLExporter
    from nbconvert.preprocessors import TagRemovePreprocessor

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    ipynb, html = outdir / f"{stem}.ipynb", outdir / f"{stem}.html"
    nbformat.write(nb, ipynb)
    doc = as_document(nb)
    for cell in doc.cells:
        if cell.cell_type == "code":
            cell.outputs = [o for o in cell.get("outputs", [])
                            if not (o.get("output_type") == "stream" and o.get("name") == "stderr")]
    exporter = HTMLExporter(exclude_input=not with_code, exclude_input_prompt=True,
                            exclude_output_prompt=True)
    exporter.register_preprocessor(TagRemovePreprocessor(
        remove_input_tags=(TEMPLATE_TAG, INJECTED_TAG), enabled=True), enabled=True)
    body, _ = exporter.from_notebook_node(doc)
    if with_code:
        body = _collapse_code(body)
    html.write_text(_with_mathjax3(body))
    return ipynb, html


def _collapse_code(body: str) -> str:
    """Wrap every highlighted code block (nbconvert's lab template) in a collapsed <details>."""
    import re

    return re.sub(r'(<div class="highlight hl-ipython3">.*?</pre></div>)',
                  r'<details><summary>code</summary>\1</details>', body, flags=re.S)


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
    ``STEM.ipynb`` (nothing partial: both are renamed into place at the end); returns the HTML
    path. Every failure is a :class:`~drillrivet.foundation.errors.ReportError` naming the notebook (and
    the failing cell)."""
    import os
    import tempfile

    from drillrivet.foundation.errors import ReportError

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
    if parameters and not any(PARAMETERS_TAG in _tags(c) for c in nb.cells):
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
        own = [c for c in nb.cells if INJECTED_TAG not in _tags(c)]     # the notebook's own cells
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
        outdir.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=outdir, prefix=f".{stem}.") as tmp:
            ipynb, html = write(nb, stem, Path(tmp), with_code=with_code)
            os.replace(ipynb, outdir / ipynb.name)
            os.replace(html, outdir / html.name)
    except OSError as exc:
        from drillrivet.foundation.errors import OutputFileError

        raise OutputFileError(str(outdir), exc.strerror or str(exc)) from None
    return outdir / f"{stem}.html"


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
