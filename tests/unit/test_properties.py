"""Property-based tests (hypothesis) of five promises volplot makes:

1. the expression parser computes what its text says (and refuses everything else);
2. a Volume comes back from a .vdb file as it was written;
3. a TransferFunction comes back from its JSON as it was;
4. Camera.project inverts Camera.rays;
5. the reference caster's empty-space skipping changes no pixel.

With CI=true the examples are derandomized and no example database is kept, so a CI run is
reproducible; locally hypothesis explores at random and replays the failures it found.
"""

from __future__ import annotations

import builtins
import contextlib
import math
import os
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, example, given, settings
from hypothesis import strategies as st
from strategies import (
    CANARY,
    FUNCTIONS,
    NAMED_CONSTANTS,
    NAMES,
    ORIGINS,
    SPACINGS,
    UNITS,
    Tree,
    cameras,
    expressions,
    hostile_expressions,
    scene_cameras,
    sparse_transfer_functions,
    sparse_volumes,
    transfer_functions,
    volume_arrays,
)

import volplot
from volplot import expression
from volplot.camera import Camera
from volplot.caster import raycast
from volplot.culling import cull, hidden_interval
from volplot.errors import ExpressionError, VolumeError
from volplot.gridfunc import grid_axes
from volplot.transfer import TransferFunction
from volplot.units import unit_name

pytestmark = pytest.mark.unit

settings.register_profile("volplot-ci", derandomize=True, database=None, print_blob=True)
if os.environ.get("CI") == "true":
    settings.load_profile("volplot-ci")

QUICK = {"deadline": None, "suppress_health_check": [HealthCheck.too_slow]}


# =========================================================== 1. the expression parser
#
# The oracle. The module's documentation fixes what it computes: the text's tree with every
# constant subexpression folded in float64 (a NaN, infinite or |value| > 1e300 constant is
# refused), integer exponents up to 64 as multiplications, sums and products regrouped (the
# constant terms of each combined first), each operation the numpy function in the inputs'
# dtype. The oracle computes, per point, an interval in 80-bit long double that contains
# every value such an evaluation can give, whatever the grouping and rounding:
#
# * a sum of n terms, in any order: within γ(n)·Σ|terms| of the exact sum (γ(n) = nu/(1 − nu),
#   u the unit roundoff of the dtype; n counts the n − 1 operations and the cast of the
#   folded constant group); a product of n factors: within γ(n)·|product|, plus n·η·M for
#   partial products that underflow (η the smallest subnormal, M a bound on any partial
#   product); a possible overflow of a partial result makes the point unknown;
# * x**n by repeated squaring: within γ(n − 1)·|x**n| (each factor of x is rounded once);
# * numpy's transcendental functions: within 8 ulp (16u relative) of the exact value of the
#   rounded argument (against long double, over 7·10⁵ arguments each, they measured at most
#   2.8 ulp in float32 and float64); monotonicity (or the extrema) of each function carries
#   the argument's interval through;
# * comparisons, floor, ceil, sign, abs, minimum, maximum, clip and where are exact: a
#   comparison whose operands' intervals overlap is unknown (True or False), floor of an
#   interval holding an integer spans both, where() over an unknown condition is the hull.
#
# NaN is tracked as "may be NaN" and "must be NaN"; the module's value must lie in the
# interval, be NaN only where NaN may arise, and be NaN wherever NaN must arise.

LD = np.longdouble
PI = LD("3.14159265358979323846264338327950288")
_NUMPY = {name: getattr(np, name) for name in FUNCTIONS if name not in ("abs", "where")} | {
    "abs": np.absolute, "add": np.add, "subtract": np.subtract, "multiply": np.multiply,
    "divide": np.divide, "remainder": np.remainder, "power": np.power,
    "negative": np.negative}
_ARITHMETIC = {"+": "add", "-": "subtract", "*": "multiply", "/": "divide", "%": "remainder",
               "**": "power"}
_FAMILIES = {"add": ("add", "subtract"), "subtract": ("add", "subtract"),
             "multiply": ("multiply", "divide"), "divide": ("multiply", "divide")}
_BOOLEAN = ("compare", "and", "or", "not")


class RefusedError(Exception):
    """The documentation says this tree is refused (a constant folds to NaN, to an infinite
    or huge value, or an exponent exceeds 64)."""


@dataclass(frozen=True)
class Node:
    """The module's checked tree as its documentation describes it."""

    op: str
    args: tuple = ()
    value: object = None
    variables: frozenset = frozenset()

    @property
    def boolean(self) -> bool:
        return self.op in _BOOLEAN


def _const(v: float) -> Node:
    return Node("const", value=float(v))


def _fold(op: str, values) -> float:
    """A constant subexpression in float64, as documented (refused when not finite)."""
    with np.errstate(all="ignore"):
        v = float(_NUMPY[op](*values))
    if math.isnan(v) or not abs(v) <= expression.MAX_CONSTANT:
        raise RefusedError(f"constant {op}{tuple(values)} = {v}")
    return v


def _make(op: str, *args: Node, value=None) -> Node:
    if op in _NUMPY and args and all(a.op == "const" for a in args):
        return _const(_fold(op, [a.value for a in args]))
    return Node(op, args, value, frozenset().union(*(a.variables for a in args)))


def _numeric(n: Node) -> Node:
    return Node("asnum", (n,), variables=n.variables) if n.boolean else n


