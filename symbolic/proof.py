"""Symbolic proof that the derived closed form inverts the forward kinematics, for any machine.

For each branch s = +1, -1 and each half-space of the normal (dz = sigma sqrt(1 - dx^2 - dy^2),
sigma = +1, -1, which is the unit-normal assumption), the derived axis values are substituted
into the PoE chains and these residuals are shown to be 0:

* FK(IK(P, O)) - (P, O): the tool point and axis in the work frame (seed 000: Eq. 6);
* each support column: its height from the work chain's pose minus the derived height;
* opposed tool: its tip minus its point on the tool axis (under the derived compatibility
  condition) and its axis plus the tool axis.

Both forms are proved: the trigonometric one and the algebraic one the generated module is
written from. The singular form (O = sigma k2, the free axis at an arbitrary value ``free``) is
proved the same way.

Each residual component is first reduced at the angle level
(:mod:`drillrivet.symbolic.proof_algebra`): the prismatic joints and columns replaced by their
formulas, cos/sin of every revolute joint by symbols c, s, the numerator reduced modulo
c^2 + s^2 - 1 (exact: a Groebner basis). The position, supports and opposed tip hold for every
angle, so they are 0 there without the angles' formulas (issue 26: a B45 table under a C took
40 s to simplify with the nested radicals of its angles substituted; now ~1 s). A remainder
that is not 0 (the tool direction, which depends on the angles) equals the residual on the
circles; it is put back in terms of the target and geometry and simplified
(:func:`_simplify`). The algebraic form's cJ, sJ are used as the pair of angle J only once
cJ^2 + sJ^2 - 1 simplifies to 0 (else its angle is reduced as a real angle).

    python -m drillrivet.symbolic.proof [MACHINE.yaml]
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import sympy as sp

from drillrivet.models.machine import Machine, resolve_machine
from drillrivet.symbolic.derive import TARGET_NORMAL, TARGET_POINT, Derivation, S, derive
from drillrivet.symbolic.proof_algebra import angle_level, reduce_on_circles

__all__ = ["Check", "prove"]


@dataclass
class Check:
    name: str
    branch: int
    half_space: int
    residual: sp.Matrix
    form: str = "trigonometric"     # "algebraic": the generated module's form; "singular"
    #: 0: a symbolic proof (every residual simplifies to 0); > 0: a measured machine's numeric
    #: check, the largest residual (mm, or unit-vector components) over the samples must stay
    #: within it
    tol: float = 0.0

    @property
    def ok(self) -> bool:
        if self.tol:
            return all(abs(float(e)) <= self.tol for e in self.residual)
        return all(e == 0 for e in self.residual)


def _radicands(e: sp.Expr) -> sp.Expr:
    """sqrt(a) -> sqrt(factor(cancel(a))): sqrt(x^2/(x^2 + y^2) + y^2/(x^2 + y^2)) becomes 1 and
    sqrt((x^2 + y^2)^2) becomes x^2 + y^2 (the variables are real)."""
    return e.replace(lambda t: t.is_Pow and t.exp.is_Rational and t.exp.q == 2,
                     lambda t: sp.Pow(sp.factor(sp.cancel(t.base)), t.exp))


def _simplify(e: sp.Expr) -> sp.Expr:
    """Simplify a residual: cheap expansions first, sympy's simplify where they do not reach 0."""
    x = sp.expand(e)
    if x == 0:
        return x
    x = sp.expand(_radicands(x))
    if x == 0:
        return x
    x = sp.cancel(sp.expand_trig(x))
    if x == 0:
        return x
    return sp.simplify(x)


def _residuals(d: Derivation):
    sm = d.sm
    P = sp.Matrix(TARGET_POINT)
    O = sp.Matrix(TARGET_NORMAL)
    p_w, o_w = sm.target_in_work()
    out = [("FK(IK) point - P", p_w - P), ("FK(IK) normal - O", o_w - O)]
    for c in sm.column_at:
        out.append((f"support {c} height", sp.Matrix([sm.column_height(c) - sp.Symbol(c, real=True)])))
    ot = sm.machine.opposed_tool
    if ot is not None:
        on = sp.nsimplify(float(ot.on), rational=True)
        out.append(("opposed tip - tool axis point", sm.opposed_tip_at() - sm.tool_tip() - on * sm.tool_direction()))
        out.append(("opposed axis + tool axis", sm.opposed_direction() + sm.tool_direction()))
    return out


#: a measured machine's numeric check: samples per branch, and the residual bound (mm; the
#: closed form evaluated in doubles reproduces a 1 m machine's FK to ~1e-12 mm)
NUMERIC_SAMPLES = 64
NUMERIC_TOL = 1e-8


