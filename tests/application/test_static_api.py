"""Static tools see the curated API: basedpyright (pyright's engine, from PyPI with its Node.js
runtime inside a wheel) resolves every name of ``drillrivet.__all__`` through the package's
``TYPE_CHECKING`` block, with the signature the function has at run time.

At run time the names load lazily (``drillrivet.__getattr__``), which a static tool cannot
follow: without the ``TYPE_CHECKING`` imports each name would be ``Any`` (what ``__getattr__``
returns; the negative control removes one). The checker runs on the package laid out as installed (tests/_layout.py):
an editable install's import hook is invisible to it.
"""

from __future__ import annotations

import inspect
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import drillrivet
from _layout import installed_layout

EXE = Path(sys.executable).parent / "basedpyright"


def _revealed(layout: Path, names) -> dict[str, str]:
    """name -> the type basedpyright reveals for ``drillrivet.NAME`` ('' when it reveals none)."""
    probe = layout / "probe_api.py"
    probe.write_text("import drillrivet\n" + "".join(f"reveal_type(drillrivet.{n})\n" for n in names))
    r = subprocess.run([str(EXE), "--pythonpath", sys.executable, "--outputjson", probe.name],
                       cwd=layout, capture_output=True, text=True, timeout=600)
    out = json.loads(r.stdout)
    errors = [d["message"] for d in out["generalDiagnostics"] if d["severity"] == "error"]
    assert not errors, errors
    types = {}
    for d in out["generalDiagnostics"]:
        m = re.match(r'Type of "drillrivet\.(\w+)" is "(.*)"$', d["message"], re.S)
        if d["severity"] == "information" and m:
            types[m.group(1)] = m.group(2)
    return {n: types.get(n, "") for n in names}


@pytest.fixture(scope="module")
def revealed(tmp_path_factory):
    if not EXE.exists():
        pytest.fail("basedpyright is not installed: pip install -e '.[test]' -c constraints.txt")
    return _revealed(installed_layout(tmp_path_factory.mktemp("static")), drillrivet.__all__)


def _parameters_in_order(text: str, params) -> bool:
    at = 0
    for p in params:
        m = re.compile(rf"(?:\(|, )\**{p.name}: ").search(text, at)
        if m is None:
            return False
        at = m.end()
    return True


@pytest.mark.parametrize("name", drillrivet.__all__)
def test_every_public_name_is_seen_with_its_signature(revealed, name):
    obj = getattr(drillrivet, name)
    got = revealed[name]
    assert got not in ("", "Unknown", "Any"), f"{name}: the checker does not see it ({got!r})"
    if inspect.isclass(obj):
        assert got == f"type[{name}]", got
    else:
        sig = inspect.signature(obj)
        assert got.startswith("(") and ") -> " in got, got
        assert _parameters_in_order(got, sig.parameters.values()), (name, str(sig), got)
        if sig.return_annotation is not inspect.Signature.empty:
            assert not got.endswith("-> Unknown"), got


def test_a_name_missing_from_the_type_checking_block_is_unknown(tmp_path):
    """Negative control: the lazy name alone (no TYPE_CHECKING import) is invisible statically:
    the checker sees only what ``__getattr__`` returns (``Any``), no signature."""
    layout = installed_layout(tmp_path)
    init = layout / "drillrivet" / "__init__.py"
    line = "    from drillrivet.application.adjust import adjust as adjust\n"
    text = init.read_text()
    assert line in text
    init.write_text(text.replace(line, ""))
    got = _revealed(layout, ["adjust", "solve"])
    assert got["adjust"] in ("", "Unknown", "Any"), got
    assert got["solve"].startswith("(point: "), got


def test_the_checker_is_the_pinned_one():
    """The version constraints.txt pins (a newer engine may reveal types differently)."""
    pins = dict(line.split("==") for line in (Path(__file__).resolve().parents[2] / "constraints.txt")
                .read_text().splitlines() if "==" in line and not line.startswith("#"))
    from importlib.metadata import version
    assert version("basedpyright") == pins["basedpyright"]
    assert shutil.which(str(EXE))
