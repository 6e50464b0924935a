"""Issue 24, security: descriptions are data, never code (names, the printer, the structure key).

Each test is one finding of the hostile review: a name that reaches the generated module is
an identifier or refused at load time, with the field, the file and the line; what the module
holds is printed, never formatted; the structure key covers every name the module reads.
"""

from __future__ import annotations

import ast
import copy
import json
import keyword
from pathlib import Path

import numpy as np
import pytest
import yaml

import drillrivet
from drillrivet.foundation.errors import DescriptionError, NameRuleError
from drillrivet.models.machine import load_machine, machine_from_dict, shipped_machines
from drillrivet.models.names import RESERVED, check_identifier

DATA = Path(__file__).resolve().parents[2] / "models" / "data"
XYZAC = yaml.safe_load((DATA / "xyzac_machine.yaml").read_text())


def renamed(**names) -> dict:
    """xyzac's description with names replaced everywhere (keys and references)."""
    text = json.dumps(XYZAC)
    for a, b in names.items():
        text = text.replace(json.dumps(a), json.dumps(b))
    return json.loads(text)


def write_yaml(tmp_path, d, name="m.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(d, sort_keys=False, allow_unicode=True), encoding="utf-8")
    return p


# -- the machine name -----------------------------------------------------------------------
def test_machine_name_closing_the_docstring_is_refused_and_runs_nothing(tmp_path):
    """Finding: a name with \"\"\" closed the module docstring; the rest ran on the first solve."""
    sentinel = tmp_path / "PWNED"
    d = renamed(C="Q")
    d["name"] = f'a"""+open({str(sentinel)!r},"w").name+"""'
    with pytest.raises(DescriptionError) as err:
        m = machine_from_dict(d, source="m.yaml")
        drillrivet.solve([10, 20, 30], [0, 0, 1], machine=m)
    assert err.value.field == "name"
    assert not sentinel.exists()


@pytest.mark.parametrize("name", ["", "a b", "machine\n", "ü-machine", "-lead", "x" * 65, "a/b", "a'b"])
def test_machine_name_outside_the_charset_is_refused(name):
    d = renamed()
    d["name"] = name
    with pytest.raises(DescriptionError, match="name"):
        machine_from_dict(d, source="m.yaml")


def test_shipped_machine_names_pass():
    for short in shipped_machines():
        load_machine(short)


# -- names that reach generated code ----------------------------------------------------------
@pytest.mark.parametrize("old,new", [
    ("C", "dx"),        # shadowed the direction argument: a wrong answer, exit 0
    ("C", "sqrt"),      # UnboundLocalError
    ("C", "lambda"),    # "derive again" forever (the printer appends '_')
    ("C", "my joint"),  # sympy ShapeError
    ("C", "Ä"),         # not ASCII
    ("C", "p"),         # the geometry mapping
    ("C", "free"),      # the singular form's argument
    ("C", "t0"),        # a work buffer of inverse_into
    ("C", "k0"),        # a folded constant of inverse_into
    ("C", "STRUCTURE"),  # a module constant
    ("C", "inverse"),    # a module function
    ("C", "len"),        # a builtin
    ("C", "__class__"),  # a dunder
    ("C", "cA"),         # the derived cosine of A
    ("T_tip", "px"),     # a point: its parameters are px_x, ... (a name used by nothing else is
                         # still checked as a point name)
    ("C_centre", "arctan2"),
])
def test_name_that_is_not_a_safe_identifier_is_refused_naming_field_file_and_line(tmp_path, old, new):
    path = write_yaml(tmp_path, renamed(**{old: new}))
    with pytest.raises(DescriptionError) as err:
        load_machine(path)
    e = err.value
    assert isinstance(e, NameRuleError), repr(e)
    assert repr(new) in str(e) or new in str(e)
    assert str(path) in str(e)
    lines = path.read_text(encoding="utf-8").splitlines()
    assert e.line is not None and new in lines[e.line - 1], (e.line, str(e))
    assert f"line {e.line}" in str(e)


def test_joint_name_clashing_with_a_derived_parameter_is_refused():
    """A point 'Z1_at' would make Z1_at_x: the column Z1's own parameter (two values, one name)."""
    with pytest.raises(NameRuleError, match="c?A"):
        machine_from_dict(renamed(X="cA"), source="m.yaml")
    d = copy.deepcopy(XYZAC)
    d["points"]["C_point"] = [0.0, 0.0, 650.0]        # C's unnamed point parameter is C_point_x
    d["joints"]["C"]["point"] = [0.0, 35.0, 180.0]
    d["tool"]["point"] = "C_point"
    with pytest.raises(NameRuleError, match="C_point"):
        machine_from_dict(d, source="m.yaml")


def test_length_and_column_names_are_checked():
    m = load_machine()                      # seed 000: lengths and support columns
    d = copy.deepcopy(dict(m.raw))
    d["lengths"] = {("sqrt" if k == "l_T1" else k): v for k, v in d["lengths"].items()}
    text = json.dumps(d).replace('"l_T1"', '"sqrt"')
    with pytest.raises(NameRuleError, match="sqrt"):
        machine_from_dict(json.loads(text), source="m.yaml")
    text = json.dumps(dict(m.raw)).replace('"Z4"', '"dz"')
    with pytest.raises(NameRuleError, match="dz"):
        machine_from_dict(json.loads(text), source="m.yaml")


def test_urdf_joint_name_is_checked_naming_the_urdf_line(tmp_path):
    src = Path(__file__).parents[1] / "data"
    urdf = (src / "tabletable.urdf").read_text().replace('name="C"', 'name="dy"')
    (tmp_path / "tabletable.urdf").write_text(urdf)
    task = (src / "tabletable.yaml").read_text().replace("C:", "dy:")
    (tmp_path / "tabletable.yaml").write_text(task)
    with pytest.raises(NameRuleError) as err:
        load_machine(tmp_path / "tabletable.yaml")
    assert err.value.field.endswith("dy")
    assert "tabletable.urdf" in str(err.value)
    assert 'name="dy"' in urdf.splitlines()[err.value.line - 1]


def test_replace_checks_names_too():
    m = load_machine("xyzac")
    with pytest.raises(NameRuleError):
        m.replace(name='a"""b')


def test_reserved_covers_what_the_printer_and_the_module_use():
    """Every function and constant sympy's numpy printer can emit, the module's arguments and
    names, keywords and builtins are reserved (names in models/ cannot import sympy)."""
    import builtins

    from sympy.printing.numpy import _numpy_known_constants, _numpy_known_functions

    emitted = {v.split(".")[-1] for v in {**_numpy_known_functions, **_numpy_known_constants}.values()}
    assert emitted <= RESERVED, sorted(emitted - RESERVED)
    assert set(keyword.kwlist) <= RESERVED
    assert {n for n in dir(builtins) if not n.startswith("_")} <= RESERVED
    for mod in shipped_machines():
        text = Path(drillrivet.__file__).parent.joinpath(
            "generated", f"{__import__('drillrivet.runtime.modules', fromlist=['x']).module_name(load_machine(mod))}.py"
        ).read_text()
        tree = ast.parse(text)
        top = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)
               and n in [t for s in tree.body if isinstance(s, ast.Assign) for t in s.targets]}
        funcs = {s.name for s in tree.body if isinstance(s, ast.FunctionDef)}
        args = {a.arg for s in tree.body if isinstance(s, ast.FunctionDef) for a in s.args.args}
        imported = {a.name for s in tree.body if isinstance(s, ast.ImportFrom) for a in s.names}
        assert (top | funcs | args | imported) <= RESERVED, sorted((top | funcs | args | imported) - RESERVED)


