"""Mutation testing of the runtime modules (``make mutation``), with cosmic-ray.

Why cosmic-ray and not mutmut: drillrivet maps root folders into its namespace
(``calibration/`` is ``drillrivet.calibration``). mutmut 3 copies the sources into
``mutants/`` and derives module names from file paths, which breaks under that mapping;
cosmic-ray mutates one file in place and runs any test command, so it works with any layout.

It never mutates the working tree: each module is tested in its own copy of the tree
(tracked and untracked-not-ignored files), importable through ``PYTHONPATH`` with the mapped
subpackages linked into ``drillrivet/``, with this interpreter (the project's venv). Modules
run in parallel (``--jobs``, default 2 = the cores of the project's machine).

Operators: the classes the issue names (operator swaps, constant tweaks, negated conditions,
boundary shifts, deleted loops and exception handlers); cosmic-ray's exhaustive cross
products of binary and comparison operators (``+`` -> ``<<``, ``<`` -> ``is``) are left out.

Usage::

    python tests/mutation/run.py [--module calibration/planes.py] [--jobs 2] [--sample N --seed S]

``--sample N``: a seeded random sample of N mutants per module (after the operator filter),
reported with the 95 % Wilson interval of the score, where every mutant is too many.

Prints, per module, killed / (mutants - listed equivalents) and every other survivor
(``MODULE:LINE OPERATOR  source line``). The equivalents are listed in
``tests/mutation/equivalents.txt``. Exit 0 when every module scores >= ``--min-score``
(default 90 %), 3 otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]

KEEP = [
    r"ReplaceBinaryOperator_(Add_Sub|Sub_Add|Mul_Div|Div_Mul|Pow_Mul)",
    r"ReplaceComparisonOperator_(Lt_LtE|LtE_Lt|Gt_GtE|GtE_Gt|Lt_GtE|GtE_Lt|Gt_LtE|LtE_Gt"
    r"|Eq_NotEq|NotEq_Eq|Is_IsNot|IsNot_Is)",
    r"ReplaceUnaryOperator_(USub_UAdd|Delete_Not)",
    r"AddNot", r"ReplaceTrueWithFalse", r"ReplaceFalseWithTrue", r"ReplaceAndWithOr",
    r"ReplaceOrWithAnd", r"ExceptionReplacer", r"NumberReplacer", r"ZeroIterationForLoop",
    r"ReplaceBreakWithContinue", r"ReplaceContinueWithBreak",
]
#: one regex that matches every operator NOT kept (cr-filter-operators skips what matches)
EXCLUDE = r"core/(?!(" + "|".join(KEEP) + r")$).*"


def _files(root: Path) -> list[str]:
    out = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=root,
                         capture_output=True, text=True, check=True).stdout
    return [f for f in out.splitlines() if (root / f).is_file()]


def make_tree(dest: Path) -> Path:
    """A copy of the repository importable as ``drillrivet`` with PYTHONPATH=dest."""
    for f in _files(ROOT):
        (dest / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, dest / f)
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())
    mapping = cfg.get("tool", {}).get("setuptools", {}).get("package-dir", {})
    for pkg, folder in mapping.items():
        parts = pkg.split(".")
        if len(parts) == 2 and parts[0] == "drillrivet" and folder != f"drillrivet/{parts[1]}":
            link = dest / "drillrivet" / parts[1]
            if not link.exists():
                link.symlink_to(Path("..") / folder)
    return dest


def load_equivalents() -> set[tuple[str, str, str]]:
    out = set()
    for line in (HERE / "equivalents.txt").read_text().splitlines():
        if line.strip() and not line.lstrip().startswith("#"):
            # the source line may hold "|" (a union type): the reason is after the last " | "
            module, op, rest = (s.strip() for s in line.split("|", 2))
            src = rest.rsplit(" | ", 1)[0].strip()
            out.add((module, op, src))
    return out


def pytest_args(spec: dict) -> list[str]:
    """The pytest arguments of a module's fast subset: ``tests`` (files or node ids, run in that
    order, ``-x``: a mutant is killed at its first failing test) minus ``deselect`` (node ids of
    slow tests the subset leaves out). Hypothesis's pytest plugin is not loaded (it costs ~1 s per
    run; ``@given`` tests run without it), nor the unraisable-exception plugin (two full garbage
    collections per run), and asserts are not rewritten (``--assert=plain``: the same pass/fail,
    plainer messages; rewriting recompiles every test module in every run, ~0.4 s)."""
    args = ["-x", "-q", "-p", "no:cacheprovider", "-p", "no:randomly", "-p", "no:hypothesispytest",
            "-p", "no:unraisableexception", "--assert=plain", *spec["tests"]]
    for node in spec.get("deselect", []):
        args += ["--deselect", node]
    return args


def skip_second_number_tweak(session: Path) -> None:
    """Constant tweaks: one mutant per number (``+1``), not cosmic-ray's two (``+1`` and ``-1``),
    which nearly always die or survive together and double the largest class."""
    from cosmic_ray.work_db import use_db
    from cosmic_ray.work_item import WorkerOutcome, WorkResult

    with use_db(str(session)) as db:
        for item in list(db.pending_work_items):
            mut = item.mutations[0]
            if mut.operator_name == "core/NumberReplacer" and mut.occurrence % 2 == 1:
                db.set_result(item.job_id, WorkResult(output="second number tweak",
                                                      worker_outcome=WorkerOutcome.SKIPPED))


def sample_work(session: Path, n: int | None, seed: int) -> int:
    """Keep a seeded random sample of ``n`` pending work items (the others are skipped); the
    number of items sampled from. ``None``: keep all."""
    import random

    from cosmic_ray.work_db import use_db
    from cosmic_ray.work_item import WorkerOutcome, WorkResult

    with use_db(str(session)) as db:
        # ordered by the mutation itself (cosmic-ray's job ids are random): a seed names one sample
        items = sorted(db.pending_work_items, key=lambda it: (
            it.mutations[0].operator_name, tuple(it.mutations[0].start_pos), it.mutations[0].occurrence))
        if n is None or n >= len(items):
            return len(items)
        keep = {it.job_id for it in random.Random(seed).sample(items, n)}
        for item in items:
            if item.job_id not in keep:
                db.set_result(item.job_id, WorkResult(output="not sampled",
                                                      worker_outcome=WorkerOutcome.SKIPPED))
    return len(items)


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The 95 % Wilson score interval (percent) of k successes in n trials."""
    if n == 0:
        return 0.0, 100.0
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * ((p * (1 - p) / n + z * z / (4 * n * n)) ** 0.5) / d
    return 100.0 * max(0.0, c - h), 100.0 * min(1.0, c + h)