def model(t: Tree) -> Node:
    """The checked, constant-folded tree of a generated expression."""
    a = [model(c) for c in t.args]
    if t.op == "var":
        return Node("var", value=t.value, variables=frozenset(t.value))
    if t.op == "const":
        return _const(t.value)
    if t.op == "name":
        return _const(NAMED_CONSTANTS[t.value])
    if t.op == "pos":
        return _numeric(a[0])
    if t.op == "neg":
        return _make("negative", _numeric(a[0]))
    if t.op == "**":
        base, p = _numeric(a[0]), _numeric(a[1])
        if p.op != "const" or base.op == "const":
            return _make("power", base, p)
        if abs(p.value) > expression.MAX_EXPONENT:
            raise RefusedError(f"exponent {p.value}")
        if not p.value.is_integer():
            return _make("power", base, p)
        n = int(p.value)
        if n == 0:
            return _const(1.0)
        power = base if abs(n) == 1 else Node("ipow", (base,), abs(n), base.variables)
        return power if n > 0 else _make("divide", _const(1.0), power)
    if t.op in _ARITHMETIC:
        return _make(_ARITHMETIC[t.op], _numeric(a[0]), _numeric(a[1]))
    if t.op == "call" and t.value == "where":
        cond = a[0] if a[0].boolean else _make("compare", a[0], _const(0.0), value=("!=",))
        return _make("where", cond, _numeric(a[1]), _numeric(a[2]))
    if t.op == "call":
        return _make(t.value, *map(_numeric, a))
    if t.op == "cmp":
        return _make("compare", *map(_numeric, a), value=t.value)
    return _make({"&": "and", "|": "or", "~": "not"}[t.op], *a)


def _terms(n: Node, family, sign=1):
    """The signed terms of a flattened sum (through negations) or product."""
    positive, negative = family
    if n.op in family:
        left, right = n.args
        return _terms(left, family, sign) + _terms(right, family,
                                                   -sign if n.op == negative else sign)
    if n.op == "negative" and positive == "add":
        return _terms(n.args[0], family, -sign)
    return [(sign, n)]


def check_constant_groups(n: Node) -> None:
    """Raise RefusedError where a sum's or product's constant terms, combined first (from the
    first positive one, left to right), fold to a refused constant."""
    family = _FAMILIES.get(n.op)
    if family is None:
        for a in n.args:
            check_constant_groups(a)
        return
    terms = _terms(n, family)
    for _, t in terms:
        check_constant_groups(t)
    group = [(s, t) for s, t in terms if not t.variables]
    if not group:
        return
    overall = 1 if any(s > 0 for s, _ in group) else -1
    group = [(s * overall, t) for s, t in group]
    first = next(k for k, (s, _) in enumerate(group) if s > 0)
    result = group[first][1]
    for s, t in group[:first] + group[first + 1:]:
        if result.op != "const" or t.op != "const":
            return
        result = _const(_fold(family[0] if s > 0 else family[1], [result.value, t.value]))


@dataclass
class Iv:
    """Per point: the module's value lies in [lo, hi] unless NaN; ``may``: it can be NaN;
    ``must``: it is NaN."""

    lo: np.ndarray
    hi: np.ndarray
    may: np.ndarray
    must: np.ndarray


