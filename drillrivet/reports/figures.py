"""Figures of the reports, drawn from the descriptions (matplotlib, imported lazily).

Each function takes a :class:`~drillrivet.models.machine.Machine` or a
:class:`~drillrivet.models.rig.Rig` and returns a matplotlib ``Figure``; nothing is drawn
from numbers that are not in the description or computed from it.

Example
-------
>>> from drillrivet.models.machine import load_machine
>>> fig = plot_machine(load_machine())
>>> fig.axes[0].get_xlabel()
'x (mm)'
"""

from __future__ import annotations

import numpy as np

__all__ = ["plot_machine", "plot_reason_map", "plot_rig", "plot_crosscheck", "crosscheck_zero_counts",
           "plot_layout_heatmap", "REASON_COLOURS", "ZERO_BIN"]

#: colours of the reasons of :func:`drillrivet.reports.tables.reason_map`: feasible, singular, then axes
REASON_COLOURS = ["#55a868", "#222222", "#c44e52", "#8172b2", "#937860", "#f7b6d2", "#8c8c8c",
                  "#ccb974", "#64b5cd", "#393b79", "#dd8452", "#1f77b4", "#17becf", "#bcbd22",
                  "#7f7f7f", "#e377c2"]


def _anchor(machine, joint: str) -> np.ndarray:
    """Where to draw a joint's axis: its own point (revolute), else the point of the next
    revolute joint of a chain holding it, else the mean of the described points."""
    j = machine.joints[joint]
    if j.point is not None:
        return np.asarray(j.point, float)
    for names in machine.chains.values():
        names = tuple(names)
        for nxt in names[names.index(joint) + 1:] if joint in names else ():
            if machine.joints[nxt].point is not None:
                return np.asarray(machine.joints[nxt].point, float)
    return np.mean([np.asarray(p, float) for p in machine.points.values()], axis=0)