@pytest.mark.parametrize("name,ok", [("X", True), ("P_A1", True), ("l_T1", True), ("a" * 64, True),
                                     ("_x", False), ("1a", False), ("a-b", False), ("a" * 65, False)])
def test_check_identifier(name, ok):
    if ok:
        check_identifier(name, "joints.J")
    else:
        with pytest.raises(NameRuleError):
            check_identifier(name, "joints.J")


# -- structure key --------------------------------------------------------------------------
def test_renamed_tool_point_does_not_reuse_the_committed_module():
    """Finding: T_tip renamed kept xyzac's structure key -> the shipped module -> KeyError 'T_tip_x'."""
    ref = drillrivet.solve([10, 20, 30], [0, 0.6, 0.8], machine="xyzac")
    m = machine_from_dict(renamed(T_tip="T_point"), source="m.yaml")
    assert m.structure_key() != load_machine("xyzac").structure_key()
    sol = drillrivet.solve([10, 20, 30], [0, 0.6, 0.8], machine=m)
    np.testing.assert_allclose(list(sol.axes.values()), list(ref.axes.values()), atol=1e-9)


def test_renamed_work_origin_changes_the_key():
    assert (machine_from_dict(renamed(O_table="O_work"), source="m.yaml").structure_key()
            != load_machine("xyzac").structure_key())


