"""Small helpers the notebooks use, so that they hold no logic of their own.

The reports are jupytext percent notebooks executed by :mod:`drillrivet.reports.build`. Their
prose is Markdown; a Markdown cell may quote a computed value as ``{{ expression }}`` or
``{{ expression | spec }}``. :mod:`drillrivet.reports.build` turns such a cell into a hidden code
cell that calls :func:`render` with the notebook's namespace at that point, so the reader sees
the paragraph once, with its numbers, formatted by :func:`fmt`.

Example
-------
>>> render_text("{{ x | .3f }} mm, {{ n }} of {{ m }} ({{ 100 * n / m | .0f }} %)", {"x": 1/3, "n": 3, "m": 4})
'0.333 mm, 3 of 4 (75 %)'
>>> fmt(1.6e-13), fmt(57.6499), fmt(12), fmt(True)
('1.6e-13', '57.65', '12', 'yes')
"""

from __future__ import annotations

import re
from typing import Any, Iterable, Mapping

__all__ = ["fmt", "render_text", "render", "table", "glossary", "provenance_block"]

_PLACEHOLDER = re.compile(r"\{\{\s*(.+?)\s*\}\}", re.S)


def fmt(value: Any, spec: str | None = None) -> str:
    """A value as the reports print it: ``spec`` is a ``format()`` spec; without it floats get
    4 significant digits (scientific below 1e-3 or from 1e6), booleans 'yes'/'no'.

    >>> fmt(0.000123), fmt(-199.38696, ".3f"), fmt(None)
    ('1.2e-04', '-199.387', '')
    """
    import numpy as np

    if value is None:
        return ""
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if spec:
        return format(value, spec)
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if v == 0 or not np.isfinite(v):
            return f"{v:g}"
        if abs(v) < 1e-3 or abs(v) >= 1e6:
            return f"{v:.1e}" if abs(v) < 1e-3 else f"{v:.3e}"
        return f"{v:.4g}"
    return str(value)


def _split(expr: str) -> tuple[str, str | None]:
    """``'a[1] | .3f'`` -> ``('a[1]', '.3f')``: the spec follows the last top-level ``|``."""
    depth = 0
    for i in range(len(expr) - 1, -1, -1):
        ch = expr[i]
        if ch in ")]}":
            depth += 1
        elif ch in "([{":
            depth -= 1
        elif ch == "|" and depth == 0:
            return expr[:i].strip(), expr[i + 1:].strip() or None
    return expr.strip(), None


def render_text(template: str, namespace: Mapping[str, Any]) -> str:
    """Replace every ``{{ expr }}`` / ``{{ expr | spec }}`` by ``fmt(eval(expr), spec)``."""
    def sub(m: re.Match) -> str:
        expr, spec = _split(m.group(1))
        try:
            value = eval(expr, dict(namespace))  # noqa: S307 - the notebook's own text
        except Exception as exc:  # name the placeholder, not just the exception
            raise ValueError(f"cannot evaluate {{{{ {m.group(1)} }}}} in a Markdown cell: "
                             f"{type(exc).__name__}: {exc}") from exc
        return fmt(value, spec)

    return _PLACEHOLDER.sub(sub, template)


def render(template: str, namespace: Mapping[str, Any]):
    """Display a Markdown cell with its computed values (IPython.display.Markdown)."""
    from IPython.display import Markdown, display

    display(Markdown(render_text(template, namespace)))


def table(rows: list[dict], columns: list[str] | None = None, floatfmt: str = ".6g"):
    """Rows of dicts as an HTML table for a notebook cell (IPython.display.HTML).

    Column names carry their unit, e.g. ``"x (mm)"``; values are formatted with ``floatfmt``.
    """
    from html import escape

    from IPython.display import HTML

    columns = columns or list(rows[0])

    def cell(v):
        if v is None:
            return ""
        if isinstance(v, float):
            return format(v, floatfmt)
        if isinstance(v, bool):
            return "yes" if v else "no"
        return escape(str(v))

    head = "".join(f"<th>{escape(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f"<td>{cell(r.get(c))}</td>" for c in columns) + "</tr>" for r in rows)
    return HTML(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")


def glossary(entries: Iterable[tuple[str, str]]):
    """A glossary as a Markdown table: ``(symbol, meaning)`` pairs, symbols in LaTeX or text."""
    from IPython.display import Markdown

    lines = ["| symbol | meaning |", "|---|---|"]
    lines += [f"| {s} | {m} |" for s, m in entries]
    return Markdown("\n".join(lines))


def provenance_block(machine=None, rig=None):
    """The provenance of a report as a Markdown table (see :func:`drillrivet.reports.tables.provenance`)."""
    from html import escape

    from IPython.display import Markdown

    from drillrivet.reports.tables import provenance

    p = provenance(machine=machine, rig=rig)
    lines = ["**Provenance**", "", "| item | value |", "|---|---|"]
    lines += [f"| {k} | {escape(v)} |" for k, v in p.items()]
    return Markdown("\n".join(lines))
