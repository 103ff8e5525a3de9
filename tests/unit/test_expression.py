"""volplot.expression: the whitelist parser agrees with numpy and refuses everything else."""

import ast
import inspect
import time

import numpy as np
import pytest

from volplot import expression
from volplot.errors import ExpressionError, VolplotError
from volplot.expression import compile_expression

pytestmark = pytest.mark.unit

PAPER = "x**2 + y**2 + z**2 - x**4 - y**4 - z**4"


def axes(n=(7, 5, 6), lo=-1.3, hi=1.1, dtype=np.float32):
    """Broadcast coordinate axes: x (n, 1, 1), y (1, m, 1), z (1, 1, k)."""
    x, y, z = (np.linspace(lo, hi, k).astype(dtype) for k in n)
    return x.reshape(-1, 1, 1), y.reshape(1, -1, 1), z.reshape(1, 1, -1)


AGREES = [
    (PAPER, lambda x, y, z: x**2 + y**2 + z**2 - x**4 - y**4 - z**4),
    ("sin(x) * cos(y) + exp(-z**2)", lambda x, y, z: np.sin(x) * np.cos(y) + np.exp(-z**2)),
    ("where(x > 0, sqrt(abs(x)), -y)", lambda x, y, z: np.where(x > 0, np.sqrt(abs(x)), -y)),
    ("where(-0.5 < x <= 0.5, x, z)", lambda x, y, z: np.where((x > -0.5) & (x <= 0.5), x, z)),
    ("(x < y) * 2 + (y >= z) - (x == 0) + (z != y)",
     lambda x, y, z: (x < y) * 2.0 + (y >= z) - (x == 0) + (z != y)),
    ("where((x > 0) & (y < 0.5) | ~(z > 0), 1, -1)",
     lambda x, y, z: np.where((x > 0) & (y < 0.5) | ~(z > 0), 1.0, -1.0)),
    ("clip(x + y, -0.5, 0.25) + clip(z, y, 0.5)",
     lambda x, y, z: np.clip(x + y, -0.5, 0.25) + np.clip(z, y, 0.5)),
    ("arctan2(y, x) + hypot(x, z)", lambda x, y, z: np.arctan2(y, x) + np.hypot(x, z)),
    ("x % 0.3 - y % -0.7 + z % 1", lambda x, y, z: x % 0.3 - y % -0.7 + z % 1),
    ("minimum(x, y) - maximum(y, z)", lambda x, y, z: np.minimum(x, y) - np.maximum(y, z)),
    ("log(1 + x*x) + log10(2 + y) + log2(3 + z)",
     lambda x, y, z: np.log(1 + x * x) + np.log10(2 + y) + np.log2(3 + z)),
    ("floor(3*x) + ceil(2*y) + sign(z)",
     lambda x, y, z: np.floor(3 * x) + np.ceil(2 * y) + np.sign(z)),
    ("tanh(x) + sinh(y) - cosh(z) + tan(x)",
     lambda x, y, z: np.tanh(x) + np.sinh(y) - np.cosh(z) + np.tan(x)),
    ("arcsin(x/2) + arccos(y/2) + arctan(z)",
     lambda x, y, z: np.arcsin(x / 2) + np.arccos(y / 2) + np.arctan(z)),
    ("2*x*y*z/3 - x/y/4 + -(x - y)", lambda x, y, z: 2 * x * y * z / 3 - x / y / 4 + -(x - y)),
    ("-x - y*z - 1 - z", lambda x, y, z: -x - y * z - 1 - z),
    ("pi * e + x - +y", lambda x, y, z: np.pi * np.e + x - y),
    ("x**-2 + y**3 + z**0 + abs(x)**1.5 + 2**y + x**y",
     lambda x, y, z: x**-2.0 + y**3 + 1 + abs(x) ** 1.5 + 2**y + np.power(x, y)),
    ("(x*x + y*y + z*z)**0.5 - 0.8", lambda x, y, z: np.sqrt(x * x + y * y + z * z) - 0.8),
]


@pytest.mark.parametrize(("text", "reference"), AGREES, ids=[t for t, _ in AGREES])
def test_agrees_with_numpy(text, reference):
    x, y, z = axes()
    with np.errstate(all="ignore"):
        expected = np.broadcast_to(reference(x, y, z), (7, 5, 6))
        got = compile_expression(text)(x, y, z)
    assert got.shape == (7, 5, 6)
    assert got.dtype == np.float32
    np.testing.assert_allclose(got, expected, rtol=2e-6, atol=2e-6)


