"""Check a paper's printed formulas, written as data, against the derivation.

A PRINTED.yaml file lists formulas (``docs/printed/seed000.yaml``)::

    machine: seed000        # a shipped machine name or a description path (relative to the file)
    branch: 1               # the branch the formulas describe (default: the principal one, +1)
    formulas:
      - {id: "Eq. 11", axis: B, printed: "atan2(dx, dz)"}
      - {id: "Eq. 3 (z)", output: tool_point_base.z, printed: "O_t_z + A2"}

Each formula is an inverse-kinematics formula (``axis:``, written in the target ``px, py, pz``,
``dx, dy, dz``, the geometry and the *other* axes, which take their derived values on the same
branch) or a forward-kinematics formula (``output:`` a component of a tool point or axis,
written in the axes), compared with the product-of-exponentials model. Optional keys: ``branch``
(1, -1 or ``both``), ``parameters`` (printed geometry values replacing the description's, for this
formula and its reference alike), ``text`` (the formula as the paper prints it), ``note`` and
``erratum`` (a label for the errata document).

A file may name intermediate quantities (``definitions: {r: "sqrt(dx^2 + dy^2)"}``, in any
order), used by the formulas as symbols. ``machine:`` may name a six-axis robot: its formulas
are written in the pose ``R00 .. R22, tx, ty, tz`` and a branch is a list of signs
(:mod:`drillrivet.symbolic.check_robot`; ``docs/printed/ur5.yaml``).

Formulas are parsed without ``eval``: Python's ``ast`` parses the text, a whitelist admits
numbers, the known symbols, ``+ - * / **`` (``^`` is power) and the functions ``sin, cos, tan,
asin, acos, atan, atan2, sqrt, Abs, sign`` and the constant ``pi``; everything else (attribute
access, subscripts, keywords, lambdas, unknown names, powers above 64) is a
:class:`~drillrivet.foundation.errors.FormulaError` naming the formula. Angles are radians inside formulas.

Verdicts, for the formula's branch (both branches with ``branch: both``):

* ``holds``: the difference simplifies to 0 for every unit normal (both half-spaces
  dz = +-sqrt(1 - dx^2 - dy^2)), FK formulas for every pose; where simplification is
  inconclusive, the difference is <= 1e-9 on >= 1000 random reachable targets, on 1000 targets
  with normals over the whole sphere and at the machine's example (``method`` says which);
* ``holds on a subset``: on one branch of two, or on one half-space of the normal (``subset``);
* ``fails``: the largest difference, the target where it occurs and a diagnosis where one
  applies: undefined, the other branch, atan2's arguments swapped or negated, a constant offset,
  a term's sign flipped, a missing or an extra term (else the terms that differ).

Example
-------
>>> res = check_formulas({"machine": "seed000",
...                       "formulas": [{"id": "B", "axis": "B", "printed": "atan2(dx, dz)"}]},
...                      samples=200)
>>> res.results[0].verdict, res.results[0].diagnosis
('fails', "atan2's first argument negated")
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

from drillrivet.symbolic.check_eval import BoundFormula, parse_definitions
from drillrivet.symbolic.check_model import CheckModel, check_model
from drillrivet.symbolic.check_parse import FUNCTIONS, TARGET, TOL, parse_formula
from drillrivet.symbolic.check_printed import Formula, load_printed, resolve_machine
from drillrivet.symbolic.check_render import as_json, html_report, markdown, rows, text_table
from drillrivet.symbolic.check_targets import Targets, sample_targets
from drillrivet.symbolic.check_verdicts import CheckResult, FormulaResult, check_one

__all__ = [
    "FUNCTIONS", "parse_formula", "Formula", "load_printed", "CheckModel", "check_model",
    "FormulaResult", "CheckResult", "check_formulas", "check_file", "markdown", "html_report", "rows",
    "as_json", "text_table", "resolve_machine", "sample_targets", "TOL", "TARGET",
]


def check_formulas(data: Mapping | str | Path, *, machine=None, samples: int = 1000, seed: int = 0,
                   symbolic: bool = True) -> CheckResult:
    """Check every formula of a PRINTED mapping or file (see the module docstring)."""
    from drillrivet.models.robot import Robot

    spec = load_printed(data)
    m = machine if machine is not None else resolve_machine(spec["machine"], spec["base"])
    if isinstance(m, Robot):
        from drillrivet.symbolic.check_robot import robot_check_model
        cm0 = robot_check_model(m)          # outside the classes: derive's StructureError
    else:
        cm0 = check_model(m)
    definitions = parse_definitions(spec["definitions"], cm0.symbols, targets=cm0.target_names)
    bound = []
    for f in spec["formulas"]:     # every formula is parsed before any is checked: bad input first
        cm = cm0.with_parameters(dict(f.parameters)) if f.parameters else cm0
        bound.append(BoundFormula(f, cm, definitions))
    targets = _targets_cached(cm0, samples, seed, m)
    cache: dict = {}
    results = [check_one(b, targets, cache, symbolic) for b in bound]
    return CheckResult(cm0.name, results, spec["text_errata"], spec["source"], spec["title"], samples,
                       cm0.example is not None, cm0.kind)


_TARGETS: dict = {}


def _targets_cached(cm: CheckModel, samples: int, seed: int, description=None) -> Targets:
    key = (id(cm), samples, seed)
    if key not in _TARGETS or _TARGETS[key][0] is not cm:
        if cm.kind == "robot":
            from drillrivet.symbolic.check_robot import sample_robot_targets
            _TARGETS[key] = (cm, sample_robot_targets(cm, description, samples, seed))
        else:
            _TARGETS[key] = (cm, sample_targets(cm, samples, seed))
    return _TARGETS[key][1]


def check_file(path: str | Path, **kw) -> CheckResult:
    return check_formulas(path, **kw)
