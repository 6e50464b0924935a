"""Build the HTML documentation: ``make docs`` runs ``python -m drillrivet.docs.site``.

Writes into ``build/docs/`` (or ``--out``):

* ``api/`` — the API reference, rendered by pdoc from the docstrings (numpydoc sections);
* ``guide/NN-slug.html`` — the user guide: one page per ``##`` section of README.md;
* ``docs/NAME.html`` — every page of ``docs/*.md``: the task pages (:data:`TASKS`), the
  machine format and the benchmarks (:data:`REFERENCE`), the notes (errata, Table 2, seed 001);
* ``cli.html`` — the CLI reference, the ``--help`` of every subcommand, generated from the
  argparse parsers in :mod:`drillrivet.cli.main`;
* ``index.html`` — links to all of them: tasks, user guide, reference, notes. The API
  reference starts at ``api/drillrivet.html``: the public names of ``drillrivet.__all__`` with
  their signatures and docstrings, and links to every subpackage.

Links between the Markdown pages (``docs/x.md``) are rewritten to the HTML pages.
"""

from __future__ import annotations

import argparse
import html
import re
import shutil
import sys
from pathlib import Path

from drillrivet.reports.tables import checkout_root

ROOT = checkout_root()         # README.md and docs/ live in the checkout, not in the package
OUT = ROOT / "build" / "docs"

__all__ = ["build", "readme_sections", "cli_reference", "markdown_to_html", "main"]

_CSS = """body{font-family:system-ui,sans-serif;max-width:60em;margin:2em auto;padding:0 1em;line-height:1.5;color:#222}
pre{background:#f6f8fa;padding:.8em;overflow-x:auto;font-size:.9em}code{background:#f6f8fa;padding:0 .2em}
table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:.2em .5em}nav{margin-bottom:1.5em;font-size:.95em}
h1,h2,h3{line-height:1.2}a{color:#0b57d0}"""


def _page(title: str, body: str, depth: int = 0) -> str:
    up = "../" * depth
    nav = (f'<nav><a href="{up}index.html">drillrivet documentation</a> · <a href="{up}cli.html">CLI</a>'
           f' · <a href="{up}api/drillrivet.html">API reference</a></nav>')
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            f"<style>{_CSS}</style></head><body>{nav}{body}</body></html>")


def markdown_to_html(text: str) -> str:
    """Markdown (tables, fenced code) as HTML, with links to ``*.md`` pointing at ``*.html``.

    >>> markdown_to_html("see [x](docs/a.md)").strip()
    '<p>see <a href="docs/a.html">x</a></p>'
    """
    import markdown2

    out = markdown2.markdown(text, extras=["fenced-code-blocks", "tables", "header-ids", "code-friendly"])
    return re.sub(r'href="([^":#]+)\.md(#[^"]*)?"', lambda m: f'href="{m.group(1)}.html{m.group(2) or ""}"', out)


def readme_sections(readme: Path = ROOT / "README.md") -> list[tuple[str, str]]:
    """The README as (title, Markdown) pairs: the text before the first ``##`` heading is
    'Overview', then one pair per ``##`` section (a ``##`` inside a code block is not one)."""
    sections: list[tuple[str, list[str]]] = [("Overview", [])]
    fence = False
    for line in readme.read_text().splitlines():
        if line.startswith("```"):
            fence = not fence
        if not fence and line.startswith("## "):
            sections.append((line[3:].strip(), []))
            continue
        if not fence and line.startswith("# ") and not sections[0][1]:
            continue                                   # the README's own title
        sections[-1][1].append(line)
    return [(t, "\n".join(body).strip() + "\n") for t, body in sections if "".join(body).strip()]


def cli_reference() -> str:
    """Markdown: ``drillrivet --help`` and ``drillrivet COMMAND --help`` for every subcommand."""
    from drillrivet.cli.main import COMMANDS, build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    parts = ["# CLI reference", "", "Generated from the argparse parsers of `drillrivet.cli.main` "
             "(`drillrivet COMMAND --help` prints the same).", "", "```", parser.format_help().rstrip(), "```"]
    for name in COMMANDS:
        parts += ["", f"## drillrivet {name}", "", "```", sub.choices[name].format_help().rstrip(), "```"]
    return "\n".join(parts) + "\n"


