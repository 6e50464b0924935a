"""A non-editable install works: a wheel built from a clean ``git clone`` of the repository,
installed into a fresh venv, runs ``drillrivet ik`` and ``drillrivet calibrate --demo`` outside
the tree.

How the fresh venv gets the dependencies without hiding a missing drillrivet module: a plain
``python -m venv`` (no --system-site-packages) plus one ``.pth`` line naming the test
environment's site-packages, which holds the third-party packages (numpy, sympy, drake, ...)
but no ``drillrivet`` directory (the development install is an editable finder, which a
``.pth`` path entry does not activate). The wheel is installed with ``--no-deps --no-index``.
So every drillrivet module the commands import comes from the wheel; the test asserts it.
Takes ~30-60 s (clone, wheel build, venv); it tests what is committed (HEAD).
"""

import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600, **kw)
    assert r.returncode == 0, f"{cmd}: {r.stdout[-2000:]}\n{r.stderr[-4000:]}"
    return r


@pytest.mark.skipif(shutil.which("git") is None or not (ROOT / ".git").exists(), reason="needs a git checkout")
def test_wheel_from_a_clean_clone_installs_and_runs(tmp_path):
    clone = tmp_path / "clone"
    _run(["git", "clone", "-q", str(ROOT), str(clone)])
    dist = tmp_path / "dist"
    _run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
          "-w", str(dist), str(clone)])
    wheel, = dist.glob("drillrivet-*.whl")
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", str(venv)])
    py = venv / "bin" / "python"
    site = Path(_run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"]).stdout.strip())
    deps = Path(sysconfig.get_paths()["purelib"])
    assert not (deps / "drillrivet").exists()          # the dev install is editable: nothing to hide
    (site / "_test_deps.pth").write_text(f"{deps}\n")
    _run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)])

    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {"PATH": f"{venv / 'bin'}:/usr/bin:/bin", "HOME": str(tmp_path),
           "DRILLRIVET_CACHE": str(tmp_path / "cache"), "MPLBACKEND": "Agg"}
    where = _run([str(py), "-c", "import drillrivet.models.machine as m, drillrivet.cli.commands.ik as c, "
                  "drillrivet.generated as g, drillrivet.notebooks as n; "
                  "print(m.__file__); print(c.__file__); print(g.__file__); print(n.__file__)"],
                 cwd=work, env=env).stdout.split()
    assert all(p.startswith(str(site)) for p in where), where

    ik = _run([str(venv / "bin" / "drillrivet"), "ik"], cwd=work, env=env).stdout
    assert "10 of 10 Table 1 values equal the paper at every printed digit." in ik
    other = _run([str(venv / "bin" / "drillrivet"), "ik", "--machine", "xyzac", "--point", "10", "20", "30",
                  "--normal", "0", "0.6", "0.8", "--json"], cwd=work, env=env).stdout
    assert '"C"' in other
    demo = subprocess.run([str(venv / "bin" / "drillrivet"), "calibrate", "--demo"], cwd=work, env=env,
                          capture_output=True, text=True, timeout=600)
    assert demo.returncode == 0, demo.stderr[-3000:]
    assert demo.stdout.startswith("Seed 001 example, rebuilt") and "Calibrated rig beside Table 1" in demo.stdout
    from drillrivet.reports.build import notebook_paths    # the notebooks ship as package data
    names = _run([str(py), "-c", "from drillrivet.reports.build import notebook_paths; "
                  "print(' '.join(p.name for p in notebook_paths()))"], cwd=work, env=env).stdout.split()
    assert names == [p.name for p in notebook_paths()] and names
