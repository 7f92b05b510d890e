"""The collocation mesh of one stride: phase-wise intervals with knots on the contact events.

The stride [0, 1) (cycle fractions, the right heel strike at 0) is cut at every event of the
schedule (:meth:`lepes_dyn.motion.schedule.Schedule.segments`), so each contact event sits exactly
on a knot, never rounded to a grid. ``N`` intervals are shared out over the segments in proportion
to their durations (at least one each; largest remainders), uniformly inside each segment. Knot k
starts interval k; knot N is knot 0 one stride on.

A knot belongs to the interval before it and the one after; its contact rows come from both
(on an event knot, the union of the two phases: a landing or lifting point is on the ground there):

- a foot's heel point is in contact in ``heel`` and ``flat``, its toe point in ``flat`` and ``toe``
  (:mod:`lepes_dyn.motion.schedule`);
- velocity rows at every knot where a point is on the ground: ``J_c v = 0`` (x, z). With a foot's
  heel and toe both down its toe x row is implied by the others (one rigid body, three planar
  degrees of freedom) and left out, so that the rows stay independent;
- a height row z = 0 at the knot where a point's contact starts (touch-down). From there on the
  position is carried by the velocity rows through the collocation (index reduction): what it
  drifts between and at the knots is the scheme's error, reported (0.1-0.3 mm at 50 nodes on the
  defaults, up to 2 mm at 70 steps/min with a wearer: docs/gait.md, Limitations);
- the acceleration level ``J_c a + Jdot_c v = 0`` is not imposed; it can be penalised
  (:class:`~lepes_dyn.gait.optimal.options.Weights` ``contact_acc``, 0 by default, so that only the
  smoothness terms damp the alternating mode these rows leave free). Imposed at every knot together
  with the velocity rows it over-determined the cubic (the 75 kg wearer's tracking error rose from
  2.7 to 11 degrees, its hip peak 6-fold); imposed instead of them, the points crept at up to
  24 mm/s (measured);
- a point is unloaded (force 0) at the knot where its contact starts and where it ends, so that
  its load rises from zero at touch-down and returns to zero at lift-off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.conventions import SIDES
from ...motion.phases import Phase
from ...motion.schedule import Schedule

RAMP = 0.4  # [swing fraction] the clearance ramps up over the first and down over the last RAMP of a swing


def clearance_profile(sigma: np.ndarray, clearance: float) -> np.ndarray:
    """Least height of a swing foot's heel and toe at swing fraction sigma [m]: ``clearance`` over 40-60 %.

    The ramps are smoothsteps (``3 x^2 - 2 x^3``), flat at both ends, so that the bound never asks a landing foot
    to be higher than a human's: a linear ramp (the former one, over 20 % of the swing) held the heel 6.5 mm up at
    87 % of the swing where the measured stride's is 2.5 mm, and the optimiser then dropped the foot at
    0.6 m/s over the last 2 % of the stride and stopped it dead at the heel strike, a load transient that
    sharpened with every refinement of the mesh (measured)."""
    x = np.clip(np.minimum(sigma, 1.0 - sigma) / RAMP, 0.0, 1.0)
    height: np.ndarray = clearance * x * x * (3.0 - 2.0 * x)
    return height


GRADING = 0.5
"""Share of cosine spacing in each phase's knots (0: uniform): finer intervals next to the contact events,
where the feet land and push off and the collocation's error per interval is largest."""


def allocate(durations: np.ndarray, n: int) -> np.ndarray:
    """Intervals per segment: ``n`` in all, in proportion to ``durations`` (fractions), at least one each."""
    d = np.asarray(durations, dtype=float)
    if n < len(d):
        raise ValueError(f"{n} intervals cannot cover {len(d)} contact phases")
    count = np.maximum(1, np.floor(d * n).astype(int))
    while count.sum() > n:  # the minimum of one took some: give back where the share is most exceeded
        count[np.argmax(np.where(count > 1, count - d * n, -np.inf))] -= 1
    while count.sum() < n:
        count[np.argmax(d * n - count)] += 1
    out: np.ndarray = count
    return out


def contact_points(phase: Phase | None) -> np.ndarray:
    """(4,) points in contact in ``phase`` (order l_heel, l_toe, r_heel, r_toe)."""
    out = np.zeros(4, dtype=bool)
    if phase is None:
        return out
    for i, side in enumerate(SIDES):
        st = phase.state(side)
        out[2 * i], out[2 * i + 1] = st in ("heel", "flat"), st in ("flat", "toe")
    return out


