"""Issue 24 for six-axis robots: a robot's generated module is verified before it is imported,
through the same functions as a machine's (drillrivet.runtime.modules; see
tests/runtime/test_cache_tampering.py): the hash header, the generator version, the cache directory's
owner and mode, no symbolic link followed, the statements checked (robot profile) before
anything is compiled, a committed module's hash. A damaged cached module is refused, and
derived again once by ``codegen6r.robot_module`` (a message on stderr). Planted code would
create a sentinel file: it must never exist.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np
import pytest
import yaml

from drillrivet.foundation.errors import CacheIntegrityError, CacheSecurityError, NameRuleError, NotDerivedError
from drillrivet.models.robot import load_robot, robot_from_dict
from drillrivet.runtime import modules, robot_modules
from drillrivet.runtime.robot_modules import ROBOT_CODEGEN_VERSION, find_robot_module, robot_parameters
from drillrivet.symbolic.families.codegen6r import generate_robot, robot_module

DATA = Path(__file__).resolve().parents[2] / "models" / "data"
IRB = yaml.safe_load((DATA / "irb6640_robot.yaml").read_text())
POSE = (np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]), np.array([1500.0, 200.0, 1500.0]))


def robot(**change):
    """irb6640 with its joints named B1..B6: not shipped, so its module goes into the cache."""
    d = yaml.safe_load(yaml.safe_dump(IRB))
    for j in d["joints"]:
        j["name"] = j["name"].replace("A", "B")
    d.update(change)
    return robot_from_dict(d, source="b.yaml")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    d = tmp_path / "cache"
    monkeypatch.setenv("DRILLRIVET_CACHE", str(d))
    modules._LOADED.clear()
    yield d
    modules._LOADED.clear()


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    """The derived module's bytes and the answer it gives (derived once for this file)."""
    d = tmp_path_factory.mktemp("pristine")
    old = os.environ.get("DRILLRIVET_CACHE")
    os.environ["DRILLRIVET_CACHE"] = str(d / "cache")
    try:
        r = robot()
        path, _ = generate_robot(r)
        data = Path(path).read_bytes()
        answer = find_robot_module(r).inverse_all(robot_parameters(r), *POSE)
    finally:
        if old is None:
            os.environ.pop("DRILLRIVET_CACHE")
        else:
            os.environ["DRILLRIVET_CACHE"] = old
    modules._LOADED.clear()
    return data, answer


def plant(cache: Path, data: bytes) -> Path:
    cache.mkdir(mode=0o700, exist_ok=True)
    path = robot_modules.robot_cache_file(robot())
    path.write_bytes(data)
    os.chmod(path, 0o644)
    return path


def payload(sentinel: Path) -> bytes:
    return f"\nopen({str(sentinel)!r}, 'w').close()\n".encode()


def assert_refused_then_healed(cache, data, sentinel, pristine, capsys):
    path = plant(cache, data)
    with pytest.raises(CacheIntegrityError):
        find_robot_module(robot())
    assert not sentinel.exists()
    mod = robot_module(robot())                       # heals: derives once, with a message
    assert not sentinel.exists()
    got = mod.inverse_all(robot_parameters(robot()), *POSE)
    assert all(np.array_equal(a, b) for a, b in zip(got, pristine[1]))
    assert capsys.readouterr().err.count("deriving it again") == 1
    assert path.read_bytes() == pristine[0]


def test_pristine_module_is_sealed_and_loads(cache, pristine):
    assert pristine[0].startswith(b"# drillrivet generated module: sha256=")
    assert f"codegen={ROBOT_CODEGEN_VERSION}\n".encode() in pristine[0].split(b"\n", 1)[0] + b"\n"
    plant(cache, pristine[0])
    mod = find_robot_module(robot())
    assert mod.MACHINE == "irb6640" and mod.JOINTS == ("B1", "B2", "B3", "B4", "B5", "B6")
    Q, LS, _ = mod.inverse_all(robot_parameters(robot()), *POSE)
    assert Q.shape == (8, 6) and np.isfinite(Q).all() and not LS.all()


def test_appended_code_is_never_run(cache, tmp_path, pristine, capsys):
    s = tmp_path / "SENTINEL"
    assert_refused_then_healed(cache, pristine[0] + payload(s), s, pristine, capsys)


def test_edited_constant_is_refused(cache, tmp_path, pristine, capsys):
    """An edited tolerance or expression changes the answers silently: the hash header refuses it."""
    text = pristine[0].decode()
    assert "LS_TOL = 1e-09" in text
    edited = text.replace("LS_TOL = 1e-09", "LS_TOL = 1e+09", 1)
    assert_refused_then_healed(cache, edited.encode(), tmp_path / "S", pristine, capsys)


