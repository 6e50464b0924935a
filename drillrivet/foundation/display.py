"""Short text and HTML renderings of results for a notebook, in user units (mm, degrees).

Foundation layer (stdlib and numpy only): the results' ``__repr__`` and ``_repr_html_`` are
built from these helpers, every cell escaped.

Example
-------
>>> html_table([["X", "-199.3870", "mm"]], header=["axis", "value", "unit"])[:41]
'<table class="drillrivet"><thead><tr><th>'
>>> vec([0.5449888, 0.44599, 0.70998])
'(0.5450, 0.4460, 0.7100)'
"""

from __future__ import annotations

import html
import math
from typing import Iterable, Sequence

__all__ = ["html_table", "vec", "num", "limits_text"]


def num(v, digits: int = 4) -> str:
    """A number with ``digits`` decimals ('-' for None, 'nan' kept)."""
    if v is None:
        return "-"
    v = float(v)
    if not math.isfinite(v):
        return str(v)
    return f"{v:.{digits}f}"


def vec(v, digits: int = 4) -> str:
    """A vector as '(a, b, c)' with ``digits`` decimals."""
    return "(" + ", ".join(num(x, digits) for x in v) + ")"


def limits_text(lo: float, hi: float, rotary: bool) -> str:
    """Limits (mm or radians inside) in user units: '[-35, 35] deg' or '[-1000, 1000] mm'."""
    if rotary:
        lo, hi, unit = math.degrees(lo), math.degrees(hi), "deg"
    else:
        unit = "mm"
    return f"[{lo:.6g}, {hi:.6g}] {unit}"


def html_table(rows: Iterable[Sequence], header: Sequence[str] | None = None,
               caption: str | None = None) -> str:
    """An HTML table; every cell and the caption are escaped."""
    out = ['<table class="drillrivet">']
    if caption:
        out.append(f"<caption>{html.escape(str(caption))}</caption>")
    if header:
        out.append("<thead><tr>" + "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
                   + "</tr></thead>")
    out.append("<tbody>")
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)
