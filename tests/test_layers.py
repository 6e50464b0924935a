"""The layers of the package, enforced by import-linter (contracts in pyproject.toml).

The package's subpackages live in root folders mapped by ``package-dir`` (models/, symbolic/,
optimization/, calibration/); import-linter walks one folder per package, so the test lays the
package out as installed (a copy of the sources in a temporary tree, as a wheel would) and runs
``lint-imports`` on it. A negative control shows the contracts can fail.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from _layout import MAPPED, ROOT, installed_layout


def _lint(tmp: Path) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).parent / "lint-imports"
    env = dict(os.environ, PYTHONPATH=str(tmp))
    return subprocess.run([str(exe), "--no-cache"], cwd=tmp, env=env, capture_output=True, text=True,
                          timeout=300)


@pytest.fixture
def layout(tmp_path):
    return installed_layout(tmp_path)


def test_import_contracts_hold(layout):
    r = _lint(layout)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Contracts: 4 kept, 0 broken" in r.stdout, r.stdout


def test_a_runtime_module_importing_sympy_breaks_a_contract(layout):
    """Negative control: the contracts see imports inside the mapped subpackages too."""
    f = layout / "drillrivet" / "runtime" / "branches.py"
    f.write_text(f.read_text() + "\n\ndef _bad():\n    import sympy  # noqa\n"
                 "    from drillrivet.symbolic import derive  # noqa\n")
    m = layout / "drillrivet" / "models" / "machine.py"
    m.write_text(m.read_text() + "\n\ndef _bad():\n    from drillrivet.runtime import solve  # noqa\n")
    r = _lint(layout)
    assert r.returncode == 1
    assert "3 broken" in r.stdout, r.stdout
    assert "drillrivet.runtime.branches -> sympy" in r.stdout
    assert "drillrivet.models.machine -> drillrivet.runtime.solve" in r.stdout


def test_package_code_finds_files_through_importlib_resources():
    """No ``__file__`` arithmetic in the package (a non-editable install must work)."""
    offenders = []
    for folder in ["drillrivet", *MAPPED.values()]:
        for f in (ROOT / folder).rglob("*.py"):
            if "__file__" in f.read_text() and "generated" not in f.parts:
                offenders.append(str(f.relative_to(ROOT)))
    assert offenders == []
