"""Whitelist parser for expressions in x, y, z: text becomes numpy calls, nothing else.

The text is parsed with :func:`ast.parse` and walked node by node; every construct outside a
small whitelist is refused with an :class:`~volplot.errors.ExpressionError` that names it and
its column. Nothing is ever passed to ``eval``, ``exec`` or ``compile``. The accepted tree is
constant-folded (refusing huge constants), integer powers become multiplications, and sums and
products are regrouped by the variables their terms use, so that with broadcast axes
(x of shape (n, 1, 1), y (1, m, 1), z (1, 1, k)) most work happens on lines and planes
rather than on the full grid.

>>> f = compile_expression("x**2 + y**2 + z**2 - x**4 - y**4 - z**4")
>>> sorted(f.variables)
['x', 'y', 'z']
>>> float(f(0.5, 0.0, 0.0))
0.1875
"""

from __future__ import annotations

import ast
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from itertools import combinations
from typing import NamedTuple, NoReturn

import numpy as np

from .errors import ExpressionError

MAX_LENGTH = 2000
MAX_DEPTH = 100
MAX_EXPONENT = 64
MAX_CONSTANT = 1e300

VARIABLES = ("x", "y", "z")
CONSTANTS = {"pi": math.pi, "e": math.e}
_UNARY_FUNCTIONS = (
    "sin cos tan arcsin arccos arctan sinh cosh tanh exp log log10 log2 sqrt abs floor ceil sign"
)
#: name -> number of arguments; each is the numpy function of the same name (abs: np.absolute).
FUNCTIONS = {name: 1 for name in _UNARY_FUNCTIONS.split()} | {
    "minimum": 2, "maximum": 2, "arctan2": 2, "hypot": 2, "clip": 3, "where": 3,
}
ALLOWED = (
    "numbers, x, y, z, pi, e, + - * / % **, comparisons < <= > >= == != "
    "(combine them with & | ~), and the functions " + ", ".join(FUNCTIONS)
)

_NUMPY = {name: getattr(np, name) for name in FUNCTIONS if name not in ("abs", "where")} | {
    "abs": np.absolute, "add": np.add, "subtract": np.subtract, "multiply": np.multiply,
    "divide": np.divide, "remainder": np.remainder, "power": np.power, "negative": np.negative,
    "and": np.logical_and, "or": np.logical_or, "not": np.logical_not,
}
_BOOLEAN_OPS = frozenset(("compare", "and", "or", "not"))
_ARITHMETIC = {
    ast.Add: "add", ast.Sub: "subtract", ast.Mult: "multiply", ast.Div: "divide",
    ast.Mod: "remainder", ast.Pow: "power",
}
_SYMBOLS = {
    "add": "+", "subtract": "-", "multiply": "*", "divide": "/", ast.BitAnd: "&", ast.BitOr: "|",
    ast.BitXor: "^", ast.LShift: "<<", ast.RShift: ">>", ast.FloorDiv: "//", ast.MatMult: "@",
}
_COMPARISONS = {
    ast.Lt: ("<", np.less), ast.LtE: ("<=", np.less_equal), ast.Gt: (">", np.greater),
    ast.GtE: (">=", np.greater_equal), ast.Eq: ("==", np.equal), ast.NotEq: ("!=", np.not_equal),
}
_WHERE_HINT = "use where(cond, a, b), or combine comparisons with & | ~: (x > 0) & (y < 1)"
_REFUSED = {
    ast.Attribute: ("attribute access", ""),
    ast.Subscript: ("subscript", ""),
    ast.Slice: ("slice", ""),
    ast.Lambda: ("lambda", ""),
    ast.ListComp: ("list comprehension", ""),
    ast.SetComp: ("set comprehension", ""),
    ast.DictComp: ("dict comprehension", ""),
    ast.GeneratorExp: ("generator expression", ""),
    ast.List: ("list display", ""),
    ast.Tuple: ("tuple", ""),
    ast.Set: ("set display", ""),
    ast.Dict: ("dict display", ""),
    ast.JoinedStr: ("f-string", ""),
    ast.FormattedValue: ("f-string field", ""),
    ast.Starred: ("starred expression", ""),
    ast.NamedExpr: ("assignment expression (walrus ':=')", ""),
    ast.IfExp: ("conditional expression 'a if c else b'", _WHERE_HINT),
    ast.Await: ("await", ""),
    ast.Yield: ("yield", ""),
    ast.YieldFrom: ("yield from", ""),
}


