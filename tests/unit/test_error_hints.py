"""Error messages name the refused part, its real column and the fix (user review findings)."""

import re

import numpy as np
import pytest

import volplot
from volplot import data_summary as ds
from volplot.errors import ExpressionError, VolplotError
from volplot.expression import compile_expression

pytestmark = pytest.mark.unit

BOUNDS, SHAPE = ((-1, 1),) * 3, (8, 8, 8)


def test_caret_names_the_operator_its_column_the_whole_text_and_the_power_operator():
    with pytest.raises(ExpressionError) as info:
        volplot.Volume.from_expression("x^2 + y^2", BOUNDS, SHAPE)
    message = str(info.value)
    assert message.startswith("operator '^' at column 2 of 'x^2 + y^2' is not allowed")
    assert "use ** for powers (x**2)" in message and "'^' is XOR in Python" in message
    assert "'x^2 + y'" not in message and "\n" not in message


@pytest.mark.parametrize(("text", "symbol", "column"), [
    ("x & y", "&", 3), ("x | 2", "|", 3), ("x @ y", "@", 3), ("x << 2", "<<", 3),
    ("x >> 1", ">>", 3), ("1 + x  <<  2", "<<", 8), ("(x) @ (y)", "@", 5),
])
def test_other_bit_and_matrix_operators_are_refused_at_their_own_column(text, symbol, column):
    pattern = (rf"^operator '{re.escape(symbol)}' at column {column} of {re.escape(repr(text))}"
               r" is not allowed; bit and matrix operators are refused")
    with pytest.raises(ExpressionError, match=pattern):
        compile_expression(text)


def test_tilde_on_a_number_says_bit_operators_are_refused():
    with pytest.raises(ExpressionError, match=r"'~x' at column 1 .*bit and matrix operators"):
        compile_expression("~x")


def test_operator_column_skips_comments_and_counts_lines():
    with pytest.raises(ExpressionError, match=r"operator '\^' at line 2, column 2 of "):
        compile_expression("(x # ^ not this one\n ^ 2)")


def test_xor_of_comparisons_suggests_not_equal():
    with pytest.raises(ExpressionError, match=r"column 9 .*\(x > 0\) != \(y > 0\)"):
        compile_expression("(x > 0) ^ (y > 0)")


def test_expression_ending_after_an_operator_names_the_column():
    with pytest.raises(ExpressionError) as info:
        volplot.Volume.from_expression("x**", BOUNDS, SHAPE)
    assert str(info.value) == (
        "syntax error at column 4 of 'x**': the expression ends after an operator ('**')")


@pytest.mark.parametrize(("text", "pattern"), [
    ("x + * y", r"^syntax error at column 5 of 'x \+ \* y': unexpected '\*'$"),
    ("x = 1", r"^syntax error at column 3 of 'x = 1': unexpected '='; to compare, use ==$"),
    ("x y", r"^syntax error at column 3 of 'x y': unexpected 'y'; is an operator missing"),
    ("x +", r"^syntax error at column 4 of 'x \+': the expression ends after an operator"),
    ("sin(x,", r"^syntax error at column 4 of 'sin\(x,': '\(' was never closed$"),
    ("(x +\n)", r"^syntax error at line 2, column 1 of '\(x \+\\n\)': unexpected '\)'$"),
    ("x\0", r"^syntax error at column 2 of .*null bytes"),
])
def test_syntax_errors_name_a_column_on_one_line(text, pattern):
    with pytest.raises(ExpressionError, match=pattern) as info:
        compile_expression(text)
    assert "\n" not in str(info.value)


def test_long_expressions_are_quoted_around_the_error():
    text = "x + " * 40 + "x ^ 2" + " + y" * 30
    with pytest.raises(ExpressionError, match=r"operator '\^' at column 163 of '\.\.\..*x \^ 2"):
        compile_expression(text)


def test_percentile_out_of_range_names_the_argument_and_a_data_value_alternative():
    a = np.random.default_rng(0).random((8, 8, 8)).astype(np.float32)
    pattern = (r"^opacity_from='150%': a percentile must be within 0 … 100.*"
               r"data value.*opacity_from=0\.3")
    with pytest.raises(VolplotError, match=pattern):
        volplot.plot(a, opacity_from="150%")


@pytest.mark.parametrize("spec", ["150%", "p-5", "-1%"])
def test_threshold_refuses_before_summarizing(spec, monkeypatch):
    def boom(*args, **kwargs):
        raise AssertionError("summarized")

    monkeypatch.setattr(ds, "summarize", boom)
    with pytest.raises(VolplotError, match=rf"^opacity_from={re.escape(repr(spec))}: "):
        ds.threshold(None, spec)