def _drop_implied_toe_x(rows: np.ndarray, down: np.ndarray) -> np.ndarray:
    """(M, 8) x/z rows with each foot's toe x row removed where both its points are ``down`` (M, 4)."""
    rows = rows.copy()
    for i in range(2):
        rows[:, 2 * (2 * i + 1)] &= ~(down[:, 2 * i] & down[:, 2 * i + 1])
    return rows


@dataclass(frozen=True)
class Mesh:
    """The knots and their contact constraints.

    Attributes:
        n: Number of intervals (= knots) N. schedule: The contact schedule.
        knots: (N + 1,) knot times as cycle fractions (0 ... 1).
        interval_phase: The phase of each interval (None: both feet in the air).
        phases: (N,) the phase of each knot (a knot on an event: the phase it starts).
        active: (N, 4) point on the ground at the knot (order of
            :data:`lepes_dyn.gait.optimal.dynamics.POINTS`: l_heel, l_toe, r_heel, r_toe).
        vel: (N, 8) velocity rows (x, z per point) at the knots (and the rows of the acceleration penalty).
        start_z: (N, 4) touch-down knots (height rows). unloaded: (N, 4) points on the ground with zero force.
        lowest: (N, 4) least height of each point not on the ground [m] (0, or the swing profile).
        swing_frac: (N, 2) fraction of its swing per foot (NaN off swing).
        weights: (N,) trapezoidal weights of the knots as cycle fractions (sum 1).
    """

    n: int
    schedule: Schedule
    knots: np.ndarray
    interval_phase: list[Phase | None]
    phases: list[Phase]
    active: np.ndarray
    vel: np.ndarray
    start_z: np.ndarray
    unloaded: np.ndarray
    lowest: np.ndarray
    swing_frac: np.ndarray
    weights: np.ndarray

    @property
    def s(self) -> np.ndarray:
        """(N,) cycle fraction of each knot."""
        return self.knots[:-1]

    @property
    def h(self) -> np.ndarray:
        """(N,) interval lengths as cycle fractions."""
        return np.diff(self.knots)

    @property
    def loaded(self) -> np.ndarray:
        """(N, 4) points whose force is free (>= 0): on the ground and not at touch-down or lift-off."""
        loaded: np.ndarray = self.active & ~self.unloaded
        return loaded

    def interval_of(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(interval index, local fraction in [0, 1]) of cycle fractions s in [0, 1)."""
        s = np.asarray(s, dtype=float)
        k = np.clip(np.searchsorted(self.knots, s, side="right") - 1, 0, self.n - 1)
        return k, (s - self.knots[k]) / self.h[k]


def build_mesh(schedule: Schedule, n: int, clearance: float) -> Mesh:
    """The :class:`Mesh` of ``n`` intervals over one stride of ``schedule``."""
    segs = schedule.segments()
    count = allocate(np.array([e - s for s, e, _ in segs]), n)
    knots: list[float] = []
    phase_of: list[Phase | None] = []
    for (start, end, phase), c in zip(segs, count, strict=True):
        u = np.arange(c) / c
        knots.extend(start + (end - start) * ((1.0 - GRADING) * u + GRADING * 0.5 * (1.0 - np.cos(np.pi * u))))
        phase_of.extend([phase] * c)
    knot_s = np.array([*knots, 1.0])
    on = np.array([contact_points(p) for p in phase_of])  # (N, 4) per interval
    prev = np.roll(on, 1, axis=0)  # the interval before each knot (knot 0: the last one, a stride earlier)
    active = on | prev
    vel = _drop_implied_toe_x(np.repeat(active, 2, axis=1), active)
    start_z = on & ~prev
    unloaded = on ^ prev  # touch-down (on, not before) and lift-off (before, not on)
    s = knot_s[:-1]
    swing_frac = np.full((n, 2), np.nan)
    lowest = np.zeros((n, 4))
    for i, side in enumerate(SIDES):
        ev = schedule.foot(side)
        span = (ev.heel_strike - ev.toe_off) % 1.0
        sw = ~active[:, 2 * i] & ~active[:, 2 * i + 1]
        swing_frac[sw, i] = np.clip(((s[sw] - ev.toe_off) % 1.0) / span, 0.0, 1.0)
        lowest[sw, 2 * i] = lowest[sw, 2 * i + 1] = clearance_profile(swing_frac[sw, i], clearance)
    h = np.diff(knot_s)
    weights = 0.5 * (h + np.roll(h, 1))
    phases = [p if p is not None else Phase("swing", "swing") for p in phase_of]
    return Mesh(n, schedule, knot_s, phase_of, phases, active, vel, start_z, unloaded, lowest, swing_frac, weights)
