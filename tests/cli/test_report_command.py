"""``drillrivet report`` on a user's own notebook in a temporary folder and ``drillrivet gallery``
on a description outside the package: the same document as the shipped reports (values
rendered, Summary first, provenance naming the commit, no code), nothing written on failure."""

import re

import pytest

from drillrivet.cli.main import main
from drillrivet.reports.tables import git_commit

pytestmark = [pytest.mark.slow, pytest.mark.notebook]

NOTEBOOK = '''# %% tags=["parameters"]
N = 3
LABEL = "default"

# %%
import numpy as np
import drillrivet
sol = drillrivet.solve([-3009.117, 533.120, 522.966], [-0.0077771, -0.310949, 0.950395])
squares = np.arange(N) ** 2
MARKER_IN_CODE = "this code line must not be in the document"
data = open("input.txt").read().strip()       # relative to the notebook's own folder

# %% [markdown]
# # A study of my own: {{ LABEL }}
#
# X = {{ sol.axes["X"] | .3f }} mm; the squares below {{ N }} sum to {{ squares.sum() }}; {{ data }}.

# %%
print("a cell's output")

# %% [markdown] tags=["summary"]
# ## Summary
#
# | item | value |
# |---|---|
# | N | {{ N }} |
'''


def _body(path):
    text = path.read_text()
    return text[text.index("<body"):]


@pytest.fixture()
def study(tmp_path):
    folder = tmp_path / "my study"
    folder.mkdir()
    (folder / "study.py").write_text(NOTEBOOK)
    (folder / "input.txt").write_text("read from input.txt\n")
    return folder / "study.py"


def test_a_user_notebook_becomes_a_document(study, tmp_path, capsys):
    out = tmp_path / "out"
    rc = main(["report", str(study), "-p", "N=5", "-p", "LABEL=tuned", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["study.html", "study.ipynb"]
    body = _body(out / "study.html")
    assert "A study of my own: tuned" in body
    assert "X = -199.387 mm; the squares below 5 sum to 30; read from input.txt." in body
    assert "{{" not in body and "MARKER_IN_CODE" not in body and "jp-InputPrompt" not in body
    assert 'class="highlight hl-ipython3"' not in body
    assert "a cell&#39;s output" in body or "a cell's output" in body
    headings = [re.sub(r"<[^>]+>", "", h).strip() for h in re.findall(r"<h[12][^>]*>(.*?)</h[12]>", body, re.S)]
    assert headings[:3] == ["A study of my own: tuned¶", "Summary¶", "Provenance¶"] or \
        [h.rstrip("¶") for h in headings[:3]] == ["A study of my own: tuned", "Summary", "Provenance"], headings
    assert git_commit().split()[0] in body and "study.py, sha256" in body
    assert "N = 5, LABEL = &#x27;tuned&#x27;" in body or "N = 5, LABEL = 'tuned'" in body
    coded = tmp_path / "coded"
    assert main(["report", str(study), "--with-code", "--out", str(coded)]) == 0
    assert "<details><summary>code</summary>" in (coded / "study.html").read_text()


def test_a_failing_cell_or_an_unknown_parameter_writes_nothing(study, tmp_path, capsys):
    out = tmp_path / "out"
    rc = main(["report", str(study), "-p", "NOT_THERE=1", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 1 and "NOT_THERE" in err and err.count("\n") == 1, err
    study.write_text(NOTEBOOK.replace('print("a cell\'s output")', "1 / 0"))
    rc = main(["report", str(study), "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 1 and err.startswith("drillrivet report: error: ") and "ZeroDivisionError" in err, err
    assert "cell 4" in err and err.count("\n") == 1, err
    assert not out.exists() or not any(out.iterdir())
    with pytest.raises(SystemExit) as e:                    # a malformed -p: the parser refuses
        main(["report", str(study), "-p", "no equals sign"])
    assert e.value.code == 2


def test_gallery_of_a_description_outside_the_package(tmp_path, capsys):
    from importlib import resources

    text = (resources.files("drillrivet.models") / "data" / "headhead_machine.yaml").read_text()
    mine = tmp_path / "descriptions" / "mine.yaml"
    mine.parent.mkdir()
    mine.write_text(text.replace("name: headhead-gantry", "name: my-fork-head"))
    out = tmp_path / "out"
    rc = main(["gallery", str(mine), "-p", "GRID_A=13", "-p", "GRID_B=13", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    body = _body(out / "gallery_my-fork-head.html")
    assert "my-fork-head" in body and str(mine) in body and "proved" in body
    assert 'class="highlight hl-ipython3"' not in body and "{{" not in body
    # the reach maps near the work, not at the zero pose 820 mm above the table
    assert "P = (0, 40, 120) mm" in body
    pct = float(re.search(r"reachable directions \(±90° × ±90°\)</td>\s*<td>([\d.]+) %", body).group(1))
    assert 0 < pct < 100