def compile_expression(text: str) -> Expression:
    """Parse ``text`` against the whitelist and compile it into an :class:`Expression`.

    Raises :class:`~volplot.errors.ExpressionError` naming the refused part and its column.

    >>> compile_expression("where(x > 0, sqrt(x), 0)")(4.0, 0.0, 0.0).item()
    2.0
    """
    if not isinstance(text, str):
        raise ExpressionError(f"an expression must be a string, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise ExpressionError(
            f"expression is too long ({len(text)} characters; at most {MAX_LENGTH})")
    if not text.strip():
        raise ExpressionError(f"empty expression; write one in x, y, z using {ALLOWED}")
    parser = _Parser(text)
    root = _reassociate(_numeric(parser.parse(_parse_tree(text), 0)))
    return Expression(text, frozenset(parser.names), _compile(root))


@dataclass(frozen=True)
class Expression:
    """A compiled expression: ``f(x, y, z)`` evaluates it with numpy.

    The inputs broadcast against each other (x may be (n, 1, 1), y (1, m, 1), z (1, 1, k)) and
    the result is a new array of the broadcast shape, float32 when the inputs are float32
    (otherwise their common floating type). Floating-point warnings are silenced: points where
    a function is undefined become NaN or inf, as numpy computes them.
    """

    text: str
    variables: frozenset[str]
    _run: Callable = field(repr=False, compare=False)

    def __call__(self, x, y, z) -> np.ndarray:
        inputs = [np.asarray(v) for v in (x, y, z)]
        dtype = np.result_type(*inputs, np.float32)
        if dtype.kind != "f":
            raise ExpressionError(
                f"cannot evaluate {self.text!r}: x, y, z must be real numbers, not {dtype}")
        try:
            shape = np.broadcast_shapes(*(v.shape for v in inputs))
        except ValueError:
            raise ExpressionError(
                f"cannot evaluate {self.text!r}: x, y, z of shapes "
                f"{', '.join(str(v.shape) for v in inputs)} do not broadcast together") from None
        env = _Env(tuple(v.astype(dtype, copy=False) for v in inputs), dtype)
        with np.errstate(all="ignore"):
            value, owned = self._run(env)
        if owned and isinstance(value, np.ndarray) and value.shape == shape:
            return value
        result = np.empty(shape, dtype)
        result[...] = value
        return result


# ------------------------------------------------------------------------- the tree

@dataclass(frozen=True, eq=False)
class _Node:
    """One operation of the checked tree: ``op`` applied to ``args`` (``value`` for leaves)."""

    op: str
    args: tuple[_Node, ...] = ()
    value: object = None
    src: str = ""
    variables: frozenset[str] = frozenset()

    @property
    def boolean(self) -> bool:
        return self.op in _BOOLEAN_OPS


def _const(value: float, src: str = "") -> _Node:
    return _Node("const", value=value, src=src or repr(value))


def _make(op: str, *args: _Node, value: object = None, src: str = "") -> _Node:
    """Build a node, folding it to a constant when all its arguments are constants."""
    src = src or f"{op}({', '.join(a.src for a in args)})"
    if op in _NUMPY and args and all(a.op == "const" for a in args):
        return _const(_fold(op, [a.value for a in args], src), src)
    variables = frozenset().union(*(a.variables for a in args))
    return _Node(op, args, value, src, variables)


