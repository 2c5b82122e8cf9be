"""Joint friction: the Makkar tanh model (Mustafa 2015) term by term, its derivative against
finite differences, its limits, symbolic use, and its place in the chain's dynamics."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from models.chain import DH, SerialChain
from models.errors import DimensionError, InvalidInputError
from models.friction import JointFriction, friction_torques

GAMMAS = (0.8, 60.0, 4.0, 1.5, 120.0, 0.25)


def seed_formula(v, g):
    """f(v) = g1 (tanh(g2 v) - tanh(g3 v)) + g4 tanh(g5 v) + g6 v (Mustafa 2015, p. 47)."""
    return (g[0] * (np.tanh(g[1] * v) - np.tanh(g[2] * v)) + g[3] * np.tanh(g[4] * v)
            + g[5] * v)


def test_seed_form_and_named_constructors():
    fr = JointFriction.from_gammas(GAMMAS)
    v = np.linspace(-3, 3, 61)
    assert np.allclose(fr.torque(v), seed_formula(v, GAMMAS), atol=1e-15)
    assert fr.gammas == GAMMAS
    assert np.allclose(JointFriction.viscous_only(0.7)(v), 0.7 * v)
    cv = JointFriction.coulomb_viscous(2.0, 0.1, sharpness=50.0)
    assert np.allclose(cv(v), 2.0 * np.tanh(50.0 * v) + 0.1 * v)
    assert JointFriction().is_zero and not fr.is_zero


def test_friction_is_odd_dissipative_and_has_the_right_limits():
    fr = JointFriction.from_gammas(GAMMAS)
    v = np.linspace(0.01, 5, 200)
    assert np.allclose(fr(-v), -fr(v))
    assert np.all(fr(v) * v > 0)
    # far from zero the Stribeck bump has decayed: Coulomb level + viscous slope remain
    big = 20.0
    assert abs(fr(big) - (GAMMAS[3] + GAMMAS[5] * big)) < 1e-10
    # the Stribeck bump lifts low-speed friction above the Coulomb + viscous level
    low = 0.05
    assert fr(low) > GAMMAS[3] + GAMMAS[5] * low + 0.5


def test_derivative_matches_finite_differences():
    fr = JointFriction.from_gammas(GAMMAS)
    h = 1e-6
    for v in (-1.0, -0.02, 0.0, 0.003, 0.5, 2.0):
        fd = (fr(v + h) - fr(v - h)) / (2 * h)
        assert abs(fr.derivative(v) - fd) < 1e-5 * max(1.0, abs(fd))


def test_symbolic_equals_numeric():
    fr = JointFriction.from_gammas(GAMMAS)
    v = ca.SX.sym("v")
    f = ca.Function("f", [v], [fr(v), ca.jacobian(fr(v), v)])
    for x in (-0.7, 0.01, 1.3):
        val, der = f(x)
        assert abs(float(val) - seed_formula(x, GAMMAS)) < 1e-14
        assert abs(float(der) - float(fr.derivative(x))) < 1e-12


def test_vector_helper_and_errors():
    frs = [JointFriction.viscous_only(1.0), None, JointFriction.from_gammas(GAMMAS)]
    qd = np.array([0.5, 2.0, -0.3])
    assert np.allclose(friction_torques(frs, qd), [0.5, 0.0, seed_formula(-0.3, GAMMAS)])
    with pytest.raises(DimensionError):
        friction_torques(frs, np.zeros(2))
    with pytest.raises(InvalidInputError):
        JointFriction(coulomb_sharpness=0.0)
    with pytest.raises(InvalidInputError):
        JointFriction(viscous=float("nan"))
    with pytest.raises(DimensionError):
        JointFriction.from_gammas((1, 2, 3))


def test_chain_friction_enters_forward_dynamics():
    rows = [DH(0.3, 0.2, 0.1), DH(0.25, -0.4, 0.0), DH(0.2, 0.0, 0.05, 0.0, "P")]
    rng = np.random.default_rng(0)
    frs = [JointFriction.from_gammas(GAMMAS), JointFriction.viscous_only(0.4), None]
    kw = dict(masses=[1.0, 2.0, 0.5], coms=rng.uniform(-0.1, 0.1, (3, 3)),
              inertias=[np.eye(3) * 0.02] * 3)
    with_f = SerialChain.from_dh(rows, friction=frs, **kw)
    without = SerialChain.from_dh(rows, **kw)
    q, qd, tau = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    tf = friction_torques(frs, qd)
    assert np.allclose(with_f.friction_torque(qd), tf)
    assert np.allclose(with_f.forward_dynamics(q, qd, tau),
                       without.forward_dynamics(q, qd, tau - tf), atol=1e-12)
    assert np.allclose(with_f.inverse_dynamics(q, qd, np.zeros(3)),
                       without.rnea(q, qd, np.zeros(3)) + tf, atol=1e-12)
    wrench = rng.normal(size=6)
    assert np.allclose(with_f.inverse_dynamics(q, qd, tau, wrench),
                       without.rnea(q, qd, tau, wrench) + tf, atol=1e-12)
    frictionless = with_f.model(friction=False)
    x = np.r_[q, qd]
    assert np.allclose(frictionless.rhs(x, tau)[3:], without.forward_dynamics(q, qd, tau),
                       atol=1e-12)
