"""No code is made at run time: nothing in drillrivet/runtime calls exec, eval or compile,
reads a function's source (inspect) or parses Python (ast.parse), but the documented places
below. The three-address form solve_batch evaluates is written by codegen into the generated
module (symbolic/fused.py), sealed by its hash like the rest of the module."""

from __future__ import annotations

import ast
from pathlib import Path

import drillrivet.runtime

RUNTIME = Path(drillrivet.runtime.__file__).parent
#: module -> {construct: why it is there}; every other occurrence fails the test
DOCUMENTED = {
    "modules.py": {
        "exec": "loading a cached generated module: its verified text (sha256 header, check_source) "
                "is compiled once; importlib would read the file a second time, after the check",
        "compile": "the same load",
        "ast.parse": "check_source: the cached module's statements checked against what codegen "
                     "writes before it is compiled (verification, no rewrite)",
    },
}
FORBIDDEN_CALLS = {"exec", "eval", "compile", "__import__"}
FORBIDDEN_MODULES = {"inspect", "textwrap", "dis", "types.CodeType"}


def _constructs(tree: ast.AST) -> list[tuple[str, int]]:
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in FORBIDDEN_CALLS:
            found.append((node.func.id, node.lineno))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and \
                isinstance(node.func.value, ast.Name) and node.func.value.id == "ast" and \
                node.func.attr in ("parse", "unparse"):
            found.append((f"ast.{node.func.attr}", node.lineno))
        if isinstance(node, ast.Attribute) and node.attr in ("getsource", "getsourcelines", "__code__"):
            found.append((node.attr, node.lineno))
        if isinstance(node, ast.Import):
            found += [(a.name, node.lineno) for a in node.names if a.name in FORBIDDEN_MODULES]
        if isinstance(node, ast.ImportFrom) and node.module in FORBIDDEN_MODULES:
            found.append((node.module, node.lineno))
    return found


def test_the_runtime_makes_no_code_at_run_time():
    files = sorted(RUNTIME.rglob("*.py"))
    assert len(files) > 10 and any(f.name == "batch_fused.py" for f in files)
    bad = []
    for f in files:
        allowed = DOCUMENTED.get(f.relative_to(RUNTIME).as_posix(), {})
        for what, line in _constructs(ast.parse(f.read_text(encoding="utf-8"), str(f))):
            if what not in allowed:
                bad.append(f"{f.relative_to(RUNTIME)}:{line}: {what}")
    assert not bad, bad
    assert not (RUNTIME / "exact_into.py").exists()


def test_the_check_finds_what_it_looks_for():
    """The walker is able to fail: each construct of a run-time rewrite is found."""
    src = ("import inspect\nfrom textwrap import dedent\nimport ast\n"
           "def f(g):\n    t = ast.parse(inspect.getsource(g))\n    ns = {}\n"
           "    exec(compile(t, '<x>', 'exec'), ns)\n    return eval('1'), g.__code__\n")
    assert sorted(w for w, _ in _constructs(ast.parse(src))) == sorted(
        ["inspect", "textwrap", "ast.parse", "getsource", "exec", "compile", "eval", "__code__"])