def test_forged_header_with_code_is_refused_by_the_verifier(cache, tmp_path, pristine, capsys):
    """A correct hash header over planted code: check_source (robot profile) refuses it before
    it is compiled -- a call of open, a builtin, a rebound numpy name."""
    s = tmp_path / "S"
    first, rest = pristine[0].split(b"\n", 1)
    for planted in (payload(s), b"\ndef inverse_one(p, R, t):\n    sqrt = eval\n    return sqrt('1')\n",
                    b"\nX = __import__('os')\n"):
        body = rest + planted
        head = first.decode().split("sha256=")[0] + "sha256=" + hashlib.sha256(body).hexdigest() + \
            first.decode().split("sha256=")[1][64:]
        modules._LOADED.clear()                      # a new process: nothing verified yet
        assert_refused_then_healed(cache, head.encode() + b"\n" + body, s, pristine, capsys)


@pytest.mark.parametrize("cut", [0, 1, 100, -1, -200])
def test_truncated_or_empty_module_is_rederived(cache, tmp_path, pristine, capsys, cut):
    data = pristine[0][:cut] if cut else b""
    assert_refused_then_healed(cache, data, tmp_path / "S", pristine, capsys)


def test_stale_version_is_rederived(cache, tmp_path, pristine, capsys):
    text = pristine[0].decode()
    stale = text.replace(f"codegen={ROBOT_CODEGEN_VERSION}", f"codegen={ROBOT_CODEGEN_VERSION - 1}", 1)
    assert stale != text
    assert_refused_then_healed(cache, stale.encode(), tmp_path / "S", pristine, capsys)


def test_symlinked_module_is_refused(cache, tmp_path, pristine, capsys):
    s = tmp_path / "S"
    planted = tmp_path / "planted.py"
    planted.write_bytes(pristine[0] + payload(s))
    cache.mkdir(mode=0o700)
    path = robot_modules.robot_cache_file(robot())
    path.symlink_to(planted)
    with pytest.raises(CacheIntegrityError, match="symbolic link"):
        find_robot_module(robot())
    robot_module(robot())                              # heals: the link replaced, not written through
    assert not s.exists() and not path.is_symlink()
    assert path.read_bytes() == pristine[0] and planted.read_bytes() == pristine[0] + payload(s)
    assert "deriving it again" in capsys.readouterr().err


@pytest.mark.parametrize("mode", [0o777, 0o1777, 0o770])
def test_group_or_world_writable_cache_directory_is_refused(cache, tmp_path, pristine, mode):
    """Nothing is read from or written into such a directory (no healing there)."""
    s = tmp_path / "S"
    path = plant(cache, pristine[0] + payload(s))
    os.chmod(cache, mode)
    with pytest.raises(CacheSecurityError, match="writable"):
        find_robot_module(robot())
    with pytest.raises(CacheSecurityError):
        robot_module(robot())
    assert not s.exists() and path.read_bytes() == pristine[0] + payload(s)


def test_group_writable_module_is_refused(cache, pristine):
    path = plant(cache, pristine[0])
    os.chmod(path, 0o666)
    with pytest.raises(CacheIntegrityError, match="writable"):
        find_robot_module(robot())


def test_missing_module_is_not_derived_then_derived(cache, pristine):
    with pytest.raises(NotDerivedError):
        find_robot_module(robot())
    mod = robot_module(robot())
    assert robot_modules.robot_cache_file(robot()).read_bytes() == pristine[0]
    assert mod is find_robot_module(robot())          # verified once, kept


def test_shipped_robot_modules_are_verified_against_the_committed_hashes():
    from drillrivet.generated.robot_index import ROBOT_MODULES, SHA256

    names = {m for entries in ROBOT_MODULES.values() for m, _, _ in entries}
    assert names == set(SHA256)
    for name in sorted(names):
        mod = find_robot_module(load_robot(name))
        path = Path(mod.__file__)
        data = path.read_bytes()
        assert SHA256[path.stem] == hashlib.sha256(data).hexdigest()
        modules.verify_file(path, data, version=ROBOT_CODEGEN_VERSION, kind="robot")   # and the full check
        with pytest.raises(CacheIntegrityError, match="hash"):
            modules.verify_file(path, data + b"\nX = 1\n", expected=SHA256[path.stem],
                                version=ROBOT_CODEGEN_VERSION, kind="robot")
        assert modules._SHIPPED[path.stem] is mod       # verified once per process


def test_machine_profile_refuses_what_only_robot_modules_hold():
    """The robot profile's extra names and nodes stay out of 5-axis modules."""
    text = find_robot_module(load_robot("ur5")).__file__
    body = Path(text).read_text().split("\n", 1)[1]
    with pytest.raises(CacheIntegrityError):
        modules.check_source(body, "ur5.py")
    modules.check_source(body, "ur5.py", "robot")


@pytest.mark.parametrize("field, value", [
    ("name", 'x"""\nimport os\n"""'), ("name", "r" * 65), ("joint", "dx y"), ("joint", "lambda"),
    ("joint", "sqrt"), ("joint", "J\u00e9"),
])
def test_hostile_names_are_refused_at_load(field, value):
    d = yaml.safe_load(yaml.safe_dump(IRB))
    if field == "name":
        d["name"] = value
    else:
        d["joints"][0]["name"] = value
    with pytest.raises(NameRuleError):
        robot_from_dict(d, source="h.yaml")
