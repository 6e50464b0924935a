"""Drake forward kinematics of any machine from axis values (mm, degrees at this edge).

``forward_axes(axes, machine)`` sets the given axes on the plant generated from (or, for a URDF
description, parsed from) the description and reports the tool point and axis in the world
and in the work frame (the target the machine is at), the opposed tool, the support heights
and a work-frame point's world position. For a machine with support columns, giving the
column heights instead of the lift joint drives the closed-chain plant: the columns place the
work link (the heights are met in the least-squares sense, ``column_rms_mm`` says how well).

Example
-------
>>> r = forward_axes({"X": 0, "Y1": 0, "Y2": 0, "Z5": 0, "A1": 0, "A2": 0, "Z": 0, "B": 0})
>>> [round(float(v), 3) for v in r["tool"]], r["plant"]
([-600.35, 637.486, 1838.823], 'serial')
"""

from __future__ import annotations

import math
from typing import Mapping


from drillrivet.foundation.errors import InvalidTargetError
from drillrivet.optimization import ik_program as dik
from drillrivet.optimization import ik_dependents
from drillrivet.optimization.urdf_writer import OPPOSED, TOOL, default_machine

__all__ = ["forward_axes"]


#: how far a given column height may be from the rigid bracket's least-squares pose (mm)
COLUMN_TOL_MM = 1e-3


def forward_axes(axes: Mapping[str, float], machine=None, point=None) -> dict:
    """World tool point(s) and axes, the target in the work frame, column heights (mm, deg).

    ``axes``: every joint of the machine (mm / degrees), or, for a machine with support
    columns, the joints without the work chain's lift but with every column height. ``point``:
    a work-frame point (mm) to report in world coordinates.
    """
    machine = machine if machine is not None else default_machine()
    mp = dik.machine_plant(machine, "serial")
    s = mp.spec
    cols = tuple(s.supports.columns) if s.supports else ()
    known = set(s.joints) | set(cols)
    unknown = sorted(k for k in axes if k not in known)
    if unknown:
        raise InvalidTargetError(f"unknown axes {unknown} (axes of {s.name}: {', '.join(s.joints)}"
                                 + (f", {', '.join(cols)}" if cols else "") + ")")
    for k, v in axes.items():
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
            raise InvalidTargetError(f"axis {k}: expected a finite number, got {v!r}")
    use_cols = bool(cols) and all(c in axes for c in cols) and s.supports.lift not in axes
    need = [j for j in s.joints if not (use_cols and j in s.work_chain)]
    missing = [j for j in need if j not in axes]
    if missing:
        alt = f" (or the columns {', '.join(cols)} instead of {', '.join(s.work_chain)})" if cols else ""
        raise InvalidTargetError(f"forward kinematics needs every joint{alt}; missing {missing}")
    vals = {j: (math.radians(axes[j]) if s.joints[j].revolute else float(axes[j])) for j in need}
    out: dict = {}
    if use_cols:
        st = ik_dependents.pogo_from_heights({c: float(axes[c]) for c in cols}, machine)
        mp = dik.machine_plant(machine, "pogo")
        q = st.q.copy()
        for j, v in vals.items():
            q[mp.start(j)] = v * mp._scale[j]
        out.update(plant="pogo", column_rms_mm=st.rms_mm)
        vals[s.supports.lift], vals[s.supports.tilt] = st.lift, st.tilt
    else:
        q = mp.positions(vals)
        out["plant"] = "serial"
    pts = mp.world_points(q, point)
    out["tool"], out["tool_axis"] = pts[TOOL], pts[f"{TOOL}_axis"]
    if mp.has_opposed:
        out["opposed_tool"], out["opposed_tool_axis"] = pts[OPPOSED], pts[f"{OPPOSED}_axis"]
    if point is not None:
        out["work_point"] = pts["work_point"]
    P, d = mp.tool_in_work(q)
    out["target_point"], out["target_direction"] = P, d
    out["work_chain"] = {j: (math.degrees(vals[j]) if s.joints[j].revolute else vals[j])
                         for j in s.work_chain}
    if cols:
        out["columns"] = mp.column_heights(q)
    if use_cols:
        # the columns over-determine a rigid bracket: heights it cannot take are an error, not
        # a least-squares pose reported as if it were the machine's
        off = {c: float(axes[c]) - out["columns"][c] for c in cols}
        worst = max(off, key=lambda c: abs(off[c]))
        if abs(off[worst]) > COLUMN_TOL_MM:
            raise InvalidTargetError(
                f"column {worst} = {float(axes[worst]):.6g} mm does not fit the rigid bracket: the "
                f"heights {', '.join(cols)} place it with {worst} at {out['columns'][worst]:.6g} mm "
                f"({off[worst]:+.6g} mm off; at most {COLUMN_TOL_MM:g} mm)")
    return out
