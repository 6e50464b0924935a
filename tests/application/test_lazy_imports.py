"""pydrake is imported only by the commands that need it (crosscheck, fk), never by
``drillrivet --help``, ``drillrivet ik`` or the runtime; nothing in drillrivet/ imports
``optimization`` (or pydrake) at module import time."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

PROBE = """
import contextlib, io, sys
out = io.StringIO()
with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
    try:
{code}
    except SystemExit:
        pass
mods = sorted(m for m in ("pydrake", "drillrivet.optimization.plant", "drillrivet.optimization.ik_program")
              if m in sys.modules)
print(",".join(mods))
"""


def _loaded(code: str) -> str:
    body = "\n".join("        " + line for line in code.splitlines())
    r = subprocess.run([sys.executable, "-c", PROBE.format(code=body)], capture_output=True,
                       text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    return r.stdout.strip()


@pytest.mark.parametrize("argv", [["--help"], ["ik"], ["ik", "--json"], ["crosscheck", "--help"],
                                  ["fk", "--help"]])
def test_commands_that_need_no_drake_do_not_import_it(argv):
    assert _loaded(f"from drillrivet.cli.main import main\nmain({argv!r})") == ""


def test_import_of_the_package_and_the_optimization_namespace_is_light():
    assert _loaded("import drillrivet, drillrivet.optimization\n"
                   "import drillrivet.cli.commands.crosscheck, drillrivet.cli.commands.fk") == ""


def test_crosscheck_and_fk_do_import_drake():
    """Positive control: the probe does see pydrake when a command needs it."""
    got = _loaded("from drillrivet.cli.main import main\nmain(['crosscheck', '--samples', '1', '--no-wide', '--json'])")
    assert "pydrake" in got.split(",")
    got = _loaded("from drillrivet.cli.main import main\nmain(['fk', '--table2', '--json'])")
    assert "pydrake" in got.split(",")


def _module_level_imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names = []
    for node in tree.body:                       # module level only (not inside functions)
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.append(node.module)
    return names


def test_runtime_modules_import_neither_drake_nor_optimization_at_module_level():
    files = sorted((ROOT / "drillrivet").rglob("*.py"))
    assert files
    bad = {}
    for f in files:
        heavy = [n for n in _module_level_imports(f)
                 if n.split(".")[0] == "pydrake" or n.startswith("drillrivet.optimization")
                 or n.split(".")[0] == "optimization"]
        if heavy:
            bad[str(f.relative_to(ROOT))] = heavy
    assert bad == {}


def test_optimization_modules_do_not_import_symbolic_or_sympy():
    for f in sorted((ROOT / "optimization").glob("*.py")):
        for n in _module_level_imports(f):
            assert not n.startswith(("drillrivet.symbolic", "sympy")), (f.name, n)
