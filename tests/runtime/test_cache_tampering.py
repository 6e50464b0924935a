"""Issue 24, security: a cached generated module is verified before it is imported.

The cache holds each module with a hash header (sha256 of the rest of the file and the
generator version) that the runtime checks, with the file read once, before anything is
compiled: appended code, an edited expression, a truncated, empty or stale-version module
is refused and re-derived once (a message on stderr), never imported; a symlink, a file
owned by another user, a group- or world-writable cache directory are refused. The planted
code would create a sentinel file: it must never exist.
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import pytest
import yaml

import drillrivet
from drillrivet.application import api
from drillrivet.foundation.errors import CacheIntegrityError, CacheSecurityError
from drillrivet.models.machine import machine_from_dict
from drillrivet.runtime import modules

DATA = Path(__file__).resolve().parents[2] / "models" / "data"
XYZAC = yaml.safe_load((DATA / "xyzac_machine.yaml").read_text())
TARGET = ([10.0, 20.0, 30.0], [0.0, 0.6, 0.8])


def machine():
    """xyzac with C renamed Q: not shipped, so its module is derived into the cache."""
    return machine_from_dict(json.loads(json.dumps(XYZAC).replace('"C"', '"Q"')), source="q.yaml")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    d = tmp_path / "cache"
    monkeypatch.setenv("DRILLRIVET_CACHE", str(d))
    modules._LOADED.clear()
    yield d
    modules._LOADED.clear()


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    """The derived module's text, and the answer it gives (derived once for the module)."""
    d = tmp_path_factory.mktemp("pristine")
    old = os.environ.get("DRILLRIVET_CACHE")
    os.environ["DRILLRIVET_CACHE"] = str(d / "cache")
    try:
        m = machine()
        path, _ = api.derive_machine(m)
        text = Path(path).read_bytes()
        sol = drillrivet.solve(*TARGET, machine=m)
    finally:
        if old is None:
            os.environ.pop("DRILLRIVET_CACHE")
        else:
            os.environ["DRILLRIVET_CACHE"] = old
    modules._LOADED.clear()
    return text, sol.axes


def plant(cache: Path, data: bytes) -> Path:
    m = machine()
    cache.mkdir(mode=0o700, exist_ok=True)
    path = modules.cache_file(m)
    path.write_bytes(data)
    os.chmod(path, 0o644)
    return path


def assert_refused_then_healed(cache, data, sentinel, pristine, capsys, kind=CacheIntegrityError):
    path = plant(cache, data)
    m = machine()
    with pytest.raises(kind):
        modules.find_module(m)
    assert not sentinel.exists()
    sol = drillrivet.solve(*TARGET, machine=machine())          # heals: derives once
    assert not sentinel.exists()
    assert sol.axes == pristine[1]
    assert "deriving it again" in capsys.readouterr().err
    assert path.read_bytes() == pristine[0]


def payload(sentinel: Path) -> bytes:
    return f"\nopen({str(sentinel)!r}, 'w').close()\n".encode()


def test_appended_code_is_never_run(cache, tmp_path, pristine, capsys):
    s = tmp_path / "SENTINEL"
    assert_refused_then_healed(cache, pristine[0] + payload(s), s, pristine, capsys)


def test_edited_expression_is_refused(cache, tmp_path, pristine, capsys):
    """Finding: an edited expression moved X by 100 mm silently."""
    text = pristine[0].decode()
    i = text.index("    X = ")
    j = text.index("\n", i)
    edited = text[:j] + " + 100.0" + text[j:]
    assert_refused_then_healed(cache, edited.encode(), tmp_path / "S", pristine, capsys)


@pytest.mark.parametrize("body", ["import time\ntime.sleep(3600)\n", "raise SystemExit(5)\n"])
def test_module_that_sleeps_or_exits_is_never_imported(cache, tmp_path, pristine, capsys, body):
    """Findings: a sleeping module hung every run; SystemExit(5) ended the run with exit 5."""
    s = tmp_path / "S"
    assert_refused_then_healed(cache, body.encode() + pristine[0], s, pristine, capsys)


def test_forged_hash_header_with_code_is_refused_by_the_verifier(cache, tmp_path, pristine, capsys):
    """Even with a correct hash header (whoever wrote it), top-level code is not a generated
    module: the structure check refuses it before it is compiled."""
    import hashlib

    s = tmp_path / "S"
    first, rest = pristine[0].split(b"\n", 1)
    rest = rest + payload(s)
    header = first.decode().split("sha256=")[0] + "sha256=" + hashlib.sha256(rest).hexdigest()
    rest_of_header = first.decode().split("sha256=")[1][64:]
    assert_refused_then_healed(cache, (header + rest_of_header).encode() + b"\n" + rest, s, pristine, capsys)


@pytest.mark.parametrize("cut", [0, 1, 100, -1, -200])
def test_truncated_or_empty_module_is_rederived(cache, tmp_path, pristine, capsys, cut):
    """Finding: a zero-byte or truncated module gave AttributeError on every run."""
    data = pristine[0][:cut] if cut else b""
    assert_refused_then_healed(cache, data, tmp_path / "S", pristine, capsys)