class Oracle:
    """Intervals of a checked tree at inputs of one dtype (see the comment above)."""

    def __init__(self, inputs, dtype):
        self.dtype = np.dtype(dtype)
        info = np.finfo(self.dtype)
        self.u = LD(info.eps) / 2 * LD(1.01)  # unit roundoff, with room for long double's
        self.huge = LD(info.max)
        self.eta = LD(info.smallest_subnormal)
        self.func = 16 * self.u  # 8 ulp
        self.inputs = dict(zip("xyz", (np.asarray(v, dtype).astype(LD) for v in inputs)))
        self.shape = np.broadcast_shapes(*(v.shape for v in self.inputs.values()))

    def gamma(self, n):
        return n * self.u / (1 - n * self.u)

    def iv(self, lo, hi, may=False, must=False) -> Iv:
        """An interval, made sound: NaN bounds become unknown, beyond the dtype's range
        becomes infinite (the module may overflow there)."""
        z = np.zeros(self.shape, LD)
        with np.errstate(invalid="ignore"):
            lo, hi = (np.asarray(v, LD) + z for v in (lo, hi))
        bad = np.isnan(lo) | np.isnan(hi)
        lo = np.where(bad | (lo < -self.huge), -np.inf, lo).astype(LD)
        hi = np.where(bad | (hi > self.huge), np.inf, hi).astype(LD)
        must = np.asarray(must, bool) | np.zeros(self.shape, bool)
        return Iv(lo, hi, np.asarray(may, bool) | bad | must, must)

    def unknown(self, where, iv: Iv) -> Iv:
        return self.iv(np.where(where, -np.inf, iv.lo), np.where(where, np.inf, iv.hi),
                       iv.may | where, iv.must & ~where)

    def widen(self, lo, hi, rel, absolute):
        """[lo, hi] padded by rel·|bound| + absolute, infinite bounds kept."""
        with np.errstate(invalid="ignore"):
            lo2 = np.where(np.isinf(lo), lo, lo - rel * np.abs(lo) - absolute)
            hi2 = np.where(np.isinf(hi), hi, hi + rel * np.abs(hi) + absolute)
        return lo2, hi2

    # ------------------------------------------------------------------ evaluation
    def __call__(self, n: Node) -> Iv:
        if n.op == "var":
            v = self.inputs[n.value]
            return self.iv(v, v)
        if n.op == "const":
            with np.errstate(over="ignore"):  # beyond float32: the module's constant is inf
                c, cast = LD(n.value), LD(self.dtype.type(n.value))
            return self.iv(min(c, cast), max(c, cast))
        family = _FAMILIES.get(n.op)
        if family is not None:
            terms = [(s, self(t)) for s, t in _terms(n, family)]
            return self.sum(terms) if family[0] == "add" else self.product(terms)
        args = [self(a) for a in n.args]
        method = getattr(self, "op_" + n.op, None)
        return self.function(n.op, args[0]) if method is None else method(*args, node=n)

    def sum(self, terms) -> Iv:
        los = [t.lo if s > 0 else -t.hi for s, t in terms]
        his = [t.hi if s > 0 else -t.lo for s, t in terms]
        with np.errstate(invalid="ignore"):
            lo, hi = sum(los), sum(his)
            size = sum(np.maximum(np.abs(a), np.abs(b)) for a, b in zip(los, his))
        pad = self.gamma(len(terms)) * size
        unsafe = ~np.isfinite(size) | (size * (1 + self.gamma(len(terms))) > self.huge)
        with np.errstate(invalid="ignore"):
            lo, hi = lo - pad, hi + pad
        out = self.iv(lo, hi, np.logical_or.reduce([t.may for _, t in terms]),
                      np.logical_or.reduce([t.must for _, t in terms]))
        return self.unknown(unsafe & ~out.must, out)

    def product(self, terms) -> Iv:
        bad = np.zeros(self.shape, bool)
        factors = []
        with np.errstate(all="ignore"):
            for s, t in terms:
                lo, hi = t.lo, t.hi
                if s < 0:
                    bad |= (lo <= 0) & (hi >= 0)
                    lo, hi = 1 / hi, 1 / lo
                bad |= ~np.isfinite(lo) | ~np.isfinite(hi)
                factors.append((lo, hi))
            lo, hi = factors[0]
            bound = np.maximum(1, np.maximum(np.abs(lo), np.abs(hi)))
            for flo, fhi in factors[1:]:
                c = np.stack([lo * flo, lo * fhi, hi * flo, hi * fhi])
                lo, hi = c.min(0), c.max(0)
                bound = bound * np.maximum(1, np.maximum(np.abs(flo), np.abs(fhi)))
            n = len(terms)
            bad |= ~(bound * (1 + self.gamma(n)) <= self.huge)
            pad = self.gamma(n) * np.maximum(np.abs(lo), np.abs(hi)) + n * self.eta * bound
            pad = np.where(bad, 0, pad)
        out = self.iv(lo - pad, hi + pad, np.logical_or.reduce([t.may for _, t in terms]),
                      np.logical_or.reduce([t.must for _, t in terms]))
        return self.unknown(bad & ~out.must, out)

    def function(self, name, a: Iv) -> Iv:
        """The one-argument functions."""
        lo, hi, may, must = a.lo, a.hi, a.may.copy(), a.must.copy()
        f = _NUMPY[name]
        with np.errstate(all="ignore"):
            if name in ("floor", "ceil", "sign"):
                return self.iv(f(lo), f(hi), may, must)
            if name == "abs":
                return self.iv(np.where(lo >= 0, lo, np.where(hi <= 0, -hi, 0)),
                               np.maximum(np.abs(lo), np.abs(hi)), may, must)
            if name in ("log", "log10", "log2", "sqrt"):
                must |= hi < 0
                may |= lo < 0
                flo, fhi = f(np.maximum(lo, 0)), f(hi)
            elif name in ("arcsin", "arccos"):
                must |= (lo > 1) | (hi < -1)
                may |= (lo < -1) | (hi > 1)
                clo, chi = np.clip(lo, -1, 1), np.clip(hi, -1, 1)
                flo, fhi = (f(clo), f(chi)) if name == "arcsin" else (f(chi), f(clo))
            elif name == "cosh":
                ends = np.maximum(f(lo), f(hi))
                flo = np.where((lo <= 0) & (hi >= 0), 1, np.minimum(f(lo), f(hi)))
                fhi = ends
            elif name in ("sin", "cos", "tan"):
                infinite = np.isinf(lo) | np.isinf(hi)
                may |= infinite
                must |= infinite & (lo == hi)
                flo, fhi = self._periodic(name, lo, hi)
                flo, fhi = np.where(infinite, -np.inf, flo), np.where(infinite, np.inf, fhi)
            else:  # arctan sinh tanh exp: increasing everywhere
                flo, fhi = f(lo), f(hi)
        flo, fhi = self.widen(flo, fhi, self.func, 8 * self.eta)
        return self.iv(flo, fhi, may, must)

    def _periodic(self, name, lo, hi):
        """Range of sin, cos or tan over finite [lo, hi] (tan: unbounded across a pole)."""
        f = _NUMPY[name]
        slack = 1e-15 * (1 + np.abs(lo) + np.abs(hi))  # include an extremum when in doubt
        lo_s, hi_s = np.where(np.isfinite(lo), lo, 0), np.where(np.isfinite(hi), hi, 0)
        if name == "tan":  # poles at π/2 + kπ
            k = np.floor((hi_s - PI / 2) / PI)
            pole = (PI / 2 + k * PI >= lo_s - slack) | (hi_s - lo_s >= PI)
            return (np.where(pole, -np.inf, f(lo_s)), np.where(pole, np.inf, f(hi_s)))

        def holds(phase):  # [lo, hi] contains phase + 2kπ for some k
            k = np.floor((hi_s + slack - phase) / (2 * PI))
            return (phase + k * 2 * PI >= lo_s - slack) | (hi_s - lo_s >= 2 * PI)

        top, bottom = (PI / 2, -PI / 2) if name == "sin" else (LD(0), PI)
        ends = np.stack([f(lo_s), f(hi_s)])
        return (np.where(holds(bottom), -1, ends.min(0)), np.where(holds(top), 1, ends.max(0)))

    # exact operations
    def op_negative(self, a, node):
        return self.iv(-a.hi, -a.lo, a.may, a.must)

    def op_asnum(self, a, node):
        return a

    def op_minimum(self, a, b, node):
        return self.iv(np.minimum(a.lo, b.lo), np.minimum(a.hi, b.hi), a.may | b.may,
                       a.must | b.must)

    def op_maximum(self, a, b, node):
        return self.iv(np.maximum(a.lo, b.lo), np.maximum(a.hi, b.hi), a.may | b.may,
                       a.must | b.must)

    def op_clip(self, a, low, high, node):  # np.clip is minimum(maximum(a, low), high)
        return self.iv(np.minimum(np.maximum(a.lo, low.lo), high.lo),
                       np.minimum(np.maximum(a.hi, low.hi), high.hi),
                       a.may | low.may | high.may, a.must | low.must | high.must)

    def op_where(self, c, a, b, node):
        true, false = c.lo == 1, c.hi == 0

        def pick(x, y, both):
            return np.where(true, x, np.where(false, y, both))

        lo = pick(a.lo, b.lo, np.where(a.must, b.lo, np.where(b.must, a.lo,
                                                               np.minimum(a.lo, b.lo))))
        hi = pick(a.hi, b.hi, np.where(a.must, b.hi, np.where(b.must, a.hi,
                                                               np.maximum(a.hi, b.hi))))
        return self.iv(lo, hi, pick(a.may, b.may, a.may | b.may),
                       pick(a.must, b.must, a.must & b.must))

    def op_compare(self, *operands, node):
        lo = np.ones(self.shape, bool)
        hi = np.ones(self.shape, bool)
        for symbol, left, right in zip(node.value, operands[:-1], operands[1:]):
            point = (left.lo == left.hi) & (right.lo == right.hi) & (left.lo == right.lo)
            apart = (left.hi < right.lo) | (left.lo > right.hi)
            true, false = {
                "<": (left.hi < right.lo, left.lo >= right.hi),
                "<=": (left.hi <= right.lo, left.lo > right.hi),
                ">": (left.lo > right.hi, left.hi <= right.lo),
                ">=": (left.lo >= right.hi, left.hi < right.lo),
                "==": (point, apart), "!=": (apart, point)}[symbol]
            must, may = left.must | right.must, left.may | right.may
            true = np.where(must, symbol == "!=", true & ~may)
            false = np.where(must, symbol != "!=", false & ~may)
            lo &= true
            hi &= ~false
        return self.iv(lo.astype(LD), hi.astype(LD))

    def op_and(self, a, b, node):
        return self.iv(np.minimum(a.lo, b.lo), np.minimum(a.hi, b.hi))

    def op_or(self, a, b, node):
        return self.iv(np.maximum(a.lo, b.lo), np.maximum(a.hi, b.hi))

    def op_not(self, a, node):
        return self.iv(1 - a.hi, 1 - a.lo)

    # rounded operations of two or three arguments
    def op_ipow(self, a, node):
        m = node.value
        with np.errstate(all="ignore"):
            plo, phi = a.lo ** m, a.hi ** m
            if m % 2:
                lo, hi = plo, phi
            else:
                lo = np.where(a.lo >= 0, plo, np.where(a.hi <= 0, phi, 0))
                hi = np.maximum(plo, phi)
        lo, hi = self.widen(lo, hi, self.gamma(m - 1), m * self.eta)
        return self.iv(lo, hi, a.may, a.must)

    def op_power(self, a, b, node):
        with np.errstate(all="ignore"):
            corners = np.stack([np.power(x, y) for x in (a.lo, a.hi) for y in (b.lo, b.hi)])
            lo, hi = corners.min(0), corners.max(0)
            integer = (b.lo == b.hi) & np.isfinite(b.lo) & (np.floor(b.lo) == b.lo)
            odd = integer & (np.remainder(b.lo, 2) == 1)
            mags = np.stack([np.power(-x, b.lo) for x in (a.lo, a.hi)])
            nlo = np.where(odd, -mags.max(0), mags.min(0))
            nhi = np.where(odd, -mags.min(0), mags.max(0))
            negative, positive = a.hi < 0, a.lo > 0
            between = (np.floor(b.lo) == np.floor(b.hi)) & (np.floor(b.lo) != b.lo) & \
                np.isfinite(b.lo) & np.isfinite(b.hi)
        lo, hi = np.where(negative, nlo, lo), np.where(negative, nhi, hi)
        lo, hi = self.widen(lo, hi, self.func, 8 * self.eta)
        # NaN does not always propagate: pow(NaN, 0) and pow(1, NaN) are 1 (C99); and a
        # negative base gives NaN for a non-integer exponent only while it is finite:
        # pow(-inf, 0.5) is +inf (C99 F.10.4.4), so an interval reaching -inf is unknown
        must = negative & np.isfinite(a.lo) & between & ~a.may & ~b.may
        known = ~a.may & ~b.may & (positive | (negative & integer))
        out = self.iv(lo, hi, a.may | b.may | must, must)
        return self.unknown(~known & ~must, out)

    def op_remainder(self, a, b, node):
        with np.errstate(all="ignore"):
            finite = np.isfinite(a.lo) & np.isfinite(a.hi) & np.isfinite(b.lo) & \
                np.isfinite(b.hi)
            zero = (b.lo <= 0) & (b.hi >= 0)
            base_lo = np.where(b.lo > 0, 0, b.lo)
            base_hi = np.where(b.lo > 0, b.hi, 0)
            q = np.stack([x / y for x in (a.lo, a.hi) for y in (b.lo, b.hi)])
            qlo, qhi = self.widen(q.min(0), q.max(0), LD(1e-17), LD(1e-300))
            k = np.floor(qlo)
            same = k == np.floor(qhi)
            rlo = a.lo - np.maximum(k * b.lo, k * b.hi)
            rhi = a.hi - np.minimum(k * b.lo, k * b.hi)
            lo = np.where(same, np.maximum(base_lo, rlo), base_lo)
            hi = np.where(same, np.minimum(base_hi, rhi), base_hi)
            # the module's fmod is exact; this long-double a − k·b rounds k·b (about a)
            pad = (self.u * np.maximum(np.abs(b.lo), np.abs(b.hi)) + self.eta
                   + 4 * np.finfo(LD).eps * np.maximum(np.abs(a.lo), np.abs(a.hi)))
        must = a.must | b.must | ((b.lo == 0) & (b.hi == 0)) | (np.isinf(a.lo) & (a.lo == a.hi))
        out = self.iv(lo - pad, hi + pad, a.may | b.may | must, must)
        return self.unknown((zero | ~finite) & ~must, out)

    def op_arctan2(self, a, b, node):
        with np.errstate(all="ignore"):
            corners = np.stack([np.arctan2(y, x) for y in (a.lo, a.hi) for x in (b.lo, b.hi)])
        cut = (a.lo <= 0) & (a.hi >= 0) & (b.lo <= 0)  # the branch cut or the origin
        lo, hi = np.where(cut, -PI, corners.min(0)), np.where(cut, PI, corners.max(0))
        lo, hi = self.widen(lo, hi, self.func, 8 * self.eta)
        return self.iv(lo, hi, a.may | b.may, a.must | b.must)

    def op_hypot(self, a, b, node):
        def magnitude(v):
            return (np.where((v.lo <= 0) & (v.hi >= 0), 0, np.minimum(abs(v.lo), abs(v.hi))),
                    np.maximum(abs(v.lo), abs(v.hi)))

        (alo, ahi), (blo, bhi) = magnitude(a), magnitude(b)
        lo, hi = self.widen(np.hypot(alo, blo), np.hypot(ahi, bhi), self.func, 8 * self.eta)
        out = self.iv(lo, hi)
        return self.unknown(a.may | b.may, out)  # hypot(inf, nan) is inf: no NaN certainty