def plot_machine(machine, *, ax=None, target=None, title: str | None = None):
    """The machine at its zero pose: described points, joint axes, frames, columns and tools.

    Revolute axes are drawn as long lines through their point, prismatic axes as arrows
    (offset so that two at one place stay apart), the base frame O_b and the bracket frame
    O_w as RGB triads (x red, y green, z blue), the tools along their axes with their
    lengths, the POGO columns (when described) as vertical lines under the bracket.
    ``target`` = (point, normal) in the bracket frame draws the rivet point and its normal.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        fig = plt.figure(figsize=(12, 6.5))
        ax = fig.add_axes((0.0, 0.0, 0.72, 0.92), projection="3d")
    fig = ax.figure
    pts = {k: np.asarray(v, float) for k, v in machine.points.items()}
    allp = [*pts.values(), np.zeros(3)]
    span = float(np.ptp(np.array(allp), axis=0).max()) or 1000.0
    L = 0.12 * span

    labels: list = []

    def label(pos, text, **kw):
        labels.append(ax.text(*pos, text, **kw))

    def triad(origin, name):
        for k, c in enumerate(("#d62728", "#2ca02c", "#1f77b4")):
            e = np.eye(3)[k] * L * 0.6
            ax.quiver(*origin, *e, color=c, lw=2, arrow_length_ratio=0.15)
        label(origin + np.array([0, 0, -0.08 * span]), name, fontsize=10, weight="bold")

    triad(np.zeros(3), "$O_b$ (base)")
    if "O_w" in pts:
        triad(pts["O_w"], "$O_w$ (bracket)")
    for name, p in pts.items():
        ax.scatter(*p, color="k", s=18)
        if name == "O_w":                       # labelled with its frame triad
            continue
        head, _, sub = name.partition("_")
        label(p + np.array([0.02, 0.0, 0.03]) * span, f"${head}_{{{sub}}}$" if sub else name, fontsize=9)
    # joint axes
    seen: dict[tuple, int] = {}
    for jn, j in machine.joints.items():
        a = np.asarray(j.axis, float)
        p = _anchor(machine, jn)
        if j.revolute:
            ax.plot(*np.array([p - 0.45 * span * a, p + 0.45 * span * a]).T, color="#9467bd", ls="-.", lw=1.2)
            label(p + 0.47 * span * a, f"{jn} (rot.)", color="#9467bd", fontsize=9)
        else:
            key = tuple(np.round(p, 3))
            k = seen.get(key, 0)
            seen[key] = k + 1
            q = p + np.array([0.0, 0.0, 0.05 * span * k]) + (0.04 * span) * np.cross(a, [0, 0, 1] if abs(a[2]) < 0.9 else [1, 0, 0])
            ax.quiver(*q, *(L * a), color="#ff7f0e", lw=2, arrow_length_ratio=0.25)
            label(q + 1.1 * L * a, jn, color="#ff7f0e", fontsize=9, weight="bold")
    # tools
    lengths = machine.lengths
    if "P_A1" in pts and "upper" in machine.tool_axes and "l_T1" in lengths:
        tip = pts["P_A1"] + lengths["l_T1"] * np.asarray(machine.tool_axes["upper"], float)
        ax.plot(*np.array([pts["P_A1"], tip]).T, color="#e6550d", lw=4, label="upper tool ($l_{T1}$)")
        label(tip + np.array([0.03, 0, 0]) * span, "tool tip T", fontsize=9)
    if "P_A2" in pts and "O_t" in pts:
        ax.plot(*np.array([pts["P_A2"], pts["O_t"]]).T, color="#3182bd", lw=4, label="lower tool ($l_{T2}$)")
    # columns
    if "O_w" in pts and machine.columns:
        top = [pts["O_w"] + np.asarray(c.at, float) for c in machine.columns.values()]
        for (cn, c), t in zip(machine.columns.items(), top):
            ax.plot(*np.array([t, t - np.array([0, 0, 0.3 * span])]).T, color="#31a354", lw=3)
            label(t - np.array([0, 0, 0.33 * span]), cn, color="#31a354", fontsize=9)
        ring = np.array(top + [top[0]])
        ax.plot(*ring.T, color="#31a354", lw=1, ls=":", label="bracket on POGO columns")
    if target is not None and "O_w" in pts:
        P = pts["O_w"] + np.asarray(target[0], float)
        n = np.asarray(target[1], float)
        ax.scatter(*P, color="#d62728", s=40, label="rivet point P and normal O\n(bracket at its zero pose)")
        ax.quiver(*P, *(0.5 * L * n), color="#d62728", lw=2, arrow_length_ratio=0.3)
    allp = np.array(allp + ([pts["O_w"] + np.asarray(c.at) for c in machine.columns.values()]
                            if "O_w" in pts else []))
    lo, hi = allp.min(axis=0) - 0.1 * span, allp.max(axis=0) + 0.1 * span
    lo[2] -= 0.3 * span
    grow = np.maximum(0.7 * (hi - lo).max() - (hi - lo), 0) / 2   # no axis thinner than 0.7 of the longest
    lo, hi = lo - grow, hi + grow
    ax.set_xlim(lo[0], hi[0]); ax.set_ylim(lo[1], hi[1]); ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(hi - lo)
    ax.set_xlabel("x (mm)"); ax.set_ylabel("y (mm)"); ax.set_zlabel("z (mm)")
    ax.view_init(elev=18, azim=-60)
    _sparse_ticks(ax, hi - lo)
    from matplotlib.lines import Line2D

    handles, _ = ax.get_legend_handles_labels()
    handles += [Line2D([], [], color="#ff7f0e", lw=2, label="prismatic joint axis (+ direction)"),
                Line2D([], [], color="#9467bd", lw=1.2, ls="-.", label="revolute joint axis"),
                Line2D([], [], color="#d62728", lw=2, label="frame axes x (red), y (green), z (blue)")]
    fig.legend(handles=handles, loc="center right", fontsize=9)
    # above the axes' box (a 3-D axes' own title can sit under a tall box's top edge)
    fig.suptitle(title or f"{machine.name} at its zero pose (from {machine.source or 'the description'})",
                 x=0.02, ha="left", fontsize=12)
    _separate_labels(fig, labels)
    return fig


def _sparse_ticks(ax, extent) -> None:
    """Fewer ticks on a short axis of a 3-D box, so that its labels do not run together: about
    one per 1.6 cm of the longest axis' share (at least 2, at most 6)."""
    from matplotlib.ticker import MaxNLocator

    extent = np.asarray(extent, float)
    for axis, e in zip((ax.xaxis, ax.yaxis, ax.zaxis), extent):
        # the outermost ticks pruned: at a corner of the box two axes' end labels would touch
        axis.set_major_locator(MaxNLocator(nbins=int(np.clip(round(6 * e / extent.max()), 2, 6)),
                                           steps=[1, 2, 2.5, 5, 10], prune="both"))
    ax.zaxis.labelpad = 12