def test_stale_version_is_rederived(cache, tmp_path, pristine, capsys):
    text = pristine[0].decode()
    stale = text.replace(f"codegen={modules.CODEGEN_VERSION}", f"codegen={modules.CODEGEN_VERSION - 1}", 1)
    assert stale != text
    assert_refused_then_healed(cache, stale.encode(), tmp_path / "S", pristine, capsys)


def test_symlinked_module_is_refused(cache, tmp_path, pristine, capsys):
    """Finding: symlinks were followed. A link to a planted file (even an intact copy) is refused."""
    s = tmp_path / "S"
    planted = tmp_path / "planted.py"
    planted.write_bytes(pristine[0] + payload(s))
    cache.mkdir(mode=0o700)
    path = modules.cache_file(machine())
    path.symlink_to(planted)
    with pytest.raises(CacheIntegrityError, match="symbolic link"):
        modules.find_module(machine())
    sol = drillrivet.solve(*TARGET, machine=machine())          # heals: the link is replaced
    assert sol.axes == pristine[1] and not s.exists()
    assert not path.is_symlink() and planted.read_bytes() == pristine[0] + payload(s)
    assert "deriving it again" in capsys.readouterr().err


@pytest.mark.skipif(os.geteuid() != 0, reason="chown to another user needs root")
def test_module_owned_by_another_user_is_refused(cache, tmp_path, pristine, capsys):
    path = plant(cache, pristine[0])
    os.chown(path, 65534, 65534)
    with pytest.raises(CacheIntegrityError, match="owned by"):
        modules.find_module(machine())
    assert drillrivet.solve(*TARGET, machine=machine()).axes == pristine[1]
    assert path.stat().st_uid == os.geteuid()


@pytest.mark.parametrize("mode", [0o777, 0o1777, 0o770])
def test_group_or_world_writable_cache_directory_is_refused(cache, tmp_path, pristine, mode):
    """Finding: a module planted in a world-writable cache directory ran. Nothing is read from
    or written into such a directory (no healing: it would write where others can)."""
    s = tmp_path / "S"
    plant(cache, pristine[0] + payload(s))
    os.chmod(cache, mode)
    with pytest.raises(CacheSecurityError, match="writable"):
        modules.find_module(machine())
    with pytest.raises(CacheSecurityError):
        drillrivet.solve(*TARGET, machine=machine())
    assert not s.exists()


def test_group_writable_module_is_refused(cache, tmp_path, pristine, capsys):
    path = plant(cache, pristine[0])
    os.chmod(path, 0o666)
    with pytest.raises(CacheIntegrityError, match="writable"):
        modules.find_module(machine())


def test_symlinked_cache_directory_is_refused(tmp_path, monkeypatch, pristine):
    real = tmp_path / "real"
    real.mkdir(mode=0o700)
    link = tmp_path / "link"
    link.symlink_to(real)
    monkeypatch.setenv("DRILLRIVET_CACHE", str(link))
    with pytest.raises(CacheSecurityError, match="symbolic link"):
        modules.find_module(machine())


def test_cache_created_private_whatever_the_umask(cache, pristine):
    """Finding: under umask 000 derive created a 0777 directory and 0666 modules."""
    old = os.umask(0)
    try:
        path, _ = api.derive_machine(machine())
    finally:
        os.umask(old)
    assert stat.S_IMODE(cache.stat().st_mode) == 0o700
    assert stat.S_IMODE(Path(path).stat().st_mode) == 0o644
    assert Path(path).read_bytes() == pristine[0]


def test_cli_heals_with_one_message(cache, tmp_path, pristine):
    import subprocess
    import sys

    s = tmp_path / "S"
    plant(cache, pristine[0] + payload(s))
    desc = tmp_path / "q.yaml"
    desc.write_text(json.dumps(json.loads(json.dumps(XYZAC).replace('"C"', '"Q"'))))
    r = subprocess.run([sys.executable, "-m", "drillrivet", "ik", "--machine", str(desc), "--point", "10", "20",
                        "30", "--normal", "0", "0.6", "0.8"], capture_output=True, text=True,
                       env={**os.environ, "DRILLRIVET_CACHE": str(cache)}, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("deriving it again") == 1 and not s.exists()


def test_shipped_module_is_verified_against_the_committed_hash(tmp_path):
    """A committed module's hash is in drillrivet/generated/__init__.py; the runtime checks it
    (once per process)."""
    from drillrivet.generated import SHA256

    m = drillrivet.load_machine("xyzac")
    mod = modules.find_module(m)
    path = Path(mod.__file__)
    import hashlib
    assert SHA256[path.stem] == hashlib.sha256(path.read_bytes()).hexdigest()
    bad = path.read_bytes() + b"\nX = 1\n"
    with pytest.raises(CacheIntegrityError, match="hash"):
        modules.verify_file(path, bad, expected=SHA256[path.stem])
    assert modules._SHIPPED[path.stem] is mod        # verified once per process
