"""Every notebook is a test: executed top to bottom with small sizes injected through its
``parameters`` cell; no cell may fail, and the HTML is a document (summary first, provenance
naming the commit, no code lines)."""

import re

import jupytext
import pytest

from drillrivet.reports.notebook import render_text
from drillrivet.models.machine import shipped_machines
from drillrivet.reports.build import GALLERY, QUICK_PARAMETERS, execute, jobs, notebook_paths, notebooks_dir
from drillrivet.reports.document import parameter_names, prepare, write
from drillrivet.reports.tables import git_commit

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
    if path.stem in QUICK_PARAMETERS:           # the reports of this repository's own notebooks
        body = text[text.index("<body"):]
        assert 'class="highlight hl-ipython3"' not in body and "jp-InputPrompt" not in body, \
            "code is visible in the default HTML"
        assert "{{" not in body, "a Markdown placeholder was not rendered"
        headings = re.findall(r"<h2[^>]*>(.*?)<a", body)
        assert headings and headings[0] == "Summary", headings[:3]
        assert "Provenance" in body and "Glossary" in body
        commit = git_commit().split()[0]
        assert commit in body
        _, coded = write(nb, path.stem + "_code", tmp_path, with_code=True)
        assert "<details><summary>code</summary>" in coded.read_text()


def test_the_gallery_has_one_page_per_shipped_machine(tmp_path):
    pages = [(stem, params) for path, stem, params in jobs() if path.stem == GALLERY]
    assert [s for s, _ in pages] == [f"gallery_{n}" for n in shipped_machines()] and len(pages) >= 2
    # one page executed here (small grid), the others by `make report`
    nb = execute(notebooks_dir() / f"{GALLERY}.py", timeout=600, quick=True, parameters={"MACHINE": "xyzbc"})
    _, html = write(nb, "gallery_xyzbc", tmp_path)
    body = html.read_text()
    assert "xyzbc" in body and "proved" in body and 'class="highlight hl-ipython3"' not in body


def test_the_gallery_has_one_page_per_shipped_robot():
    from drillrivet.models.robot import shipped_robots
    from drillrivet.reports.build import GALLERY_ROBOT

    pages = [(stem, params) for path, stem, params in jobs() if path.stem == GALLERY_ROBOT]
    assert pages == [(f"gallery_{n}", {"ROBOT": n}) for n in shipped_robots()] and len(pages) >= 3
    # the robot page itself is executed by tests/reports/test_robot_gallery.py


@pytest.mark.parametrize("stem", sorted(QUICK_PARAMETERS))
def test_quick_parameters_are_assigned_in_the_parameters_cell(stem):
    nb = jupytext.read(next(p for p, s, _ in jobs() if p.stem == stem))
    assert set(QUICK_PARAMETERS[stem]) <= set(parameter_names(nb))


def test_an_unknown_parameter_is_an_error():
    nb = jupytext.read(PATHS[0])
    with pytest.raises(ValueError, match="NOT_A_PARAMETER"):
        prepare(nb, {"NOT_A_PARAMETER": 1})


def test_markdown_placeholders_are_rendered_with_the_formatter():
    assert render_text("{{ x | .2f }} mm; {{ d['a'] }}; {{ 1 | 1 }}", {"x": 2 / 3, "d": {"a": 5}}) \
        == "0.67 mm; 5; 1"
    with pytest.raises(ValueError, match="missing"):
        render_text("{{ missing }}", {})
