"""A notebook as a report document (:mod:`drillrivet.reports.build` runs the notebooks).

* :func:`prepare`: parameters injected after the cell tagged ``parameters``, Markdown cells
  quoting ``{{ expression }}`` turned into code cells rendered by
  :func:`drillrivet.reports.notebook.render`;
* :func:`as_document`: the reading order (cells tagged ``summary`` right after the title);
* :func:`write`: ``STEM.ipynb`` (executed, source order) and ``STEM.html`` (a document: no
  code, no prompts, no stderr; MathJax 3 inline when npm can fetch it), both rendered first,
  then each written by the one atomic writer (:func:`drillrivet.io.files.write_atomic`).

Example
-------
>>> import nbformat
>>> nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("N = 10", metadata={"tags": ["parameters"]})])
>>> parameter_names(nb), prepare(nb, {"N": 3}).cells[1].source.splitlines()[-1]
(['N'], 'N = 3')
"""

from __future__ import annotations

from pathlib import Path

from drillrivet.io.files import write_atomic

__all__ = ["TEMPLATE_TAG", "INJECTED_TAG", "SUMMARY_TAG", "PARAMETERS_TAG", "parameter_names",
           "cell_tags", "prepare", "as_document", "mathjax_bundle", "MATHJAX_VERSION", "MATHJAX_CDN", "render", "write"]

#: tags of the cells this module adds or rearranges
TEMPLATE_TAG, INJECTED_TAG, SUMMARY_TAG, PARAMETERS_TAG = ("markdown-template", "injected-parameters",
                                                           "summary", "parameters")


def cell_tags(cell) -> list[str]:
    return list(cell.get("metadata", {}).get("tags", []))


def parameter_names(nb) -> list[str]:
    """Names assigned in the notebook's cell tagged ``parameters`` (the papermill convention)."""
    import ast

    names: list[str] = []
    for cell in nb.cells:
        if cell.cell_type == "code" and PARAMETERS_TAG in cell_tags(cell):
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
        at = next(i for i, c in enumerate(nb.cells) if PARAMETERS_TAG in cell_tags(c))
        src = "# injected by drillrivet.reports.build\n" + "\n".join(f"{k} = {v!r}" for k, v in parameters.items())
        nb.cells.insert(at + 1, nbformat.v4.new_code_cell(src, metadata={"tags": [INJECTED_TAG]}))
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "markdown" and "{{" in cell.source:
            tags = cell_tags(cell) + [TEMPLATE_TAG]
            src = ("__import__('drillrivet.reports.notebook', fromlist=['render']).render("
                   f"{cell.source!r}, globals())")
            nb.cells[i] = nbformat.v4.new_code_cell(src, metadata={"tags": tags, "template": cell.source})
    return nb


def as_document(nb):
    """The executed notebook in reading order: cells tagged ``summary`` right after the title
    cell (they are computed at the end, where their numbers exist, and read first)."""
    import copy

    nb = copy.deepcopy(nb)
    summary = [c for c in nb.cells if SUMMARY_TAG in cell_tags(c)]
    rest = [c for c in nb.cells if SUMMARY_TAG not in cell_tags(c)]

    def is_title(c) -> bool:
        text = c.source if c.cell_type == "markdown" else c.get("metadata", {}).get("template", "")
        return text.lstrip().startswith("# ")

    at = next((i + 1 for i, c in enumerate(rest) if is_title(c)), 1)
    nb.cells = rest[:at] + summary + rest[at:]
    return nb


def _cache() -> Path:
    import platformdirs
    return Path(platformdirs.user_cache_dir("drillrivet"))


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


def render(nb, with_code: bool = False) -> tuple[str, str]:
    """The texts of ``STEM.ipynb`` (executed, in source order) and ``STEM.html`` (a document:
    summary first, no code, no prompts, no stderr; ``with_code`` keeps the code cells, each in
    a collapsed ``<details>`` block)."""
    import nbformat
    from nbconvert import HTMLExporter
    from nbconvert.preprocessors import TagRemovePreprocessor

    ipynb = nbformat.writes(nb)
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
    return ipynb if ipynb.endswith("\n") else ipynb + "\n", _with_mathjax3(body)


def write(nb, stem: str, outdir: Path, with_code: bool = False) -> tuple[Path, Path]:
    """Write ``outdir/stem.ipynb`` and ``outdir/stem.html`` (:func:`render`): both rendered
    before either is written, each by :func:`~drillrivet.io.files.write_atomic` (an error
    leaves no partial file; OS errors are an OutputFileError naming the path)."""
    outdir = Path(outdir)
    ipynb, html = outdir / f"{stem}.ipynb", outdir / f"{stem}.html"
    texts = render(nb, with_code)
    outdir.mkdir(parents=True, exist_ok=True)
    for path, text in zip((ipynb, html), texts):
        write_atomic(str(path), lambda fh, text=text: fh.write(text))
    return ipynb, html


def _collapse_code(body: str) -> str:
    """Wrap every highlighted code block (nbconvert's lab template) in a collapsed <details>."""
    import re

    return re.sub(r'(<div class="highlight hl-ipython3">.*?</pre></div>)',
                  r'<details><summary>code</summary>\1</details>', body, flags=re.S)
