"""Issue 23's claims and hints: a nearly unit axis is normalised with a warning naming the
field; an unreachable direction against the tool axis names the convention; the degenerate
direction is given with both signs; the README says what first use does and does not do."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import drillrivet
from drillrivet.foundation.errors import DescriptionError, DescriptionWarning, InvalidTargetError
from drillrivet.models.fields import data_file
from drillrivet.models.machine import load_machine

ROOT = Path(__file__).resolve().parents[2]
NUTATING = ROOT / "tests" / "data" / "nutating_table.yaml"


def _variant(tmp_path, old, new, name="variant"):
    text = NUTATING.read_text()
    assert old in text
    f = tmp_path / f"{name}.yaml"
    f.write_text(text.replace(old, new))
    return f


def test_an_axis_typed_to_4_digits_is_normalised_with_a_warning(tmp_path):
    f = _variant(tmp_path, "axis: [0, 0.7071067811865476, 0.7071067811865476]", "axis: [0, 0.7071, 0.7071]")
    with pytest.warns(DescriptionWarning, match=r"field 'joints\.B\.axis': norm 0\.99999040995\d*, "
                                                r"normalised") as rec:
        m = load_machine(f)
    assert str(f) in str(rec[0].message)
    np.testing.assert_allclose(m.joints["B"].axis, [0, 1 / np.sqrt(2), 1 / np.sqrt(2)], atol=1e-15)
    assert np.linalg.norm(m.joints["B"].axis) == pytest.approx(1.0, abs=1e-15)


def test_an_exact_axis_warns_nothing_and_a_far_one_is_refused(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = load_machine(NUTATING)
    assert m.joints["B"].axis.tolist() == [0, 0.7071067811865476, 0.7071067811865476]
    f = _variant(tmp_path, "axis: [0, 0.7071067811865476, 0.7071067811865476]", "axis: [0, 0.707, 0.707]")
    with pytest.raises(DescriptionError, match=r"joints\.B\.axis.*norm is 0\.99984\d+ \(an axis off "
                                               r"unit length by at most 0\.0001 is normalised\)"):
        load_machine(f)
    f = _variant(tmp_path, "tool: {point: T_tip, axis: [0, 0, 1]}", "tool: {point: T_tip, axis: [0, 0, 1.00005]}", "t")
    with pytest.warns(DescriptionWarning, match=r"field 'tool\.axis'"):
        assert load_machine(f).tool_axis.tolist() == [0.0, 0.0, 1.0]


def test_unreachable_against_the_tool_axis_names_the_convention(tmp_path):
    """A tool axis typed pointing into the work (-z) and the outward (upward) normal as target:
    the 45 deg nutating B cannot turn -z up; the message says the description's convention."""
    f = _variant(tmp_path, "tool: {point: T_tip, axis: [0, 0, 1]}", "tool: {point: T_tip, axis: [0, 0, -1]}", "down")
    m = load_machine(f)
    with pytest.raises(InvalidTargetError, match=r"cannot be reached.*Convention: the target direction is "
                                                 r"the tool axis's direction, and this description's tool "
                                                 r"axis at the zero pose is -z, opposite to it: a tool axis "
                                                 r"from the tip into the work needs the inward normal"):
        drillrivet.solve([0, 0, 0], [0, 0, 1.0], m)
    # a reachable target says nothing of it; nor does an unreachable one along the tool axis
    assert drillrivet.solve([0, 0, 0], [0, 0, -1.0], m).singular


def test_the_degenerate_direction_has_both_signs():
    from drillrivet.symbolic.derive import derive

    d = derive(load_machine("xyzac"))
    text = " ".join(d.decomposition)
    assert "degenerate where O is parallel to ±z (C turns freely)" in text
    # and both signs are singular indeed
    from drillrivet.foundation.errors import SingularNormalError

    assert drillrivet.solve([0, 0, 0], [0, 0, 1.0], "xyzac").singular
    with pytest.raises(SingularNormalError, match="parallel to the C axis"):   # -z: singular too
        drillrivet.solve([0, 0, 0], [0, 0, -1.0], "xyzac")
    assert "parallel to ±y (B turns freely)" in (ROOT / "drillrivet" / "generated" / "seed000_gantry.py").read_text()


def test_readme_says_first_use_does_not_prove():
    text = (ROOT / "README.md").read_text()
    assert "derived, proved and generated on first use" not in text
    assert "first use does **not** prove" in text and "`drillrivet derive MACHINE` derives, generates *and*" in text
    # the API says the same
    from drillrivet.application import api
    assert "prove nothing" in api.derive_machine.__doc__
