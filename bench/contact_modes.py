"""The optimal gait's stance contact points at the knots (issue 22): height and vertical acceleration.

    python bench/contact_modes.py [CADENCE,PAYLOAD,WEARER,NODES ...]   (default: 97.2,0,0,50)

For each scenario (steps/min, kg, kg, intervals) the OCP is solved as ``lepes gait`` solves it
(``solve_ocp`` with the default options) and, for every contact point on the ground, the knots of its
contact are read: the least height [mm] (``report.py`` flags a knot ``check:ground`` below -1 mm), the
largest |z''| of the point [m/s^2] (``J_c a + Jdot_c v``, penalised, not imposed), the share of
consecutive knots where z'' changes sign, and the largest mean of two neighbours' z''. A sign change at
nearly every knot with small neighbour means is the alternating mode the velocity-only stance rows leave
free (docs/gait.md, Limitations): on an interval with zero contact velocity at both knots the cubic gives
z''_{k+1} = -z''_k and moves the height by h^2 z''_k / 6.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

POINTS = ("l_heel", "l_toe", "r_heel", "r_toe")


def contact_modes(cadence: float, payload: float, wearer: float, nodes: int) -> tuple[str, list[dict[str, float]]]:
    """(IPOPT status, one dict per contact point) for one scenario; see the module docstring."""
    from lepes_dyn.gait.cycle import GaitOptions
    from lepes_dyn.gait.optimal.dynamics import build_dynamics
    from lepes_dyn.gait.optimal.options import OCPOptions
    from lepes_dyn.gait.optimal.report import point_states
    from lepes_dyn.gait.optimal.solve import solve_ocp
    from lepes_dyn.model.build import build_model
    from lepes_dyn.model.params import Params

    lm = build_model(Params.default().replace({"payload_mass": payload, "wearer_mass": wearer}))
    sol, _ = solve_ocp(lm, GaitOptions(stride_time=120.0 / cadence), OCPOptions(nodes=nodes))
    dyn = build_dynamics(lm.model, None)  # the points' kinematics only: the trunk does not enter
    pos, _ = point_states(dyn, sol)
    acc = np.array(dyn.point_acc.map(len(sol.t))(sol.q.T, sol.v.T, sol.a.T)).T  # (N, 8): x, z per point
    rows = []
    for i, name in enumerate(POINTS):
        on = np.flatnonzero(sol.active[:, i])
        z, az = pos[on, 2 * i + 1], acc[on, 2 * i + 1]
        rows.append({
            "point": name,
            "z_min_mm": 1e3 * float(np.min(z)),
            "az_max": float(np.max(np.abs(az))),
            "sign_changes_pct": 100.0 * float(np.mean(np.sign(az[1:]) != np.sign(az[:-1]))),
            "neighbour_mean_max": float(np.max(np.abs(0.5 * (az[1:] + az[:-1])))),
        })  # fmt: skip
    return str(sol.status), rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", default=["97.2,0,0,50"], help="CADENCE,PAYLOAD,WEARER,NODES")
    args = ap.parse_args()
    print("| cadence, payload, wearer, N | IPOPT | point | least height [mm] | max abs z'' [m/s^2] | "
          "z'' sign changes | max neighbour mean [m/s^2] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for text in args.scenarios:
        cadence, payload, wearer, nodes = text.split(",")
        status, rows = contact_modes(float(cadence), float(payload), float(wearer), int(nodes))
        for r in rows:
            print(f"| {text} | {status} | {r['point']} | {r['z_min_mm']:.2f} | {r['az_max']:.2f} | "
                  f"{r['sign_changes_pct']:.0f} % | {r['neighbour_mean_max']:.2f} |", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
