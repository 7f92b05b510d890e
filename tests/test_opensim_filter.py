"""OpenSim's coordinate preprocessing (lepes_dyn.motion.opensim_filter) against straight ports of its C++ loops."""

from __future__ import annotations

import math

import numpy as np
import pytest
from oracle_helpers import DATA

from lepes_dyn.core.errors import InputError
from lepes_dyn.io.opensim import read_storage
from lepes_dyn.motion.opensim_filter import _grid, natural_quintic, opensim_coordinates, opensim_iir


def _lowpass_iir_port(T: float, fc: float, sig: np.ndarray) -> np.ndarray:
    """Signal::LowpassIIR of OpenSim 4 (Common/Signal.cpp), line by line."""
    wc = 2 * math.pi * fc
    wa = math.tan(wc * T / 2.0)
    wa2, wa3 = wa * wa, wa * wa * wa
    denom = (wa + 1) * (wa * wa + wa + 1.0)
    a = [wa3 / denom, 3 * wa3 / denom, 3 * wa3 / denom, wa3 / denom]
    b = [1, (3 * wa3 + 2 * wa2 - 2 * wa - 3) / denom, (3 * wa3 - 2 * wa2 - 2 * wa + 3) / denom]
    b.append((wa - 1) * (wa2 - wa + 1) / denom)
    n = len(sig)

    def run(x):
        f = np.array(x[:4].tolist() + [0.0] * (n - 4))
        for i in range(3, n):
            f[i] = a[0] * x[i] + a[1] * x[i - 1] + a[2] * x[i - 2] + a[3] * x[i - 3]
            f[i] -= b[1] * f[i - 1] + b[2] * f[i - 2] + b[3] * f[i - 3]
        return f

    return run(run(sig)[::-1])[::-1]


def _pad_port(pad: int, s: np.ndarray) -> np.ndarray:
    """Signal::Pad: prepend and append by reflecting and negating about the end values."""
    n = len(s)
    pre = [2.0 * s[0] - s[pad - i] for i in range(pad)]
    post = [2.0 * s[n - 1] - s[n - 2 - i] for i in range(pad)]
    return np.array(pre + list(s) + post)


def test_iir_is_opensims_recursion(rng):
    y = np.cumsum(rng.normal(size=(300, 2)), axis=0)
    for fc in (6.0, 1.5, 20.0):
        ours = opensim_iir(y, 1 / 60.0, fc)
        for j in range(2):
            np.testing.assert_allclose(ours[:, j], _lowpass_iir_port(1 / 60.0, fc, y[:, j]), atol=1e-10)


def test_pad_is_opensims(rng):
    s = rng.normal(size=151)
    np.testing.assert_array_equal(np.pad(s, 75, mode="reflect", reflect_type="odd"), _pad_port(75, s))


def test_grid_is_opensims_resampled_times():
    """The padded, resampled grid of the bundled trial hits OpenSim's own output times."""
    st = read_storage(DATA / "subject01_walk_IK.mot")
    t = st.column("time")
    tp = np.pad(t, len(t) // 2, mode="reflect", reflect_type="odd")
    grid = _grid(tp[0], tp[-1], float(np.diff(tp).min()))
    ref = read_storage(DATA / "subject01_walk_id_opensim.sto").column("time")
    k = int(np.argmin(np.abs(grid - ref[0])))
    np.testing.assert_allclose(grid[k : k + len(ref)], ref, atol=5e-9)  # the .sto prints 8 decimals


def test_natural_quintic_interpolates_with_natural_ends(rng):
    t = np.sort(rng.uniform(0, 2, 20))
    y = rng.normal(size=(20, 3))
    s = natural_quintic(t, y)
    np.testing.assert_allclose(s(t), y, atol=1e-10)
    for k in (3, 4):
        np.testing.assert_allclose(s.derivative(k)(t[[0, -1]]), 0.0, atol=1e-6 * np.abs(s.derivative(k)(t)).max())
    q = 0.3 * t**2 - t + 2.0  # a quadratic has zero third and fourth derivatives: reproduced exactly
    sq = natural_quintic(t, q)
    tt = np.linspace(t[0], t[-1], 50)
    np.testing.assert_allclose(sq.derivative(2)(tt), 0.6, atol=1e-8)


def test_unfiltered_and_bad_cutoff():
    t = np.linspace(0, 1, 30)
    y = np.sin(3 * t)[:, None]
    np.testing.assert_allclose(opensim_coordinates(t, y, None)(t), y, atol=1e-12)
    with pytest.raises(InputError, match=r"cut-off -1\.0 Hz must be positive"):
        opensim_coordinates(t, y, -1.0)
    with pytest.raises(InputError, match="5 samples are too few"):
        opensim_coordinates(t[:5], y[:5], 6.0)


def test_the_splines_do_not_import_scipy_signal():
    """lepes gait supersamples gait.mot with natural_quintic; scipy.signal (0.4-0.8 s of imports, with the
    scipy.stats it pulls in) is only for the filter, so the gait pipeline's modules must not load it."""
    import subprocess
    import sys

    code = (
        "import sys, numpy as np\n"
        "import lepes_cli.gait, lepes_dyn.pipelines.gait.write, lepes_dyn.pipelines.id.human\n"
        "from lepes_dyn.motion.opensim_filter import natural_quintic\n"
        "t = np.linspace(0.0, 1.0, 12)\n"
        "natural_quintic(t, np.sin(t))(0.5)\n"
        "assert 'scipy.signal' not in sys.modules, 'scipy.signal was imported'\n"
        "from lepes_dyn.motion.opensim_filter import opensim_iir\n"
        "opensim_iir(np.ones((8, 1)), 0.01, 6.0)\n"
        "assert 'scipy.signal' in sys.modules\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
