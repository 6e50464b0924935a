"""`make docs`: the API reference, the user guide, the task pages and the CLI reference build
from the sources; the API's landing page shows every public name with its signature and
docstring."""

import html as htmllib
import inspect
import re

import pytest

import drillrivet
from drillrivet.cli.main import COMMANDS
from drillrivet.docs.site import REFERENCE, TASKS, api_modules, build, readme_sections

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    return build(tmp_path_factory.mktemp("docs"))


def _section(text: str, heading: str) -> str:
    """The index's list under ``<h2>heading</h2>``."""
    m = re.search(rf"<h2>{re.escape(heading)}</h2><ul>(.*?)</ul>", text, re.S)
    assert m, heading
    return m.group(1)


def test_index_links_every_page_and_they_exist(site):
    text = site.read_text()
    hrefs = re.findall(r"href=['\"]([^'\"#]+)", text)
    assert "api/drillrivet.html" in hrefs and "cli.html" in hrefs
    guide = [h for h in hrefs if h.startswith("guide/")]
    titles = [t for t, _ in readme_sections()]
    assert len(guide) == len(titles) - ("Benchmarks" in titles)      # Benchmarks: the docs page
    assert len(hrefs) > len(guide) + len(TASKS) + len(REFERENCE)
    for h in hrefs:
        assert (site.parent / h).exists(), h


def test_index_lists_benchmarks_once_and_the_formats_as_reference(site):
    text = site.read_text()
    labels = [htmllib.unescape(t) for t in re.findall(r"<a href=['\"][^'\"]+['\"]>(.*?)</a>", text)]
    assert labels.count("Benchmarks") == 1, labels
    notes, reference, tasks = (_section(text, h) for h in ("Notes and errata", "Reference", "Tasks"))
    assert "machine-format" not in notes and "docs/machine-format.html" in reference
    for stem in TASKS:
        assert f"docs/{stem}.html" in tasks, stem
    assert [htmllib.unescape(t) for t in re.findall(r">([^<]+)</a>", tasks)] == [
        "Describe your machine", "Describe your robot", "Describe and calibrate your rig", "Validate a printed formula",
        "Write your own report"]


def test_api_reference_has_every_module_with_its_docstring(site):
    for name in api_modules():
        page = site.parent / "api" / (name.replace(".", "/") + ".html")
        assert page.exists(), name
    api = (site.parent / "api" / "drillrivet" / "application" / "api.html").read_text()
    assert "solve_batch" in api and "derives it" in api    # a function and the module docstring
    # the robots: the description, its readers, the runtime, the view and the generated modules
    for name, needle in (("drillrivet.models.robot", "product-of-exponentials"),
                         ("drillrivet.models.robot_yaml", "dh:"),
                         ("drillrivet.models.robot_urdf", "task YAML"),
                         ("drillrivet.models.robot_nominal", "NEAR_TOL_RAD"),
                         ("drillrivet.runtime.robot", "solve_pose"),
                         ("drillrivet.runtime.robot_calibrated", "Newton"),
                         ("drillrivet.optimization.view_robot", "RobotView"),
                         ("drillrivet.generated.irb6640", "inverse_all"),
                         ("drillrivet.generated.ur5", "inverse_all")):
        page = (site.parent / "api" / (name.replace(".", "/") + ".html")).read_text()
        assert needle in page, (name, needle)


def _member_block(page: str, name: str) -> str:
    start = page.index(f'<section id="{name}">')
    return page[start:page.index("</section>", start)]


@pytest.mark.parametrize("name", drillrivet.__all__)
def test_landing_page_shows_every_public_name_with_signature_and_docstring(site, name):
    page = (site.parent / "api" / "drillrivet.html").read_text()
    block = _member_block(page, name)
    obj = getattr(drillrivet, name)
    if inspect.isclass(obj):
        assert '<span class="def">class</span>' in block and f'<span class="name">{name}</span>' in block
        if "__init__" in vars(obj) or (not issubclass(obj, BaseException)):
            at = block.find(f'id="{name}.__init__"')
            assert at >= 0 and 'class="signature' in block[at:at + 2000], f"{name}: no constructor signature"
        else:
            assert "<wbr>(" in block, f"{name}: its bases are not shown"
    else:
        assert 'class="signature' in block, f"{name}: no signature"
        params = list(inspect.signature(obj).parameters)
        for p in params[:2]:
            assert f'<span class="n">{p}</span>' in block, (name, p)
    doc = re.search(r'<div class="docstring">(.*?)</div>', block, re.S)
    assert doc and len(re.sub(r"<[^>]+>", "", doc.group(1)).strip()) > 20, f"{name}: no docstring"
    first_word = re.search(r"[A-Za-z_]{3,}", re.sub(r":\w+:", "", inspect.getdoc(obj))).group(0)
    assert first_word in htmllib.unescape(re.sub(r"<[^>]+>", "", doc.group(1))), name


def test_landing_page_links_every_subpackage(site):
    page = (site.parent / "api" / "drillrivet.html").read_text()
    for pkg in ("foundation", "io", "models", "runtime", "generated", "symbolic", "calibration", "optimization",
                "application", "cli", "reports", "docs"):
        assert re.search(rf'href="drillrivet/{pkg}\.html"', page), pkg
    for fn in ("solve", "solve_batch", "forward", "load_machine", "measure_normal", "calibrate", "adjust"):
        assert f'<section id="{fn}">' in page


def test_cli_reference_is_generated_from_argparse(site):
    text = (site.parent / "cli.html").read_text()
    for name in COMMANDS:
        assert f"drillrivet {name}" in text
    assert "--all-branches" in text and "--rig" in text and "NAME=VALUE" in text


def test_guide_links_to_docs_pages_resolve(site):
    found = 0
    for page in (site.parent / "guide").glob("*.html"):
        for h in re.findall(r'href="(\.\./docs/[^"#]+)', page.read_text()):
            assert (page.parent / h).resolve().exists(), (page.name, h)
            found += 1
    assert found >= 3, "the guide links no docs page: the pattern or the pages changed"


def test_links_between_docs_pages_resolve(site):
    found = 0
    for page in (site.parent / "docs").glob("*.html"):
        for h in re.findall(r'href="([^":#]+\.html)', page.read_text()):
            assert (page.parent / h).resolve().exists(), (page.name, h)
            found += 1
    assert found >= len(TASKS), "the docs pages link nothing: the pattern or the pages changed"


def test_task_pages_name_real_api_and_commands(site):
    import drillrivet.calibration.frames as frames

    rig = (site.parent / "docs" / "describe-and-calibrate-your-rig.html").read_text()
    for field in ("name", "datum_plane", "reading_sigma", "mounting", "rotation", "translation",
                  "beams", "origin", "direction", "direction_basis", "covariance", "tilt1", "tilt2"):
        assert field in rig, field
    assert "points_in_head_frame" in rig and frames.points_in_head_frame is drillrivet.points_in_head_frame
    report = (site.parent / "docs" / "write-your-own-report.html").read_text()
    assert "drillrivet report" in report and "drillrivet gallery" in report
    for cmd in ("report", "gallery", "check", "derive", "calibrate"):
        assert cmd in COMMANDS