def run_module(module: str, spec: dict, workdir: Path, timeout: float,
               sample: int | None = None, seed: int = 0) -> dict:
    tree = make_tree(workdir / "tree")
    cfg = workdir / "cr.toml"
    args = pytest_args(spec)
    sock = workdir / "pytest.sock"
    test_cmd = " ".join([sys.executable, "-S", str(HERE / "forkserver.py"), "client", str(sock),
                         str(int(timeout)), *args])
    cfg.write_text(
        "[cosmic-ray]\n"
        f"module-path = {json.dumps(module)}\n"
        f"timeout = {timeout}\n"
        "excluded-modules = []\n"
        f"test-command = {json.dumps(test_cmd)}\n"
        "[cosmic-ray.distributor]\nname = \"local\"\n"
        "[cosmic-ray.filters.operators-filter]\n"
        f"exclude-operators = [{json.dumps(EXCLUDE)}]\n")
    env = dict(os.environ, PYTHONPATH=str(tree), PYTHONDONTWRITEBYTECODE="1",
               MPLBACKEND="Agg", HYPOTHESIS_PROFILE=os.environ.get("HYPOTHESIS_PROFILE", ""),
               OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    session = workdir / "session.sqlite"
    bindir = Path(sys.executable).parent

    def cr(*args):
        subprocess.run([str(bindir / args[0]), *args[1:]], cwd=tree, env=env, check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    t0 = time.perf_counter()
    base = subprocess.run([sys.executable, "-m", "pytest", *args], cwd=tree, env=env,
                          capture_output=True, text=True)
    if base.returncode != 0:
        raise SystemExit(f"{module}: the test subset fails on unmutated code:\n{base.stdout[-2000:]}")
    cr("cosmic-ray", "init", str(cfg), str(session))
    cr("cr-filter-operators", str(session), str(cfg))
    skip_second_number_tweak(session)
    population = sample_work(session, sample, seed)
    server = subprocess.Popen([sys.executable, str(HERE / "forkserver.py"), "serve", str(sock)],
                              cwd=tree, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(600):
            if sock.exists():
                break
            time.sleep(0.1)
        cr("cosmic-ray", "exec", str(cfg), str(session))
    finally:
        server.terminate()
        server.wait()
    dump = subprocess.run([str(bindir / "cosmic-ray"), "dump", str(session)], cwd=tree, env=env,
                          capture_output=True, text=True, check=True).stdout
    lines = (tree / module).read_text().splitlines()
    results = []
    for row in dump.splitlines():
        item, result = json.loads(row)
        if result is None or result.get("worker_outcome") == "skipped":
            continue
        mut = item["mutations"][0]
        line = mut["start_pos"][0]
        killed = (result.get("test_outcome") == "killed"
                  or result.get("worker_outcome") in ("timeout", "exception", "abnormal"))
        results.append({"line": line, "operator": mut["operator_name"].removeprefix("core/"),
                        "source": lines[line - 1].strip(), "killed": killed})
    return {"module": module, "results": results, "seconds": time.perf_counter() - t0,
            "population": population}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--module", action="append", help="only this module (repeatable)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds per mutant")
    ap.add_argument("--min-score", type=float, default=90.0)
    ap.add_argument("--sample", type=int, default=None,
                    help="a seeded random sample of N mutants per module (the score gets a 95 %% interval)")
    ap.add_argument("--seed", type=int, default=0, help="the sample's seed")
    args = ap.parse_args(argv)
    spec = tomllib.loads((HERE / "modules.toml").read_text())["modules"]
    todo = {m: s for m, s in spec.items() if not args.module or m in args.module}
    # the largest modules first (most mutants): the jobs finish closer together
    todo = dict(sorted(todo.items(), key=lambda kv: -len((ROOT / kv[0]).read_text().splitlines())))
    if not todo:
        raise SystemExit(f"no such module in modules.toml: {args.module}")
    equivalents = load_equivalents()
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="drillrivet-mutation-") as tmp:
        dirs = {m: Path(tmp) / f"m{i}" for i, m in enumerate(todo)}
        for d in dirs.values():
            d.mkdir()
        def one(m):
            try:
                out = run_module(m, todo[m], dirs[m], args.timeout, args.sample, args.seed)
            except SystemExit as exc:          # its subset fails unmutated: said, the others run on
                print(exc, file=sys.stderr, flush=True)
                return None
            killed = sum(r["killed"] for r in out["results"])
            print(f"done {m}: {killed} of {len(out['results'])} killed", file=sys.stderr, flush=True)
            return out

        with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            outs = list(pool.map(one, todo))
    ok = all(o is not None for o in outs)
    outs = [o for o in outs if o is not None]
    print(f"{'module':28s} {'mutants':>7s} {'equiv':>5s} {'killed':>6s} {'score':>6s} {'time':>6s}")
    survivors = []
    for out in outs:
        res = out["results"]
        eq = [r for r in res if not r["killed"] and (out["module"], r["operator"], r["source"]) in equivalents]
        alive = [r for r in res if not r["killed"] and r not in eq]
        n = len(res) - len(eq)
        killed = sum(r["killed"] for r in res)
        score = 100.0 * killed / n if n else 100.0
        ok &= score >= args.min_score
        print(f"{out['module']:28s} {len(res):7d} {len(eq):5d} {killed:6d} {score:5.1f}% "
              f"{out['seconds']:5.0f}s")
        if args.sample is not None and args.sample < out["population"]:
            lo, hi = wilson(killed, n)
            print(f"{'':28s} a sample of {len(res)} of {out['population']} mutants (seed "
                  f"{args.seed}): 95 % interval {lo:.1f}-{hi:.1f} %")
        survivors += [(out["module"], r) for r in alive]
    print(f"total wall time {time.perf_counter() - t0:.0f} s ({args.jobs} jobs)")
    if survivors:
        print("\nsurvivors (a gap to close, or an equivalent to list with its reason):")
        for module, r in sorted(survivors, key=lambda t: (t[0], t[1]["line"])):
            print(f"  {module}:{r['line']} {r['operator']}  {r['source']}")
    return 0 if ok else 3


if __name__ == "__main__":
    sys.exit(main())
