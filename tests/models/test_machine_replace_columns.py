"""Machine.replace(lengths=...) moves the support columns written with length names."""

import numpy as np

from drillrivet.models.machine import load_machine


def test_columns_written_with_lengths_move_with_them():
    """seed 000's columns stand at [0,0,0], [0,l23,0], [-l12,l23,0], [-l12,0,0]: a new l12
    and l23 move them there (numbers in the file stay put)."""
    m = load_machine()
    l12, l23 = m.lengths["l12"] + 0.7, m.lengths["l23"] - 0.3
    m2 = m.replace(lengths={"l12": l12, "l23": l23})
    want = {"Z1": [0, 0, 0], "Z2": [0, l23, 0], "Z3": [-l12, l23, 0], "Z4": [-l12, 0, 0]}
    for c, at in want.items():
        assert np.array_equal(m2.columns[c].at, np.array(at, float)), c
    # the limits path keeps the link: a second change of lengths still moves them
    m3 = m2.with_limits(Z3=(-700, 200)).replace(lengths={"l12": 4000.0})
    assert m3.columns["Z3"].at[0] == -4000.0 and m3.columns["Z3"].limits == (-700.0, 200.0)


def test_to_dict_writes_the_length_names_back():
    d = load_machine().to_dict()
    assert d["supports"]["columns"]["Z3"]["at"] == ["-l12", "l23", 0.0]
