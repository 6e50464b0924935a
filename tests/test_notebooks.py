"""Every notebook is a test: executed top to bottom (small sizes), no cell may fail."""

import pytest

from drillrivet.reporting import execute, notebook_paths, write

PATHS = notebook_paths()


def test_there_are_notebooks():
    assert PATHS, "notebooks/NN_*.py missing"


@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_notebook_executes_without_error(path, tmp_path):
    nb = execute(path, timeout=600, quick=True)
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors
    ipynb, html = write(nb, path.stem, tmp_path)
    text = html.read_text()
    assert "<html" in text.lower() and len(text) > 10_000
