"""Fuzzing the names of a machine description (issue 24): random Unicode names for a revolute
joint, a prismatic joint and a named point. Either the load refuses the name with a typed
:class:`NameRuleError` / :class:`DescriptionError` naming the field, or the generated module,
imported from its printed text, holds exactly the proven closed form (the printed check) and
reads and writes the name given."""

from __future__ import annotations

import json
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.machine import machine_from_dict
from drillrivet.symbolic.codegen import render
from drillrivet.symbolic.derive import derive
from drillrivet.symbolic.printed_check import check_printed, load_printed

DATA = Path(__file__).resolve().parents[2] / "models" / "data"
XYZAC = json.dumps(yaml.safe_load((DATA / "xyzac_machine.yaml").read_text()))

#: bounded so that the test takes well under 30 s (each accepted name is a derivation)
FUZZ = settings(max_examples=20, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])

identifiers = st.from_regex(r"[A-Za-z][A-Za-z0-9_]{2,8}", fullmatch=True)   # mostly accepted
names = st.one_of(
    st.text(min_size=0, max_size=10),                                      # any Unicode
    st.sampled_from(["dx", "sqrt", "lambda", "p", "free", "t3", "cA", "h", "None", "a b", 'a"""',
                     "\u0391", "x\u200b", "X\n", "s", "out"]),              # the findings, hostile
    identifiers,
)


@st.composite
def three_names(draw):
    """(revolute joint, prismatic joint, point): one of them (or none) from any text."""
    out = [draw(identifiers) for _ in range(3)]
    slot = draw(st.sampled_from([0, 1, 2, None]))
    if slot is not None:
        out[slot] = draw(names)
    return out


@FUZZ
@given(three_names())
def test_random_names_are_refused_or_give_the_proven_module(triple):
    rev, pri, point = triple
    text = XYZAC
    for old, new in (("C", rev), ("Y", pri), ("T_tip", point)):
        text = text.replace(json.dumps(old), json.dumps(new))
    try:
        m = machine_from_dict(json.loads(text), source="fuzz.yaml")
    except DescriptionError as exc:
        assert str(exc).startswith("fuzz.yaml") and "\n" not in str(exc)
        assert exc.field.split(".")[0] in ("name", "joints", "points", "tool", "work", "work_chain",
                                           "tool_chain", "lengths")
        return
    if len({rev, pri, "X", "Z", "A"}) < 5 or point in (rev, pri, "X", "Z", "A"):
        # a name used twice with different meanings must have been refused above
        assert False, f"accepted {rev!r}, {pri!r}, {point!r}"
    d = derive(m)
    printed = render(m, d)
    report = check_printed(d, printed, samples=8)
    assert report.compared > 50
    mod = load_printed(printed)
    assert rev in mod.OUTPUTS and pri in mod.OUTPUTS
    assert f"{point}_z" in mod.PARAMETERS
