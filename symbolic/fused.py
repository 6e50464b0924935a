"""The three-address form of a generated module's ``inverse``: ``inverse_into``, written at
code-generation time (the one three-address rewrite; nothing is rewritten at run time).

``inverse`` (:mod:`drillrivet.symbolic.codegen`) is one printed assignment per derived
variable; every numpy operation in it allocates a fresh array. ``inverse_into`` computes the
same program into buffers: each operation of each printed expression, in the order Python
evaluates it (``a + b + c*d`` is ``(a + b) + (c*d)``) on the same operands, becomes one numpy
call with ``out=`` (``x**2`` is ``multiply(x, x)``, which is what numpy's ``x**2`` computes,
``square``; ``x**-1`` is ``divide(1.0, x)``, ``x**0.5`` ``sqrt(x)``, any other power ``power``). So its doubles are those of ``inverse`` on the same arrays, bit for bit (the
printed check, :func:`drillrivet.symbolic.printed_check.check_printed`, compares them with
``==`` before a module is written). Only storage and repetition change:

- geometry-only (scalar) sub-expressions are evaluated once, first (``k0 = ...``), as Python
  evaluates them in ``inverse``;
- an array sub-expression printed more than once (across or within assignments) is computed
  once and kept until its last use (the same operations on the same doubles: the same value);
- a variable no output depends on is not computed; a buffer is reused once its value is dead;
- an alias (``A1 = A2``) is a copy into its output, and is listed in ``INTO_ALIASES``.

The input is the *printed text* of ``inverse``'s assignments (what the module holds), parsed
here, at generation time, so the two functions cannot drift apart.

Example
-------
>>> lines, n_work, aliases = emit_into([("h", "sqrt(dx**2 + dy**2)"), ("X", "px*h + (a - b)")], ("X",))
>>> print("\\n".join(lines))
    k0 = (a - b)
    t0, t1 = work[:2]
    X = out['X']
    # h = sqrt(dx**2 + dy**2)
    multiply(dx, dx, out=t0)
    multiply(dy, dy, out=t1)
    add(t0, t1, out=t0)
    sqrt(t0, out=t0)
    # X = px*h + (a - b)
    multiply(px, t0, out=X)
    add(X, k0, out=X)
>>> n_work, aliases
(2, {})
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field

__all__ = ["emit_into", "ARRAY_INPUTS"]

#: the arguments of inverse that are arrays (the branch s and the geometry are numbers)
ARRAY_INPUTS = ("px", "py", "pz", "dx", "dy", "dz")

_BINOPS = {ast.Add: "add", ast.Sub: "subtract", ast.Mult: "multiply", ast.Div: "divide"}
_SYMBOLS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
#: numpy functions of the printed module with an ``out=`` form (ufuncs)
_UFUNCS = frozenset({"sqrt", "arctan2", "maximum", "minimum", "cos", "sin", "add", "subtract", "multiply",
                     "divide", "negative"})


@dataclass
class _Buffers:
    """Work buffers t0, t1, ...: free ones are reused; a buffer holding a value still needed
    (a variable or a repeated sub-expression) is held until its last use."""

    free: list[str] = field(default_factory=list)
    n: int = 0

    def take(self) -> str:
        if self.free:
            return self.free.pop()
        self.n += 1
        return f"t{self.n - 1}"

    def give(self, name: str) -> None:
        if _is_work(name) and name not in self.free:
            self.free.append(name)


def _is_work(name: str) -> bool:
    return name[:1] == "t" and name[1:].isdigit()


def _key(node: ast.AST) -> str:
    return ast.dump(node, annotate_fields=False)


class _Rewriter:
    """One pass over the printed assignments, in order (see the module docstring)."""

    def __init__(self, statements, outputs):
        self.outputs = tuple(outputs)
        self.array: set[str] = set(ARRAY_INPUTS)      # names holding arrays
        self.where: dict[str, str] = {a: a for a in ARRAY_INPUTS}   # array name -> its buffer
        self.alias: dict[str, str] = {}                 # name -> the array name it copies
        self.consts: dict[str, str] = {}                # scalar expression text -> k name
        self.scalar_of: dict[str, str] = {}             # a scalar output -> the k holding it
        self.prelude: list[str] = []                    # the scalar lines, in order
        self.lines: list[str] = []
        self.buf = _Buffers()
        self.held: dict[str, int] = {}                  # buffer -> uses left (variables, repeats)
        self.pending: dict[str, int] = {}               # operands computed, their operation not yet written
        self.repeat: dict[str, str] = {}                # key of a repeated sub-expression -> buffer
        self.statements = self._live(statements)
        self.uses = self._count()

    # -- analysis ------------------------------------------------------------------------
    def _live(self, statements):
        """(name, text, tree, is_array) of the assignments an output depends on, in order;
        which names are arrays (an assignment of an expression of arrays). Each variable is
        assigned once (so equal sub-expressions have equal values)."""
        parsed = []
        for name, text in statements:
            if name in self.array or any(name == p[0] for p in parsed):
                raise NotImplementedError(f"{name} assigned twice (or an argument reassigned)")
            tree = ast.parse(text, mode="eval").body
            names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
            is_array = bool(names & self.array)
            if is_array:
                self.array.add(name)
            parsed.append((name, text, tree, names, is_array))
        need = set(self.outputs)
        live = []
        for name, text, tree, names, is_array in reversed(parsed):
            if name in need:
                need |= names
                live.append((name, text, tree, is_array))
        missing = set(self.outputs) - {s[0] for s in live}
        if missing:
            raise NotImplementedError(f"outputs not assigned: {sorted(missing)}")
        return live[::-1]

    def _count(self) -> dict[str, int]:
        """Uses of every array variable and every compound array sub-expression, counted as
        the rewrite visits them (a repeated sub-expression's own operands once)."""
        uses: dict[str, int] = {}
        seen: set[str] = set()

        def visit(node):
            if isinstance(node, ast.Name):
                if node.id in self.array:
                    uses[node.id] = uses.get(node.id, 0) + 1
                return
            if not self._is_array(node) or isinstance(node, ast.Constant):
                return
            k = _key(node)
            uses[k] = uses.get(k, 0) + 1
            if k in seen:
                return
            seen.add(k)
            for child in ast.iter_child_nodes(node):
                visit(child)

        for name, _, tree, is_array in self.statements:
            if is_array and isinstance(tree, ast.Name) and tree.id in self.array:
                uses[tree.id] = uses.get(tree.id, 0) + 1
                continue
            if is_array:
                k = _key(tree)
                uses[k] = uses.get(k, 0) + 1
                if k in seen:        # a whole expression printed before: that value
                    continue
                seen.add(k)
                for child in ast.iter_child_nodes(tree):
                    visit(child)
        return uses

    def _is_array(self, node) -> bool:
        return any(isinstance(n, ast.Name) and n.id in self.array for n in ast.walk(node))

    # -- emission ------------------------------------------------------------------------
    def scalar(self, node) -> str:
        """A scalar sub-expression as Python evaluates it in inverse, folded once (k0, ...)."""
        if isinstance(node, ast.Name):
            return self.scalar_of.get(node.id, node.id)
        if isinstance(node, ast.Constant):
            if not isinstance(node.value, (int, float)) or isinstance(node.value, bool):
                raise NotImplementedError(f"the constant {node.value!r}")
            return repr(node.value)
        text = self._scalar_text(node)
        if text not in self.consts:
            self.consts[text] = f"k{len(self.consts)}"
            self.prelude.append(f"    {self.consts[text]} = {text}")
        return self.consts[text]

    def _scalar_text(self, node) -> str:
        if isinstance(node, ast.Name):
            return self.scalar_of.get(node.id, node.id)
        if isinstance(node, ast.Constant):
            return self.scalar(node)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            return f"({'-' if isinstance(node.op, ast.USub) else '+'}{self._scalar_text(node.operand)})"
        if isinstance(node, ast.BinOp) and type(node.op) in _SYMBOLS:
            return (f"({self._scalar_text(node.left)} {_SYMBOLS[type(node.op)]} "
                    f"{self._scalar_text(node.right)})")
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
            return f"{node.func.id}({', '.join(self._scalar_text(a) for a in node.args)})"
        raise NotImplementedError(f"no three-address form for {ast.unparse(node)[:60]}")

    def operand(self, node, into: str | None = None) -> str:
        """A name or constant holding the value of ``node`` (computed into a buffer if needed:
        ``into``, the consumer's destination, when the value is needed only there)."""
        if not self._is_array(node):
            return self.scalar(node)
        if isinstance(node, ast.Name):
            buf = self.where[node.id]
            self._used(buf)
            return buf
        k = _key(node)
        if k in self.repeat:
            buf = self.repeat[k]
            self._used(buf)
            return buf
        repeated = self.uses.get(k, 1) > 1
        buf = self.compute(node, None if repeated else into)
        if repeated:
            self.repeat[k] = buf
            self.held[buf] = self.held.get(buf, 0) + self.uses[k] - 1
        return buf

    def _used(self, buf: str) -> None:
        """One use of a held buffer done (the consumer's operation is written next)."""
        if buf in self.held:
            self.held[buf] -= 1
            if self.held[buf] <= 0:
                del self.held[buf]

    def release(self, *names: str) -> None:
        for n in names:
            if _is_work(n) and n not in self.held and not self.pending.get(n):
                self.buf.give(n)

    def _pend(self, names, by: int) -> None:
        """Operands of an operation being written: their buffers are neither reused nor freed
        by the operations computing its other operands (the value is still to be read)."""
        for n in names:
            self.pending[n] = self.pending.get(n, 0) + by

    def dest_for(self, dest, operands) -> str:
        """The buffer an operation writes: ``dest``, else an operand's dead work buffer (an
        element-wise ufunc may write over its input), else a fresh one."""
        if dest is not None:
            return dest
        for a in operands:
            if _is_work(a) and a not in self.held and not self.pending.get(a):
                return a
        return self.buf.take()

    def compute(self, node, dest) -> str:
        """Write the array expression ``node`` into ``dest`` (or a work buffer): its name."""
        w = self.lines.append
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            x = self.operand(node.operand, dest)
            d = self.dest_for(dest, [x])
            w(f"    negative({x}, out={d})")
            self.release(*[a for a in (x,) if a != d])
            return d
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.UAdd):
            raise NotImplementedError("unary + on an array")
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            if self._is_array(node.right):
                raise NotImplementedError(f"an array exponent in {ast.unparse(node)[:60]}")
            x = self.operand(node.left, dest)
            d = self.dest_for(dest, [x])
            # what numpy's array ** number computes (its fast paths): x**2 is square(x), x*x in
            # one rounding; x**-1 reciprocal, 1/x; x**0.5 sqrt; any other exponent power()
            try:                                  # a number as printed: 2, -1.0, 0.5
                value = ast.literal_eval(node.right)
            except ValueError:
                value = None
            if value == 2:
                w(f"    multiply({x}, {x}, out={d})")
            elif value == -1:
                w(f"    divide(1.0, {x}, out={d})")
            elif value == 0.5:
                w(f"    sqrt({x}, out={d})")
            else:
                w(f"    power({x}, {self.scalar(node.right)}, out={d})")
            self.release(*[a for a in (x,) if a != d])
            return d
        if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            a = self.operand(node.left, dest)
            self._pend([a], 1)
            b = self.operand(node.right, None if a == dest else dest)
            self._pend([a], -1)
            d = self.dest_for(dest, [a, b])
            w(f"    {_BINOPS[type(node.op)]}({a}, {b}, out={d})")
            self.release(*[x for x in (a, b) if x != d])
            return d
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _UFUNCS \
                and not node.keywords:
            args = []
            for x in node.args:      # the first array argument may be computed in dest
                self._pend(args, 1)
                args.append(self.operand(x, None if dest in args else dest))
                self._pend(args[:-1], -1)
            d = self.dest_for(dest, args)
            w(f"    {node.func.id}({', '.join(args)}, out={d})")
            self.release(*[x for x in args if x != d])
            return d
        if isinstance(node, ast.Name):       # a variable copied into an output
            x = self.operand(node)
            if dest is None:
                return x
            w(f"    copyto({dest}, {x})")
            self.release(x)
            return dest
        raise NotImplementedError(f"no three-address form for {ast.unparse(node)[:60]}")

    def run(self) -> tuple[list[str], int, dict[str, str]]:
        aliases = {}
        for name, text, tree, is_array in self.statements:
            out = f"out[{name!r}]" if name in self.outputs else None
            if not is_array:
                value = self.scalar(tree)
                if out is not None:       # a number written into its output; read as that number
                    if not (value[:1] == "k" and value[1:].isdigit()):
                        k = f"k{len(self.consts)}"
                        self.consts[f"<{name}>"] = k
                        self.prelude.append(f"    {k} = {value}")
                        value = k
                    self.scalar_of[name] = value
                    self.lines.append(f"    # {name} = {text}")
                    self.lines.append(f"    copyto({name}, {value})")
                elif value != name:
                    self.prelude.append(f"    {name} = {value}")
                continue
            self.lines.append(f"    # {name} = {text}")
            target = name if out is not None else None
            if isinstance(tree, ast.Name) or _key(tree) in self.repeat:   # an alias of a value
                src = self.operand(tree)
                root = self.alias.get(tree.id, tree.id) if isinstance(tree, ast.Name) else None
                if out is not None:
                    self.lines.append(f"    copyto({name}, {src})")
                    if root is not None:
                        aliases[name] = root
                    self.where[name] = name
                    self.release(src)
                else:
                    self.where[name] = src
                    if root is not None:
                        self.alias[name] = root
                    left = self.uses.get(name, 0)
                    if left:
                        self.held[src] = self.held.get(src, 0) + left
                    else:
                        self.release(src)
                continue
            buf = self.compute(tree, target)
            self.where[name] = buf
            k = _key(tree)
            if self.uses.get(k, 1) > 1:     # printed again later (inside another expression)
                self.repeat[k] = buf
                self.held[buf] = self.held.get(buf, 0) + self.uses[k] - 1
            left = self.uses.get(name, 0)
            if out is None:
                if left:
                    self.held[buf] = self.held.get(buf, 0) + left
                else:
                    self.release(buf)
        work = [f"t{i}" for i in range(self.buf.n)]
        head = list(self.prelude)
        if work:
            head.append(f"    {', '.join(work)}{',' if len(work) == 1 else ''} = work[:{len(work)}]")
        head += [f"    {a} = out[{a!r}]" for a in self.outputs]
        return head + self.lines, len(work), {a: aliases[a] for a in self.outputs if a in aliases}


def emit_into(statements, outputs) -> tuple[list[str], int, dict[str, str]]:
    """(body lines of ``inverse_into``, number of work buffers, aliases {output: the array
    variable it copies}).

    ``statements``: ``inverse``'s printed assignments, (variable, expression text) in order;
    ``outputs``: the variables written into ``out[name]``. NotImplementedError names an
    expression the rewrite has no form for (an array exponent, an unknown call).
    """
    return _Rewriter(statements, outputs).run()