def _fold(op: str, values: list[float], src: str) -> float:
    """Compute a constant subexpression in float64, refusing non-finite or huge results."""
    with np.errstate(all="ignore"):
        result = float(_NUMPY[op](*values))
    if math.isnan(result):
        raise ExpressionError(f"constant {src!r} is not a number (NaN)")
    if not abs(result) <= MAX_CONSTANT:
        raise ExpressionError(
            f"constant {src!r} is infinite or too large (|value| > {MAX_CONSTANT:g}); "
            "use smaller numbers")
    return result


def _numeric(node: _Node) -> _Node:
    """A comparison used as a number counts 1 where true, 0 where false."""
    return _Node("asnum", (node,), src=node.src, variables=node.variables) if node.boolean else node


def _condition(node: _Node) -> _Node:
    """A number used as a condition is true where it is non-zero."""
    if node.boolean:
        return node
    return _make("compare", node, _const(0.0, "0"), value=(np.not_equal,), src=node.src)


def _power(base: _Node, exponent: _Node, src: str, where: str) -> _Node:
    """``base ** exponent``: integer exponents up to 64 become multiplications."""
    if exponent.op != "const" or base.op == "const":
        return _make("power", base, exponent, src=src)
    p = exponent.value
    if abs(p) > MAX_EXPONENT:
        raise ExpressionError(
            f"exponent {p:g} in {src!r} at {where} is too large; |exponent| must be at most "
            f"{MAX_EXPONENT}")
    if not p.is_integer():
        return _make("power", base, exponent, src=src)
    n = int(p)
    if n == 0:
        return _const(1.0, src)
    power = base if abs(n) == 1 else _make("ipow", base, value=abs(n), src=src)
    return power if n > 0 else _make("divide", _const(1.0, "1"), power, src=src)


# ------------------------------------------------------------------------- parsing

def _parse_tree(text: str) -> ast.Expression:
    try:
        return ast.parse(text, mode="eval")
    except SyntaxError as err:
        raise _syntax_error(text, err) from None
    except (ValueError, RecursionError, MemoryError) as err:
        raise ExpressionError(f"cannot parse the expression: {err}") from None


_LINE_BREAK = re.compile(r"\r\n|\r|\n")
_TRAILING_OPERATOR = re.compile(r"[-+*/%<>=!&|^~@]+$")
#: characters that end an operand / start one: two operands in a row lack an operator between
_OPERAND_END = re.compile(r"[\w.)]$")
_OPERAND_START = re.compile(r"[\w.(]")
_QUOTE_WIDTH = 80


def _syntax_error(text: str, err: SyntaxError) -> ExpressionError:
    """One line: where the parser stopped (line, column, from the SyntaxError's offset) in the
    quoted expression, and what is wrong there: "syntax error at column 4 of 'x**': the
    expression ends after an operator ('**')"."""
    body = text.rstrip()
    if err.offset and err.offset > 0 and err.lineno:
        index = _char_index(text, err.lineno, err.offset - 1)
    elif "\0" in text:
        index = text.index("\0")
    else:  # Python reports no offset when the text ends too early
        index = len(body)
    index = max(0, min(index, len(text)))
    if err.msg != "invalid syntax":
        detail = err.msg  # Python's own words: "'(' was never closed", "unmatched ')'", …
    elif index >= len(body):
        operator = _TRAILING_OPERATOR.search(body)
        detail = (f"the expression ends after an operator ({operator.group()!r})" if operator
                  else "the expression is incomplete")
    else:
        length = 1
        if err.end_lineno == err.lineno and err.end_offset and err.offset \
                and err.end_offset > err.offset:
            length = err.end_offset - err.offset
        token = _LINE_BREAK.split(text[index:index + length])[0] or text[index]
        detail = f"unexpected {token!r}"
        before = text[:index].rstrip()
        if token.startswith("=") and not token.startswith("=="):
            detail += "; to compare, use =="
        elif _OPERAND_END.search(before) and _OPERAND_START.match(token):
            detail += "; is an operator missing before it?"
    return ExpressionError(
        f"syntax error at {_location(text, index)} of {_quote(text, index)}: {detail}")


