"""A six-axis arm outside the closed-form classes and a seven-axis arm: one typed error each,
with the reason and the distance, from solve_pose, `ik` and `crosscheck`; no traceback, no
answer."""

import re
from pathlib import Path

import numpy as np
import pytest

from drillrivet.application.api import solve_pose, solve_pose_batch
from drillrivet.cli.main import main
from drillrivet.foundation.errors import StructureError

DATA = Path(__file__).parents[1] / "data"
GENERAL = str(DATA / "robot_6r_general.yaml")
SEVEN = str(DATA / "robot_7r.yaml")


def _check_message(msg: str, seven: bool) -> None:
    if seven:
        assert "7" in msg and "joint" in msg
    else:
        # every family's reason, with how far the arm is from it
        assert re.search(r"\d+(\.\d+)?(e-?\d+)?\s*(mm|deg|degrees|rad)", msg), msg
        assert "0.8" in msg or "2" in msg


@pytest.mark.parametrize("path, seven", [(GENERAL, False), (SEVEN, True)])
def test_solve_pose_refuses(path, seven):
    with pytest.raises(StructureError) as e:
        solve_pose(np.eye(3), [1500.0, 0.0, 1500.0], path)
    _check_message(str(e.value), seven)
    with pytest.raises(StructureError):
        solve_pose_batch(np.eye(3)[None], [[1500.0, 0.0, 1500.0]], path)


@pytest.mark.parametrize("path, seven", [(GENERAL, False), (SEVEN, True)])
@pytest.mark.parametrize("cmd", [["ik", "--pose", "1500", "0", "1500", "1", "0", "0", "0"],
                                 ["crosscheck", "--samples", "2"]])
def test_cli_refuses_with_one_line(capsys, path, seven, cmd):
    rc = main([cmd[0], "--machine", path, *cmd[1:]])
    out, err = capsys.readouterr()
    assert rc == 1 and out == ""
    assert err.startswith(f"drillrivet {cmd[0]}: error: ") and err.count("\n") == 1
    assert "Traceback" not in err
    _check_message(err, seven)
