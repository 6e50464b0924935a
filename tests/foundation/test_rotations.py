"""drillrivet.foundation.rotations: seeded comparisons with numpy's own functions."""

import numpy as np
import pytest

from drillrivet.foundation.rotations import cross_rows


@pytest.mark.parametrize("shape", [(3,), (1, 3), (257, 3)])
def test_cross_rows_is_np_cross_bit_for_bit(shape):
    rng = np.random.default_rng(17)
    for _ in range(40):
        a = rng.normal(size=shape) * 10.0 ** rng.integers(-6, 6)
        b = rng.normal(size=3) * 10.0 ** rng.integers(-6, 6)
        assert cross_rows(a, b).tobytes() == np.cross(a, b).tobytes()
    for b in np.eye(3):                                   # the free axes of the shipped machines
        a = rng.normal(size=shape)
        assert cross_rows(a, b).tobytes() == np.cross(a, b).tobytes()