def _char_index(text: str, line: int, column: int) -> int:
    """The index in ``text`` of 1-based ``line``, 0-based character ``column``."""
    starts = [0] + [m.end() for m in _LINE_BREAK.finditer(text)]
    return starts[max(1, min(line, len(starts))) - 1] + max(0, column)


def _node_index(text: str, line: int, byte_column: int) -> int:
    """The index in ``text`` of an ast position (1-based line, 0-based UTF-8 byte column)."""
    start = _char_index(text, line, 0)
    line_text = _LINE_BREAK.split(text[start:], maxsplit=1)[0]
    prefix = line_text.encode("utf-8", "surrogatepass")[:byte_column]
    return start + len(prefix.decode("utf-8", "ignore"))


def _location(text: str, index: int) -> str:
    """'column C' or, in a text of several lines, 'line L, column C' (1-based) of ``index``."""
    breaks = list(_LINE_BREAK.finditer(text[:index]))
    if not breaks:
        return f"column {index + 1}"
    return f"line {len(breaks) + 1}, column {index - breaks[-1].end() + 1}"


def _quote(text: str, index: int) -> str:
    """The expression quoted whole, or when long the part of it around ``index``."""
    if len(text) <= _QUOTE_WIDTH:
        return repr(text)
    start = max(0, min(index - _QUOTE_WIDTH // 2, len(text) - _QUOTE_WIDTH))
    stop = start + _QUOTE_WIDTH
    return repr(("..." if start else "") + text[start:stop] + ("..." if stop < len(text) else ""))


class _Parser:
    """Walks the syntax tree, refusing what is not whitelisted, building :class:`_Node` s."""

    def __init__(self, text: str):
        self.text = text
        self.names: set[str] = set()

    def parse(self, node: ast.AST, depth: int) -> _Node:
        if depth > MAX_DEPTH:
            self.refuse(node, "expression", "long operator chains count as nesting too",
                        verdict=f"is nested more than {MAX_DEPTH} levels deep")
        handler = getattr(self, "parse_" + type(node).__name__, None)
        if handler is None:
            what, hint = _REFUSED.get(type(node), (type(node).__name__, ""))
            self.refuse(node, what, hint)
        return handler(node, depth + 1)

    def refuse(self, node: ast.AST, what: str, hint: str = "",
               verdict: str = "is not allowed") -> NoReturn:
        """Raise an ExpressionError: what, the source text and column, verdict; hint."""
        segment = ast.get_source_segment(self.text, node) or ""
        if len(segment) > 60:
            segment = segment[:57] + "..."
        head = " ".join(filter(None, (what, repr(segment), "at", self.where(node), verdict)))
        raise ExpressionError(f"{head}; {hint or 'allowed: ' + ALLOWED}")

    @staticmethod
    def where(node: ast.AST) -> str:
        column = f"column {getattr(node, 'col_offset', 0) + 1}"
        line = getattr(node, "lineno", 1)
        return f"line {line}, {column}" if line > 1 else column

    def segment(self, node: ast.AST) -> str:
        return ast.get_source_segment(self.text, node) or type(node).__name__

    def parse_Expression(self, node: ast.Expression, depth: int) -> _Node:
        return self.parse(node.body, depth)

    def parse_Constant(self, node: ast.Constant, depth: int) -> _Node:
        value = node.value
        if isinstance(value, bool) or value is None or value is Ellipsis:
            self.refuse(node, "the constant", "use numbers such as 1 or 0")
        if isinstance(value, str | bytes):
            self.refuse(node, "string literal" if isinstance(value, str) else "bytes literal")
        if isinstance(value, complex):
            self.refuse(node, "complex number", "only real numbers are supported")
        try:
            number = float(value)
        except OverflowError:
            number = math.inf
        if not abs(number) <= MAX_CONSTANT:
            self.refuse(node, "number", f"numbers must be at most {MAX_CONSTANT:g} in size",
                        verdict="is too large")
        return _const(number, self.segment(node))

    def parse_Name(self, node: ast.Name, depth: int) -> _Node:
        name = node.id
        if name in VARIABLES:
            self.names.add(name)
            return _Node("var", value=name, src=name, variables=frozenset((name,)))
        if name in CONSTANTS:
            return _const(CONSTANTS[name], name)
        if name in FUNCTIONS:
            self.refuse(node, "function", f"call it, as in {name}(x)",
                        verdict="is named without being called")
        self.refuse(node, "unknown name", "the names allowed are x, y, z, pi, e", verdict="")

    def parse_BoolOp(self, node: ast.BoolOp, depth: int) -> NoReturn:
        self.refuse(node, f"boolean '{'and' if isinstance(node.op, ast.And) else 'or'}'",
                    _WHERE_HINT)

    def parse_UnaryOp(self, node: ast.UnaryOp, depth: int) -> _Node:
        if isinstance(node.op, ast.Not):
            self.refuse(node, "boolean 'not'", "use ~(cond) or where(cond, 0, 1)")
        operand = self.parse(node.operand, depth)
        src = self.segment(node)
        if isinstance(node.op, ast.Invert):
            if not operand.boolean:
                self.refuse(node, "bitwise '~' on a number",
                            "bit and matrix operators are refused; '~' negates comparisons "
                            "only: ~(x > 0)")
            return _make("not", operand, src=src)
        operand = _numeric(operand)
        return _make("negative", operand, src=src) if isinstance(node.op, ast.USub) else operand

    def parse_BinOp(self, node: ast.BinOp, depth: int) -> _Node:
        left, right = self.parse(node.left, depth), self.parse(node.right, depth)
        src = self.segment(node)
        op = _ARITHMETIC.get(type(node.op))
        if op == "power":
            return _power(_numeric(left), _numeric(right), src, self.where(node))
        if op is not None:
            return _make(op, _numeric(left), _numeric(right), src=src)
        symbol = _SYMBOLS[type(node.op)]
        if isinstance(node.op, ast.BitAnd | ast.BitOr) and left.boolean and right.boolean:
            return _make("and" if symbol == "&" else "or", left, right, src=src)
        if symbol == "//":
            hint = "use floor(a / b)"
        elif symbol == "^" and left.boolean and right.boolean:
            hint = ("'^' (XOR) is not supported; for one condition or the other but not both "
                    "write (x > 0) != (y > 0)")
        elif symbol == "^":
            hint = "use ** for powers (x**2) — '^' is XOR in Python"
        else:
            hint = "bit and matrix operators are refused"
            if symbol in ("&", "|"):
                hint += ("; '&' and '|' combine comparisons only; put them in parentheses: "
                         "(x > 0) & (y > 0)")
        self.refuse_operator(node, symbol, hint)

    def refuse_operator(self, node: ast.BinOp, symbol: str, hint: str) -> NoReturn:
        """Raise an ExpressionError naming the operator, its own column and the whole text."""
        index = self.operator_index(node, symbol)
        raise ExpressionError(
            f"operator {symbol!r} at {_location(self.text, index)} of "
            f"{_quote(self.text, index)} is not allowed; {hint}")

    def operator_index(self, node: ast.BinOp, symbol: str) -> int:
        """Where ``symbol`` stands in the text: between the end of the left operand and the
        start of the right one (past closing parentheses, skipping comments)."""
        text = self.text
        start = _node_index(text, node.left.end_lineno, node.left.end_col_offset)
        stop = _node_index(text, node.right.lineno, node.right.col_offset)
        i = start
        while i < stop:
            if text.startswith(symbol, i):
                return i
            if text[i] == "#":
                newline = _LINE_BREAK.search(text, i)
                i = newline.start() if newline else stop
            i += 1
        return start

    def parse_Compare(self, node: ast.Compare, depth: int) -> _Node:
        functions = []
        for op in node.ops:
            if type(op) not in _COMPARISONS:
                name = {ast.In: "in", ast.NotIn: "not in", ast.Is: "is"}.get(type(op), "is not")
                self.refuse(node, f"comparison '{name}' in", "use < <= > >= == !=")
            functions.append(_COMPARISONS[type(op)][1])
        operands = [_numeric(self.parse(n, depth)) for n in (node.left, *node.comparators)]
        return _make("compare", *operands, value=tuple(functions), src=self.segment(node))

    def parse_Call(self, node: ast.Call, depth: int) -> _Node:
        if not isinstance(node.func, ast.Name):
            self.parse(node.func, depth)
            self.refuse(node, "call", "only the listed functions can be called, by name")
        name = node.func.id
        if name not in FUNCTIONS:
            self.refuse(node, f"unknown function '{name}' in", verdict="")
        if node.keywords:
            self.refuse(node, "keyword arguments in", f"pass {name}'s arguments by position",
                        verdict="are not allowed")
        args = [self.parse(a, depth) for a in node.args]
        if len(args) != FUNCTIONS[name]:
            expected = FUNCTIONS[name]
            self.refuse(node, "call", f"{name} takes {expected}",
                        verdict=f"has {len(args)} argument(s)")
        if name == "where":
            args = [_condition(args[0]), _numeric(args[1]), _numeric(args[2])]
        else:
            args = [_numeric(a) for a in args]
        return _make(name, *args, src=self.segment(node))


# ------------------------------------------------------------------------- regrouping

#: sum or product -> (operator for a positive term, for a negative one)
_FAMILIES = {
    "add": ("add", "subtract"), "subtract": ("add", "subtract"),
    "multiply": ("multiply", "divide"), "divide": ("multiply", "divide"),
}


def _reassociate(node: _Node) -> _Node:
    """Regroup sums and products so that terms using fewer variables are combined first.

    ``x**2 + y**2 + z**2 - x**4`` becomes ``((x*x - x**4) + y*y) + z*z``: one operation on the
    full grid instead of three. The result agrees with left-to-right evaluation to rounding.
    """
    family = _FAMILIES.get(node.op)
    if family is None:
        args = tuple(_reassociate(a) for a in node.args)
        return _Node(node.op, args, node.value, node.src, node.variables)
    terms = [(sign, _reassociate(t)) for sign, t in _terms(node, family, 1)]
    sign, result = _combine(terms, family)
    if sign > 0:
        return result
    if family[0] == "add":
        return _make("negative", result)
    return _make("divide", _const(1.0, "1"), result)


def _terms(node: _Node, family: tuple[str, str], sign: int) -> list[tuple[int, _Node]]:
    """The signed terms of a flattened sum (sign -1: subtracted) or product (-1: divided)."""
    positive, negative = family
    if node.op in (positive, negative):
        left, right = node.args
        flip = -1 if node.op == negative else 1
        return _terms(left, family, sign) + _terms(right, family, sign * flip)
    if node.op == "negative" and positive == "add":
        return _terms(node.args[0], family, -sign)
    return [(sign, node)]


def _combine(terms: list[tuple[int, _Node]], family: tuple[str, str]) -> tuple[int, _Node]:
    """Combine signed terms: same variables first, then subsets into supersets, then the rest
    pairwise, always the pair with the fewest variables between them."""
    groups: dict[frozenset[str], list[tuple[int, _Node]]] = {}
    for sign, term in terms:
        groups.setdefault(term.variables, []).append((sign, term))
    keys = sorted(groups, key=len)
    for i, key in enumerate(keys):
        parent = next((k for k in keys[i + 1:] if key < k), None)
        if parent is not None:
            groups[parent].append(_chain(groups.pop(key), family))
    items = [_chain(group, family) for group in groups.values()]
    while len(items) > 1:
        i, j = min(combinations(range(len(items)), 2),
                   key=lambda p: len(items[p[0]][1].variables | items[p[1]][1].variables))
        items[i] = _chain([items[i], items[j]], family)
        del items[j]
    return items[0]


def _chain(items: list[tuple[int, _Node]], family: tuple[str, str]) -> tuple[int, _Node]:
    """Left-to-right combination of signed terms, starting from a positive one if any."""
    overall = 1 if any(sign > 0 for sign, _ in items) else -1
    items = [(sign * overall, term) for sign, term in items]
    first = next(k for k, (sign, _) in enumerate(items) if sign > 0)
    result = items[first][1]
    for sign, term in items[:first] + items[first + 1:]:
        op = family[0] if sign > 0 else family[1]
        result = _make(op, result, term, src=f"({result.src} {_SYMBOLS[op]} {term.src})")
    return overall, result


# ------------------------------------------------------------------------- evaluation

class _Env(NamedTuple):
    inputs: tuple[np.ndarray, np.ndarray, np.ndarray]
    dtype: np.dtype


#: evaluates a node: returns its value and whether that array is a temporary it may overwrite
_Run = Callable[[_Env], tuple[np.ndarray, bool]]


def _compile(node: _Node) -> _Run:
    """Turn a checked tree into nested closures calling numpy, reusing temporaries (``out=``)."""
    if node.op == "const":
        value = node.value
        return lambda env: (env.dtype.type(value), False)
    if node.op == "var":
        index = VARIABLES.index(node.value)
        return lambda env: (env.inputs[index], False)
    args = [_compile(a) for a in node.args]
    if node.op == "ipow":
        return _compile_ipow(args[0], node.value)
    if node.op == "asnum":
        return _compile_asnum(args[0])
    if node.op == "compare":
        return _compile_compare(args, node.value)
    if node.op == "where":
        return _compile_where(args)
    return _compile_ufunc(_NUMPY[node.op], args, node.boolean)


def _scratch(values: list[tuple[np.ndarray, bool]], dtype: np.dtype) -> np.ndarray | None:
    """An argument that is a temporary of the result's shape and dtype, to write into."""
    shape = np.broadcast_shapes(*(np.shape(v) for v, _ in values))
    for value, owned in values:
        if owned and isinstance(value, np.ndarray) and value.shape == shape \
                and value.dtype == dtype:
            return value
    return None


def _compile_ufunc(func: Callable, args: list[_Run], boolean: bool) -> _Run:
    def run(env: _Env) -> tuple[np.ndarray, bool]:
        values = [a(env) for a in args]
        out = _scratch(values, np.dtype(bool) if boolean else env.dtype)
        return func(*(v for v, _ in values), out=out), True
    return run


def _compile_ipow(base: _Run, n: int) -> _Run:
    """``base ** n`` for 2 <= n <= 64 by repeated squaring."""
    def run(env: _Env) -> tuple[np.ndarray, bool]:
        square, owned = base(env)
        result, result_owned, k = None, False, n
        while True:
            if k & 1:
                if result is None:
                    result, result_owned = square, owned
                else:
                    result = np.multiply(result, square, out=_own(result, result_owned))
                    result_owned = True
            k >>= 1
            if not k:
                return result, result_owned
            reusable = owned and result is not square
            square = np.multiply(square, square, out=_own(square, reusable))
            owned = True
    return run


def _own(value, owned: bool) -> np.ndarray | None:
    """``value`` if it is a temporary array that may be overwritten, else None."""
    return value if owned and isinstance(value, np.ndarray) else None


def _compile_asnum(arg: _Run) -> _Run:
    return lambda env: (np.asarray(arg(env)[0]).astype(env.dtype), True)


def _compile_compare(args: list[_Run], functions: tuple[Callable, ...]) -> _Run:
    def run(env: _Env) -> tuple[np.ndarray, bool]:
        values = [a(env)[0] for a in args]
        pairs = zip(functions, values[:-1], values[1:], strict=True)
        result = None
        for func, left, right in pairs:
            value = func(left, right)
            result = value if result is None else np.logical_and(result, value)
        return result, True
    return run


def _compile_where(args: list[_Run]) -> _Run:
    def run(env: _Env) -> tuple[np.ndarray, bool]:
        return np.where(*(a(env)[0] for a in args)), True
    return run
