"""What the 3-D view shows beside the plant: the gantry structure, the panel, the normal as an
arrow, labels of joints and frames, a legend and a time slider.

:class:`drillrivet.optimization.view.MachineView` draws the Drake plant and records the
move. :func:`decorate` adds, from the machine description:

* the fixed structure: a rail along the first shared prismatic axis (X of the gantry) through
  each chain's carriage, over the axis' travel (its limits), and portal posts at both ends;
* the panel: a thin plate tangent at the rivet point, and the normal as an arrow; both are
  children of the bracket's body in the Meshcat tree, so they move with the recorded bracket;
* labels (text sprites) of every joint at its axis and of the frames O_b, O_w, the tool tip T,
  the bucking bar O_t and the rivet point P, each a child of the body that carries it;
* an HTML legend of the colours, and a time slider (with play/pause) over the recorded move.

The labels, legend and slider are HTML/JavaScript injected into ``Meshcat.StaticHtml()`` by
:func:`drillrivet.optimization.view_page.annotate_html` (re-exported here).
"""

from __future__ import annotations

import numpy as np

from drillrivet.optimization.view_page import LEGEND, Decorations, annotate_html

__all__ = ["Decorations", "decorate", "annotate_html", "write_view", "view_html", "axis_text", "tool_point_base_m",
           "LEGEND"]


_GANTRY = (0.43, 0.43, 0.43, 1.0)
_PANEL = (0.69, 0.77, 0.87, 0.55)
_ARROW = (0.84, 0.15, 0.16, 1.0)


def _body_paths(view) -> dict[str, str]:
    """Body name -> the Meshcat path of the nearest ancestor body drawn in the tree (welded
    bodies without geometry of their own are drawn through their parent)."""
    from pydrake.multibody.tree import BodyIndex, JointIndex

    plant = view.plant
    parent = {}
    for j in range(plant.num_joints()):
        jt = plant.get_joint(JointIndex(j))
        parent[jt.child_body().name()] = jt.parent_body()
    out = {}
    for b in range(plant.num_bodies()):
        body = plant.get_body(BodyIndex(b))
        name = body.name()
        cur = body
        for _ in range(50):
            model = plant.GetModelInstanceName(cur.model_instance())
            path = f"/drake/visualizer/{model}/{cur.name()}"
            if cur.name() != "world" and view.meshcat.HasPath(path):
                out[name] = (path, cur)
                break
            if cur.name() not in parent:
                out[name] = ("/drake", None)
                break
            cur = parent[cur.name()]
    return out


def _zero_pose_frames(view):
    """X_WB of every body at the zero pose (the description's reference)."""
    pc = view.plant.GetMyContextFromRoot(view.context)
    keep = view.plant.GetPositions(pc).copy()
    view.plant.SetPositions(pc, view.mp.positions({}))
    poses = {}
    from pydrake.multibody.tree import BodyIndex

    for b in range(view.plant.num_bodies()):
        body = view.plant.get_body(BodyIndex(b))
        poses[body.name()] = view.plant.EvalBodyPoseInWorld(pc, body)
    view.plant.SetPositions(pc, keep)
    return poses


def _attach(view, paths, poses, body_name: str, p_W_m: np.ndarray):
    """(path, p_B) for a world point at the zero pose carried by ``body_name``."""
    path, body = paths.get(body_name, ("/drake", None))
    if body is None:
        return "/drake", np.asarray(p_W_m, float)
    X_WB = poses[body.name()]
    return path, X_WB.inverse().multiply(np.asarray(p_W_m, float))


def _chains(spec) -> list[tuple[str, ...]]:
    out = [tuple(spec.tool_chain), tuple(spec.work_chain)]
    if spec.opposed is not None:
        out.append(tuple(spec.opposed.chain))
    return out