def check_against_oracle(text: str, got: np.ndarray, want: Iv, inputs) -> float:
    """Assert the module's values lie in the oracle's intervals; the fraction of points
    whose interval is narrow (the test's strength) is returned."""
    m = got.astype(LD)
    nan = np.isnan(got)
    with np.errstate(invalid="ignore"):
        inside = (want.lo <= m) & (m <= want.hi)
    wrong = np.where(nan, ~want.may, want.must | ~inside)
    if wrong.any():
        i = tuple(np.argwhere(wrong)[0])
        at = [v[tuple(min(k, s - 1) for k, s in zip(i, v.shape))] for v in inputs]
        pytest.fail(f"{text!r} at (x, y, z) = {at}: the module gives {got[i]!r}, the oracle "
                    f"allows [{want.lo[i]}, {want.hi[i]}] (NaN: may {want.may[i]}, must "
                    f"{want.must[i]})")
    with np.errstate(invalid="ignore"):
        narrow = (want.hi - want.lo <= 1e-3 * (1 + abs(want.lo))) | want.must
    return float(narrow.mean())


def _variables(tree: Tree) -> set:
    return {tree.value} if tree.op == "var" else set().union(*map(_variables, tree.args))


def expected_outcome(tree: Tree):
    """The checked tree, or RefusedError when the documentation says it is refused."""
    node = model(tree)
    check_constant_groups(node)
    return node


