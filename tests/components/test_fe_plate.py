"""FE plates (scikit-fem Bogner-Fox-Schmit bending + bilinear membrane)
against the Ritz solution of cantilever_plate (add_plate's product beam
functions), rigid-body integrals in closed form, and the centrifugal
stiffening of a narrow strip against add_beam."""
import math

import casadi as ca
import numpy as np
import pytest
import scipy.linalg as sl

from generator import DomainError, Frame, Model, Section, add_beam, add_plate
from generator.components import fe_reduce
from generator.components.fe_body import add_fe_body
from generator.components.fe_plate import fe_plate

E, NU, RHO, H = 70e9, 0.3, 2700.0, 0.01          # cantilever_plate defaults, a = b = 1
D = E * H ** 3 / (12 * (1 - NU ** 2))
SCALE = math.sqrt(RHO * H / D)                    # lambda = omega a^2 sqrt(rho h / D)


def fe_lambdas(n, k=5):
    d = fe_plate(1.0, 1.0, n, n, h=H, E=E, nu=NU, rho=RHO)
    return np.sqrt(fe_reduce.modes(d, k)[0]) * SCALE


def ritz_lambdas(n, k=5):
    """Leissa's lambda of cantilever_plate's Ritz model with n x n functions:
    the Hessians of add_plate's T and U (generalized eigenproblem)."""
    m = Model("ritz")
    pl = add_plate(m, Frame.fixed(), "p", a=1.0, b=1.0, rho_h=RHO * H, D=D, nu=NU, modes_length=n,
                   modes_width=n, stiffening=False, outputs=False)
    keys = sorted(pl.H)
    q, qd = ca.vertcat(*[pl.H[k] for k in keys]), ca.vertcat(*[pl.Hd[k] for k in keys])
    M = np.array(ca.evalf(ca.hessian(pl.T, qd)[0]))
    K = np.array(ca.evalf(ca.hessian(pl.U, q)[0]))
    return np.sqrt(sl.eigh(K, M, eigvals_only=True)[:k]) * SCALE


@pytest.mark.slow
def test_fe_plate_reproduces_converged_ritz_cantilever_plate():
    """Square cantilever plate, nu = 0.3, the five lowest lambda.  The Ritz
    solution of cantilever_plate converges slowly, as 1/n in the number n of
    functions per direction (the product beam functions cannot meet the
    Poisson-coupled free-edge conditions; lambda_1 = 3.48688, 3.48386,
    3.48179 at n = 8, 10, 12, successive differences in the ratios 1.46 and
    1.37 that 1/n predicts, 1.5 and 1.4), so its converged value is the
    Richardson limit of n = 10, 12 with that order.  The FE plate converges
    from above at rate ~2 (corner singularities; 3.47201, 3.47122 at 8, 16
    elements per side).  Measured: the converged Ritz values and the FE
    values at 16 x 16 agree to 1.4e-4 (lambda_1) ... 1.2e-3 (lambda_5), the
    gap shrinking as the Ritz basis grows (from n = 8, 10 to n = 10, 12);
    every FE value lies below the Ritz ones (both are upper bounds)."""
    R = {n: ritz_lambdas(n) for n in (8, 10, 12)}

    def limit(a, b):                     # x_n = x_inf + C/n through n = a, b
        return (b * R[b] - a * R[a]) / (b - a)
    F8, F16 = fe_lambdas(8), fe_lambdas(16)
    assert np.all(F16 < F8) and np.all(F16 < R[12])
    gap = np.abs(F16 / limit(10, 12) - 1)
    assert gap[0] < 3e-4 and np.all(gap < 1.5e-3), gap
    older = np.abs(F16 / limit(8, 10) - 1)
    assert np.sum(gap) < np.sum(older), (gap, older)


def test_fe_plate_converges_from_above():
    """Bogner-Fox-Schmit plates are conforming: the lowest frequencies fall
    monotonically with the mesh; the FE lambda_1 at 16 x 16 is 3.4712
    (within 2e-4 of the literature's converged 3.4711 for nu = 0.3, and below
    Leissa's 36-term Ritz value 3.4917)."""
    F = np.array([fe_lambdas(n, 3) for n in (4, 8)])
    assert np.all(F[1] < F[0])
    assert 3.4705 < F[1][0] < 3.4917


def test_plate_rigid_invariants():
    """Mass rho h a b, first moment rho h a b (a/2, 0, 0), inertia about the
    root-edge centre rho h (a b^3/12, a^3 b/3, a b^3/12 + a^3 b/3)."""
    a, b = 1.2, 0.5
    inv = fe_reduce.reduce(fe_plate(a, b, 4, 2, h=H, E=E, nu=NU, rho=RHO), 2, stiffening=False).invariants
    m = RHO * H * a * b
    assert inv.mass == pytest.approx(m, rel=1e-12)
    assert np.allclose(inv.first_moment, [m * a / 2, 0, 0], rtol=1e-12, atol=1e-9 * m)
    J = RHO * H * np.array([a * b ** 3 / 12, a ** 3 * b / 3, a * b ** 3 / 12 + a ** 3 * b / 3])
    assert np.allclose(np.diag(inv.MRR), J, rtol=1e-12)


def test_narrow_plate_stiffening_matches_add_beam():
    """A narrow strip (10 m x 0.4 m, nu = 0) spinning about its normal at
    1 rad/s, root 1 m off the axis: the stiffening from the membrane stress
    of the plate reproduces add_beam's foreshortening for the same single
    mode (EI = D b, rhoA = rho h b): measured 2.8e-4, 7.0e-5, 1.7e-5 at 20,
    40, 80 elements (rate 2)."""
    a, b, h, Em, rho = 10.0, 0.4, 0.01, 7e9, 2700.0
    Dp = Em * h ** 3 / 12
    out = []
    for kind, nx in (("beam", 0), ("fe", 20), ("fe", 40)):
        m = Model("strip")
        fr = Frame(ca.vertcat(0, 0, 1.0))
        if kind == "beam":
            add_beam(m, fr, "b", L=a, section=Section(rho * h * b, 1e3 * Dp * b, Dp * b), root=(1.0, 0, 0),
                     modes=1)
        else:
            add_fe_body(m, fr, "f", data=fe_plate(a, b, nx, 1, h=h, E=Em, nu=0.0, rho=rho), modes=1,
                        root=(1.0, 0, 0))
        m.set_operating_point({}, kind="equilibrium")
        ev = m.linearize().eigenvalues
        out.append(np.min(ev.imag[ev.imag > 1e-9]))
    e20, e40 = abs(out[1] / out[0] - 1), abs(out[2] / out[0] - 1)
    assert e40 < 1.5e-4 and 3.5 < e20 / e40 < 4.5, (e20, e40)


def test_plate_bad_input():
    with pytest.raises(DomainError, match="nu must be in"):
        fe_plate(1.0, 1.0, 2, 2, h=H, E=E, nu=0.5, rho=RHO)
    with pytest.raises(DomainError, match="nx must be an integer"):
        fe_plate(1.0, 1.0, 0, 2, h=H, E=E, nu=NU, rho=RHO)
    with pytest.raises(DomainError, match="h must be > 0"):
        fe_plate(1.0, 1.0, 2, 2, h=0.0, E=E, nu=NU, rho=RHO)
