"""The shifting mass centre split by degree in the deformation
(generator.components.deploy.MassCentreShift, Model.add_coupling; Modi et
al. 1983 eq. (5), docs/structured.md) against Koenig's correction and the
inertia about the mass centre computed from the whole assembly, as before
the split (Assembly.about_mass_centre).

The two are the same second-order truncation written in two ways, so
their energies agree to round-off: 1e-12 relative to max(1, |E|) is about
1e3 times the measured differences and far below any missing term (the
smallest, -<Gamma, S1 S1^T>/M, is of order 1e-6 of V at these states)."""
import os
import sys

import casadi as ca
import numpy as np
import pytest

import generator
from generator.components import deploy

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import structured_models as sm  # noqa: E402


def _energies(m):
    return ca.Function("e", [m.t, m.x, m.p], [m.T, m.V])


def test_split_by_degree_equals_koenig_and_the_inertia_about_the_mass_centre():
    new, old = sm.coupled_beams(), sm.coupled_beams(koenig=True)
    assert new.state_names == old.state_names and new.param_names == old.param_names
    fn, fo = _energies(new), _energies(old)
    rng = np.random.default_rng(5)
    p0 = np.array(new.param_vector())
    for seed in range(4):
        t, x, p = rng.uniform(0, 700), sm.random_state(new, seed, 0.2), p0 * rng.uniform(0.9, 1.1, p0.size)
        for a, b in zip(fn(t, x, p), fo(t, x, p)):
            assert abs(float(a) - float(b)) <= 1e-12 * max(1.0, abs(float(b)))


def test_the_split_is_not_vacuous():
    """Dropping the coupling's position term (the one the gathered lambda
    carries) changes V by more than the tolerance above: the comparison
    sees every term."""
    m = sm.coupled_beams()
    cp = m.coupling
    f = ca.Function("v", [m.t, m.x, m.p], [m.V, 0.5 * ca.dot(cp.Y, ca.mtimes(cp.W, cp.Y))])
    V, Vc = f(300.0, sm.random_state(m, 1, 0.2), m.param_vector())
    assert abs(float(Vc)) > 1e-9 * max(1.0, abs(float(V)))


def test_by_degree_splits_a_polynomial():
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    t = ca.SX.sym("t")
    e = ca.vertcat(3 * t + a * t - 2 * b + a * b + t * b ** 2, t)
    e0, e1, e2 = (ca.Function("f", [a, b, t], [x]) for x in deploy.by_degree(e, ca.vertcat(a, b)))
    args = (0.7, -1.3, 2.0)
    # against the parts written by hand; values of order 1 to 5 from a few operations (the degree-2
    # part is a difference of the whole and the lower parts): 1e-15 and 1e-14 are a few ulps
    assert np.allclose(np.array(e0(*args)).ravel(), [6.0, 2.0], rtol=0, atol=1e-15)
    assert np.allclose(np.array(e1(*args)).ravel(), [0.7 * 2.0 + 2.6, 0.0], rtol=0, atol=1e-15)
    assert np.allclose(np.array(e2(*args)).ravel(), [0.7 * -1.3 + 2.0 * 1.69, 0.0], rtol=0, atol=1e-14)


def test_opposite_copies_cancel_exactly():
    """modi_deploying's six beams along +-x, +-y, +-z: built once in their
    own axes and turned into each direction, the undeformed first moment
    and deployment velocity moment cancel structurally (so their terms and
    arguments are dropped), while the element-by-element sum only cancels
    numerically; both give the same numbers, and the total mass agrees."""
    m = generator.load("modi_deploying")
    el = m.extras["assembly"]
    shift = m.extras["mass_centre_shift"]
    assert shift.S0 is None and shift.n is None and shift.g0 is None
    S0 = generator.truncate(el.first_moment(), el.small, 0)
    f = ca.Function("f", [m.t, m.p], [el.mass() - shift.M, S0])
    for t in (0.0, 123.0, 700.0):
        dM, s = f(t, m.param_vector())
        # kg and kg m of a 1000 kg vehicle with 20 m beams: round-off of the sums
        assert abs(float(dM)) <= 1e-12 * 1000.0 and np.max(np.abs(np.array(s))) <= 1e-12 * 1000.0 * 20.0


def test_mass_centre_needs_a_frame_at_the_reference_point():
    m = generator.Model("bad_shift", "")
    shift = deploy.MassCentreShift(10.0, None, None)
    with pytest.raises(generator.ModelDefinitionError, match="'b'.*mass_centre= needs a frame at the reference"):
        generator.add_beam(m, generator.Frame(ca.SX.sym("w", 3), r=ca.DM([1.0, 0.0, 0.0])), "b", L=2.0,
                           section=generator.Section(1.0, 10.0, 10.0), mass_centre=shift)
