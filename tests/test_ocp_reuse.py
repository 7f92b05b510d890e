"""The reusable NLP (``OCPOptions.reuse``, what sweep cases use): one structure, many cases' numbers.

Checked against independent things: the same case solved with its numbers as constants (the NLP that
``lepes gait`` builds), and the same case solved by a solver built afresh for it. Payloads change only the
pelvis's inertial data, so a payload case reuses the solver of the case without one.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("casadi")

from lepes_dyn.gait.cycle import GaitOptions
from lepes_dyn.gait.optimal import problem as problem_module
from lepes_dyn.gait.optimal import solve as solve_module
from lepes_dyn.gait.optimal.options import TAU_REF_ARM, OCPOptions, Weights
from lepes_dyn.model.build import build_model
from lepes_dyn.model.params import Params

NODES = 20  # the structure is what matters here; 20 knots keep each build to about a second
REUSE = OCPOptions(nodes=NODES, reuse=True)


def _model(**values: float):
    return build_model(Params.default().replace(values))


def _solve(lm, ocp: OCPOptions = REUSE, gait: GaitOptions | None = None):
    built: list[problem_module.Problem] = []
    real = solve_module.build_problem

    def spy(*a, **k):
        built.append(real(*a, **k))
        return built[-1]

    solve_module.build_problem, saved = spy, solve_module.build_problem
    try:
        sol, _ = solve_module.solve_ocp(lm, gait or GaitOptions(), ocp)
    finally:
        solve_module.build_problem = saved
    assert sol.success, sol.status
    return sol, built[-1]


@pytest.fixture
def empty_cache():
    problem_module._SOLVERS.__dict__.pop("by_key", None)
    yield
    problem_module._SOLVERS.__dict__.pop("by_key", None)


def test_a_reused_solver_gives_what_a_fresh_one_gives_bit_for_bit(empty_cache):
    """Case B solved first (its own solver, built afresh), then A, then B again on the solver A left: the same
    iterates, so the same numbers to the last bit. A sweep's table therefore cannot depend on which case a
    worker ran before."""
    loaded, bare = _model(payload_mass=10.0), _model()
    first, prob_b = _solve(loaded)
    problem_module._SOLVERS.__dict__.pop("by_key", None)
    other, prob_a = _solve(bare)  # builds the solver of the structure ...
    again, _ = _solve(loaded)  # ... which B now reuses
    assert prob_a.digest == prob_b.digest
    assert len(problem_module._SOLVERS.__dict__["by_key"]) == 1
    assert not np.array_equal(other.tau, first.tau)  # A is another case
    assert again.iterations == first.iterations
    for name in ("q", "v", "a", "tau", "lam"):
        assert np.array_equal(getattr(again, name), getattr(first, name)), name


def test_the_reused_nlp_solves_each_case_with_its_own_numbers(empty_cache):
    """A 20 kg payload solved on the no-payload case's solver agrees with the NLP of its constants to a
    millionth of the torque scale M g 0.1 m (both converge to IPOPT's tol 1e-9 on the scaled problem; a
    parameter left at the other case's value moves the hip torque by tens of N m: the payload's weight
    times its lever)."""
    bare, loaded = _model(), _model(payload_mass=20.0)
    _solve(bare)
    reused, prob = _solve(loaded)
    assert len(problem_module._SOLVERS.__dict__["by_key"]) == 1  # B did not build its own
    assert prob.p.size > 0
    plain, plain_prob = _solve(loaded, replace(REUSE, reuse=False))
    assert plain_prob.digest == "" and plain_prob.p.size == 0
    tau_ref = loaded.total_mass() * 9.81 * TAU_REF_ARM
    assert np.max(np.abs(reused.tau - plain.tau)) <= 1e-6 * tau_ref
    assert np.max(np.abs(reused.lam - plain.lam)) <= 1e-6 * loaded.total_mass() * 9.81
    assert np.max(np.abs(reused.q - plain.q)) <= 1e-6
    # and the payload really is in it: its weight moves the stance hips
    bare_sol, _ = _solve(bare, replace(REUSE, reuse=False))
    assert np.max(np.abs(reused.tau - bare_sol.tau)) > 5.0


def test_the_digest_is_the_structure_not_the_numbers():
    """Same tree and mesh pattern at another cadence and payload: one digest. Another tree (a wearer),
    another knot count or another weight: another NLP."""
    base = _model()
    gait = GaitOptions()
    fast = replace(gait, stride_time=gait.stride_time * 0.9)
    digests = {
        "base": _solve(base)[1].digest,
        "payload_fast": _solve(_model(payload_mass=10.0), gait=fast)[1].digest,
        "wearer": _solve(_model(wearer_mass=75.0))[1].digest,
        "nodes": _solve(base, replace(REUSE, nodes=NODES + 4))[1].digest,
        "weight": _solve(base, replace(REUSE, weights=replace(Weights(), tau=2 * Weights().tau)))[1].digest,
    }
    assert digests["payload_fast"] == digests["base"]
    assert len({digests[k] for k in ("base", "wearer", "nodes", "weight")}) == 4


def test_the_cache_keeps_the_most_recently_used_solvers(empty_cache, monkeypatch):
    """At most SOLVER_CACHE solvers per thread; a solver used again outlives one used once before it."""
    monkeypatch.setattr(problem_module, "SOLVER_CACHE", 2)
    exo, wearer = _model(), _model(wearer_mass=75.0)
    _, a = _solve(exo)
    _, b = _solve(wearer)
    assert b.digest != a.digest
    _solve(exo)  # a is now the most recently used
    _, c = _solve(exo, replace(REUSE, nodes=NODES + 4))
    kept = {key[0] for key in problem_module._SOLVERS.__dict__["by_key"]}
    assert kept == {a.digest, c.digest}  # b, used once before a again, went