def axis_text(axis) -> str:
    """A joint axis as a label names it: the coordinate axis it is along, else its direction
    (three decimals), so a 45° axis is not called after its largest component.

    >>> axis_text([0, 0, 1]), axis_text([0, -1, 0]), axis_text([0, 0.7071067811865476, 0.7071067811865476])
    ('z', '-y', '(0, 0.707, 0.707)')
    """
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    for i, name in enumerate("xyz"):
        if abs(abs(a[i]) - 1.0) < 1e-9:
            return name if a[i] > 0 else "-" + name
    def num(v: float) -> str:
        return "0" if abs(v) < 5e-4 else f"{v:.3f}".rstrip("0").rstrip(".")

    return "(" + ", ".join(num(v) for v in a) + ")"


def tool_point_base_m(view, poses) -> np.ndarray | None:
    """The tool point at the zero pose in the base frame (m). A URDF description gives it in
    its tool link's frame: it is carried to the base frame by that link's pose at the zero pose
    (Drake's, from the parsed file)."""
    from drillrivet.optimization.urdf_writer import M_PER_MM

    spec = view.mp.spec
    if spec.tool_point is None:
        return None
    p = np.asarray(spec.tool_point, float) * M_PER_MM
    if spec.urdf is not None and spec.tool_link is not None and spec.tool_link in poses:
        return np.asarray(poses[spec.tool_link].multiply(p), float)
    return p


def _anchor_mm(spec, joint: str, tool_point_mm=None) -> np.ndarray:
    """Where to draw a joint: its axis point (revolute), else the point of the next revolute
    joint of a chain holding it, else that chain's tool point (zero pose, base frame, mm;
    ``tool_point_mm`` overrides the description's, e.g. a URDF link-frame one carried over)."""
    j = spec.joints[joint]
    if j.point is not None:
        return np.asarray(j.point, float)
    for chain in _chains(spec):
        if joint in chain:
            for nxt in chain[chain.index(joint) + 1:]:
                if spec.joints[nxt].point is not None:
                    return np.asarray(spec.joints[nxt].point, float)
    tool = spec.tool_point if tool_point_mm is None else tool_point_mm
    for chain, end in ((spec.tool_chain, tool), (spec.work_chain, spec.work_origin),
                       (spec.opposed.chain if spec.opposed else (), spec.opposed.point if spec.opposed else None)):
        if joint in chain and end is not None:
            return np.asarray(end, float)
    return np.zeros(3)


