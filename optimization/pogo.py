"""The closed chain of a machine's support columns (POGO): which column carries the hinge,
which slide, which hold the work link by a ball joint. Pure topology from the description
(mm, radians); the URDF text of it is written by ``optimization.urdf_writer``.

Work link, two ways (``bracket=``):

``"serial"``
    The work chain's joints as they are (seed 000: Z prismatic, then B revolute about the B axis
    through its point O_w). Column heights, if any, follow by forward kinematics of the ball
    points.

``"pogo"`` (a description with ``supports``)
    The closed chain of the support columns holding the work link. Column ``Zi`` is a prismatic
    joint along the lift axis standing under its ball point ``work_origin + at_i`` (zero pose);
    its value is the column height, the displacement of the ball point along the lift axis. The
    work link is carried by the *master* column, the first one whose ball point lies on the
    tilt axis line, through a passive revolute joint about the tilt axis at its ball point
    (named after the tilt joint). Every other column holds the work link through a ball joint,
    a Drake ball constraint between the column head and the point ``at_i``
    (``<drake:ball_constraint>``), which ``InverseKinematics`` imposes itself.

    Why some columns slide: a column whose ball point is off the tilt axis cannot follow the
    work link along the lift axis alone, because that point moves sideways when it tilts (a
    point at distance ``l`` from the axis moves by ``l (1 - cos B)`` across; 0.148 mm at seed
    000's Table 1). Such a column gets a passive, unlimited slide along ``tilt axis x lift
    axis`` between the ram and the ball head. The closed chain then has exactly the motions of
    the serial work chain.

    Why a hinge at the master column and not a free work link on four ball joints: that variant
    (12 ball rows) was built and measured; its loop rows become tangent-degenerate at every
    consistent configuration: from perturbed or zero-pose guesses SNOPT solved only 14 to 42 of
    100 whole-machine targets. With the hinge the rows left redundant are identically zero, not
    degenerate, and SNOPT solves every target (``drillrivet crosscheck``, case ``pogo``).

"""

from __future__ import annotations

import numpy as np

from drillrivet.foundation.errors import DescriptionError
from drillrivet.optimization.spec import KinematicSpec, spec_of

__all__ = ["ON_AXIS_TOL_MM", "pogo_master", "ball_heads", "column_slide_axis", "require_supports"]

#: distance (mm) below which a column's ball point counts as on the tilt axis line
ON_AXIS_TOL_MM = 1e-9


def column_slide_axis(spec: KinematicSpec, at_world: np.ndarray) -> np.ndarray | None:
    """Slide direction of a column whose ball point is off the tilt axis line, else None."""
    sup = spec.supports
    jb = spec.joints[sup.tilt]
    rel = at_world - jb.point
    dist = np.linalg.norm(rel - (rel @ jb.axis) * jb.axis)
    if dist <= ON_AXIS_TOL_MM:
        return None
    s = np.cross(jb.axis, sup.direction)
    n = np.linalg.norm(s)
    if n < 1e-12:
        raise DescriptionError(f"joints.{sup.tilt}", f"the {sup.tilt} axis is parallel to the "
                               "support direction: no column slide direction", spec.source)
    return s / n


def require_supports(spec: KinematicSpec) -> None:
    sup = spec.supports
    if sup is None or not sup.columns:
        raise DescriptionError("supports", "the closed-chain (pogo) plant needs support columns; "
                               "this machine has none", spec.source)
    if sup.lift is None or sup.tilt is None or tuple(spec.work_chain) != (sup.lift, sup.tilt):
        raise DescriptionError("work_chain", f"the closed-chain plant models support columns under a "
                               f"work chain of one prismatic (lift) then one revolute (tilt) joint, "
                               f"got {list(spec.work_chain)}", spec.source)
    if np.linalg.norm(np.cross(spec.joints[sup.lift].axis, sup.direction)) > 1e-12:
        raise DescriptionError("supports.direction", f"the closed-chain plant needs the columns "
                               f"along the {sup.lift} axis", spec.source)


def pogo_master(machine) -> str:
    """The support column that carries the work link's hinge: the first one on the tilt axis."""
    spec = spec_of(machine)
    require_supports(spec)
    master = next((n for n, c in spec.supports.columns.items()
                   if column_slide_axis(spec, spec.work_origin + c.at) is None), None)
    if master is None:
        raise DescriptionError("supports", f"the POGO model needs a column whose ball point lies "
                               f"on the {spec.supports.tilt} axis (it carries the hinge); the B axis "
                               "line has none", spec.source)
    return master


def ball_heads(machine) -> dict[str, str]:
    """POGO: column -> name of the body whose origin is ball-constrained to the work link."""
    spec = spec_of(machine)
    master = pogo_master(spec)
    out = {}
    for name, col in spec.supports.columns.items():
        if name == master:
            continue
        slide = column_slide_axis(spec, spec.work_origin + col.at)
        out[name] = f"{name}_head" if slide is not None else f"{name}_ram"
    return out