def _slug(title: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-") or "section"


#: the task pages of docs/ (listed first on the index, in this order)
TASKS = ("describe-your-machine", "describe-your-robot", "describe-and-calibrate-your-rig", "validate-a-printed-formula",
         "write-your-own-report")
#: reference pages of docs/ (beside the API and CLI references); the other pages are notes
REFERENCE = ("machine-format", "robot-format", "BENCHMARKS")

#: the packages of the one namespace (pyproject's package list)
PACKAGES = ("drillrivet", "drillrivet.foundation", "drillrivet.io", "drillrivet.models", "drillrivet.runtime",
            "drillrivet.generated", "drillrivet.symbolic", "drillrivet.symbolic.families",
            "drillrivet.calibration", "drillrivet.optimization", "drillrivet.application", "drillrivet.cli",
            "drillrivet.cli.commands", "drillrivet.reports", "drillrivet.docs")


def api_modules() -> list[str]:
    """Every module of the namespace but ``__main__`` ones, packages first (``pkgutil``)."""
    import importlib
    import pkgutil

    names = []
    for pkg in PACKAGES:
        mod = importlib.import_module(pkg)
        names.append(pkg)
        names += [f"{pkg}.{m.name}" for m in pkgutil.iter_modules(mod.__path__)
                  if not m.ispkg and m.name != "__main__"]
    return names


def _api(out: Path) -> list[str]:
    import pdoc
    import pdoc.render

    pdoc.render.configure(docformat="numpy", math=True, search=True,
                          footer_text="drillrivet API reference (pdoc, from the docstrings)")
    import warnings

    names = api_modules()
    import drillrivet

    # the lazy facade's names (module __getattr__) loaded into the package's namespace, so that
    # pdoc documents each one on the package's page, with its signature and docstring
    for name in drillrivet.__all__:
        vars(drillrivet)[name] = getattr(drillrivet, name)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)     # a name of __all__ that does not resolve
        # a package's walk already added some of the listed modules (one page each all the same)
        warnings.filterwarnings("ignore", message=".*but a module with this name has already been added")
        pdoc.pdoc(*names, output_directory=out)
    return names


def build(out: Path = OUT) -> Path:
    """Build everything into ``out``; returns ``out / 'index.html'``."""
    out = Path(out)
    if out.exists():
        shutil.rmtree(out)
    (out / "guide").mkdir(parents=True)
    (out / "docs").mkdir()
    modules = _api(out / "api")
    pages = sorted((ROOT / "docs").glob("*.md")) + [ROOT / "BENCHMARKS.md"]
    doc_links: dict[str, tuple[str, str]] = {}
    for md in pages:
        if md.exists():
            first = next((ln[2:] for ln in md.read_text().splitlines() if ln.startswith("# ")), md.stem)
            body = markdown_to_html(md.read_text()).replace('href="../BENCHMARKS.html', 'href="BENCHMARKS.html')
            (out / "docs" / f"{md.stem}.html").write_text(_page(first, body, depth=1))
            doc_links[md.stem] = (f"docs/{md.stem}.html", first)
    links = []
    for i, (title, text) in enumerate(readme_sections(), 1):
        name = f"{i:02d}-{_slug(title)}.html"
        # README links are relative to the repository root: docs/x.md -> ../docs/x.html
        body = markdown_to_html(f"# {title}\n\n{text}").replace('href="docs/', 'href="../docs/')
        body = body.replace('href="BENCHMARKS.html"', 'href="../docs/BENCHMARKS.html"')
        (out / "guide" / name).write_text(_page(title, body, depth=1))
        # a README section with the title of a docs page (Benchmarks) is listed once, as that page
        if title not in {t for _, t in doc_links.values()}:
            links.append(("guide/" + name, title))
    (out / "cli.html").write_text(_page("CLI reference", markdown_to_html(cli_reference())))
    items = lambda ls: "".join(f'<li><a href="{h}">{html.escape(t)}</a></li>' for h, t in ls)  # noqa: E731
    tasks = [doc_links.pop(k) for k in TASKS if k in doc_links]
    reference = [doc_links.pop(k) for k in REFERENCE if k in doc_links]
    index = (f"<h1>drillrivet documentation</h1>"
             f"<h2>Tasks</h2><ul>{items(tasks)}</ul>"
             f"<h2>User guide</h2><ul>{items(links)}</ul>"
             f"<h2>Reference</h2><ul><li><a href='api/drillrivet.html'>API reference</a> (the public "
             f"names with their signatures and docstrings, then every module: {len(modules)}, "
             f"with search)</li><li><a href='cli.html'>CLI reference</a> (every subcommand's --help)</li>"
             f"{items(reference)}</ul>"
             f"<h2>Notes and errata</h2><ul>{items(doc_links.values())}</ul>")
    (out / "index.html").write_text(_page("drillrivet documentation", index))
    return out / "index.html"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m drillrivet.docs.site", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    index = build(args.out)
    print(f"wrote {index}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
