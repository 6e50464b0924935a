"""Writing the machines' generated modules: the shipped machines' committed modules and their
index (``drillrivet/generated/__init__.py``, :func:`render_index`: structure key -> module, and
each module's sha256), a non-shipped machine's module into the cache (:func:`generate`), all
through the one atomic writer (:func:`_write`). The text is :func:`drillrivet.symbolic.codegen.render`'s.

>>> from drillrivet.symbolic.codegen_write import render_index
>>> text = render_index({"key": ("seed000", "seed 000")}, {"seed000": "ab12"})
>>> print(text[text.index("MODULES"):].rstrip())
MODULES = {
    'key': ('seed000', 'seed 000'),
}
SHA256 = {
    'seed000': 'ab12',
}
"""

from __future__ import annotations

import sys
from importlib import resources
from pathlib import Path

from drillrivet.models.machine import Machine, load_machine, shipped_machines
from drillrivet.runtime.modules import cache_file, check_cache_dir, module_name
from drillrivet.symbolic.derive import Derivation, derive

__all__ = ["render_index", "sha256_lines", "shipped", "write_shipped", "cache_path", "generate"]

COMMAND = "python -m drillrivet.symbolic.codegen"


def _generated_dir() -> Path:
    """The source folder of ``drillrivet.generated`` (committed modules; editable checkouts)."""
    return Path(str(resources.files("drillrivet.generated")))


def render_index(entries: dict[str, tuple[str, str]], hashes: dict[str, str] | None = None) -> str:
    """``drillrivet/generated/__init__.py``: structure key -> (module, machine name), and each
    module's sha256 (the runtime checks a committed module against it before importing it)."""
    lines = ['"""Generated closed-form modules of the shipped machines (GENERATED index - do not edit;',
             f'written by `{COMMAND}`). Structure key -> (module, machine); module -> sha256."""', "",
             "MODULES = {"]
    for key, (mod, name) in sorted(entries.items(), key=lambda kv: kv[1]):
        lines.append(f"    {key!r}: ({mod!r}, {name!r}),")
    lines.append("}")
    return "\n".join(lines + sha256_lines(hashes)) + "\n"


def sha256_lines(hashes: dict[str, str] | None) -> list[str]:
    """An index's ``SHA256 = {module: digest}`` block, sorted by module (the lines, no newline)."""
    return ["SHA256 = {", *(f"    {mod!r}: {digest!r}," for mod, digest in sorted((hashes or {}).items())), "}"]


def shipped() -> list[Machine]:
    return [load_machine(k) for k in shipped_machines()]


def write_shipped(check: bool = False, out_dir: Path | None = None) -> int:
    """(Re)write, or check, every shipped machine's committed module and the index."""
    out_dir = out_dir or _generated_dir()
    import hashlib

    from drillrivet.symbolic.codegen import render
    from drillrivet.symbolic.printed_check import check_printed

    stale, entries, hashes = [], {}, {}
    files = {}
    for m in shipped():
        mod = module_name(m)
        entries[m.structure_key()] = (mod, m.name)
        d = derive(m)
        text = render(m, d)
        check_printed(d, text)
        files[out_dir / f"{mod}.py"] = text
        hashes[mod] = hashlib.sha256(text.encode("utf-8")).hexdigest()
    files[out_dir / "__init__.py"] = render_index(entries, hashes)
    for path, text in files.items():
        current = path.read_text() if path.exists() else ""
        if current != text:
            stale.append(path)
            if not check:
                _write(path, text)
    if check:
        for p in stale:
            print(f"{p} is stale: run `{COMMAND}`", file=sys.stderr)
        if not stale:
            print(f"{len(files)} generated files are fresh")
        return 1 if stale else 0
    print(f"wrote {len(stale)} of {len(files)} generated files in {out_dir}")
    return 0


def cache_path(machine: Machine) -> Path:
    """Where the runtime looks for a non-shipped machine's module (see drillrivet.runtime.modules)."""
    return cache_file(machine)


def _write(path: Path, text: str, cached: bool = False) -> None:
    """Write a module through the one atomic writer, mode 0644 whatever the umask. ``cached``:
    into the cache (its directory checked, made 0700; a link or odd file there replaced, not
    written through)."""
    import os

    from drillrivet.io.files import write_atomic

    if cached:
        check_cache_dir(path.parent, create=True)
        if os.path.islink(path) or (os.path.lexists(path) and not path.is_file()):
            os.unlink(path)
    else:
        path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(str(path), lambda fh: fh.write(text))
    os.chmod(path, 0o644)


def generate(machine: Machine, out: Path | None = None) -> tuple[Path, Derivation]:
    """Derive a machine, check the printed module against the proven expressions
    (:func:`drillrivet.symbolic.printed_check.check_printed`) and write it (default: into the
    cache); returns (path, derivation)."""
    from drillrivet.symbolic.codegen import render
    from drillrivet.symbolic.printed_check import check_printed

    d = derive(machine)
    text = render(machine, d)
    check_printed(d, text)
    path = Path(out) if out is not None else cache_path(machine)
    _write(path, text, cached=out is None)
    return path, d
