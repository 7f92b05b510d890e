"""Two-node thermal model of a motor over endlessly repeated cycles (the periodic steady state).

Nodes: the winding (temperature T_w) and the housing (T_h), as maxon's datasheets model them:

    C_w dT_w/dt = P - (T_w - T_h) / R_wh
    C_h dT_h/dt = (T_w - T_h) / R_wh - (T_h - T_a) / R_ha

with the heat capacities from the thermal time constants, C_w = tau_w / R_wh and C_h = tau_h / R_ha
(the datasheet's "motor" time constant taken as the housing node's: an approximation, exact only
when C_w << C_h). The loss is the copper loss at the winding's temperature,
P = R_25 (1 + ALPHA_CU (T_w - 25 °C)) i^2; iron and friction losses are neglected (they are small at
the low speeds of walking, and make the result slightly optimistic).

Each sample's current is held over its weight dt (zero-order hold; the thermal part is integrated
exactly by the matrix exponential, the resistance taken at the sample's start temperature, which
differs by far less than 0.1 K over a step of milliseconds against time constants of tens of
seconds). The periodic state is solved directly: x_0 = (I - M)^-1 d for the cycle's monodromy map
M and offset d, so no cycle-by-cycle warm-up is needed. When M has an eigenvalue >= 1 the
resistance rises faster with temperature than the heat leaves: thermal runaway, reported as inf.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.linalg import expm

ALPHA_CU = 0.0039  # [1/K] temperature coefficient of copper's resistance (maxon uses 0.0039)
T_REF = 25.0  # [°C] temperature of the datasheet's terminal resistance


@dataclass(frozen=True)
class ThermalResult:
    """Winding and housing temperature over one cycle of the periodic steady state.

    Attributes:
        t_winding: (N,) winding temperature at each sample's start [°C] (inf: thermal runaway).
        t_housing: (N,) housing temperature [°C].
        r_hot: (N,) terminal resistance at the winding's temperature [ohm].
    """

    t_winding: np.ndarray
    t_housing: np.ndarray
    r_hot: np.ndarray

    @property
    def max_winding(self) -> float:
        """Hottest winding temperature of the cycle [°C]."""
        return float(np.max(self.t_winding))


def resistance_at(r25: float, temp: np.ndarray | float) -> np.ndarray:
    """Terminal resistance [ohm] at winding temperature ``temp`` [°C] from its 25 °C value [ohm]."""
    r: np.ndarray = r25 * (1.0 + ALPHA_CU * (np.asarray(temp, dtype=float) - T_REF))
    return r


def steady_constant_current(current: float, r25: float, rth_total: float, ambient: float) -> float:
    """Closed-form steady winding temperature [°C] at a constant current [A] (inf: runaway).

    T_w - T_a = R_th R_25 (1 + alpha (T_w - 25)) I^2, solved for T_w; R_th = R_wh + R_ha [K/W].
    """
    k = rth_total * r25 * current**2
    if k * ALPHA_CU >= 1.0:
        return float("inf")
    return (ambient + k * (1.0 - ALPHA_CU * T_REF)) / (1.0 - k * ALPHA_CU)


@lru_cache(maxsize=4096)
def _step_matrices(dt: float, rth_wh: float, rth_ha: float, tau_w: float, tau_h: float) -> tuple[np.ndarray, ...]:
    """Exact zero-order-hold step: x+ = Phi x + g_p P + g_a T_a for x = (T_w, T_h).

    Cached: a selection evaluates one motor with every gearbox on every joint and result, at the same step and
    thermal figures, and the matrix exponential dominated its time; the arrays are read-only for that reason.
    """
    c_w, c_h = tau_w / rth_wh, tau_h / rth_ha
    a = np.array(
        [[-1.0 / (rth_wh * c_w), 1.0 / (rth_wh * c_w)], [1.0 / (rth_wh * c_h), -(1.0 / rth_wh + 1.0 / rth_ha) / c_h]]
    )
    b = np.array([[1.0 / c_w, 0.0], [0.0, 1.0 / (rth_ha * c_h)]])
    big = np.zeros((4, 4))
    big[:2, :2], big[:2, 2:] = a, b
    e = expm(big * dt)
    out = e[:2, :2].copy(), e[:2, 2].copy(), e[:2, 3].copy()
    for x in out:
        x.flags.writeable = False
    return out


def periodic_temperature(
    current: np.ndarray,
    dt: np.ndarray,
    r25: float,
    rth_wh: float,
    rth_ha: float,
    tau_w: float,
    tau_h: float,
    ambient: float,
) -> ThermalResult:
    """Periodic steady state of the two-node model under a current repeated cycle after cycle.

    Args:
        current: (N,) motor current over one cycle [A]. dt: (N,) sample weights [s] (sum: the cycle time).
        r25: Terminal resistance at 25 °C [ohm]. rth_wh, rth_ha: Thermal resistances [K/W].
        tau_w, tau_h: Thermal time constants of winding and motor [s]. ambient: Ambient [°C].
    """
    i2 = np.nan_to_num(np.asarray(current, dtype=float)) ** 2
    dt = np.asarray(dt, dtype=float)
    # x_{k+1} = A_k x_k + c_k with the loss a_k + b_k T_w folded into A_k. A_k and c_k for every sample at
    # once (elementwise, so the same numbers as one sample at a time); the products of A_k in order.
    steps_dt, which = np.unique(dt, return_inverse=True)
    mats = [_step_matrices(round(float(s), 12), rth_wh, rth_ha, tau_w, tau_h) for s in steps_dt]
    shapes = ((2, 2), (2,), (2,))
    phi, g_p, g_a = (np.array([m[j] for m in mats]).reshape(-1, *sh)[which] for j, sh in enumerate(shapes))
    a_k = r25 * i2 * (1.0 - ALPHA_CU * T_REF)
    b_k = r25 * i2 * ALPHA_CU
    big_a = phi + g_p[:, :, None] * np.stack([b_k, np.zeros_like(b_k)], axis=1)[:, None, :]
    c = g_p * a_k[:, None] + g_a * ambient
    steps = list(zip(big_a, c, strict=True))
    m, d = np.eye(2), np.zeros(2)
    for a, ck in steps:
        m, d = a @ m, a @ d + ck
    if np.max(np.abs(np.linalg.eigvals(m))) >= 1.0:
        inf = np.full(len(i2), np.inf)
        return ThermalResult(inf, inf, inf)
    x = np.linalg.solve(np.eye(2) - m, d)
    start = np.empty((len(i2), 2))  # each sample's start (T_w, T_h)
    for k, (a, ck) in enumerate(steps):
        start[k] = x
        x = a @ x + ck
    tw, th = start[:, 0].copy(), start[:, 1].copy()
    return ThermalResult(tw, th, resistance_at(r25, tw))