POINTS = st.lists(st.one_of(
    st.sampled_from([0.0, -0.0, 1.0, -1.0, 0.5, -0.5, 2.0, -2.0, 3.0, math.pi / 2, 1e-3]),
    st.floats(-4.0, 4.0, allow_subnormal=False)), min_size=1, max_size=4)


def test_the_whitelist_is_the_documented_one():
    assert expression.FUNCTIONS == FUNCTIONS
    assert expression.CONSTANTS == NAMED_CONSTANTS
    assert expression.VARIABLES == ("x", "y", "z")


@settings(max_examples=1500, **QUICK)
@given(expressions, POINTS, POINTS, POINTS, st.sampled_from([np.float32, np.float64]))
def test_expressions_compute_what_their_text_says(tree, xs, ys, zs, dtype):
    text = tree.text
    inputs = [np.asarray(v, dtype).reshape(shape) for v, shape in
              zip((xs, ys, zs), ((-1, 1, 1), (1, -1, 1), (1, 1, -1)))]
    try:
        node = expected_outcome(tree)
    except RefusedError:
        with pytest.raises(ExpressionError, match="constant|exponent"):
            expression.compile_expression(text)
        return
    f = expression.compile_expression(text)
    assert f.variables == _variables(tree)
    got = f(*inputs)
    shape = np.broadcast_shapes(*(v.shape for v in inputs))
    assert got.shape == shape and got.dtype == dtype
    check_against_oracle(text, got, Oracle(inputs, dtype)(node), inputs)