def _prove_numeric(d: Derivation) -> list[Check]:
    """A measured machine (float axes): its formulas hold to the double's rounding, not
    identically, so the proof is numeric: for targets that are FK images of random joint
    values (seeded), every form and branch is evaluated (each assignment lambdified on its own,
    in order) and its joint values put through the machine's numeric forward kinematics
    (:func:`drillrivet.runtime.fk.forward`, products of exponentials of the description: not
    the derivation's chains), whose residuals are those of :func:`_residuals`."""
    import numpy as np

    from drillrivet.runtime.fk import forward

    sm = d.sm
    m = sm.machine
    rng = np.random.default_rng(20261222)
    geom = {sp.Symbol(k, real=True): v for k, v in m.flat_parameters().items()}
    geom.update({sp.Symbol(k, positive=True): v for k, v in m.flat_parameters().items()})
    checks = []
    n = NUMERIC_SAMPLES
    free_joints = [j for j in m.joints if j not in m.locked]
    q0 = {j: (rng.uniform(-1.5, 1.5, n) if m.joints[j].revolute else rng.uniform(-300, 300, n))
          for j in free_joints}
    pose = forward(m, q0)
    P_ = [pose.point[:, i] for i in range(3)]
    O_ = [pose.normal[:, i] for i in range(3)]

    def evaluate(assignments, env):
        for v, e in assignments:
            e = e.subs(geom)
            syms = sorted(e.free_symbols, key=str)
            val = sp.lambdify(syms, e, "numpy")(*(env[x] for x in syms)) if syms else float(e)
            env[v] = np.broadcast_to(np.asarray(val, float), (n,))
        return {str(k): v for k, v in env.items()}

    def residuals(sol, P, O):
        q = {j: sol[j] for j in free_joints}
        f = forward(m, q)
        out = [("FK(IK) point - P", f.point - np.stack(P, axis=1)),
               ("FK(IK) normal - O", f.normal - np.stack(O, axis=1))]
        for c in sm.column_at:
            out.append((f"support {c} height", f.columns[c] - sol[c]))
        ot = m.opposed_tool
        if ot is not None:
            on = float(ot.on)
            out.append(("opposed tip - tool axis point", f.opposed_tip - f.tool_point - on * f.tool_axis))
            out.append(("opposed axis + tool axis", f.opposed_axis + f.tool_axis))
        return out

    for form, assignments in (("trigonometric", d.assignments), ("algebraic", d.algebraic)):
        for s_ in (1, -1):
            env = dict(zip(TARGET_POINT, P_))
            env.update(zip(TARGET_NORMAL, O_))
            env[sp.Symbol("s", real=True)] = np.full(n, float(s_))
            sol = evaluate(assignments, env)
            for name, r in residuals(sol, P_, O_):
                worst = float(np.max(np.abs(np.asarray(r, float))))
                checks.append(Check(name, s_, 0, sp.Matrix([worst]), f"{form} (numeric)", NUMERIC_TOL))
    # the singular form: O = sigma k2 (reachable sigma), the free axis at random values
    from drillrivet.symbolic.derive import FREE
    for sigma in d.singular.reachable:
        vec = np.asarray([float(x) for x in d.singular.vector])
        vec = vec / np.linalg.norm(vec)
        Os = [np.full(n, sigma * x) for x in vec]
        env = dict(zip(TARGET_POINT, P_))
        env.update(zip(TARGET_NORMAL, Os))
        env[FREE] = rng.uniform(-np.pi, np.pi, n)
        sol = evaluate(d.singular.assignments, env)
        for name, r in residuals(sol, P_, Os):
            worst = float(np.max(np.abs(np.asarray(r, float))))
            checks.append(Check(name, 0, sigma, sp.Matrix([worst]), "singular (numeric)", NUMERIC_TOL))
    return checks


def prove(machine: Machine | None = None, derivation: Derivation | None = None, *,
          timeout: float | None = None) -> list[Check]:
    """Every residual of every form, branch and half-space (0 when proved). A measured
    machine (float axes) is checked numerically (:func:`_prove_numeric`).

    Bounded like the derivation: past ``timeout`` seconds (default ``$DRILLRIVET_DERIVE_TIMEOUT``
    or :data:`~drillrivet.symbolic.derive.DERIVE_TIMEOUT`; <= 0: unbounded) a
    :class:`~drillrivet.foundation.errors.DerivationTimeoutError` in the "proof" step (an
    interval timer in the main thread of a POSIX process, elsewhere unbounded).

    Each residual component is first reduced at the angle level
    (:mod:`drillrivet.symbolic.proof_algebra`: a polynomial in the joints' cos and sin modulo
    c^2 + s^2 - 1, exact); one it does not bring to 0 is substituted down to the target and
    geometry and simplified (:func:`_simplify`)."""
    d = derivation or derive(machine)
    if d.sm.measured:
        return _prove_numeric(d)
    return _bounded(lambda: _prove_symbolic(d), d.sm.machine.name, timeout)