def decorate(view, point_mm, normal) -> Decorations:
    """Add the structure, panel, arrow and label positions to ``view`` (after ``animate``)."""
    from pydrake.geometry import Box, Cylinder, MeshcatCone, Rgba
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.multibody.tree import JointIndex

    from drillrivet.optimization.urdf_writer import M_PER_MM, OPPOSED, TOOL, WORK

    spec, mc = view.mp.spec, view.meshcat
    dec = Decorations(duration_s=_duration(view))
    paths = _body_paths(view)
    poses = _zero_pose_frames(view)
    scale = getattr(view, "reach_m", 1.0) or 1.0                      # ~1 m for the seed machine
    dec.scale_m = scale
    chains = _chains(spec)
    seed_like = spec.supports is not None and spec.opposed is not None
    dec.legend = list(LEGEND) if seed_like else [
        (c, t) for c, t in (
            ("#33a02c", "work table (work chain " + ("-".join(spec.work_chain) or "none") + ")"),
            ("#1f78b4", "tool (chain " + "-".join(spec.tool_chain) + ")"),
            ("#ff8c1a", "opposed tool" if spec.opposed is not None else ""),
            ("#b0c4de", "panel, tangent at the target point P"),
            ("#d62728", "target point P and its direction (arrow)")) if t]

    # the fixed structure: rails along the first prismatic joint shared by two chains
    shared = [j for j in spec.tool_chain if not spec.joints[j].revolute
              and sum(j in c for c in chains) > 1 and spec.tool_chain.index(j) == 0]
    if shared:
        jn = shared[0]
        jt = spec.joints[jn]
        a = np.asarray(jt.axis, float)
        lo, hi = jt.limits
        ends = []
        for k, chain in enumerate(c for c in chains if jn in c):
            p = _anchor_mm(spec, chain[1]) if len(chain) > 1 else _anchor_mm(spec, jn)
            c = p + 0.5 * (lo + hi) * a
            R = RotationMatrix.MakeFromOneVector(a, 2)
            side = 0.09 * scale
            mc.SetObject(f"/drake/structure/rail_{k}", Box(side, side, (hi - lo) * M_PER_MM), Rgba(*_GANTRY))
            mc.SetTransform(f"/drake/structure/rail_{k}", RigidTransform(R, c * M_PER_MM))
            ends.append((p + lo * a, p + hi * a))
        if len(ends) >= 2:
            zs = [e[0][2] for e in ends]
            low = min(zs + ([float(spec.work_origin[2])] if spec.work_origin is not None else []))
            floor = low * M_PER_MM - 0.6 * scale
            top = max(zs) * M_PER_MM
            for k, end in enumerate((0, 1)):
                x = ends[int(np.argmax(zs))][end] * M_PER_MM
                h = top - floor
                mc.SetObject(f"/drake/structure/post_{k}", Box(0.12 * scale, 0.12 * scale, h), Rgba(*_GANTRY))
                mc.SetTransform(f"/drake/structure/post_{k}",
                                RigidTransform(np.array([x[0], x[1], floor + h / 2])))
        dec.notes.append(f"rails along {jn} over [{lo:g}, {hi:g}] mm")
        if not seed_like:
            dec.legend.insert(2, ("#6e6e6e", f"rails and portal (travel of {jn})"))

    # the panel and the arrow, carried by the work (bracket) link
    X_WB0 = view.mp.work_pose({})
    p_W = X_WB0.multiply(np.asarray(point_mm, float) * M_PER_MM)
    n_W = X_WB0.rotation().matrix() @ (np.asarray(normal, float) / np.linalg.norm(normal))
    R_n = RotationMatrix.MakeFromOneVector(n_W, 2)
    work_body = spec.work_link or WORK
    bpath, p_B = _attach(view, paths, poses, work_body, p_W)
    carrier = paths.get(work_body, ("/drake", None))[1]
    X_BW = poses[carrier.name()].inverse() if carrier is not None else RigidTransform()
    R_B = X_BW.rotation().multiply(R_n)
    mc.SetObject(f"{bpath}/panel", Box(1.6 * scale, 1.1 * scale, 0.006 * scale), Rgba(*_PANEL))
    mc.SetTransform(f"{bpath}/panel", RigidTransform(R_B, p_B))
    shaft = 1.5 * scale                # longer than the tools, so that it shows above them
    mc.SetObject(f"{bpath}/normal_arrow/shaft", Cylinder(0.012 * scale, shaft), Rgba(*_ARROW))
    mc.SetTransform(f"{bpath}/normal_arrow", RigidTransform(R_B, p_B))
    mc.SetTransform(f"{bpath}/normal_arrow/shaft", RigidTransform(np.array([0, 0, shaft / 2])))
    mc.SetObject(f"{bpath}/normal_arrow/head", MeshcatCone(0.1 * scale, 0.04 * scale, 0.04 * scale),
                 Rgba(*_ARROW))
    # MeshcatCone's apex is at its origin and it opens along +z: flip it to point along +z
    mc.SetTransform(f"{bpath}/normal_arrow/head",
                    RigidTransform(RotationMatrix.MakeXRotation(np.pi), np.array([0, 0, shaft + 0.1 * scale])))
    dec.labels.append((bpath, list(p_B + R_B.matrix() @ np.array([0.03, 0.03, 0.02]) * scale), "P", "#d62728"))
    dec.labels.append((bpath, list(p_B + R_B.matrix() @ np.array([0, 0, shaft + 0.12 * scale])), "normal O",
                       "#d62728"))

    # frame labels: base, work frame, tool and opposed tool points
    dec.labels.append(("/drake", [0.0, 0.0, 0.05 * scale], "O_b (base)", "#000000"))
    m = view.machine
    if spec.work_origin is not None:
        name = getattr(m, "work_origin_name", None) or "work origin"
        path, p = _attach(view, paths, poses, work_body, np.asarray(spec.work_origin) * M_PER_MM)
        dec.labels.append((path, list(p), f"{name} (work frame)", "#1b7a1b"))
    tool_W = tool_point_base_m(view, poses)
    dec.tool_point_m = None if tool_W is None else [float(v) for v in tool_W]
    if tool_W is not None:
        name = getattr(m, "tool_point_name", None) or "tool point"
        path, p = _attach(view, paths, poses, spec.tool_link or TOOL,
                          tool_W + np.array([0.08, 0, -0.06]) * scale)
        dec.labels.append((path, list(p), f"{name} (tool: {'-'.join(spec.tool_chain)})", "#1f78b4"))
    if spec.opposed is not None:
        path, p = _attach(view, paths, poses, OPPOSED,
                          np.asarray(spec.opposed.point) * M_PER_MM + np.array([0.08, 0, 0.06]) * scale)
        dec.labels.append((path, list(p), f"T (opposed tool: {'-'.join(spec.opposed.chain)})", "#c45a00"))
    # joint labels, on the body each joint moves (its child link), at its axis
    drake_joints = {view.plant.get_joint(JointIndex(j)).name(): view.plant.get_joint(JointIndex(j))
                    for j in range(view.plant.num_joints())}
    seen: dict[tuple, int] = {}
    tool_mm = None if tool_W is None else tool_W / M_PER_MM
    for jn, jt in spec.joints.items():
        p = _anchor_mm(spec, jn, tool_mm) * M_PER_MM
        key = tuple(np.round(p, 4))
        k = seen.get(key, 0)
        seen[key] = k + 1
        p = p + np.array([-0.12, 0.0, 0.1 + 0.1 * k]) * scale
        kind = "rotation about" if jt.revolute else "slide along"
        axis = axis_text(jt.axis)
        body = drake_joints[jn].child_body().name() if jn in drake_joints else work_body
        path, pb = _attach(view, paths, poses, body, p)
        dec.labels.append((path, list(pb), f"{jn} ({kind} {axis})", "#5b2c83"))
    if spec.supports is not None and spec.work_origin is not None:
        for cn, col in spec.supports.columns.items():
            ram = f"{cn}_ram"
            p = (np.asarray(spec.work_origin) + np.asarray(col.at, float)) * M_PER_MM + np.array([0, 0, -0.35]) * scale
            path, pb = _attach(view, paths, poses, ram if ram in paths else "world", p)
            dec.labels.append((path, list(pb), cn, "#1b7a1b"))
    return dec