@settings(max_examples=400, **QUICK)
@given(expressions, st.tuples(*[st.tuples(st.floats(-3, 0), st.floats(0.01, 3))] * 3),
       st.tuples(*[st.integers(1, 4)] * 3))
def test_from_expression_samples_the_text_or_says_where_it_is_not_finite(tree, box, shape):
    bounds = tuple((lo, lo + width) for lo, width in box)
    try:
        node = expected_outcome(tree)
    except RefusedError:
        with pytest.raises(ExpressionError):
            volplot.Volume.from_expression(tree.text, bounds, shape)
        return
    axes = grid_axes(bounds, shape)  # the documented sample positions, float32
    inputs = [a.reshape(s) for a, s in zip(axes, ((-1, 1, 1), (1, -1, 1), (1, 1, -1)))]
    want = Oracle(inputs, np.float32)(node)
    finite = ~want.may & (want.lo > -np.inf) & (want.hi < np.inf)
    not_finite = want.must | (want.lo == np.inf) | (want.hi == -np.inf)
    try:
        vol = volplot.Volume.from_expression(tree.text, bounds, shape)
    except VolumeError as exc:  # documented: NaN or infinite samples are refused, located
        assert not finite.all(), f"{tree.text!r} refused though finite: {exc}"
        assert "NaN or infinite" in str(exc)
        return
    assert not not_finite.any(), f"{tree.text!r}: non-finite samples were not refused"
    assert vol.data.dtype == np.float32 and vol.shape == shape
    check_against_oracle(tree.text, vol.data, want, inputs)


class _Tripwires:
    """Replace eval, exec and the hostile expressions' canary by recorders while the parser
    runs: had anything been executed, a call would be recorded."""

    def __enter__(self):
        self.calls = []
        self.saved = {k: getattr(builtins, k, None) for k in (CANARY, "eval", "exec")}
        for k in self.saved:
            setattr(builtins, k, lambda *a, _k=k, **kw: self.calls.append((_k, a)))
        return self

    def __exit__(self, *exc):
        for k, v in self.saved.items():
            if v is None:
                delattr(builtins, k)
            else:
                setattr(builtins, k, v)


@settings(max_examples=500, **QUICK)
@given(st.one_of(hostile_expressions(), st.sampled_from([None, b"x", 1.0, ["x"], ("x",)])))
def test_everything_outside_the_whitelist_is_refused_and_never_run(text):
    with _Tripwires() as wires, pytest.raises(ExpressionError) as refusal:
        expression.compile_expression(text)
    assert not wires.calls
    assert isinstance(refusal.value, volplot.VolplotError) and str(refusal.value)


@settings(max_examples=300, **QUICK)
@given(st.text(max_size=40) | st.text("xyz+-*/%()<>=!&|~.,0123456789e sinpqrtw_", max_size=40))
def test_arbitrary_text_compiles_or_raises_expression_error_only(text):
    with _Tripwires() as wires, contextlib.suppress(ExpressionError):
        expression.compile_expression(text)
    assert not wires.calls


# ============================================================= 2. Volume ⇄ .vdb files
@settings(max_examples=150, **QUICK)
@given(volume_arrays(), SPACINGS, ORIGINS, NAMES, UNITS, st.booleans(),
       st.sampled_from([0.0, 0.0, 1.0, -1000.0, 0.5, 7.0]))
def test_vdb_round_trip(array_labels, spacing, origin, name, units, shell, background):
    a, labels = array_labels
    if labels:  # an Int32Grid's background is int(background) (vdb._new_grid, reported)
        background = float(math.floor(background))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # float64 → float32 rounding is recorded and warned
        vol = volplot.Volume.from_array(a, spacing=spacing, origin=origin, name=name,
                                        units=units, labels=labels, background=background)
    # the design's conversion: labels to int32, everything else to float32; bool and
    # integers up to 2**24 exactly, float16 exactly, float64 rounded to nearest
    want = a.astype(np.int32 if labels else np.float32)
    np.testing.assert_array_equal(vol.data, want)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "v.vdb"
        volplot.write_vdb(path, vol, shell=shell)
        back = volplot.read_vdb(path)
    assert back.data.dtype == want.dtype and back.shape == a.shape
    # equal values; floats equal as numbers are equal bit for bit except the sign of zero,
    # which a voxel pruned as the background (−0.0 == 0.0) does not keep
    np.testing.assert_array_equal(back.data, want)
    assert back.is_labels == labels
    assert back.spacing == vol.spacing == tuple(float(s) for s in spacing)
    assert back.origin == vol.origin == tuple(float(o) for o in origin)
    assert (back.name, back.units) == (name, unit_name(units))  # "um" is µm, "pixel" none
    assert back.value_range == vol.value_range == (float(want.min()), float(want.max()))
    # backgrounds are drawn as float32 values (integers for labels): vdb._grid_to_volume
    # reads the grid's own float32 or int32 background, so 0.1 comes back as 0.10000000149
    # and a label volume's 0.5 as 0.0 (a reported bug in vdb.py)
    assert back.background == vol.background