def _bounded(run, name: str, timeout: float | None):
    """run() under the derivation's time budget (the "proof" step of machine ``name``)."""
    import os
    import signal
    import threading

    from drillrivet.symbolic.derive import DERIVE_TIMEOUT, TIMEOUT_ENV

    if timeout is None:
        timeout = float(os.environ.get(TIMEOUT_ENV) or DERIVE_TIMEOUT)
    if timeout <= 0 or not hasattr(signal, "setitimer") or threading.current_thread() is not threading.main_thread():
        return run()

    def expired(signum, frame):
        from drillrivet.foundation.errors import DerivationTimeoutError
        raise DerivationTimeoutError(name, "proof", timeout)

    old = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        return run()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _prove_symbolic(d: Derivation) -> list[Check]:
    sm = d.sm
    m = sm.machine
    dx, dy, dz = TARGET_NORMAL
    compat_subs = {}
    for e in d.compatibility:
        sym = sorted(e.free_symbols, key=sp.default_sort_key)[-1]
        compat_subs[sym] = sp.solve(e, sym)[0]
    residuals = _residuals(d)
    angles = {j for j, jt in m.joints.items() if jt.revolute}
    substituted = {j for j, jt in m.joints.items() if not jt.revolute} | set(sm.column_at)
    reduced: dict = {}                    # angle-level expression -> (remainder, denominator)

    def level(assignments, s_value, pair=True):
        return angle_level(assignments, s_value=s_value, angles=angles, substituted=substituted, s_symbol=S,
                           pair=pair)

    def angle_level_of(assignments, s_value, sol, side):
        """(level, true values) for one form, branch and half-space, on first need: the algebraic
        form's pairs cJ, sJ once cJ^2 + sJ^2 - 1 simplifies to 0 under ``side``; else every
        angle as a real angle."""
        memo = []

        def get():
            if not memo:
                lv = level(assignments, s_value)
                if not all(_simplify((sol[str(x)]**2 + sol[str(y)]**2 - 1).subs(side)) == 0
                           for x, y in lv.obligations):
                    lv = level(assignments, s_value, pair=False)
                memo.append((lv, lv.values(sol)))
            return memo[0]
        return get

    def component(e, get, side):
        """0 if proved, else a residual that is not 0: the angle-level remainder (which the
        residual equals wherever the cos/sin pairs are on their circles, as the level's are)
        over its denominator, put back in terms of the target and geometry and simplified."""
        lv, values = get()
        e1 = e.xreplace(lv.subs).subs(compat_subs)
        key = (e1, tuple(lv.pairs))
        if key not in reduced:
            reduced[key] = reduce_on_circles(e1, lv.pairs)
        rem, den = reduced[key]
        if rem == 0:
            return rem
        num = _simplify(rem.xreplace(values).subs(compat_subs).subs(side))
        return num if num == 0 else num / den.xreplace(values).subs(compat_subs).subs(side)

    checks = []
    for form, s in ((f, s) for f in ("trigonometric", "algebraic") for s in (1, -1)):
        algebraic = form == "algebraic"
        sol = d.substituted(s, algebraic=algebraic)
        for sigma in (1, -1):
            unit = {dz: sigma * sp.sqrt(1 - dx**2 - dy**2)}
            get = angle_level_of(d.algebraic if algebraic else d.assignments, s, sol, unit)
            for name, res in residuals:
                r = res.applyfunc(lambda e: component(e, get, unit))
                checks.append(Check(name, s, sigma, r, form))
    # the singular form: O = sigma k2, the free axis at any value
    sg = d.singular
    sol = d.substituted_singular()
    for sigma in sg.reachable:          # O = -k2 may be out of reach (tilted axes)
        on_axis = {t: sigma * v for t, v in zip(TARGET_NORMAL, sg.vector)}
        get = angle_level_of(sg.assignments, None, sol, on_axis)
        for name, res in residuals:
            r = res.applyfunc(lambda e: component(e, get, on_axis))
            checks.append(Check(name, 0, sigma, r, "singular"))
    return checks


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    checks = prove(resolve_machine(argv[0] if argv else None))
    for c in checks:
        print(f"{c.form:13s} branch s={c.branch:+d} sign={c.half_space:+d}  {c.name:30s} "
              f"{'0 (proved)' if c.ok else list(c.residual)}")
    return 0 if all(c.ok for c in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
