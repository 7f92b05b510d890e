"""OpenSim's inverse-dynamics preprocessing of coordinates, step by step (``--osim`` measured mode).

What ``InverseDynamicsTool::run`` (OpenSim 4.x) does to the coordinate file before it solves,
read from its source (``Tools/InverseDynamicsTool.cpp``, ``Common/Storage.cpp``,
``Common/Signal.cpp``, ``Common/GCVSplineSet.cpp``), and how it is done here:

1. ``Storage::pad(size / 2)``: prepend and append ``n // 2`` samples by odd reflection about the
   end values (``2 y_0 - y_k``; time too). Here: ``numpy.pad(mode="reflect", reflect_type="odd")``.
2. ``lowpassIIR`` first checks the sampling: if the smallest interval is below the mean one by
   more than machine epsilon (it is, for any file whose times are printed with 8 digits), it
   resamples the padded data at that smallest interval, from the first padded time on, with its
   quintic GCV spline (step 3's spline). Done here the same way.
3. ``Signal::LowpassIIR``: a 3rd-order Butterworth low-pass designed by the bilinear transform
   with frequency prewarping (``scipy.signal.butter(3, fc, fs=fs)`` gives the same coefficients),
   run forward, reversed, run again, reversed. OpenSim starts each pass by copying the first
   three samples and running the recursion from the fourth; here that is
   ``scipy.signal.lfilter`` with the initial state ``lfiltic`` makes from those three samples.
4. ``GCVSplineSet(5, storage)``: Woltring's GCVSPL quintic spline with zero error variance, i.e.
   the interpolating natural quintic spline (knots at the samples; 3rd and 4th derivatives zero
   at both ends), which is ``scipy.interpolate.make_interp_spline(k=5)`` with those end conditions.
   Its value, first and second derivative are the coordinates, speeds and accelerations.

OpenSim evaluates at the resampled grid's times; lepes evaluates the same spline at the file's own
times (they differ by the grid's drift, at most 1.5e-6 s for the bundled trial).
The ground reaction forces are not filtered: OpenSim interpolates each column with a cubic GCV
spline of zero error variance, the natural cubic interpolating spline (:func:`natural_cubic`).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import BSpline, make_interp_spline

from ..core.errors import InputError

EPS = np.finfo(float).eps  # SimTK::Eps, the uniformity test of Storage::lowpassIIR


def natural_quintic(t: np.ndarray, y: np.ndarray) -> BSpline:
    """The interpolating natural quintic spline of ``y`` (N, ...) over ``t`` (N,) (GCVSPL, variance 0)."""
    y = np.asarray(y, dtype=float)
    zero = np.zeros(y.shape[1:])
    ends = [(3, zero), (4, zero)]  # GCVSPL's natural end conditions for half-order m = 3: f''' = f'''' = 0
    # scipy's stubs know bc_type's strings and numbers, not its documented (order, value) lists
    return make_interp_spline(t, y, k=5, bc_type=(ends, ends), axis=0)  # type: ignore[arg-type]


def natural_cubic(t: np.ndarray, y: np.ndarray) -> BSpline:
    """The interpolating natural cubic spline (OpenSim's ExternalForce data: GCVSpline degree 3, variance 0)."""
    return make_interp_spline(t, y, k=3, bc_type="natural", axis=0)


def opensim_iir(y: np.ndarray, dt: float, cutoff_hz: float) -> np.ndarray:
    """``Signal::LowpassIIR``: 3rd-order Butterworth forward and backward, OpenSim's start-up.

    Args:
        y: Samples (N, m), uniform at ``dt`` [s].
        dt: Sampling interval [s].
        cutoff_hz: Cut-off [Hz]; OpenSim lowers it to 0.49 fs when it is at or above fs / 2.
    """
    fs = 1.0 / dt
    fc = min(cutoff_hz, 0.49 * fs) if cutoff_hz >= 0.5 * fs else cutoff_hz
    # scipy.signal (with the scipy.stats it pulls in) takes 0.4-0.8 s to import, and lepes gait needs only
    # this module's splines (gait.mot's supersampling): imported where the filter runs
    from scipy.signal import butter, lfilter, lfiltic

    b, a = butter(3, fc, btype="low", fs=fs)

    def one_pass(x: np.ndarray) -> np.ndarray:
        out = np.empty_like(x)
        out[:3] = x[:3]  # OpenSim copies the first samples and starts the recursion at the fourth
        for j in range(x.shape[1]):
            zi = lfiltic(b, a, y=x[2::-1, j], x=x[2::-1, j])
            out[3:, j] = lfilter(b, a, x[3:, j], zi=zi)[0]
        return out

    return one_pass(one_pass(y)[::-1])[::-1]


def opensim_coordinates(t: np.ndarray, y: np.ndarray, cutoff_hz: float | None, *, what: str = "coordinates") -> BSpline:
    """The spline OpenSim's inverse dynamics differentiates, for coordinates ``y`` (N, m) at times ``t``.

    Args:
        t: Sample times (N,) [s], strictly increasing, (nearly) uniform.
        y: Coordinates (N, m) in the file's units (filtering is linear: degrees or radians alike).
        cutoff_hz: Low-pass cut-off [Hz]; None: no filtering (OpenSim's ``lowpass_cutoff_frequency`` -1).
        what: Name for error messages.

    Returns:
        A quintic BSpline: ``s(t)``, ``s.derivative(1)(t)``, ``s.derivative(2)(t)``.

    Raises:
        InputError: fewer than 6 samples, or a cut-off that is not positive.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float).reshape(len(t), -1)
    if len(t) < 6:
        raise InputError(f"{what}: {len(t)} samples are too few (a quintic spline needs 6)")
    if cutoff_hz is None:
        return natural_quintic(t, y)
    if not cutoff_hz > 0:
        raise InputError(f"{what}: cut-off {cutoff_hz!r} Hz must be positive")
    pad = len(t) // 2
    tp = np.pad(t, pad, mode="reflect", reflect_type="odd")
    yp = np.pad(y, ((pad, pad), (0, 0)), mode="reflect", reflect_type="odd")
    dt = float(np.diff(tp).min())
    if (tp[-1] - tp[0]) / (len(tp) - 1) - dt > EPS:  # Storage::resample(dtmin, 5)
        grid = _grid(tp[0], tp[-1], dt)
        yp, tp = natural_quintic(tp, yp)(grid), grid
    return natural_quintic(tp, opensim_iir(yp, dt, cutoff_hz))


def _grid(t0: float, t1: float, dt: float) -> np.ndarray:
    """GCVSplineSet::constructStorage's times: ``x = t0; x <= t1; x += dt`` (accumulated in floating point)."""
    out = [t0]
    x = t0
    while True:
        x += dt
        if x > t1:
            break
        out.append(x)
    return np.array(out)