@pytest.mark.parametrize("p", [p for p in range(-64, 65) if p not in (0, 1)])
def test_integer_powers_match_np_power(p):
    x = np.linspace(0.6, 1.4, 41, dtype=np.float32) * np.where(np.arange(41) % 2, 1, -1)
    got = compile_expression(f"x**{p}")(x, 0, 0)
    np.testing.assert_allclose(got, np.power(x, np.float32(p)), rtol=4e-6)


def test_integer_powers_never_call_np_power(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("np.power called")

    monkeypatch.setitem(expression._NUMPY, "power", refuse)
    x, y, z = axes()
    for text, expected in (("x**4", x * x * x * x), ("y**-3", 1 / (y * y * y)),
                           ("z**64", z**64.0)):
        np.testing.assert_allclose(compile_expression(text)(x, y, z),
                                   np.broadcast_to(expected, (7, 5, 6)), rtol=4e-6)
    with pytest.raises(AssertionError, match="np.power"):
        compile_expression("x**y")(x, y, z)


def test_result_has_broadcast_shape_and_is_new():
    x, y, z = axes()
    for text in ("2", "x", "y * 2", "pi"):
        result = compile_expression(text)(x, y, z)
        assert result.shape == (7, 5, 6) and result.dtype == np.float32
        assert result.flags.writeable and not np.shares_memory(result, x)
    assert float(compile_expression("x + 1")(1.0, 2.0, 3.0)) == 2.0


def test_dtypes_follow_the_inputs():
    assert compile_expression("x + y")(*axes(dtype=np.float64)).dtype == np.float64
    assert compile_expression("x / 2")(np.arange(3), 0, 0).dtype == np.float64
    assert compile_expression("x > 0")(*axes()).dtype == np.float32
    with pytest.raises(ExpressionError, match="real"):
        compile_expression("x")(np.ones(2, complex), 0, 0)
    with pytest.raises(ExpressionError, match="broadcast"):
        compile_expression("x + y")(np.ones(2), np.ones(3), 0)


def test_text_and_variables():
    f = compile_expression("x + sin(z) * pi")
    assert f.text == "x + sin(z) * pi"
    assert f.variables == frozenset({"x", "z"})
    assert compile_expression("2 * pi").variables == frozenset()


def test_constants_are_folded_and_powers_of_constants_are_safe():
    x, y, z = axes()
    np.testing.assert_allclose(compile_expression("2**10 * x + 9**9")(x, y, z),
                               1024 * x + 387420489.0 + 0 * y * z, rtol=1e-6)
    start = time.perf_counter()
    for text in ("9**9**9", "9**9**9**9", "(10**10)**(10**10)", "2**2000"):
        with pytest.raises(ExpressionError, match="too large"):
            compile_expression(text)
    assert time.perf_counter() - start < 0.5


LONG = "x + " * 1250 + "x"
HOSTILE = [
    # (text, a fragment the message must contain)
    ("__import__('os').system('touch /tmp/pwned')", "attribute access"),
    ("().__class__.__bases__", "attribute access"),
    ("x.__class__", "attribute access 'x.__class__'"),
    ("np.sin(x)", "attribute access"),
    ("open('f')", "unknown function 'open'"),
    ("eval('1')", "unknown function 'eval'"),
    ("getattr(x,'a')", "unknown function 'getattr'"),
    ("globals()", "unknown function 'globals'"),
    ("sum(x)", "unknown function 'sum'"),
    ("lambda: 1", "lambda"),
    ("(lambda: 0)()", "lambda"),
    ("[i for i in x]", "list comprehension"),
    ("[c for c in ().__class__.__base__.__subclasses__()]", "list comprehension"),
    ("{i for i in x}", "set comprehension"),
    ("(i for i in x)", "generator expression"),
    ("'abc'", "string literal"),
    ("b'abc'", "bytes literal"),
    ("f'{x}'", "f-string"),
    ("9**9**9", "too large"),
    ("2**2000", "too large"),
    ("1e999", "too large"),
    ("x**1000", "exponent 1000"),
    ("x ** (10 ** 10)", "exponent"),
    ("x if y else z", "conditional expression"),
    ("x and y", "'and'"),
    ("x or y", "'or'"),
    ("not x", "'not'"),
    ("sin(x, y, z)", "3 argument"),
    ("clip(x, 1)", "2 argument"),
    ("where(x > 0, 1)", "2 argument"),
    ("sin()", "0 argument"),
    ("sin(x=1)", "keyword arguments"),
    ("sin(**x)", "keyword arguments"),
    ("sin(*x)", "starred"),
    ("*x", "syntax error"),
    ("exp", "without being called"),
    ("import os", "syntax error"),
    ("x; y", "syntax error"),
    ("x = 1", "syntax error"),
    ("x +", "syntax error"),
    ("a", "unknown name 'a'"),
    ("__builtins__", "unknown name '__builtins__'"),
    ("x[0]", "subscript"),
    ("{1:2}", "dict display"),
    ("{x}", "set display"),
    ("[x]", "list display"),
    ("(x, y)", "tuple"),
    ("(x:=1)", "walrus"),
    ("x & y", "operator '&'"),
    ("x > 0 & y > 0", "parentheses"),
    ("x | y", "operator '|'"),
    ("x ^ y", "operator '^'"),
    ("x << 2", "operator '<<'"),
    ("~x", "'~'"),
    ("x // y", "floor(a / b)"),
    ("x @ y", "operator '@'"),
    ("x in y", "'in'"),
    ("x is y", "'is'"),
    ("True", "constant 'True'"),
    ("None", "constant 'None'"),
    ("...", "constant '...'"),
    ("1j", "complex"),
    ("sin(x)(y)", "called, by name"),
    ("await x", "await"),
    ("(yield x)", "yield"),
    ("log(0)", "infinite"),
    ("sqrt(-1)", "NaN"),
    ("x\0", "null bytes"),
    ("", "empty"),
    ("   ", "empty"),
    ("(" * 300 + "x" + ")" * 300, "too many nested parentheses"),
    ("-" * 150 + "x", "nested more than"),
    ("sin(" * 120 + "x" + ")" * 120, "nested more than"),
    (LONG, "too long"),
]


@pytest.mark.parametrize(("text", "fragment"), HOSTILE, ids=[t[:40] for t, _ in HOSTILE])
def test_hostile_input_is_refused(text, fragment):
    start = time.perf_counter()
    with pytest.raises(ExpressionError) as info:
        compile_expression(text)
    assert time.perf_counter() - start < 0.5
    assert fragment.lower() in str(info.value).lower()
    assert isinstance(info.value, VolplotError) and isinstance(info.value, ValueError)


def test_hostile_table_is_long_and_has_a_5000_character_entry():
    assert len(HOSTILE) >= 25 and len(LONG) > 5000


def test_messages_say_where():
    with pytest.raises(ExpressionError, match="'y.z' at column 5"):
        compile_expression("x + y.z")
    with pytest.raises(ExpressionError, match="syntax error at column 5"):
        compile_expression("x + * y")
    with pytest.raises(ExpressionError, match="allowed: numbers, x, y, z"):
        compile_expression("x[0]")


def test_non_string_is_refused():
    with pytest.raises(ExpressionError, match="string"):
        compile_expression(b"x")


def test_nothing_is_executed(tmp_path):
    sentinel = tmp_path / "pwned"
    payloads = [
        f"__import__('os').system('touch {sentinel}')",
        f"open('{sentinel}', 'w')",
        f"(lambda: open('{sentinel}', 'w'))()",
        (f"[c for c in ().__class__.__base__.__subclasses__() if c.__name__ == 'Popen'][0]"
         f"(['touch', '{sentinel}'])"),
        f"sin(__import__('pathlib').Path('{sentinel}').touch())",
        f"where(x > 0, exec(\"open('{sentinel}', 'w')\"), 0)",
    ]
    for text in payloads:
        with pytest.raises(ExpressionError):
            compile_expression(text)(*axes())
    assert not sentinel.exists()


def test_module_never_calls_eval_exec_or_compile():
    tree = ast.parse(inspect.getsource(expression))
    called = {node.func.id for node in ast.walk(tree)
              if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)}
    assert not called & {"eval", "exec", "compile", "__import__"}
