"""The import graph of the package: no import cycle, and every module in a layer's folder.

The graph is read with ``ast`` from the sources as pyproject's ``package-dir`` maps them (the
root folders models/, symbolic/, optimization/, calibration/ are subpackages of drillrivet), so
it is the graph of the installed package. Its edges are the *module-level* imports, the ones
that run when a module is imported (function-level imports are the package's way to load
lazily and cannot deadlock an import; imports under ``if TYPE_CHECKING:`` never run). An edge
goes to the most specific module named: ``from drillrivet.io import strict`` is an edge to
``drillrivet.io.strict``. A parent package being imported first is not an edge of its own.

Negative controls show that a cycle introduced into a copy of the tree, and a module outside
every layer, are found.
"""

from __future__ import annotations

import ast
import graphlib
import shutil
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: package data that happen to be .py files (notebooks: executed, never imported by the package)
DATA_PACKAGES = ("drillrivet.notebooks",)
#: the entry modules above the layers: the lazy curated API (``import drillrivet``) and
#: ``python -m drillrivet`` (which calls the cli layer)
ENTRY_MODULES = ("drillrivet", "drillrivet.__main__")


def package_dirs(root: Path = ROOT) -> dict[str, Path]:
    """Package name -> folder, from pyproject's ``[tool.setuptools.package-dir]``."""
    cfg = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]
    return {pkg: root / folder for pkg, folder in cfg["package-dir"].items() if pkg}


def modules(root: Path = ROOT) -> dict[str, Path]:
    """Every module of the ``drillrivet`` namespace -> its file (mapped folders win over the
    root folder's subfolders of the same name, as in the wheel)."""
    dirs = package_dirs(root)
    out: dict[str, Path] = {}
    for pkg, folder in sorted(dirs.items(), key=lambda kv: kv[0].count(".")):
        for f in sorted(folder.rglob("*.py")):
            rel = f.relative_to(folder).with_suffix("")
            parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
            sub = ".".join((pkg, *parts))
            inside = next((p for p in dirs if p != pkg and (sub == p or sub.startswith(p + "."))
                           and p.count(".") > pkg.count(".")), None)
            if inside is None and "__pycache__" not in rel.parts:
                out[sub] = f
    return {m: f for m, f in out.items() if not m.startswith(DATA_PACKAGES)}


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _module_level_imports(tree: ast.Module):
    """Import statements that run on import: top level, and inside top-level ``if`` (not
    ``TYPE_CHECKING``), ``try`` and ``with`` blocks; not inside functions or classes."""
    stack = list(tree.body)
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        elif isinstance(node, ast.If):
            stack += node.orelse if _is_type_checking(node.test) else node.body + node.orelse
        elif isinstance(node, ast.Try):
            stack += node.body + node.orelse + node.finalbody + [s for h in node.handlers for s in h.body]
        elif isinstance(node, ast.With):
            stack += node.body


def import_graph(root: Path = ROOT) -> dict[str, set[str]]:
    """Module -> the package modules it imports at module level."""
    mods = modules(root)
    graph: dict[str, set[str]] = {}
    for name, f in mods.items():
        is_pkg = f.name == "__init__.py"
        edges: set[str] = set()
        for node in _module_level_imports(ast.parse(f.read_text(), str(f))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                base = node.module or ""
                if node.level:
                    anchor = name.split(".") if is_pkg else name.split(".")[:-1]
                    anchor = anchor[:len(anchor) - (node.level - 1)]
                    base = ".".join([*anchor, *([base] if base else [])])
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
            for t in targets:
                while t and t not in mods:         # `import a.b.c` of a module or a name in it
                    t = t.rpartition(".")[0]
                if t and t != name:
                    edges.add(t)
        graph[name] = edges
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle of the graph (its modules, the first repeated at the end), or None."""
    try:
        graphlib.TopologicalSorter(graph).prepare()
    except graphlib.CycleError as exc:
        return list(exc.args[1])
    return None


def layer_packages(root: Path = ROOT) -> list[str]:
    """The packages of the import-linter layers contract (``a | b`` and ``a : b`` split)."""
    cfg = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["importlinter"]
    layers = next(c["layers"] for c in cfg["contracts"] if c["type"] == "layers")
    return [p.strip() for layer in layers for p in layer.replace(":", "|").split("|")]


def outside_layers(root: Path = ROOT) -> list[str]:
    layers = layer_packages(root)
    return sorted(m for m in modules(root) if m not in ENTRY_MODULES
                  and not any(m == p or m.startswith(p + ".") for p in layers))


def test_the_graph_sees_the_whole_package():
    graph = import_graph()
    # every layer and mapped subpackage is there, with the edges a reader sees in the files
    for pkg in layer_packages():
        assert any(m == pkg or m.startswith(pkg + ".") for m in graph), pkg
    assert len(graph) > 120, len(graph)
    assert "drillrivet.io.strict_yaml" in graph["drillrivet.io.strict"]
    assert "drillrivet.foundation.errors" in graph["drillrivet.io.strict_yaml"]
    assert "drillrivet.calibration.result" in graph["drillrivet.calibration.calibrate"]   # a mapped folder
    assert "drillrivet.application.api" not in graph["drillrivet"]    # TYPE_CHECKING and lazy: no edge


def test_no_import_cycle():
    assert find_cycle(import_graph()) is None, " -> ".join(find_cycle(import_graph()) or [])


def test_every_module_is_in_a_layer():
    assert outside_layers() == []


@pytest.fixture
def tree(tmp_path):
    """A copy of the package's sources and pyproject (the negative controls edit it)."""
    for folder in {p.relative_to(ROOT).parts[0] for p in package_dirs().values()}:
        shutil.copytree(ROOT / folder, tmp_path / folder,
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "generated"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


def test_a_cycle_introduced_is_found(tree):
    """Negative control: io.strict_yaml importing io.strict at module level closes a cycle
    (strict imports strict_yaml); the same import inside a function does not."""
    f = tree / "drillrivet" / "io" / "strict_yaml.py"
    text = f.read_text()
    f.write_text(text + "\n\ndef _later():\n    from drillrivet.io import strict  # noqa\n")
    assert find_cycle(import_graph(tree)) is None
    f.write_text(text.replace("from drillrivet.foundation.errors import InputFileError",
                              "from drillrivet.foundation.errors import InputFileError\n"
                              "from drillrivet.io import strict  # noqa", 1))
    cycle = find_cycle(import_graph(tree))
    assert cycle is not None and set(cycle) == {"drillrivet.io.strict", "drillrivet.io.strict_yaml"}, cycle


def test_a_longer_cycle_through_a_mapped_folder_is_found(tree):
    """Negative control: models.machine importing application.api at module level (api imports
    models.machine) is a cycle across layers and folders."""
    f = tree / "models" / "machine.py"
    f.write_text("import drillrivet.application.api  # noqa\n" + f.read_text())
    cycle = find_cycle(import_graph(tree))
    assert cycle is not None and {"drillrivet.models.machine", "drillrivet.application.api"} <= set(cycle), cycle


def test_a_module_outside_the_layers_is_found(tree):
    (tree / "drillrivet" / "stray.py").write_text("X = 1\n")
    (tree / "drillrivet" / "misc").mkdir()
    (tree / "drillrivet" / "misc" / "__init__.py").write_text("")
    assert outside_layers(tree) == ["drillrivet.misc", "drillrivet.stray"]
