"""The CasADi planar dynamics of the OCP against Pinocchio (the engine of record), on random states."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from lepes_dyn.model.build import build_model
from lepes_dyn.model.params import Params
from tests.conftest import assert_close

ca = pytest.importorskip("casadi")
from lepes_dyn.gait.optimal.dynamics import POINTS, build_dynamics  # noqa: E402

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
TOL = 1e-10
MODELS = {
    "exo": {},
    "exo+payload": {"payload_mass": 20.0},
    "wearer": {"wearer_mass": 75.0},
    "wearer+payload": {"wearer_mass": 110.0, "payload_mass": 20.0},
    "wearer alone": {"wearer_mass": 50.0, "exoskeleton": "off"},
}


@pytest.fixture(scope="module", params=list(MODELS))
def pair(request):
    lm = build_model(Params.default().replace(MODELS[request.param]))
    return lm.model, build_dynamics(lm.model)


def _states(rng, n=8):
    for _ in range(n):
        q = rng.uniform(-1.5, 1.5, 9)
        q[:2] = rng.uniform(-1, 1, 2)
        yield q, rng.normal(0, 2, 9), rng.normal(0, 5, 9)


def test_rnea_and_mass_matrix_match_pinocchio(pair, rng):
    model, dyn = pair
    data = model.createData()
    assert dyn.total_mass == pytest.approx(sum(i.mass for i in model.inertias), rel=1e-14)
    for q, v, a in _states(rng):
        expected = pin.rnea(model, data, q, v, a)
        scale = max(1.0, np.max(np.abs(expected)))
        assert_close(np.array(dyn.rnea(q, v, a)).ravel(), expected, atol=TOL * scale, what="rnea")
        M = pin.crba(model, data, q).copy()
        M = np.triu(M) + np.triu(M, 1).T
        assert_close(np.array(dyn.mass_matrix(q)), M, atol=TOL, what="crba")


def test_points_jacobians_and_drifts_match_frames(pair, rng):
    model, dyn = pair
    data = model.createData()
    ids = [model.getFrameId(name) for name in POINTS]
    for q, v, a in _states(rng):
        pin.forwardKinematics(model, data, q, v, a)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        pos, vel = (np.array(x).ravel() for x in dyn.points(q, v))
        J = np.array(dyn.jacobian(q))
        acc = J @ a + np.array(dyn.drift(q, v)).ravel()
        for i, f in enumerate(ids):
            rows = slice(2 * i, 2 * i + 2)
            assert_close(pos[rows], data.oMf[f].translation[[0, 2]], atol=TOL, what=f"{POINTS[i]} position")
            Jf = pin.getFrameJacobian(model, data, f, _LWA)[[0, 2]]
            assert_close(J[rows], Jf, atol=TOL, what=f"{POINTS[i]} Jacobian")
            assert_close(vel[rows], pin.getFrameVelocity(model, data, f, _LWA).linear[[0, 2]], atol=TOL)
            classical = pin.getFrameClassicalAcceleration(model, data, f, _LWA).linear[[0, 2]]
            assert_close(acc[rows], classical, atol=TOL * 100, what=f"{POINTS[i]} acceleration")


def test_point_forces_and_eom_residual(pair, rng):
    """inverse() = rnea - J^T lambda with Pinocchio's frame Jacobians; eom() is zero on the tau it gives."""
    model, dyn = pair
    data = model.createData()
    for q, v, a in _states(rng, 4):
        lam = rng.normal(0, 300, 2 * len(POINTS))
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        gen = pin.rnea(model, data, q, v, a).copy()
        for i, name in enumerate(POINTS):
            Jf = pin.getFrameJacobian(model, data, model.getFrameId(name), _LWA)[[0, 2]]
            gen -= Jf.T @ lam[2 * i : 2 * i + 2]
        got = np.array(dyn.inverse(q, v, a, lam)).ravel()
        assert_close(got, gen, atol=TOL * max(1.0, np.max(np.abs(gen))), what="rnea - J^T lambda")
        res = np.array(dyn.eom(q, v, a, got[3:], lam)).ravel()
        assert_close(res[3:], np.zeros(6), atol=1e-12)
        assert_close(res[:3], got[:3], atol=1e-12)


def test_com_matches_pinocchio(pair, rng):
    model, dyn = pair
    data = model.createData()
    for q, _, _ in _states(rng, 3):
        assert_close(np.array(dyn.com(q)).ravel(), pin.centerOfMass(model, data, q)[[0, 2]], atol=TOL)


def test_default_torque_bounds_are_the_urdf_effort_limits():
    from lepes_dyn.gait.optimal.options import default_max_torque

    params = Params.default()
    limits = build_model(params).model.effortLimit[3:]
    assert_close(default_max_torque(params), limits, atol=1e-12)
    assert default_max_torque(params.replace({"wearer_mass": 75.0})) == (None,) * 6


def test_the_parametric_twins_fed_a_models_numbers_are_pinocchios(rng):
    """The reusable NLP's dynamics (masses, centres of mass, inertias and armature as an input) built from
    one model and fed another model of the same tree (a payload, another wearer mass): that model's
    ``pin.rnea`` less ``J^T lambda``, and its centre of mass and rates (``pin.centerOfMass``)."""
    from lepes_dyn.gait.optimal.dynamics import PlanarBodies, build_parametric, inertial_vector

    for built_from, fed in ((MODELS["exo"], MODELS["exo+payload"]), (MODELS["wearer"], MODELS["wearer+payload"])):
        pdyn = build_parametric(PlanarBodies.of(build_model(Params.default().replace(built_from)).model))
        model = build_model(Params.default().replace(fed)).model
        dyn, data = build_dynamics(model), model.createData()
        pi = inertial_vector(PlanarBodies.of(model))
        assert float(pdyn.total_mass(pi)) == pytest.approx(sum(i.mass for i in model.inertias), rel=1e-14)
        for q, v, a in _states(rng, 4):
            lam = rng.normal(0, 300, 2 * len(POINTS))
            expected = pin.rnea(model, data, q, v, a) - np.array(dyn.jacobian(q)).T @ lam
            got = np.array(pdyn.eom(q, v, a, np.zeros(6), lam, pi)).ravel()
            assert_close(got, expected, atol=TOL * max(1.0, np.max(np.abs(expected))), what="eom")
            pin.centerOfMass(model, data, q, v, a)
            c, cd, cdd = (np.array(x).ravel() for x in pdyn.com_motion(q, v, a, pi))
            assert_close(c, data.com[0][[0, 2]], atol=TOL, what="com")
            assert_close(cd, data.vcom[0][[0, 2]], atol=TOL, what="com velocity")
            assert_close(cdd, data.acom[0][[0, 2]], atol=TOL * 100, what="com acceleration")
