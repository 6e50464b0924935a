"""Small helpers the notebooks use (so that they hold no logic of their own)."""

from __future__ import annotations

import os


def quick() -> bool:
    """True when the notebooks run with small sample sizes (the test suite sets DRILLRIVET_QUICK=1)."""
    return os.environ.get("DRILLRIVET_QUICK", "") not in ("", "0")


def size(full: int, small: int) -> int:
    """``full`` for reports, ``small`` under the test suite."""
    return small if quick() else full


def table(rows: list[dict], columns: list[str] | None = None, floatfmt: str = ".6g"):
    """Rows of dicts as an HTML table for a notebook cell (IPython.display.HTML)."""
    from html import escape

    from IPython.display import HTML

    columns = columns or list(rows[0])

    def cell(v):
        if v is None:
            return ""
        if isinstance(v, float):
            return format(v, floatfmt)
        return escape(str(v))

    head = "".join(f"<th>{escape(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f"<td>{cell(r.get(c))}</td>" for c in columns) + "</tr>" for r in rows)
    return HTML(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
