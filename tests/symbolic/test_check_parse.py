"""The formula parser of `drillrivet check`: a whitelist over Python's ast, never eval."""

import pytest
import sympy as sp

from drillrivet.foundation.errors import DrillrivetError, FormulaError
from drillrivet.symbolic.check_parse import FUNCTIONS, parse_formula

X, Y = sp.symbols("x y", real=True)
SYMS = {"x": X, "y": Y}


@pytest.mark.parametrize("text, expected", [
    ("atan2(y, x)", sp.atan2(Y, X)),
    ("2*sin(x)^2 + cos(x)**2", 2 * sp.sin(X) ** 2 + sp.cos(X) ** 2),
    ("-sqrt(1 - x**2) / 2", -sp.sqrt(1 - X**2) / 2),
    ("Abs(x) * sign(y) + pi", sp.Abs(X) * sp.sign(Y) + sp.pi),
    ("asin(x) + acos(x) + atan(y) + tan(y)", sp.asin(X) + sp.acos(X) + sp.atan(Y) + sp.tan(Y)),
    ("630.35", sp.Rational(63035, 100)),
])
def test_whitelisted_formulas_parse(text, expected):
    assert sp.simplify(parse_formula(text, SYMS) - expected) == 0


def test_the_whitelist_is_the_issues():
    assert set(FUNCTIONS) == {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sqrt", "Abs", "sign"}


INJECTIONS = [
    "__import__('os').system('touch /tmp/drillrivet-pwned')",
    "x.__class__.__bases__[0].__subclasses__()",
    "().__class__.__mro__[1].__subclasses__()",
    "eval('1+1')",
    "exec('import os')",
    "open('/etc/passwd').read()",
    "getattr(x, 'evalf')()",
    "lambda: 0",
    "[c for c in ().__class__.__base__.__subclasses__()]",
    "sin.__globals__",
    "sin(x, evaluate=False)",
    "sympify('x')",
    "Symbol('x')",
    "x if y else x",
    "(x := 3)",
    "9**9**9**9",
    "10**1000",
    "'abc'",
    "f'{x}'",
    "x[0]",
    "x == y",
    "x and y",
    "*x",
    "E",
    "pi()",
    "sin",
    "1/0",
    "x; import os",
    "x\nimport os",
]


@pytest.mark.parametrize("text", INJECTIONS)
def test_injection_strings_are_refused_with_a_typed_error(text, tmp_path):
    with pytest.raises(FormulaError) as e:
        parse_formula(text, SYMS, "Eq. 99")
    assert isinstance(e.value, DrillrivetError)
    assert "formula 'Eq. 99'" in str(e.value)
    assert not (tmp_path / "drillrivet-pwned").exists()


@pytest.mark.parametrize("text, cause", [
    ("foo + x", "unknown symbol 'foo'"),
    ("atan2(x)", "atan2() takes 2 arguments, got 1"),
    ("sin(x", "syntax error"),
    ("x.real", "attribute access is not allowed ('.real')"),
    ("exp(x)", "function 'exp' is not allowed"),
    ("x**100", "power 100 refused"),
])
def test_bad_formulas_name_the_cause(text, cause):
    with pytest.raises(FormulaError, match=r"formula 'F1': .*" + cause.replace("(", r"\(").replace(")", r"\)")
                       .replace("*", r"\*").replace(".", r"\.")):
        parse_formula(text, SYMS, "F1")


def test_non_string_and_oversized_input():
    with pytest.raises(FormulaError, match="expected a formula string"):
        parse_formula(["x"], SYMS, "F")
    with pytest.raises(FormulaError, match="longer than"):
        parse_formula("x+" * 3000 + "x", SYMS, "F")
    with pytest.raises(FormulaError):
        parse_formula("(" * 5000 + "x" + ")" * 5000, SYMS, "F")


@pytest.mark.parametrize("name", ["check", "check_parse"])
def test_docstring_examples(name):
    import doctest
    import importlib

    module = importlib.import_module(f"drillrivet.symbolic.{name}")
    result = doctest.testmod(module)
    assert result.attempted > 0 and result.failed == 0


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet="xy0123456789.+-*/^()_,' atan2sqrtcoimp[]{}:=lambd\\\"", max_size=40))
def test_any_text_parses_or_gives_a_formula_error(text):
    """Whatever the text, the parser returns a sympy expression over the known symbols or raises
    FormulaError; never another exception (and never evaluates code)."""
    try:
        e = parse_formula(text, SYMS, "fuzz")
    except FormulaError:
        return
    assert isinstance(e, sp.Basic)
    assert e.free_symbols <= {X, Y}


# -- the bounds, exactly at their edges (mutation survivors of check_parse) -----------------------
def test_length_bound_is_inclusive():
    text = "x" + " " * 3999                              # 4000 characters: accepted
    assert len(text) == 4000 and parse_formula(text, SYMS) == X
    with pytest.raises(FormulaError, match="formula 'F': formula longer than 4000 characters"):
        parse_formula(text + " ", SYMS, "F")


def test_power_bound_is_64():
    assert parse_formula("x^64", SYMS) == X**64 and parse_formula("x^-64", SYMS) == X**-64
    with pytest.raises(FormulaError, match=r"formula 'F': power 65 refused \(\|exponent\| <= 64\)"):
        parse_formula("x^65", SYMS, "F")


def test_digit_bound_is_40():
    assert parse_formula("1" * 30, SYMS) == int("1" * 30)
    with pytest.raises(FormulaError, match=r"formula 'F': a number with more than 40 digits \(column 3\)"):
        parse_formula("x+" + "1" * 41, SYMS, "F")
    with pytest.raises(FormulaError, match="integer constant too large"):
        parse_formula("1" * 40, SYMS, "F")


def test_powers_of_zero_and_one_are_numbers():
    assert parse_formula("0^3 + 1^60 + 0^64", SYMS) == 1


def test_a_long_refused_exponent_is_shortened_to_40_characters():
    shown = str(sp.nsimplify(1.2345678901234567e40, rational=True))
    assert len(shown) == 41
    with pytest.raises(FormulaError) as e:
        parse_formula("x^1.2345678901234567e40", SYMS, "F")
    assert str(e.value) == f"formula 'F': power {shown[:37]}... refused (|exponent| <= 64)"


def test_an_unlisted_construct_is_named_by_its_node_type():
    with pytest.raises(FormulaError, match="formula 'F': ListComp expressions not allowed"):
        parse_formula("[x for x in y]", SYMS, "F")
    with pytest.raises(FormulaError, match="formula 'F': comparisons not allowed"):
        parse_formula("x < y", SYMS, "F")
