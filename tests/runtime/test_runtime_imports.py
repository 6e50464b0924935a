"""The runtime needs neither sympy nor pydrake; `drillrivet --help` stays light."""

import subprocess
import sys

PROBE = """
import sys
{code}
heavy = sorted(m for m in ("sympy", "pydrake", "drillrivet.symbolic", "drillrivet.optimization")
               if m in sys.modules)
print(",".join(heavy))
"""


def _heavy(code: str) -> str:
    r = subprocess.run([sys.executable, "-c", PROBE.format(code=code)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r.stdout.strip()


def test_solve_imports_no_sympy_no_drake():
    assert _heavy("import drillrivet as d\nd.solve([-3009, 533, 523], [0, 0, 1])\n"
                  "d.solve_batch([[-3009, 533, 523]], [[0, 0, 1]])") == ""


def test_cli_ik_imports_no_sympy_no_drake():
    assert _heavy("import contextlib, io\nfrom drillrivet.cli.main import main\n"
                  "with contextlib.redirect_stdout(io.StringIO()):\n    main(['ik', '--json'])") == ""


def test_help_imports_no_sympy_no_drake():
    assert _heavy("from drillrivet.cli.main import build_parser\nbuild_parser().format_help()") == ""
