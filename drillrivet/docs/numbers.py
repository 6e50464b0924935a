"""Numbers in the Markdown docs that the code computes are written by the code.

A computed passage is marked in the Markdown file as::

    <!-- computed: NAME -->text<!-- /computed -->

(inline, or around a fenced block). ``python -m drillrivet.docs.numbers`` rewrites every such
passage in README.md and docs/*.md from :data:`COMPUTED` (NAME -> function returning the
text); ``--check`` only reports stale ones (exit 1), and ``tests/docs/test_docnumbers.py`` fails
when one is stale. Timings are never written into the docs: they point to BENCHMARKS.md.

Example
-------
>>> update("a <!-- computed: x -->old<!-- /computed --> b", {"x": lambda: "new"})
'a <!-- computed: x -->new<!-- /computed --> b'
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import re
import sys
from pathlib import Path

from drillrivet.reports.tables import checkout_root
from typing import Callable, Mapping

ROOT = checkout_root()         # README.md and docs/ live in the checkout, not in the package

__all__ = ["COMPUTED", "update", "doc_files", "stale", "below", "main"]

_MARK = re.compile(r"(<!-- computed: (?P<name>[\w.-]+) -->)(?P<body>.*?)(<!-- /computed -->)", re.S)


def below(x: float) -> str:
    """The next power of ten above ``|x|``, for round-off-sized results that vary between
    platforms in their digits but not in their order: ``below(1.6e-13) == '1e-12'``."""
    return f"1e{math.floor(math.log10(abs(x))) + 1:d}" if x else "0"


def _demo_output() -> str:
    from drillrivet.cli.main import main as cli

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        cli(["calibrate", "--demo"])
    return buf.getvalue()


_cache: dict[str, object] = {}


def _noise_free():
    if "noise_free" not in _cache:
        from drillrivet.calibration import example as ex

        _cache["noise_free"] = ex.reproduce(noise=0.0)
    return _cache["noise_free"]


def _seed001_demo() -> str:
    """`drillrivet calibrate --demo` from the rig table on (its header carries a timing)."""
    out = _demo_output()
    lines = out.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("Calibrated rig beside"))
    return "\n```\n" + "\n".join(lines[start:]).rstrip() + "\n```\n"


def _seed001_readings_span() -> str:
    r = _noise_free()["readings"]
    return f"{r.min():.1f}-{r.max():.1f} mm"


def _seed001_noise_free() -> str:
    r = _noise_free()
    return (f"below {below(r['calibrated_max_origin_error_mm'])} mm and "
            f"{below(r['calibrated_max_direction_error_deg'])} deg")


#: NAME -> the text of that computed passage
COMPUTED: dict[str, Callable[[], str]] = {
    "seed001-demo": _seed001_demo,
    "seed001-readings-span": _seed001_readings_span,
    "seed001-noise-free": _seed001_noise_free,
}


def update(text: str, computed: Mapping[str, Callable[[], str]] = COMPUTED) -> str:
    """``text`` with every computed passage rewritten (unknown names are an error)."""
    def sub(m: re.Match) -> str:
        name = m.group("name")
        if name not in computed:
            raise KeyError(f"unknown computed passage {name!r} (known: {sorted(computed)})")
        return m.group(1) + computed[name]() + m.group(4)

    return _MARK.sub(sub, text)


def doc_files() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _normalise(text: str) -> str:
    """Round-off-sized numbers in e-notation (< 1e-9) compare equal whatever their digits."""
    return re.sub(r"\b\d\.\de-(1\d|[2-9]\d)\b", "~0", text)


def stale() -> list[Path]:
    """The doc files whose computed passages differ from what the code gives now."""
    return [p for p in doc_files() if _MARK.search(p.read_text())
            and _normalise(update(p.read_text())) != _normalise(p.read_text())]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m drillrivet.docs.numbers", description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="report stale passages, write nothing")
    args = ap.parse_args(argv)
    if args.check:
        bad = stale()
        for p in bad:
            print(f"stale: {p.relative_to(ROOT)} (run python -m drillrivet.docs.numbers)", file=sys.stderr)
        return 1 if bad else 0
    for p in doc_files():
        text = p.read_text()
        new = update(text)
        if new != text:
            p.write_text(new)
            print(f"rewrote {p.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
