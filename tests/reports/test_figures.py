"""Figures as the reports draw them: no label on another, no run-together tick labels, the
rig's legends inside the figure and off the other panel's axis labels."""

import itertools

import matplotlib
import pytest

matplotlib.use("Agg")

from drillrivet.reports.figures import plot_machine, plot_rig  # noqa: E402
from drillrivet.models.machine import load_example, load_machine, shipped_machines  # noqa: E402
from drillrivet.models.rig import load_rig  # noqa: E402

pytestmark = pytest.mark.slow


def _boxes(fig, artists):
    r = fig.canvas.get_renderer()
    return [a.get_window_extent(r) for a in artists if a.get_visible() and a.get_text()]


def _overlapping(boxes):
    return [(i, j) for (i, a), (j, b) in itertools.combinations(enumerate(boxes), 2) if a.overlaps(b)]


@pytest.mark.parametrize("name", shipped_machines())
def test_machine_figure_labels_and_ticks_do_not_overlap(name):
    import matplotlib.pyplot as plt

    ex = load_example() if name == "seed000" else None
    fig = plot_machine(load_machine(name), target=(ex.point, ex.normal) if ex else None)
    fig.canvas.draw()
    ax = fig.axes[0]
    texts = [t for t in ax.texts]
    boxes = _boxes(fig, texts)
    assert len(boxes) >= 5
    bad = _overlapping(boxes)
    assert not bad, [(texts[i].get_text(), texts[j].get_text()) for i, j in bad]
    _assert_tick_labels_apart(fig, ax)
    plt.close(fig)


def _assert_tick_labels_apart(fig, ax):
    """Consecutive tick labels of each axis, centred on their ticks projected on the page,
    are apart horizontally or vertically by more than their sizes (a 3-D axes' tick labels'
    own window extents are not in page coordinates, so the ticks are projected here)."""
    import numpy as np
    from mpl_toolkits.mplot3d import proj3d

    r = fig.canvas.get_renderer()
    lims = np.array([ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()])
    centre = lims.mean(axis=1)
    for k, axis in enumerate((ax.xaxis, ax.yaxis, ax.zaxis)):
        lo, hi = sorted(lims[k])
        ticks = [(v, t) for v, t in zip(axis.get_ticklocs(), axis.get_ticklabels())
                 if lo <= v <= hi and t.get_text()]
        pts = []
        for v, t in ticks:
            p = centre.copy()
            p[k] = v
            x, y, _ = proj3d.proj_transform(*p, ax.get_proj())
            ext = t.get_window_extent(r)
            pts.append((*ax.transData.transform((x, y)), ext.width, ext.height, t.get_text()))
        for (x0, y0, w0, h0, s0), (x1, y1, w1, h1, s1) in zip(pts, pts[1:]):
            apart = abs(x1 - x0) > (w0 + w1) / 2 or abs(y1 - y0) > (h0 + h1) / 2
            assert apart, f"axis {'xyz'[k]}: tick labels {s0!r} and {s1!r} run together"


def test_rig_figure_legends_are_inside_and_cover_no_axis_label():
    import matplotlib.pyplot as plt

    fig = plot_rig(load_rig())
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    page = fig.bbox
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    assert len(legends) == 2
    labels = [lab for ax in fig.axes for lab in (ax.xaxis.label, ax.yaxis.label)]
    for leg in legends:
        bb = leg.get_window_extent(r)
        assert page.x0 <= bb.x0 and bb.x1 <= page.x1 and page.y0 <= bb.y0 and bb.y1 <= page.y1, bb
        for lab in labels:
            assert not bb.overlaps(lab.get_window_extent(r)), lab.get_text()
        for ax in fig.axes:
            assert not bb.overlaps(ax.bbox), "a legend covers a panel"
    plt.close(fig)