def _duration(view) -> float:
    from drillrivet.optimization.view import DURATION_S

    return float(DURATION_S)


def write_view(out, machine=None, point=None, normal=None):
    """:func:`view_html` written to ``out`` by the atomic writer (``inputs``: the machine's
    files, which ``out`` may not be); returns its path."""
    from pathlib import Path

    from drillrivet.io.files import write_atomic

    html = view_html(machine, point, normal)
    srcs = [getattr(machine, "source", None), getattr(machine, "urdf", None)] if machine is not None else []
    write_atomic(str(out), lambda fh: fh.write(html), inputs=[s for s in srcs if s and not s.startswith("<")])
    return Path(out)


def view_html(machine=None, point=None, normal=None) -> str:
    """Animate the adjustment to (point, normal) (work frame, mm; default: seed 000's example
    for seed 000's machine, :func:`~drillrivet.optimization.view.adjustment_values` for
    another), decorate it and return the self-contained page."""
    from types import SimpleNamespace

    from drillrivet.optimization.view import MachineView, adjustment_values

    view = MachineView(machine)
    if point is not None and normal is not None:
        example = SimpleNamespace(point=np.asarray(point, float), normal=np.asarray(normal, float))
        values, point, normal = adjustment_values(view.machine, example)
    else:
        values, point, normal = adjustment_values(view.machine)
    view.animate(values, point, normal)
    dec = decorate(view, point, normal)
    title = f"{view.machine.name}: adjustment to P = ({', '.join(f'{v:.1f}' for v in point)}) mm"
    return annotate_html(view.static_html(), dec, title)