# ================================================= 3. TransferFunction ⇄ JSON round trips
def _probe_values(tf):
    stops = np.concatenate([tf.color_positions, tf.opacity_positions])
    span = tf.vmax - tf.vmin
    return np.concatenate([
        np.linspace(tf.vmin - 0.25 * span, tf.vmax + 0.25 * span, 129), stops,
        np.nextafter(stops, np.inf), np.nextafter(stops, -np.inf),
        [tf.vmin, tf.vmax, 0.0, -0.0, 1e-300, -1e-300, np.nan, np.inf, -np.inf]])


def _same_bits(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


@settings(max_examples=150, **QUICK)
@given(transfer_functions())
def test_transfer_function_json_round_trip(tf):
    text = tf.to_json()
    back = TransferFunction.from_json(text)
    assert back == tf
    assert back.to_json() == text
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "tf.json"
        tf.to_json(path)
        assert TransferFunction.from_json(path).to_json() == text
    values = _probe_values(tf)
    with np.errstate(all="ignore"):  # the probes include ±inf, NaN and values near stops
        for dtype in (np.float64, np.float32):
            s = values.astype(dtype)
            for mine, theirs in zip(tf.evaluate(s), back.evaluate(s)):
                assert _same_bits(mine, theirs)
            assert _same_bits(tf.normalize(s), back.normalize(s))
        for mine, theirs in zip(tf.lut(65), back.lut(65)):
            assert _same_bits(mine, theirs)
        g = np.linspace(-1, 120, 33)
        assert _same_bits(tf.gradient_factor(g), back.gradient_factor(g))
        assert _same_bits(tf.extinction(values, 0.7), back.extinction(values, 0.7))


def test_opacity_from_at_vmin_on_a_log_scale():
    """normalize(denormalize(0)) is −1e-16 on this log axis: the squeezed curve's first stop
    fell below opacity_from's, and the stops were refused as not ascending."""
    tf = TransferFunction.from_colormap("gray", vmin=0.2978202922321526, vmax=6531.663168966317,
                                        opacity=0.9, scale="log", opacity_from=0.2978202922321526)
    assert np.all(np.diff(tf.opacity_positions) >= 0)
    assert TransferFunction.from_json(tf.to_json()) == tf


def test_a_colour_field_below_zero_beside_a_log_opacity_axis():
    """A colour field's stops are in its own units, linear over color_range: they were
    checked against the log scale of the opacity axis and refused when ≤ 0."""
    tf = TransferFunction.from_colormap("viridis", vmin=1, vmax=100, scale="log",
                                        color_field="temperature", color_range=(-20, 40))
    assert tf.color_positions[0] == -20
    assert TransferFunction.from_json(tf.to_json()) == tf


# ============================================================= 4. Camera.project ∘ rays
#: Floating-point operations between a pixel's plane coordinates and its projection (ray
#: set-up, normalisation, the point along the ray, subtraction of the position, rotation,
#: division by depth, pixel mapping), with room to spare: each costs at most u relative to
#: the magnitudes it works on.
OPERATIONS = 16


def _tolerances(cam: Camera, origins, points):
    """Per pixel, the largest rounding error of (pixel x, pixel y, depth).

    Camera-space coordinates are off by at most OPERATIONS·u·L, L the magnitudes involved
    (position, origin, point). A pixel spans fx·scale/W of the view plane at unit depth, so
    perspective divides that error by depth·fx·scale/W, times (1 + |plane coordinate|) for
    the division by an inexact depth; the pixel mapping adds OPERATIONS·u·(|pixel| + W).
    """
    u = np.finfo(float).eps / 2
    fx, fy, scale = cam._plane()  # sizes of the view plane: the scale of the tolerance only
    w, h = cam.resolution
    pos = np.asarray(cam.position)
    mag = (np.linalg.norm(pos) + np.linalg.norm(points - pos, axis=-1)
           + np.linalg.norm(origins, axis=-1))
    err = OPERATIONS * u * mag
    if cam.projection == "ORTHO":
        per_x, per_y = err * w / (fx * scale), err * h / (fy * scale)
    else:
        depth = np.einsum("...i,i->...", points - pos, cam.forward)
        reach = 1 + (0.5 * max(fx, fy) + abs(cam.shift_x) + abs(cam.shift_y)) * scale
        per_x = err * reach * w / (fx * scale * np.abs(depth))
        per_y = err * reach * h / (fy * scale * np.abs(depth))
    cols, rows = np.meshgrid(np.arange(w), np.arange(h))
    return (per_x + OPERATIONS * u * (cols + w), per_y + OPERATIONS * u * (rows + h), err)


@settings(max_examples=400, **QUICK)
@given(cameras(), st.floats(0.0, 1.0), st.floats(0.01, 1.0))
@example(  # a tiny up vector: its squares underflowed and the rotation was not orthonormal
    Camera(position=(0, 0, 0), target=(0, 1, 0), up=(0, 0, 1.7440549292722546e-161),
           lens=5.0, sensor_width=5.0, resolution=(1, 1), shift_y=1.0, clip_start=1.0,
           clip_end=2.0), 0.0, 1.0)
def test_project_inverts_rays_in_front_and_behind(cam, ahead, behind):
    origins, directions = cam.rays()
    w, h = cam.resolution
    cols, rows = np.meshgrid(np.arange(w), np.arange(h))
    cos = directions @ cam.forward  # depth gained per unit along each ray
    assert np.all(cos > 0)
    reach = cam.clip_end - cam.clip_start
    t = ahead * reach  # a point on every ray, anywhere in the clip range
    points = origins + t * directions
    px, py, depth = cam.project(points)
    tx, ty, td = _tolerances(cam, origins, points)
    np.testing.assert_array_less(np.abs(px - cols), tx + 1e-300)
    np.testing.assert_array_less(np.abs(py - rows), ty + 1e-300)
    np.testing.assert_array_less(np.abs(depth - (cam.clip_start + t * cos)), td + 1e-300)
    assert np.all(depth > 0)
    # Behind the camera. project's docstring: depth is the distance in front along the view
    # axis, so a point behind has negative depth. A perspective point on the ray's line
    # behind the eye, and an orthographic one on the ray behind the image plane, project
    # to the same pixel centre (the mapping x / depth is unchanged by a point reflection).
    t = behind * reach + cam.clip_start
    if cam.projection == "PERSP":
        points = np.asarray(cam.position) - t * directions
        expected = -t * cos
    else:
        points = origins - t * directions
        expected = cam.clip_start - t
    px, py, depth = cam.project(points)
    tx, ty, td = _tolerances(cam, origins, points)
    assert np.all(depth < 0)
    np.testing.assert_array_less(np.abs(depth - expected), td + 1e-300)
    np.testing.assert_array_less(np.abs(px - cols), tx + 1e-300)
    np.testing.assert_array_less(np.abs(py - rows), ty + 1e-300)


# ============================================ 5. empty-space skipping changes no pixel
@settings(max_examples=150, **QUICK)
@given(sparse_volumes(), sparse_transfer_functions(), st.data())
def test_empty_space_skipping_is_bit_identical_to_marching_every_step(vol, tf, data):
    cam = data.draw(scene_cameras(vol.bounds))
    options = {
        "mode": data.draw(st.sampled_from(["emission_absorption", "lit"])),
        "step": data.draw(st.one_of(st.none(), st.floats(0.05, 1.0))),
        "early_termination": data.draw(st.sampled_from([None, 0.5, 0.99])),
        "background": data.draw(st.sampled_from([(0.0, 0.0, 0.0), (0.2, 0.3, 0.4)])),
        "clip_planes": data.draw(st.sampled_from([(), [(tuple(vol.bounds.mean(0)),
                                                        (1.0, -0.5, 0.25))]])),
        "workers": 1,
    }
    plain = raycast(vol, tf, cam, empty_space_skipping=False, **options)
    skipped = raycast(vol, tf, cam, empty_space_skipping=True, **options)
    assert np.array_equal(plain, skipped), (
        f"{int((plain != skipped).any(-1).sum())} pixels differ, by up to "
        f"{float(np.abs(plain - skipped).max()):.3g}")


@settings(max_examples=60, deadline=None,  # culling often moves an extreme: filtered
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(sparse_volumes(), st.data())
def test_a_culled_volume_with_skipping_renders_as_the_full_one_marched(vol, data):
    """Both kinds of empty-space skipping at once: culling.cull (voxels whose neighbourhood
    the TF hides set to the background, for Cycles) and the caster's block skipping."""
    # The caster's σ table spans the values a sample can take (caster.sampling.sample_range: data
    # and background) in lut_size − 1 = 4095 entries; culling leaves one Cycles table cell
    # (1/255 of the TF's range) between the hidden interval and the first visible value. A
    # hidden sample interpolates two zero entries only if the table is as fine as that cell
    # (a TF range of at least 255/4094 of the sampled one), and only if culling left the
    # sampled range as it was (a culled extreme voxel would move the table's entries).
    lo = min(float(vol.array().min()), vol.background)  # the sampled range (the table's)
    hi = max(float(vol.array().max()), vol.background)
    tf = data.draw(sparse_transfer_functions(min_span=max(0.1, (hi - lo) * 255 / 4094)))
    culled = cull(vol, hidden_interval(tf, vol.background))
    assume((min(culled.array().min(), vol.background), max(culled.array().max(),
            vol.background)) == (lo, hi))
    event(f"voxels culled: {culled is not vol}")
    cam = data.draw(scene_cameras(vol.bounds))
    options = {"step": data.draw(st.one_of(st.none(), st.floats(0.05, 1.0))), "workers": 1,
               "early_termination": data.draw(st.sampled_from([None, 0.5, 0.99]))}
    full = raycast(vol, tf, cam, empty_space_skipping=False, **options)
    assert np.array_equal(full, raycast(culled, tf, cam, **options))


def test_skipping_survives_a_step_too_small_for_its_reciprocal():
    """A ray 1e-41 off an axis has a subnormal float32 step along it, whose reciprocal
    overflowed to inf: the skipping arithmetic turned NaN and indexed outside the grid."""
    a = np.zeros((12, 12, 12), np.float32)
    a[8:11, 4:8, 4:8] = 1.0
    vol = volplot.Volume.from_array(a, origin=(0, -5.5, -5.5))
    tf = TransferFunction.from_colormap("gray", vmin=0, vmax=1, unit_distance=1.0,
                                        opacity=("threshold", {"at": 0.5}))
    for projection in ("ORTHO", "PERSP"):
        cam = Camera(position=(-10, 0, 0), target=(0, 1e-41, 0), projection=projection,
                     ortho_scale=12, resolution=(9, 9), lens=30)
        plain = raycast(vol, tf, cam, empty_space_skipping=False, workers=1)
        assert plain[..., 3].max() > 0.5
        assert np.array_equal(plain, raycast(vol, tf, cam, workers=1))