def _separate_labels(fig, labels) -> None:
    """Move 3-D labels that overlap on the drawn figure apart: a label overlapping an earlier
    one is offset on the page (points: below, above, twice that, to the right, to the left)
    to the first place where it overlaps none; it stays next to what it names."""
    from matplotlib.transforms import offset_copy

    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    placed = []
    for t in labels:
        bb = t.get_window_extent(renderer)
        h, w = 1.15 * bb.height, 0.6 * bb.width
        for dx, dy in ((0, 0), (0, -h), (0, h), (0, -2 * h), (0, 2 * h), (w, 0), (-w, 0),
                       (w, -h), (-w, -h), (w, h), (-w, h), (0, -3 * h)):
            moved = bb.translated(dx, dy)
            if not any(moved.overlaps(p) for p in placed):
                break
        if (dx, dy) != (0, 0):
            t.set_transform(offset_copy(t.get_transform(), fig=fig, x=dx, y=dy, units="dots"))
        placed.append(moved)


def plot_reason_map(machine, point, tilt_a_deg, tilt_b_deg, *, branches=(1, -1), titles=None):
    """Per branch, where it is feasible over normal tilts and otherwise the first axis (in
    :func:`drillrivet.reports.tables.reason_labels` order) outside its limits."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    from drillrivet.reports.tables import reason_labels, reason_map

    labels = reason_labels(machine)
    cmap = ListedColormap(REASON_COLOURS[:len(labels)])
    fig, axes = plt.subplots(1, len(branches), figsize=(5.5 * len(branches), 4.2), sharey=True,
                             squeeze=False)
    used = set()
    for ax, s, title in zip(axes[0], branches, titles or [None] * len(branches)):
        codes = reason_map(machine, point, tilt_a_deg, tilt_b_deg, s)
        used |= set(np.unique(codes).tolist())
        ax.pcolormesh(tilt_a_deg, tilt_b_deg, codes, cmap=cmap, vmin=-0.5, vmax=len(labels) - 0.5,
                      shading="nearest")
        ax.set_title(title or f"branch s = {s:+d}: {100 * np.mean(codes == 0):.0f} % feasible")
        ax.set_xlabel("normal tilt a about x (deg)")
    axes[0][0].set_ylabel("normal tilt b about y (deg)")
    handles = [Patch(color=REASON_COLOURS[c], label=labels[c] if c < 2 else f"{labels[c]} outside its limits")
               for c in sorted(used)]
    fig.legend(handles=handles, loc="center right", fontsize=8, title="first reason")
    fig.subplots_adjust(right=0.8)
    return fig


def plot_rig(rig, *, plane=None, title: str | None = None):
    """The rangefinder head seen in the tool frame: origin at the tool tip T on the (datum)
    plane ``plane`` = (a, b, c, d) (n.x = d in the sensor frame), z along the tool axis (the
    plane's normal through the sensor origin, as the mounting rule ``datum_plane_at_tool_tip``
    puts it). Left: beams from their zero points to their spots, side view; right: the spots
    on the plane around the tool tip, seen along the tool axis.
    """
    import matplotlib.pyplot as plt

    plane = np.asarray(rig.datum_plane if plane is None else plane, float)
    n, d = plane[:3] / np.linalg.norm(plane[:3]), plane[3] / np.linalg.norm(plane[:3])
    O, U = rig.origins, rig.directions
    Lr = (d - O @ n) / (U @ n)
    Q = O + Lr[:, None] * U
    tip = d * n
    e1 = np.cross([0.0, 0.0, 1.0], n) if abs(n[2]) < 0.9 else np.cross([0.0, 1.0, 0.0], n)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    R = np.vstack([e1, e2, n])                      # sensor -> tool frame rows
    o, q, s0 = (O - tip) @ R.T, (Q - tip) @ R.T, (np.zeros(3) - tip) @ R.T
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 5.6), layout="constrained")
    for i, name in enumerate(rig.names):
        c = f"C{i}"
        ax.plot([o[i, 0], q[i, 0]], [o[i, 2], q[i, 2]], color=c, lw=1.8, label=f"{name}: reading {Lr[i]:.2f} mm")
        ax.plot(o[i, 0], o[i, 2], "s", color=c, ms=6)
        ax.plot(q[i, 0], q[i, 2], "o", color=c, ms=6)
        ax.annotate(name, (o[i, 0], o[i, 2]), textcoords="offset points", xytext=(5, 4), fontsize=9)
        ax2.plot(*q[i, :2], "o", color=c, ms=8, label=f"{name} spot")
        ax2.annotate(name, q[i, :2], textcoords="offset points", xytext=(6, 4), fontsize=9)
    top = max(o[:, 2].max(), s0[2]) + 10
    ax.plot([0, 0], [-10, top], color="k", lw=2.5, label="tool axis")
    ax.plot(0, 0, "kx", ms=10, mew=2, label="tool tip T")
    ax.plot(s0[0], s0[2], "^", color="0.3", ms=7, label="sensor-frame origin")
    r = 1.2 * np.abs(q[:, 0]).max()
    ax.plot([-r, r], [0, 0], color="0.6", lw=3, label="datum plane (edge on)")
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("x tool (mm)"); ax.set_ylabel("z tool, along the tool axis (mm)")
    # below the panel: beside it the legend would cover the other panel's y label
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.3), ncol=2)
    ax.set_title("side view: beams from zero points (squares) to spots (dots)", fontsize=10)
    ax2.plot(0, 0, "kx", ms=10, mew=2, label="tool tip T (tool axis)")
    ax2.set_aspect("equal")
    ax2.grid(True, alpha=0.3)
    ax2.set_xlabel("x tool (mm)"); ax2.set_ylabel("y tool (mm)")
    ax2.set_title("spots on the plane, seen along the tool axis", fontsize=10)
    ax2.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3)
    fig.suptitle(title or f"{rig.name} ({rig.source or 'described in code'})")
    return fig


#: differences at or below this are drawn in the "exactly 0" bin of :func:`plot_crosscheck`
ZERO_BIN = 1e-16


def plot_crosscheck(cc, *, acceptance: float = 1e-6):
    """Histograms of |Drake - closed form| per cross-check case (one row each), linear axes
    (mm) left and rotary axes (deg) right, on a log scale. Exact zeros (both methods give
    the same double) cannot be drawn on a log axis: they are counted in a bin at 1e-16,
    left of the dotted line at the spacing of doubles near 1 (2.2e-16), and labelled."""
    import matplotlib.pyplot as plt

    cases = list(cc.cases.items())
    fig, axes = plt.subplots(len(cases), 2, figsize=(11, 2.2 * len(cases) + 0.6), sharex=True, squeeze=False)
    bins = np.linspace(-16.5, -5, 47)
    groups = (("X", "Y1", "Y2", "Z1", "Z3", "Z5"), ("A1", "A2", "B"))
    for row, (name, case) in zip(axes, cases):
        for ax, axes_names, unit in zip(row, groups, ("mm", "deg")):
            for k, axis in enumerate(axes_names):
                d = np.asarray(case.diffs[axis], float)
                if d.size:
                    ax.hist(np.log10(np.maximum(d, ZERO_BIN)), bins=bins, histtype="step",
                            color=f"C{k}", label=axis)
            ax.axvline(np.log10(acceptance), color="k", ls="--", lw=1)
            ax.axvline(np.log10(np.finfo(float).eps), color="0.5", ls=":", lw=1)
            ax.set_ylabel(f"{name}\nsolves (count)")
            ax.legend(fontsize=7, ncol=3, loc="upper left")
    axes[0][0].set_title("|Drake − closed form|, linear axes")
    axes[0][1].set_title("|Drake − closed form|, rotary axes")
    axes[-1][0].set_xlabel("log10 |difference| (mm); leftmost bin: exactly 0")
    axes[-1][1].set_xlabel("log10 |difference| (deg); leftmost bin: exactly 0")
    fig.tight_layout()
    return fig


def crosscheck_zero_counts(cc) -> dict[str, tuple[int, int]]:
    """Per case, (differences exactly 0, all differences) over every axis."""
    out = {}
    for name, case in cc.cases.items():
        d = np.concatenate([np.asarray(v, float) for v in case.diffs.values()])
        out[name] = (int(np.sum(d == 0)), int(d.size))
    return out


def plot_layout_heatmap(rows, value: str, *, label: str, title: str | None = None, fmt: str = ".2g"):
    """A heat map of one value of symmetric-head layouts instead of a long table: rows of
    dicts with ``n`` (beams), ``slant_deg`` and ``spot_radius_mm`` (e.g.
    :func:`drillrivet.calibration.curved_study.layout_table`), one cell per layout, the number
    written in it, the colour on a log scale. Rows: the numbers of beams; columns: slant, then
    spot radius."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    ns = sorted({r["n"] for r in rows})
    cols = sorted({(r["slant_deg"], r["spot_radius_mm"]) for r in rows})
    grid = np.full((len(ns), len(cols)), np.nan)
    for r in rows:
        grid[ns.index(r["n"]), cols.index((r["slant_deg"], r["spot_radius_mm"]))] = r[value]
    shown = np.where(grid > 0, grid, np.nan)
    finite = shown[np.isfinite(shown)]
    fig, ax = plt.subplots(figsize=(max(6.0, 0.75 * len(cols) + 2.5), 0.55 * len(ns) + 2.0),
                           layout="constrained")
    norm = LogNorm(vmin=finite.min(), vmax=finite.max()) if finite.size and finite.min() < finite.max() else None
    im = ax.imshow(shown, cmap="viridis", norm=norm, aspect="auto")
    for i in range(len(ns)):
        for j in range(len(cols)):
            v = grid[i, j]
            if np.isfinite(v):
                light = norm is not None and v > 0 and norm(v) < 0.6
                ax.text(j, i, format(v, fmt), ha="center", va="center", fontsize=8,
                        color="white" if light else "black")
    ax.set_yticks(range(len(ns)), [str(n) for n in ns])
    ax.set_xticks(range(len(cols)), [f"{t:g}°\n{r:g} mm" for t, r in cols], fontsize=8)
    ax.set_ylabel("beams n")
    ax.set_xlabel("slant angle / spot radius")
    fig.colorbar(im, ax=ax, label=label)
    ax.set_title(title or label, fontsize=10)
    return fig
