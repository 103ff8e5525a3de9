"""volplot.gridfunc: slabbed, threaded evaluation equals a meshgrid evaluation."""

import numpy as np
import pytest

from volplot.errors import VolplotError, VolumeError
from volplot.expression import compile_expression
from volplot.gridfunc import evaluate_into, evaluate_on_grid, grid_axes

pytestmark = pytest.mark.unit

SHAPE = (17, 31, 45)
BOUNDS = ((-1.0, 2.0), (0.0, 0.5), (-10.0, 10.0))


def f(x, y, z):
    return np.sin(x) * y - z * z / 7 + x * y * z


def meshgrid_values(func, dtype=np.float32):
    x, y, z = np.meshgrid(*grid_axes(BOUNDS, SHAPE, dtype), indexing="ij")
    return func(x, y, z)


def test_grid_axes_are_point_samples_including_both_ends():
    ax, ay, az = grid_axes(((0, 1), (-2, 2), (3, 7)), (5, 3, 1))
    assert ax.dtype == np.float32
    np.testing.assert_array_equal(ax, [0, 0.25, 0.5, 0.75, 1])
    np.testing.assert_array_equal(ay, [-2, 0, 2])
    np.testing.assert_array_equal(az, [3])
    ax, _, _ = grid_axes(BOUNDS, SHAPE, dtype=np.float64)
    np.testing.assert_allclose(ax, -1 + np.arange(17) * 3 / 16, rtol=0, atol=1e-15)


def test_matches_meshgrid_exactly_for_odd_shapes_and_anisotropic_bounds():
    values = evaluate_on_grid(f, BOUNDS, SHAPE, slab_bytes=4096)
    assert values.shape == SHAPE and values.dtype == np.float32
    np.testing.assert_array_equal(values, meshgrid_values(f))


def test_compiled_expression_matches_meshgrid():
    text = "x**2 + y**2 + z**2 - x**4 - y**4 - z**4"
    values = evaluate_on_grid(compile_expression(text), BOUNDS, SHAPE)
    expected = meshgrid_values(lambda x, y, z: x**2 + y**2 + z**2 - x**4 - y**4 - z**4)
    np.testing.assert_allclose(values, expected, rtol=1e-6, atol=1e-6 * np.abs(expected).max())


def test_threads_and_slab_sizes_give_identical_results():
    one = evaluate_on_grid(f, BOUNDS, SHAPE, threads=1)
    for threads, slab_bytes in ((2, 4096), (2, 1), (3, 1 << 30), (8, 31 * 45 * 4 * 3)):
        np.testing.assert_array_equal(
            evaluate_on_grid(f, BOUNDS, SHAPE, threads=threads, slab_bytes=slab_bytes), one)


def test_scalar_and_smaller_results_are_broadcast():
    np.testing.assert_array_equal(evaluate_on_grid(lambda x, y, z: 3.5, BOUNDS, SHAPE),
                                  np.full(SHAPE, 3.5, np.float32))
    values = evaluate_on_grid(lambda x, y, z: 2 * y, BOUNDS, SHAPE, slab_bytes=1)
    np.testing.assert_array_equal(values, meshgrid_values(lambda x, y, z: 2 * y))
    positive = evaluate_on_grid(lambda x, y, z: x > 0, BOUNDS, (3, 1, 1))
    assert positive.ravel().tolist() == [0, 1, 1]


def test_dtype_float64():
    values = evaluate_on_grid(f, BOUNDS, SHAPE, dtype=np.float64)
    assert values.dtype == np.float64
    np.testing.assert_array_equal(values, meshgrid_values(f, np.float64))


def test_single_sample_axes_sit_at_the_lower_bound():
    values = evaluate_on_grid(lambda x, y, z: x + 10 * y + 100 * z, ((2, 2), (3, 9), (1, 0)),
                              (1, 1, 1))
    assert values.tolist() == [[[132.0]]]


@pytest.mark.parametrize(("func", "fragment"), [
    (lambda x, y, z: np.zeros(5), "shape (5,)"),
    (lambda x, y, z: np.zeros((2, 31, 45)), "(2, 31, 45)"),
    (lambda x, y, z: x + 1j * y + z, "complex"),
    (lambda x, y, z: None, "None"),
    (lambda x, y, z: "abc", "str"),
    (lambda x, y, z: [x, y, z], "list"),
    (lambda x, y, z: np.array([x, y, z], dtype=object), "object"),
])
def test_wrong_results_are_refused(func, fragment):
    with pytest.raises(VolplotError, match="f\\(x, y, z\\) returned") as info:
        evaluate_on_grid(func, BOUNDS, SHAPE)
    assert fragment in str(info.value) and "broadcastable" in str(info.value)


def test_errors_from_f_are_named_and_coordinates_are_read_only():
    def fails(x, y, z):
        raise KeyError("boom")

    with pytest.raises(VolumeError, match="fails raised KeyError: 'boom'") as err:
        evaluate_on_grid(fails, BOUNDS, SHAPE, threads=2)
    assert isinstance(err.value.__cause__, KeyError)  # the user's traceback is kept

    def writes(x, y, z):
        x += 1
        return x

    with pytest.raises(ValueError, match="read-only"):
        evaluate_on_grid(writes, BOUNDS, SHAPE)


@pytest.mark.parametrize(("bounds", "shape", "fragment"), [
    (BOUNDS, (0, 2, 2), "positive integers"),
    (BOUNDS, (2, 2), "positive integers"),
    (BOUNDS, (2.5, 2, 2), "positive integers"),
    (BOUNDS, (True, 2, 2), "positive integers"),
    (BOUNDS, 8, "positive integers"),
    (((0, 1), (0, 1)), SHAPE, "bounds must be"),
    (((0, 1), (0, 1), (0, np.nan)), SHAPE, "finite"),
    (((0, 1), (0, 1), (0, np.inf)), SHAPE, "finite"),
    (((0, 1), (0, 1), ("a", 1)), SHAPE, "bounds must be"),
    (((0, 1), (1, 0), (0, 1)), SHAPE, "y0 < y1"),
    (((0, 0), (0, 1), (0, 1)), SHAPE, "x0 < x1"),
])
def test_bad_bounds_and_shapes_are_refused(bounds, shape, fragment):
    with pytest.raises(VolplotError, match=fragment):
        evaluate_on_grid(f, bounds, shape)


def test_bad_threads_slab_bytes_and_out_are_refused():
    with pytest.raises(VolplotError, match="threads"):
        evaluate_on_grid(f, BOUNDS, SHAPE, threads=0)
    with pytest.raises(VolplotError, match="dtype must be a floating-point"):
        evaluate_on_grid(f, BOUNDS, SHAPE, dtype=np.int16)
    with pytest.raises(VolplotError, match="slab_bytes"):
        evaluate_on_grid(f, BOUNDS, SHAPE, slab_bytes=0)
    with pytest.raises(VolplotError, match="3-D floating-point"):
        evaluate_into(f, np.zeros((2, 2), np.float32), BOUNDS)
    with pytest.raises(VolplotError, match="3-D floating-point"):
        evaluate_into(f, np.zeros(SHAPE, np.int32), BOUNDS)


def test_evaluate_into_fills_and_returns_out():
    out = np.zeros(SHAPE, np.float32)
    assert evaluate_into(f, out, BOUNDS, threads=2, slab_bytes=1) is out
    np.testing.assert_array_equal(out, meshgrid_values(f))
