"""Holonomic and velocity constraints with multipliers: a pendulum written in
Cartesian coordinates against an independent scipy solution of the angle form."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import casadi as ca
from generator import Model
from generator.core.errors import ModelDefinitionError, SingularMassMatrixError

G, L, MASS, TH0 = 9.81, 1.3, 2.0, 0.8


def cartesian_pendulum(kind="holonomic", baumgarte=0.0, redundant=False):
    m = Model("cart_pendulum", "point mass on a rigid rod, Cartesian coordinates")
    mass = m.parameter("m", MASS, "kg", "bob mass", ">0")
    l = m.parameter("l", L, "m", "rod length", ">0")
    g = m.parameter("g", G, "m/s^2", "gravity", ">=0")
    x, xd = m.coordinate("bob", "x", "m")
    y, yd = m.coordinate("bob", "y", "m")
    m.add_kinetic_energy(0.5 * mass * (xd ** 2 + yd ** 2))
    m.add_potential_energy(mass * g * y)
    if kind == "holonomic":
        m.add_holonomic_constraint("rod", x ** 2 + y ** 2 - l ** 2)
    else:
        m.add_velocity_constraint("rod", x * xd + y * yd)
    if redundant:
        m.add_holonomic_constraint("rod_again", 2 * (x ** 2 + y ** 2 - l ** 2))
    m.set_operating_point({"bob_y": -l}, kind="equilibrium")
    m.baumgarte = baumgarte
    return m


def _reference(t):
    """theta'' = -(g/l) sin(theta), by scipy's DOP853 at rtol 1e-13."""
    sol = solve_ivp(lambda _, s: [s[1], -G / L * np.sin(s[0])], (0, t[-1]), [TH0, 0.0],
                    t_eval=t, rtol=1e-13, atol=1e-13, method="DOP853")
    return sol.y


def _x0():
    return np.array([L * np.sin(TH0), -L * np.cos(TH0), 0.0, 0.0])


@pytest.mark.parametrize("kind", ["holonomic", "velocity"])
def test_cartesian_pendulum_matches_angle_form(kind):
    """Angle atan2(x, -y) equals the independent angle-form solution over 10 s
    (~4 periods) to 1e-7 rad: both at ~1e-11..1e-13 tolerances; the index-1
    formulation drifts off the constraint at O(rtol * t), which moves the
    angle far less than this."""
    m = cartesian_pendulum(kind)
    tr = m.simulate(10.0, 0.1, x0=_x0())
    th = np.arctan2(tr.state("bob_x"), -tr.state("bob_y"))
    ref = _reference(tr.t)
    assert np.max(np.abs(th - ref[0])) < 1e-7


def test_multiplier_is_rod_tension():
    """M v' = f + A^T lam with A = [2x, 2y]: the rod force 2 lam (x, y) has
    magnitude m (g cos(th) + l th'^2) (closed form), 1e-9 relative."""
    m = cartesian_pendulum()
    tr = m.simulate(2.0, 0.25, x0=_x0())
    F = m.functions()["rhs"]
    p = m.param_vector()
    ref = _reference(tr.t)
    for k in range(len(tr.t)):
        lam = float(F(tr.t[k], tr.x[k], [], p)[3])
        tension = -2 * lam * L
        assert tension == pytest.approx(MASS * (G * np.cos(ref[0, k]) + L * ref[1, k] ** 2), rel=1e-9)


def test_baumgarte_limits_drift():
    """Constraint drift |x^2+y^2-l^2| over 30 s at a loose rtol 1e-8: exact
    index reduction lets it accumulate (measured 4e-5); Baumgarte (alpha =
    5/s) keeps it at the integrator's local error level: a radial error
    rtol * l in the bob position gives |c| = 2 l (rtol l) = 3.4e-8 (measured
    1.1e-8 at the end), and >= 100x smaller than without overall."""
    x0 = _x0()
    drift = []
    for a in (0.0, 5.0):
        m = cartesian_pendulum(baumgarte=a)
        tr = m.simulate(30.0, 0.5, x0=x0, rtol=1e-8, atol=1e-9)
        c = np.abs(tr.state("bob_x") ** 2 + tr.state("bob_y") ** 2 - L ** 2)
        drift.append((np.max(c), c[-1]))
    assert drift[1][1] < 2 * 1e-8 * L ** 2 < drift[0][1]
    assert drift[1][0] < drift[0][0] / 100


def test_constrained_linearization_equals_finite_differences():
    """The implicit (KKT) Jacobian equals central differences of the
    constrained ODE (1e-8, step 1e-5: truncation 1e-10, round-off 1e-11),
    and contains the pendulum pair +-i sqrt(g/l) (1e-10)."""
    m = cartesian_pendulum()
    lin = m.linearize()
    f = m.functions()["rhs"]
    p = m.param_vector()
    h = 1e-5
    J = np.column_stack([(np.array(f(0, lin.x0 + h * e, [], p)[0]).ravel()
                          - np.array(f(0, lin.x0 - h * e, [], p)[0]).ravel()) / (2 * h)
                         for e in np.eye(4)])
    assert np.allclose(J, lin.A, atol=1e-8)
    w = np.sqrt(G / L)
    assert np.min(np.abs(lin.eigenvalues - 1j * w)) < 1e-10


def test_redundant_constraint_is_reported():
    with pytest.raises(SingularMassMatrixError, match="redundant"):
        cartesian_pendulum(redundant=True).linearize()


def test_nonlinear_velocity_constraint_rejected():
    m = Model("bad", "")
    x, xd = m.coordinate("p", "x", "m")
    m.add_kinetic_energy(0.5 * xd ** 2)
    m.add_velocity_constraint("squared", xd ** 2 - 1)
    with pytest.raises(ModelDefinitionError, match="squared"):
        m.equations()


def test_dae_residual_vanishes_on_the_ode_solution():
    """The exported index-1 DAE residual is zero (1e-12) at (x, xdot from the
    ODE, z = lambda from the multipliers) and non-zero for a perturbed xdot."""
    m = cartesian_pendulum()
    F = m.functions()
    p = m.param_vector()
    x = np.array([0.4, -1.2, 0.3, 0.1])
    x[2:] = [1.2 * 0.3, 0.4 * 0.3]          # tangential velocity: x*xd + y*yd = 0
    xd, _, _, lam = (np.array(a).ravel() for a in F["rhs"](0, x, [], p))
    res = np.array(F["dae_residual"](0, x, xd, lam, [], p)).ravel()
    assert np.max(np.abs(res)) < 1e-12
    res2 = np.array(F["dae_residual"](0, x, xd + 1e-3, lam, [], p)).ravel()
    assert np.max(np.abs(res2)) > 1e-4
