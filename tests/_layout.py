"""The package laid out as installed, for tools that walk one folder per package.

The package's subpackages live in root folders mapped by ``package-dir`` (models/, symbolic/,
optimization/, calibration/, notebooks/); an editable install reaches them through an import
hook that static tools (import-linter, pyright) do not follow. :func:`installed_layout` copies
the sources into a temporary tree as a wheel would lay them out, with pyproject.toml beside.
"""

import shutil
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAPPED = {"models": "models", "symbolic": "symbolic", "optimization": "optimization",
          "calibration": "calibration", "notebooks": "notebooks"}


def installed_layout(tmp: Path) -> Path:
    """``tmp/drillrivet/...`` as installed, and ``tmp/pyproject.toml``; returns ``tmp``."""
    pkg = tmp / "drillrivet"
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    shutil.copytree(ROOT / "drillrivet", pkg, ignore=ignore)
    for sub, folder in MAPPED.items():
        if (ROOT / folder / "__init__.py").exists():
            shutil.copytree(ROOT / folder, pkg / sub, ignore=ignore)
    shutil.copy(ROOT / "pyproject.toml", tmp / "pyproject.toml")
    return tmp
