"""Forward check of seed 000's Table 2 (world coordinates after the CATIA DMU adjustment).

Units: mm and degrees at the edges; the Drake plants work in SI (see ``optimization.plant``).

Two Drake forward computations of the upper tool tip, the rivet point and the lower
bucking-bar point, in world (base) coordinates:

``table1``       the paper's printed Table 1 axis values driven into the closed-chain POGO plant:
                 X, Y1, Y2, Z5, A1, A2 set on their joints, the four columns set to Table 1's
                 Z1-Z4, and the bracket placed by the closed chain (B is not printed in Table 1;
                 the columns determine it);
``closed_form``  the closed form's unrounded values (including the bracket's Z and B) on the
                 serial plant.

Beside them: the paper's Table 2, the differences, and what could explain the paper's
0.2-0.3 mm x-offsets between its three points (:func:`table2_report`):

* rounding: every printed input moved by half a unit of its last printed digit, propagated
  as a worst-case linear bound (:mod:`drillrivet.optimization.table2_bounds`);
* single modelling alternatives, each quantified on the same forward kinematics: P_A1 x as
  printed, the other column pairing (lever l23 instead of l12), the sign of B, the line of
  columns that holds the bracket in x, and the effector x positions that would reproduce
  Table 2 exactly.

The bounds and the alternatives use the numpy forward kinematics (product of exponentials),
independent of Drake; the tests check that both agree. That and the closed form are other
methods: this module (the Drake side) imports neither, the application layer passes them in
(:class:`~drillrivet.optimization.table2_bounds.Methods`;
``drillrivet.application.crosscheck.table2_report``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from drillrivet.models.machine import Example, Machine, default_machine, load_example
from drillrivet.optimization.table2_bounds import (COLUMNS, MACHINE_AXES, OFFSETS, POINTS, ROTARY, Methods,
                                                   RoundingBound, _machine_with, numpy_points,
                                                   rounding_bound)


# -- Drake forward kinematics ----------------------------------------------------------------

def forward_axes(axes: Mapping[str, float], machine: Machine | None = None,
                 point=None) -> dict[str, np.ndarray | float]:
    """World tool tip, bucking bar (and a bracket-frame ``point``, mm) by Drake FK.

    ``axes`` in mm / degrees: X, Y1, Y2, Z5, A1, A2 and either Z and B (serial bracket) or the
    column heights Z1-Z4 (closed-chain POGO bracket, which then places the bracket itself).
    Seed 000's names of :func:`drillrivet.optimization.fk.forward_axes`: the upper tool tip is
    the opposed tool, the bucking bar the main tool, the rivet point the work-frame point.
    """
    from drillrivet.optimization.fk import forward_axes as drake_forward

    machine = machine or default_machine()
    r = drake_forward(axes, machine, point)
    wc = r["work_chain"]
    out: dict[str, np.ndarray | float] = {"bracket": r["plant"], "Z": wc["Z"], "B_deg": wc["B"]}
    if "column_rms_mm" in r:
        out["column_rms_mm"] = r["column_rms_mm"]
    out["tool_tip"], out["bucking_bar"] = r["opposed_tool"], r["tool"]
    if point is not None:
        out["rivet_point"] = r["work_point"]
    out["columns"] = r["columns"]
    return out


# -- the report --------------------------------------------------------------------------------

@dataclass
class Table2Report:
    paper: dict[str, np.ndarray]
    drake: dict[str, dict[str, np.ndarray]]         # source -> point -> world (mm)
    bracket: dict[str, dict[str, float]]            # source -> Z (mm), B (deg), ...
    bounds: dict[str, RoundingBound]
    candidates: list[dict]
    required: dict[str, float]

    def diffs(self, source: str) -> dict[str, np.ndarray]:
        return {k: self.drake[source][k] - self.paper[k] for k in POINTS}

    def offsets(self, pts: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {f"{a}-{b}": np.asarray(pts[a]) - np.asarray(pts[b]) for a, b in OFFSETS}

    def as_dict(self) -> dict:
        def lst(v):
            return [float(x) for x in v]
        return {
            "paper_table2": {k: lst(v) for k, v in self.paper.items()},
            "paper_offsets": {k: lst(v) for k, v in self.offsets(self.paper).items()},
            "drake": {s: {"points": {k: lst(v) for k, v in pts.items()},
                          "minus_paper": {k: lst(v) for k, v in self.diffs(s).items()},
                          "offsets": {k: lst(v) for k, v in self.offsets(pts).items()},
                          "bracket": self.bracket[s]}
                      for s, pts in self.drake.items()},
            "rounding_bounds": {k: {"source": b.source, "inputs": list(b.inputs),
                                    "bound": {q: lst(v) for q, v in b.bound.items()}}
                                for k, b in self.bounds.items()},
            "candidates": self.candidates,
            "required_to_reproduce_table2": self.required,
        }

    def text(self) -> str:
        L = []
        w = L.append
        w("seed 000, Table 2: world coordinates (mm) after the adjustment, Drake FK beside the paper")
        w("")
        names = {"table1": "Drake FK of Table 1 (POGO closed chain places the bracket)",
                 "closed_form": "Drake FK of the closed form's values (serial bracket)"}
        for s, pts in self.drake.items():
            b = self.bracket[s]
            w(f"{names[s]}:  bracket Z = {b['Z']:.6f} mm, B = {b['B_deg']:.7f} deg")
            w(f"  {'point':12s} {'x':>12s} {'y':>11s} {'z':>12s}   {'paper x':>10s} {'y':>9s} "
              f"{'z':>10s}   {'dx':>8s} {'dy':>8s} {'dz':>8s}")
            d = self.diffs(s)
            for k in POINTS:
                v, p = pts[k], self.paper[k]
                w(f"  {k:12s} {v[0]:12.5f} {v[1]:11.5f} {v[2]:12.5f}   {p[0]:10.3f} {p[1]:9.3f} "
                  f"{p[2]:10.3f}   {d[k][0]:+8.4f} {d[k][1]:+8.4f} {d[k][2]:+8.4f}")
            w("")
        w("offsets between the points (mm, x y z):")
        po = self.offsets(self.paper)
        for s, pts in self.drake.items():
            o = self.offsets(pts)
            b = self.bounds.get(s)
            for k in po:
                bx = f"   rounding bound +-{b.bound[k][0]:.4f} {b.bound[k][1]:.4f} {b.bound[k][2]:.4f}" if b else ""
                w(f"  {s:11s} {k:24s} {o[k][0]:+9.5f} {o[k][1]:+9.5f} {o[k][2]:+9.5f}{bx}")
        for k, v in po.items():
            w(f"  {'paper':11s} {k:24s} {v[0]:+9.5f} {v[1]:+9.5f} {v[2]:+9.5f}")
        w("")
        for k, b in self.bounds.items():
            if k in self.drake:
                continue
            w(f"rounding bound '{k}' ({b.source}, {len(b.inputs)} inputs):")
            for q in ("tool_tip-bucking_bar", "tool_tip-rivet_point", "bucking_bar-rivet_point"):
                w(f"  {q:24s} x +-{b.bound[q][0]:.4f} (largest: "
                  + ", ".join(f"{n} {v:.4f}" for n, v in b.top(q)) + ")")
        cb = self.bounds.get("closed_form")
        if cb is not None:
            w("closed form's points (all three coincide): rounding bound of the world position "
              "x +-{:.4f}, y +-{:.4f}, z +-{:.4f} mm".format(*cb.bound["rivet_point"]))
            w("  largest x contributions: " + ", ".join(f"{n} {v:.4f}" for n, v in cb.top("rivet_point")))
        w("")
        w("single alternatives (x of tool tip, rivet point, bucking bar; offsets tool-rivet, bar-rivet):")
        for c in self.candidates:
            x = c["x"]
            w(f"  {c['name']:44s} {x['tool_tip']:10.4f} {x['rivet_point']:10.4f} {x['bucking_bar']:10.4f}"
              f"   {c['offsets_x']['tool_tip-rivet_point']:+9.4f} {c['offsets_x']['bucking_bar-rivet_point']:+9.4f}")
        px = {k: self.paper[k][0] for k in POINTS}
        w(f"  {'paper Table 2':44s} {px['tool_tip']:10.4f} {px['rivet_point']:10.4f} {px['bucking_bar']:10.4f}"
          f"   {px['tool_tip'] - px['rivet_point']:+9.4f} {px['bucking_bar'] - px['rivet_point']:+9.4f}")
        w("")
        r = self.required
        w(f"to reproduce Table 2's x with Table 1's X = {r['X']:.3f} mm the effector axes would sit at "
          f"x = {r['x_A1']:.3f} (upper, described {r['x_A1_described']:.2f}) and "
          f"{r['x_t']:.3f} (lower, described {r['x_t_described']:.2f}), {r['x_A1'] - r['x_t']:.3f} mm apart; "
          f"or the upper / lower tool axes would lean {r['tilt_upper_mrad']:.3f} / "
          f"{r['tilt_lower_mrad']:.3f} mrad in the x-z plane.")
        w("see docs/table2.md for the discussion.")
        return "\n".join(L)


def _candidate(name: str, machine: Machine, example: Example, note: str, methods: Methods, **kw) -> dict:
    pts = numpy_points(machine, example.point, methods=methods, **kw)
    off = {f"{a}-{b}": float(pts[a][0] - pts[b][0]) for a, b in OFFSETS}
    return {"name": name, "note": note, "x": {k: float(v[0]) for k, v in pts.items()},
            "y": {k: float(v[1]) for k, v in pts.items()}, "offsets_x": off}


def _rotate_about(machine: Machine, point_world: np.ndarray) -> Machine:
    """A copy of ``machine`` whose B axis passes through ``point_world`` (mm), B and Z kept."""
    import dataclasses
    joints = dict(machine.joints)
    joints["B"] = dataclasses.replace(joints["B"], point=np.array(point_world, float), point_name=None)
    return machine.replace(joints=joints, source=f"{machine.source} (B axis moved)")


def table2_report(machine: Machine | None = None, example: Example | None = None, *,
                  methods: Methods) -> Table2Report:
    """Drake FK of Table 1 and of the closed form beside Table 2, bounds and alternatives.

    ``methods``: the closed form and the numeric forward kinematics (:class:`Methods`; the
    application layer's ``drillrivet.application.crosscheck.table2_report`` passes drillrivet's own)."""
    machine = machine or default_machine()
    example = example or load_example()
    t1 = {a: v for a, (v, _) in example.table1.items()}
    paper = {k: np.asarray(example.table2[k], float) for k in POINTS}

    fk1 = forward_axes(t1, machine, point=example.point)
    cf_q = dict(methods.closed_form(example.point, example.normal, machine))
    cf_axes = {a: (math.degrees(v) if machine.is_rotary(a) else v) for a, v in cf_q.items()
               if a in machine.joints}
    fk2 = forward_axes(cf_axes, machine, point=example.point)
    drake = {"table1": {k: fk1[k] for k in POINTS}, "closed_form": {k: fk2[k] for k in POINTS}}
    bracket = {"table1": {"Z": fk1["Z"], "B_deg": fk1["B_deg"], "column_rms_mm": fk1["column_rms_mm"]},
               "closed_form": {"Z": fk2["Z"], "B_deg": fk2["B_deg"]}}

    bounds = {
        "table1": rounding_bound("table1", machine, example, methods=methods),
        "closed_form": rounding_bound("closed_form", machine, example, methods=methods),
        "table1_values_only": rounding_bound("table1", machine, example, kinds=("table1",), methods=methods),
        "table1_without_O_w_x": rounding_bound("table1", machine, example, exclude=("O_w_x",),
                                               methods=methods),
    }

    # single alternatives, all on Table 1's values
    heights = {c: t1[c] for c in COLUMNS}
    ax = {a: t1[a] for a in MACHINE_AXES}
    Z, B, _ = methods.work_from_columns(machine, heights)
    q1 = {a: (math.radians(ax[a]) if a in ROTARY else ax[a]) for a in MACHINE_AXES} | {"Z": Z, "B": B}
    l12, l23 = machine.lengths["l12"], machine.lengths["l23"]
    cands = [_candidate("as described (Table 1 values)", machine, example,
                        "P_A1 x = -600.35, B axis through O_w, Z1/Z2 on it, Z3/Z4 at -l12", methods, q=q1)]
    m_print = _machine_with(machine, {("point", ("P_A1", 0)): 630.35 - machine.points["P_A1"][0]})
    cands.append(_candidate("P_A1 x as printed (630.35)", m_print, example,
                            "the upper effector off the lower one's axis", methods, q=q1))
    B_l23 = math.asin((t1["Z3"] - t1["Z1"]) / l23)
    cands.append(_candidate("other column pairing (lever l23 = 1400 mm)", machine, example,
                            "B from Table 1's columns over l23 instead of l12", methods,
                            q=q1 | {"B": B_l23}))
    cands.append(_candidate("B sign flipped", machine, example, "bracket turned by -B", methods, q=q1 | {"B": -B}))
    O_w = machine.points["O_w"]
    for label, frac in (("Z3/Z4 line", 1.0), ("mid-span", 0.5)):
        # the bracket held in x at another line of columns: rotation about a parallel axis there,
        # Z kept such that the columns keep Table 1's heights
        c = O_w + np.array([-frac * l12, 0.0, 0.0])
        m_alt = _rotate_about(machine, c)
        Z_alt, B_alt, _ = methods.work_from_columns(m_alt, heights)
        cands.append(_candidate(f"bracket held in x at the {label}", m_alt, example,
                                "B axis through that line; Z from the columns", methods,
                                q=q1 | {"Z": Z_alt, "B": B_alt}))
    X = t1["X"]
    L1, L2 = machine.lengths["l_T1"], machine.lengths["l_T2"]
    required = {
        "X": X,
        "x_A1": float(paper["tool_tip"][0] - X),
        "x_t": float(paper["bucking_bar"][0] - X),
        "x_A1_described": float(machine.points["P_A1"][0]),
        "x_t_described": float(machine.points["O_t"][0]),
        "tilt_upper_mrad": float(1e3 * math.asin((paper["tool_tip"][0] - drake["table1"]["tool_tip"][0]) / L1)),
        "tilt_lower_mrad": float(1e3 * math.asin((paper["bucking_bar"][0] - drake["table1"]["bucking_bar"][0]) / L2)),
    }
    return Table2Report(paper, drake, bracket, bounds, cands, required)
