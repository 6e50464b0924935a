"""`drillrivet gallery` on a six-axis robot: the robot gallery page (description, family and
decomposition, proof, round trip, the arm); a robot no family accepts is refused as `derive`
refuses it, before any kernel starts."""

import html as htmllib
import re
from pathlib import Path

from drillrivet.cli.main import main

DATA = Path(__file__).parents[1] / "data"


def _text(path: Path) -> str:
    t = path.read_text()
    t = re.sub(r"<script.*?</script>|<style.*?</style>", "", t, flags=re.S)
    return htmllib.unescape(re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", t)))


def test_robot_gallery_page(tmp_path, capsys):
    assert main(["gallery", "ur5", "--out", str(tmp_path), "-p", "POSES=12"]) == 0
    page = tmp_path / "gallery_ur5.html"
    assert str(page) in capsys.readouterr().out
    text = _text(page)
    assert "Robot gallery: ur5" in text and "{{" not in text
    assert "Family three_parallel" in text and "subproblem 4 -> q1" in text
    m = re.search(r"(\d+) of (\d+) checks hold", text)
    assert m and m.group(1) == m.group(2) and int(m.group(2)) >= 8
    m = re.search(r"Over (\d+) random joint values .* answers for (\d+);", text)
    assert m and m.group(1) == m.group(2) and int(m.group(1)) > 0
    assert "J6 (0.0, -1.0, 0.0)" in text and "<img" in page.read_text()


def test_robot_gallery_refuses_what_derive_refuses(tmp_path, capsys):
    path = str(DATA / "robot_6r_general.yaml")
    assert main(["derive", path]) == 1
    derive_err = capsys.readouterr().err
    assert main(["gallery", path, "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err.replace("drillrivet gallery:", "") == derive_err.replace("drillrivet derive:", "")
    assert not list(tmp_path.iterdir())
