"""Issue 24, writers: every output through drillrivet.io.files.write_atomic (view --out, derive
--out, check --out), with the README's --out rules; the view's HTML escapes every text taken
from a description (stored XSS). Each test failed before the fix."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from drillrivet.cli.main import main

pytestmark = pytest.mark.hostile
DATA = Path(__file__).parents[1] / "data"
SEED = Path(__file__).parents[2] / "models" / "data" / "seed000_gantry.yaml"


def run(capsys, *argv):
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


# --- view --out: refusals before any Drake work ------------------------------------------------

def test_view_out_refuses_its_machine_input(tmp_path, capsys):
    m = tmp_path / "m.yaml"
    m.write_bytes(SEED.read_bytes())
    rc, out, err = run(capsys, "view", "--machine", m, "--out", m)
    assert rc == 1 and "it is the input" in err and "Traceback" not in err
    assert m.read_bytes() == SEED.read_bytes()


@pytest.mark.parametrize("name, why", [("v.html/", "ends with a slash"), ("/dev/null", "not a regular file")])
def test_view_out_refuses_a_slash_name_and_a_device(tmp_path, capsys, name, why):
    target = name if name.startswith("/") else f"{tmp_path}/{name}"
    before = os.stat("/dev/null")
    rc, out, err = run(capsys, "view", "--out", target)
    assert rc == 1 and why in err and ".tmp" not in err
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode) and os.stat("/dev/null").st_rdev == before.st_rdev
    assert not (tmp_path / "v.html").exists()


@pytest.fixture(scope="module")
def seed_view(tmp_path_factory):
    d = tmp_path_factory.mktemp("view")
    old = os.umask(0o022)
    try:
        assert main(["view", "--out", str(d / "v.html")]) == 0
        existing = d / "e.html"
        existing.write_text("old")
        existing.chmod(0o640)
        assert main(["view", "--out", str(existing)]) == 0
    finally:
        os.umask(old)
    return d


def test_view_out_modes_follow_the_readme(seed_view):
    assert stat.S_IMODE(os.stat(seed_view / "v.html").st_mode) == 0o644       # 0666 minus umask 022
    assert stat.S_IMODE(os.stat(seed_view / "e.html").st_mode) == 0o640       # kept
    assert (seed_view / "e.html").read_text().startswith("<")
    assert not [p for p in os.listdir(seed_view) if p.endswith(".tmp")]


# --- derive --out and check --out never overwrite their input ------------------------------

def test_derive_out_refuses_its_machine_input(tmp_path, capsys):
    m = tmp_path / "m.yaml"
    m.write_bytes(SEED.read_bytes())
    rc, out, err = run(capsys, "derive", m, "--out", m, "--no-proof")
    assert rc == 1 and "it is the input" in err
    assert m.read_bytes() == SEED.read_bytes()


def test_derive_out_refuses_the_urdf_of_a_task(tmp_path, capsys):
    for f in ("tabletable.urdf", "tabletable.yaml"):
        (tmp_path / f).write_bytes((DATA / f).read_bytes())
    rc, out, err = run(capsys, "derive", tmp_path / "tabletable.yaml", "--out", tmp_path / "tabletable.urdf",
                       "--no-proof")
    assert rc == 1 and "it is the input" in err
    assert (tmp_path / "tabletable.urdf").read_bytes() == (DATA / "tabletable.urdf").read_bytes()


def test_check_out_refuses_its_printed_input(tmp_path, capsys):
    p = tmp_path / "p.md"
    text = 'machine: xyzac\nformulas:\n  - {id: "A", axis: A, printed: "acos(dz)"}\n'
    p.write_text(text)
    rc, out, err = run(capsys, "check", p, "--out", p)
    assert rc == 1 and "it is the input" in err
    assert p.read_text() == text


# --- the view's HTML escapes what a description says ------------------------------------------

def test_view_html_escapes_every_description_text():
    import numpy as np

    from drillrivet.optimization.view_scene import Decorations, annotate_html

    evil = '<img src=x onerror=alert(1)></script><script>alert(2)</script>'
    dec = Decorations()
    dec.labels = [("/drake", [0.0, 0.0, 0.0], f"joint {evil}", "#000")]
    dec.legend = [("#fff", f"rails of {evil}")]
    dec.scale_m = 1.0
    dec.duration_s = 1.0
    html = annotate_html("<html><body></body></html>", dec, f"{evil}: adjustment")
    assert "<img" not in html and "<script>alert" not in html and "</script><script>" not in html
    assert "&lt;img src=x onerror=alert(1)&gt;" in html            # the title and the legend
    assert "\\u003cimg" in html                                     # the label strings in the JS
    assert np.isfinite(dec.scale_m)
