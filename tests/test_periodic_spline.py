"""The periodic quintic solved once for all columns, against scipy's own periodic spline."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import make_interp_spline

from lepes_dyn.motion.derivatives import differentiate
from lepes_dyn.motion.periodic_spline import MIN_PERIOD, periodic_knots, periodic_quintic


def _cycle(rng, n: int, cols: int, jitter: float = 0.5):
    """Uneven samples of one period (x[-1] closes it) of smooth periodic signals plus noise."""
    x = np.concatenate([[0.0], np.cumsum(1e-3 * (1 + jitter * rng.random(n - 1)))])
    phase = 2 * np.pi * x[:, None] / x[-1] * np.arange(1, cols + 1)
    y = np.sin(phase) + 0.3 * np.cos(3 * phase) + 0.01 * rng.standard_normal((n, cols))
    y[-1] = y[0]
    return x, y


@pytest.mark.parametrize("n", [MIN_PERIOD + 1, MIN_PERIOD + 2, 37, 500, 20_001])
def test_is_scipys_periodic_spline_and_its_derivatives(rng, n):
    x, y = _cycle(rng, n, 4)
    ref = make_interp_spline(x, y, k=5, bc_type="periodic", axis=0)
    got = periodic_quintic(x, y)
    assert np.array_equal(got.t, ref.t)  # the same knots on the circle
    xs = np.concatenate([x, x[:-1] + 0.37 * np.diff(x)])  # at the samples and between them
    for d in range(4):
        want = ref.derivative(d)(xs)
        err = np.abs(got.derivative(d)(xs) - want).max() / np.abs(want).max()
        assert err < 1e-12, (d, err)  # observed 1e-16 to 4e-15
    assert np.abs(got(x) - y).max() < 1e-13  # it interpolates
    assert np.abs(got(x[-1] + 0.25) - got(x[0] + 0.25)).max() < 1e-12  # and repeats


def test_knots_are_scipys():
    x = np.array([0.0, 0.1, 0.25, 0.3, 0.5, 0.55, 0.7, 1.0])
    ref = make_interp_spline(x, np.sin(2 * np.pi * x), k=5, bc_type="periodic")
    assert np.array_equal(periodic_knots(x), ref.t)


def test_too_few_samples_is_refused(rng):
    x, y = _cycle(rng, MIN_PERIOD, 1)
    with pytest.raises(ValueError, match="samples per period"):
        periodic_quintic(x, y)


@pytest.mark.parametrize("n", [8, MIN_PERIOD, MIN_PERIOD + 1, 400])
def test_differentiate_periodic_agrees_with_scipy_per_column(rng, n):
    """Either side of MIN_PERIOD (scipy's solve below it, one solve for all columns from it)."""
    x, y = _cycle(rng, n, 3, jitter=0.0)
    open_x, open_y = x[:-1], y[:-1]  # uniform, the period's end left out
    d = differentiate(open_x, open_y, periodic=True)
    for j in range(3):
        ref = make_interp_spline(x, y[:, j], k=5, bc_type="periodic")
        for got, k in ((d.y, 0), (d.yd, 1), (d.ydd, 2)):
            want = ref.derivative(k)(open_x)
            assert np.abs(got[:, j] - want).max() <= 1e-12 * np.abs(want).max()
