"""The 3-D view: a self-contained Meshcat page that headless Chromium draws with the machine."""

import os
import shutil
import subprocess

import numpy as np
import pytest

from drillrivet.reports.build import find_chromium, screenshot, write_view


@pytest.fixture(scope="module")
def chromium():
    path = find_chromium()
    if path is None and shutil.which("apt-get") and os.geteuid() == 0:
        env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
        subprocess.run(["apt-get", "update", "-qq"], env=env, capture_output=True, timeout=600)
        subprocess.run(["apt-get", "install", "-y", "-qq", "chromium"], env=env, capture_output=True,
                       timeout=1200)
        path = find_chromium()
    if path is None:
        pytest.skip("Debian's chromium is not installed and could not be installed here "
                    "(needs root and apt-get); the 3-D view test needs a headless browser")
    return path


@pytest.fixture(scope="module")
def view_html(tmp_path_factory):
    return write_view(tmp_path_factory.mktemp("view"))


def test_view_is_self_contained(view_html):
    text = view_html.read_text()
    assert len(text) > 500_000 and "<script" in text
    assert "http://localhost" not in text and "ws://" not in text.split("</script>")[-1]


def test_headless_screenshot_shows_the_machine(chromium, view_html, tmp_path):
    import matplotlib.image as mpimg

    png = screenshot(view_html, tmp_path / "view.png", chromium=chromium)
    img = mpimg.imread(png)[..., :3]
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    assert img.std() > 0.05                                     # not a blank canvas
    green = np.mean((g > r + 0.15) & (g > b + 0.15))            # the bracket plate
    orange = np.mean((r > 0.7) & (g > 0.3) & (g < 0.75) & (b < 0.4))   # the upper effector
    blue = np.mean((b > r + 0.25) & (b > g + 0.1))              # the lower effector
    # the camera frames the whole machine (rails, portal, columns), so the bracket is ~2 % of it
    assert green > 0.015 and orange > 2e-4 and blue > 2e-4, (green, orange, blue)
    red = np.mean((r > 0.75) & (g < 0.35) & (b < 0.35))        # the normal's arrow, P
    grey = np.mean((abs(r - g) < 0.03) & (abs(g - b) < 0.03) & (r > 0.3) & (r < 0.55))   # gantry
    panel = np.mean((b > r + 0.05) & (b > 0.75) & (g > 0.75))  # the panel (light steel blue)
    assert red > 2e-4 and grey > 5e-3 and panel > 1e-3, (red, grey, panel)
    h, w = img.shape[:2]
    legend = img[int(0.75 * h):h - 12, 12:int(0.3 * w)]        # the legend box, bottom left
    assert np.mean(legend.min(axis=2) > 0.93) > 0.5


def test_view_has_labels_legend_and_time_slider(view_html):
    text = view_html.read_text()
    for needle in ('id="dr-legend"', 'id="dr-slider"', "A1 (rotation about x)", "X (slide along x)",
                   "O_w (work frame)", "T (opposed tool", "normal O"):
        assert needle in text, needle


def test_view_command_writes_the_page_or_nothing(tmp_path, capsys):
    from drillrivet.cli.main import main

    out = tmp_path / "view.html"
    assert main(["view", "--out", str(out), "--point", "-2900", "600", "500",
                 "--normal", "0.050025", "-0.200102", "0.978497"]) == 0
    assert out.stat().st_size > 500_000 and 'id="dr-slider"' in out.read_text()
    bad = tmp_path / "bad.html"
    assert main(["view", "--out", str(bad), "--point", "-2900", "600", "500", "--normal", "0", "1", "0"]) == 1
    assert "no adjusted pose" in capsys.readouterr().err        # Drake IK: a typed error, exit 1
    assert not bad.exists() and [p.name for p in tmp_path.iterdir()] == ["view.html"]


def test_view_of_another_shipped_machine(tmp_path):
    from drillrivet.cli.main import main

    out = tmp_path / "xyzac.html"
    assert main(["view", "--machine", "xyzac", "--out", str(out)]) == 0
    text = out.read_text()
    assert "xyzac-table-table" in text and "work table (work chain A-C)" in text and "POGO" not in text


@pytest.mark.parametrize("name", ["xyzac", "tests/data/tabletable.yaml"])
def test_any_machine_renders_from_the_generic_plant(name, tmp_path):
    """A machine-tool description and a URDF one: the view builds, draws the tool and the work
    plate, and saves a self-contained page (no closed form: the pose comes from Drake's FK)."""
    from pathlib import Path

    from drillrivet.models.machine import load_machine
    from drillrivet.optimization.view import MachineView, adjustment_values, write_adjustment_html

    root = Path(__file__).resolve().parents[2]
    m = load_machine(root / name if name.endswith(".yaml") else name)
    view = MachineView(m)
    names = {view.plant.GetBodyFromFrameId(view.mp.scene_graph.model_inspector().GetFrameId(g)).name()
             for g in view.mp.scene_graph.model_inspector().GetAllGeometryIds()}
    assert view.mp.frame("tool").body().name() in names and view.mp.frame("work").body().name() in names
    values, point, direction = adjustment_values(m)
    P, n = view.mp.tool_in_work(view.mp.positions(values))
    assert np.allclose(P, point, atol=1e-9) and np.allclose(n, direction, atol=1e-12)
    out = write_adjustment_html(tmp_path / "v.html", m)
    assert out.stat().st_size > 500_000
