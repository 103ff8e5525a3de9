"""The panel's data summary: non-background statistics, percentiles, robust range."""

import json

import numpy as np
import pytest

from volplot import Volume
from volplot import data_summary as ds
from volplot.errors import VolplotError


def brain_like(n=32):
    a = np.zeros((n, n, n), np.float32)  # background 0 around an object
    a[8:24, 8:24, 8:24] = np.random.default_rng(1).uniform(10, 110, (16, 16, 16))
    return a


def test_statistics_leave_the_background_out():
    a = brain_like()
    s = ds.summarize(Volume.from_array(a))
    inside = a[a != 0]
    assert s["min"] == 0.0 and s["max"] == pytest.approx(inside.max())
    assert sum(s["counts"]) == inside.size
    assert ds.percentile(s, 50) == pytest.approx(np.percentile(inside, 50), rel=1e-6)
    assert ds.robust_range(s) == pytest.approx(tuple(np.percentile(inside, [1, 99])), rel=1e-6)
    assert ds.full_range(s) == (0.0, pytest.approx(inside.max()))


def test_large_grids_are_subsampled_and_still_close(monkeypatch):
    monkeypatch.setattr(ds, "MAX_SAMPLES", 5000)
    a = brain_like(48)
    s = ds.summarize(Volume.from_array(a))
    inside = a[a != 0]
    assert sum(s["counts"]) < 6000
    assert ds.percentile(s, 50) == pytest.approx(np.percentile(inside, 50), rel=0.05)


def test_labels_constant_data_and_round_trip():
    lab = Volume.from_array(np.arange(27).reshape(3, 3, 3) % 4, labels=True)
    s = ds.summarize(lab)
    assert s["labels"] == [0, 1, 2, 3]
    assert ds.loads(ds.dumps(s)) == json.loads(json.dumps(s))
    flat = ds.summarize(Volume.from_array(np.full((4, 4, 4), 5.0)))
    assert ds.full_range(flat) == (5.0, 6.0) and ds.robust_range(flat) == (5.0, 6.0)
    with pytest.raises(VolplotError, match="0 … 100"):
        ds.percentile(flat, 120)
