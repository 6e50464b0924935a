"""Helpers of the description edge tests: a machine edited in one place, and the field a
refusal names."""

import copy

import pytest

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.machine import machine_from_dict


def _edited(m, edit):
    """``m`` with ``edit`` applied to a copy of its description dict, parsed again."""
    d = copy.deepcopy(m.to_dict())
    edit(d)
    return machine_from_dict(d, "edited.yaml")


def _field(fn) -> str:
    """The field of the DescriptionError that ``fn()`` raises."""
    with pytest.raises(DescriptionError) as e:
        fn()
    return e.value.field