def test_joint_in_no_chain_is_a_typed_error(tmp_path):
    """Finding: a joint in no chain -> KeyError 'W' on the first solve."""
    d = copy.deepcopy(XYZAC)
    d["joints"]["W"] = {"type": "prismatic", "axis": [1, 0, 0], "limits": [-1, 1]}
    path = write_yaml(tmp_path, d)
    with pytest.raises(DescriptionError) as err:
        drillrivet.solve([10, 20, 30], [0, 0, 1], machine=load_machine(path))
    assert err.value.field == "joints.W" and "chain" in str(err.value)


# -- the printer ----------------------------------------------------------------------------
@pytest.mark.parametrize("short", list(shipped_machines()))
def test_committed_module_has_only_printed_content(short):
    """The docstring is the first statement and the only one holding description text; every
    constant is a literal (ast.literal_eval), and the module passes the runtime's verifier."""
    from drillrivet.runtime.modules import check_source, module_name

    m = load_machine(short)
    path = Path(drillrivet.__file__).parent / "generated" / f"{module_name(m)}.py"
    text = path.read_text()
    check_source(text, str(path))
    tree = ast.parse(text)
    assert isinstance(tree.body[0], ast.Expr) and isinstance(tree.body[0].value, ast.Constant)
    for stmt in tree.body[1:]:
        assert isinstance(stmt, (ast.ImportFrom, ast.Assign, ast.FunctionDef)), ast.dump(stmt)[:80]
        if isinstance(stmt, ast.Assign) and not (isinstance(stmt.value, ast.Constant) and stmt.value.value is None):
            ast.literal_eval(stmt.value)
    ns: dict = {}
    exec(compile(text, str(path), "exec"), ns)
    assert ns["MACHINE"] == m.name


def test_docstring_text_cannot_close_the_docstring():
    from drillrivet.symbolic.codegen import doc_text

    for hostile in ['a"""b', "a'''b", "a\\", 'end"', "x\\u0022\"\"\"", "a\x00b"]:
        text = f'"""{doc_text(hostile)}"""\n'
        tree = ast.parse(text)
        assert len(tree.body) == 1 and isinstance(tree.body[0].value, ast.Constant)


def test_cli_refuses_a_hostile_name_in_one_line_and_writes_nothing(tmp_path):
    import os
    import subprocess
    import sys

    sentinel = tmp_path / "PWNED"
    d = renamed(C="dx")
    d["name"] = "fine-name"
    path = write_yaml(tmp_path, d)
    cache = tmp_path / "cache"
    r = subprocess.run([sys.executable, "-m", "drillrivet", "derive", str(path)], capture_output=True,
                       text=True, env={**os.environ, "DRILLRIVET_CACHE": str(cache)}, timeout=300)
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("drillrivet derive: error: ")
    assert "joints.dx" in lines[0] and ", line " in lines[0]
    assert not cache.exists() and not sentinel.exists()


def test_cli_refuses_an_unsafe_cache_directory_in_one_line(tmp_path):
    import os
    import subprocess
    import sys

    cache = tmp_path / "cache"
    cache.mkdir()
    os.chmod(cache, 0o777)
    path = write_yaml(tmp_path, renamed(C="Q"))
    r = subprocess.run([sys.executable, "-m", "drillrivet", "ik", "--machine", str(path), "--point", "1", "2",
                        "3", "--normal", "0", "0", "1"], capture_output=True, text=True,
                       env={**os.environ, "DRILLRIVET_CACHE": str(cache)}, timeout=300)
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "writable" in lines[0], r.stderr
    assert list(cache.iterdir()) == []
