"""Issue 24, readers: every input goes through the one strict reader (drillrivet.io.strict).

Each test failed before the fix (the class of the finding in its name): URDF bytes (declared
XML encoding, size and file-type bounds, <mimic> refused, limits within 1e12), PRINTED.yaml
and task YAMLs (duplicate keys, an alias bomb refused fast, non-UTF-8, wrong types), JSON and
description files on /dev/zero refused fast; plus issue 25's URDF reader gaps (a joint loop, two
unrelated trees, a continuous joint, roll and pitch against an independent rotation).
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from drillrivet.foundation.errors import DescriptionError, DrillrivetError, InputFileError
from drillrivet.models.machine import load_machine

DATA = Path(__file__).parents[1] / "data"
URDF = (DATA / "tabletable.urdf").read_text()
TASK = (DATA / "tabletable.yaml").read_text()

pytestmark = pytest.mark.hostile


@contextlib.contextmanager
def within(seconds: float):
    """Fail (instead of hanging) when the body runs longer than ``seconds``."""
    def on_alarm(signum, frame):
        raise TimeoutError(f"took longer than {seconds} s")
    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _task(tmp_path, urdf_text=URDF, task_text=TASK, urdf_bytes=None) -> Path:
    u = tmp_path / "tabletable.urdf"
    if urdf_bytes is not None:
        u.write_bytes(urdf_bytes)
    else:
        u.write_text(urdf_text)
    t = tmp_path / "t.yaml"
    t.write_text(task_text)
    return t


# --- URDF bytes ---------------------------------------------------------------------------

def test_urdf_not_utf8_is_a_description_error_naming_the_line(tmp_path):
    bad = URDF.replace("<!-- A table-table", "<!-- A t\xe4ble-table").encode("latin-1")
    with pytest.raises(DescriptionError) as e:
        load_machine(_task(tmp_path, urdf_bytes=bad))
    assert "UTF-8" in str(e.value) and "line 2" in str(e.value)


def test_urdf_in_its_declared_encoding_is_read(tmp_path):
    text = URDF.replace('<?xml version="1.0"?>', '<?xml version="1.0" encoding="ISO-8859-1"?>')
    text = text.replace("<!-- A table-table", "<!-- A t\xe4ble-table")
    m = load_machine(_task(tmp_path, urdf_bytes=text.encode("latin-1")))
    ref = load_machine(DATA / "tabletable.yaml")
    assert m.joints["A"].limits == ref.joints["A"].limits
    assert np.array_equal(m.joints["C"].axis, ref.joints["C"].axis)


def test_urdf_on_dev_zero_is_refused_fast(tmp_path):
    t = tmp_path / "t.yaml"
    t.write_text(TASK.replace("urdf: tabletable.urdf", "urdf: /dev/zero"))
    with within(10):
        with pytest.raises(DescriptionError) as e:
            load_machine(t)
    assert "not a regular file" in str(e.value)


def test_urdf_size_is_bounded(tmp_path, monkeypatch):
    from drillrivet.io import strict

    monkeypatch.setattr(strict, "MAX_FILE_BYTES", 1000)
    with pytest.raises(DescriptionError) as e:
        load_machine(_task(tmp_path))
    assert "larger than 1000 bytes" in str(e.value)


def test_urdf_mimic_joint_is_refused_by_name(tmp_path):
    text = URDF.replace('<axis xyz="0 0 1"/>\n    <limit lower="-6.3"',
                        '<axis xyz="0 0 1"/><mimic joint="A" multiplier="2"/>\n    <limit lower="-6.3"')
    assert "<mimic" in text
    with pytest.raises(DescriptionError) as e:
        load_machine(_task(tmp_path, text))
    assert e.value.field == "joint C.mimic" and "mimic" in str(e.value) and "'A'" in str(e.value)


@pytest.mark.parametrize("element, tag", [
    ('<loop_joint name="L" type="revolute"><parent link="table"/><child link="base"/></loop_joint>',
     "loop_joint"),
    ('<drake:joint xmlns:drake="http://drake.mit.edu" name="S" type="screw"><parent link="base"/>'
     '<child link="cradle"/></drake:joint>', "drake:joint"),
    ('<drake:ball_constraint xmlns:drake="http://drake.mit.edu"/>', "drake:ball_constraint"),
    ('<drake:linear_bushing_rpy xmlns:drake="http://drake.mit.edu"/>', "drake:linear_bushing_rpy"),
])
def test_urdf_other_couplings_are_refused_by_name(tmp_path, element, tag):
    text = URDF.replace("</robot>", element + "</robot>")
    with pytest.raises(DescriptionError) as e:
        load_machine(_task(tmp_path, text))
    assert e.value.field == f"<{tag}>" and "not supported" in str(e.value)


def test_urdf_huge_limits_refused(tmp_path):
    text = URDF.replace('lower="-0.6" upper="0.6"', 'lower="-1e300" upper="1e300"', 1)
    with pytest.raises(DescriptionError) as e:
        load_machine(_task(tmp_path, text))
    assert e.value.field == "joint X.limit.lower" and "too large" in str(e.value)


def test_task_yaml_huge_limit_override_refused(tmp_path):
    with pytest.raises(DescriptionError) as e:
        load_machine(_task(tmp_path, task_text=TASK.replace("A: [-100, 100]", "A: [-1.0e+300, 1.0e+300]")))
    assert "too large" in str(e.value)


# --- issue 25: URDF reader gaps -----------------------------------------------------------

def test_urdf_joint_loop_is_refused_not_a_hang(tmp_path):
    # the table's top carries the base: every link has one parent joint, and they form a loop
    text = URDF.replace("</robot>", '<joint name="back" type="fixed"><parent link="table_top"/>'
                                    '<child link="base"/></joint></robot>')
    with within(10):
        with pytest.raises(DescriptionError) as e:
            load_machine(_task(tmp_path, text))
    assert "loop" in str(e.value)


def test_urdf_two_unrelated_trees_refused(tmp_path):
    # the cradle hangs from a second root link: the tool and the work are in different trees
    text = URDF.replace('<link name="cradle"/>', '<link name="cradle"/><link name="floor"/>')
    text = text.replace('<parent link="base"/><child link="cradle"/>', '<parent link="floor"/><child link="cradle"/>')
    with pytest.raises(DescriptionError) as e:
        load_machine(_task(tmp_path, text))
    assert e.value.field == "work.link" and "different roots" in str(e.value)
    assert "'base'" in str(e.value) and "'floor'" in str(e.value)


def test_urdf_continuous_joint_loaded_with_a_full_turn(tmp_path):
    text = URDF.replace('<joint name="C" type="revolute">', '<joint name="C" type="continuous">')
    text = text.replace('<limit lower="-6.3" upper="6.3" effort="1" velocity="1"/>', "")
    m = load_machine(_task(tmp_path, text))
    ref = load_machine(DATA / "tabletable.yaml")
    assert m.joints["C"].type == "revolute"
    assert m.limits("C") == (-math.pi, math.pi)
    assert np.array_equal(m.joints["C"].axis, ref.joints["C"].axis)
    assert np.allclose(m.joints["C"].point, ref.joints["C"].point, atol=1e-12)


@pytest.mark.parametrize("rpy", [(0.3, 0.0, 0.0), (0.0, 0.4, 0.0), (0.3, -0.4, 0.5), (-1.2, 0.7, 2.1)])
def test_urdf_rpy_equals_an_independent_rotation(rpy):
    from scipy.spatial.transform import Rotation

    from drillrivet.models.urdf import parse_urdf

    xml = (f'<robot name="r"><link name="a"/><link name="b"/><joint name="J" type="fixed">'
           f'<parent link="a"/><child link="b"/><origin rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/></joint></robot>')
    joints, _ = parse_urdf(xml, "r.urdf")
    # URDF: fixed axes roll about x, then pitch about y, then yaw about z (extrinsic xyz)
    assert np.allclose(joints["J"].R, Rotation.from_euler("xyz", rpy).as_matrix(), atol=1e-15)


def test_urdf_rolled_mount_moves_the_tool_as_an_independent_rotation(tmp_path):
    from scipy.spatial.transform import Rotation

    text = URDF.replace('rpy="0 0 0.3"', 'rpy="0.2 -0.1 0.3"')
    m = load_machine(_task(tmp_path, text))
    R = Rotation.from_euler("xyz", (0.2, -0.1, 0.3)).as_matrix()
    # z_ram at the zero pose: (0, 0, 0.9) m; the mount 0.01 -0.02 0.15 m; the tool 100 mm along -z
    want = np.array([0, 0, 900.0]) + np.array([10, -20, 150.0]) + R @ np.array([0, 0, -100.0])
    assert np.allclose(m.tool_point, want, atol=1e-9)
    assert np.allclose(m.tool_axis, R @ np.array([0, 0, 1.0]), atol=1e-12)


# --- YAML: PRINTED.yaml and task descriptions ---------------------------------------------

ALIAS_BOMB = "\n".join(
    ["a: &a [x, x, x, x, x, x, x, x, x]"]
    + [f"{chr(98 + i)}: &{chr(98 + i)} [" + ", ".join([f"*{chr(97 + i)}"] * 9) + "]" for i in range(8)]
    + ["machine: xyzac", "formulas: [*i]"]) + "\n"


def test_alias_bomb_in_printed_yaml_refused_fast(tmp_path):
    from drillrivet.symbolic.check_printed import load_printed

    assert len(ALIAS_BOMB) < 1024
    p = tmp_path / "p.yaml"
    p.write_text(ALIAS_BOMB)
    t0 = time.process_time()
    with within(10):
        with pytest.raises(InputFileError) as e:
            load_printed(p)
    assert time.process_time() - t0 < 5
    assert "aliases expand to more than" in e.value.reason


def test_alias_bomb_in_a_machine_description_refused(tmp_path):
    p = tmp_path / "m.yaml"
    p.write_text(ALIAS_BOMB.replace("machine: xyzac\nformulas: [*i]\n", "name: m\njoints: *i\n"))
    with within(10):
        with pytest.raises(DescriptionError) as e:
            load_machine(p)
    assert "aliases expand to more than" in str(e.value).split(": ", 1)[1]


def test_a_few_aliases_still_allowed():
    from drillrivet.io.strict import load_yaml

    assert load_yaml("a: &l [-100, 100]\nb: *l\nc: *l\n", "x.yaml") == {"a": [-100, 100], "b": [-100, 100],
                                                                         "c": [-100, 100]}


def _printed(tmp_path, text: str) -> Path:
    p = tmp_path / "p.yaml"
    p.write_text(text) if isinstance(text, str) else p.write_bytes(text)
    return p


GOOD = 'machine: xyzac\nformulas:\n  - {id: "A", axis: A, printed: "acos(dz)"}\n'


def test_printed_yaml_duplicate_key_refused(tmp_path):
    from drillrivet.symbolic.check_printed import load_printed

    with pytest.raises(InputFileError) as e:
        load_printed(_printed(tmp_path, "machine: seed000\n" + GOOD))
    assert "duplicate key 'machine'" in str(e.value) and e.value.line == 2


def test_printed_yaml_not_utf8_refused(tmp_path):
    from drillrivet.symbolic.check_printed import load_printed

    with pytest.raises(InputFileError) as e:
        load_printed(_printed(tmp_path, ("# caf\xe9\n" + GOOD).encode("latin-1")))
    assert "not UTF-8" in str(e.value) and e.value.line == 1


@pytest.mark.parametrize("extra, key", [("title: [a, b]\n", "title"), ("machine: [a]\n", "machine"),
                                        ("text_errata: 5\n", "text_errata")])
def test_printed_yaml_wrong_types_are_typed_errors(tmp_path, extra, key):
    from drillrivet.symbolic.check import check_formulas

    text = GOOD.replace("machine: xyzac\n", "") if key == "machine" else GOOD
    with pytest.raises(InputFileError) as e:
        check_formulas(_printed(tmp_path, extra + text), samples=1000)
    assert key in str(e.value)


@pytest.mark.parametrize("key", ["text", "note", "erratum"])
def test_printed_formula_text_fields_must_be_strings(tmp_path, key):
    from drillrivet.foundation.errors import FormulaError
    from drillrivet.symbolic.check_printed import load_printed

    text = GOOD.replace('printed: "acos(dz)"}', f'printed: "acos(dz)", {key}: [a, b]}}')
    with pytest.raises(FormulaError) as e:
        load_printed(_printed(tmp_path, text))
    assert key in str(e.value)


def test_printed_yaml_on_dev_zero_refused_fast():
    from drillrivet.symbolic.check_printed import load_printed

    with within(10):
        with pytest.raises(InputFileError) as e:
            load_printed("/dev/zero")
    assert "not a regular file" in str(e.value)


# --- --current, --machine on /dev/zero; a FIFO --------------------------------------------

def test_current_json_on_dev_zero_refused_fast():
    from drillrivet.io.files import read_current

    with within(10):
        with pytest.raises(InputFileError) as e:
            read_current("/dev/zero")
    assert "not a regular file" in str(e.value)


def test_machine_on_dev_zero_refused_fast():
    with within(10):
        with pytest.raises(DescriptionError) as e:
            load_machine("/dev/zero")
    assert "not a regular file" in str(e.value)


def test_description_over_the_size_bound_refused(tmp_path, monkeypatch):
    from drillrivet.io import strict

    monkeypatch.setattr(strict, "MAX_FILE_BYTES", 100)
    p = tmp_path / "m.yaml"
    p.write_text("# " + "x" * 200 + "\nname: m\n")
    with pytest.raises(DescriptionError) as e:
        load_machine(p)
    assert "larger than 100 bytes" in str(e.value)


@pytest.mark.parametrize("argv", [["fk", "--axes", "/dev/zero"],
                                  ["ik", "--point", "0", "0", "0", "--normal", "0", "0", "1",
                                   "--current", "/dev/zero"],
                                  ["ik", "--machine", "/dev/zero", "--point", "0", "0", "0",
                                   "--normal", "0", "0", "1"],
                                  ["ik", "--batch", "/dev/zero", "--out", "OUT"]])
def test_cli_inputs_on_dev_zero_fail_fast(capsys, tmp_path, argv):
    from drillrivet.cli.main import main

    argv = [str(tmp_path / "o.csv") if a == "OUT" else a for a in argv]
    with within(30):
        rc = main(argv)
    out, err = capsys.readouterr()
    assert rc == 1 and "not a regular file" in err and "Traceback" not in err
    assert not (tmp_path / "o.csv").exists()


def test_batch_from_a_named_pipe_is_allowed(tmp_path, capsys):
    import threading

    from drillrivet.cli.main import main

    fifo = tmp_path / "in.csv"
    os.mkfifo(fifo)
    body = "x,y,z,dx,dy,dz\n100,-250,200,0,0,1\n"

    def feed():
        with open(fifo, "w") as fh:
            fh.write(body)
    th = threading.Thread(target=feed, daemon=True)
    th.start()
    try:
        with within(60):
            rc = main(["ik", "--batch", str(fifo), "--out", str(tmp_path / "o.csv")])
    finally:
        if th.is_alive():               # the reader failed before the writer opened: release it
            os.close(os.open(fifo, os.O_RDONLY | os.O_NONBLOCK))
        th.join(10)
    assert rc == 0, capsys.readouterr().err
    assert (tmp_path / "o.csv").read_text().count("\n") == 2


def test_strict_read_bytes_refuses_a_fifo_unless_allowed(tmp_path):
    from drillrivet.io.strict import read_bytes

    fifo = tmp_path / "p"
    os.mkfifo(fifo)
    with pytest.raises(InputFileError) as e:
        read_bytes(str(fifo))
    assert "not a regular file" in str(e.value)
    assert issubclass(InputFileError, DrillrivetError)
