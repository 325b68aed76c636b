"""Beam component options against independent references: tip mass and tip
inertia, rotary inertia (Rayleigh beam) and torsion against boundary-value
solutions derived here from Hamilton's principle; modal and Rayleigh damping
against their definitions."""
import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from generator import Model
from generator.core import shapes
from generator.components.beam import add_beam
from generator import Damping, Frame, Section, TipBody

L, RHOA, EI = 2.0, 3.0, 50.0


def fixed_base(modes=10, shape="polynomial", tip_mass=None, tip_inertia=None, rotary_inertia=None,
               torsion_modes=0, GJ=None, rhoJ=None, zeta=None, alpha_m=None, beta_k=None):
    m = Model("beam_test", "cantilever on a fixed base")
    add_beam(m, Frame.fixed(), "b", L=L, section=Section(RHOA, EI, 2 * EI, GJ=GJ, rhoJ=rhoJ,
                                                       rotary_inertia=rotary_inertia),
             modes=modes, shape=shape, torsion_modes=torsion_modes,
             damping=Damping(zeta=zeta, alpha_m=alpha_m, beta_k=beta_k),
             tip=TipBody(mass=tip_mass, inertia=tip_inertia))
    m.set_operating_point({}, kind="equilibrium")
    return m


def bvp_frequencies(m_tip=0.0, J_tip=0.0, rhoI=0.0, n=3):
    """Clamped beam, Hamilton's principle: EI w'''' + rhoI om^2 w'' - rhoA om^2 w = 0,
    w(0) = w'(0) = 0, EI w''(L) = J om^2 w'(L), EI w'''(L) = -rhoI om^2 w'(L) - m om^2 w(L).
    Shooting with DOP853 at rtol 1e-13 (accuracy ~1e-11)."""
    def det(om2):
        def rhs(x, y):
            return [y[1], y[2], y[3], (RHOA * om2 * y[0] - rhoI * om2 * y[2]) / EI]
        ends = [solve_ivp(rhs, (0, L), y0, method="DOP853", rtol=1e-13, atol=1e-14).y[:, -1]
                for y0 in ([0, 0, 1, 0], [0, 0, 0, 1])]
        r = [[EI * e[2] - J_tip * om2 * e[1], EI * e[3] + rhoI * om2 * e[1] + m_tip * om2 * e[0]]
             for e in ends]
        return r[0][0] * r[1][1] - r[0][1] * r[1][0]
    scale = EI / (RHOA * L ** 4)
    grid = np.geomspace(scale * 1e-2, scale * (4.8 * n) ** 4, 90)
    f = [det(g) for g in grid]
    roots = [brentq(det, a, b, xtol=1e-14, rtol=1e-14) for a, b, fa, fb in zip(grid, grid[1:], f, f[1:])
             if fa * fb < 0]
    return np.sqrt(np.array(roots[:n]))


def v_frequencies(m):
    """Frequencies of the v (toward a2, EI) bending coordinates."""
    import scipy.linalg as sl
    lin = m.linearize()
    idx = [k for k, nme in enumerate(m.state_names[:len(m.coords)]) if nme.startswith("b_y")]
    ev = sl.eigh(lin.K[np.ix_(idx, idx)], lin.M[np.ix_(idx, idx)], eigvals_only=True)
    return np.sqrt(ev)


@pytest.mark.parametrize("kw,ref", [
    ({"tip_mass": 1.7}, {"m_tip": 1.7}),
    ({"tip_mass": 1.7, "tip_inertia": (0.0, 0.4, 0.4)}, {"m_tip": 1.7, "J_tip": 0.4}),
    ({"rotary_inertia": 0.02}, {"rhoI": 0.02}),
])
def test_tip_body_and_rotary_inertia_against_bvp(kw, ref):
    """Lowest three v-bending frequencies with 10 orthogonal polynomials equal
    the boundary-value solution to 1e-7 relative (Ritz error measured ~1e-9
    for mode 1, ~1e-8 for mode 3: spectral convergence)."""
    got = v_frequencies(fixed_base(**kw))
    assert np.allclose(got[:3], bvp_frequencies(**ref), rtol=1e-7)


def test_tip_mass_frequency_equation():
    """Blevins (table 8-1, cantilever with end mass): the first root of
    1 + cos l cosh l + r l (cos l sinh l - sin l cosh l) = 0, r = M_t/(rhoA L),
    gives w = (l/L)^2 sqrt(EI/rhoA); 1e-8."""
    r = 1.7 / (RHOA * L)
    lam = brentq(lambda l: 1 + np.cos(l) * np.cosh(l) + r * l * (np.cos(l) * np.sinh(l) - np.sin(l) * np.cosh(l)),
                 0.5, 1.875104)
    got = v_frequencies(fixed_base(tip_mass=1.7))
    assert got[0] == pytest.approx((lam / L) ** 2 * np.sqrt(EI / RHOA), rel=1e-8)


def test_torsion_exact():
    """Clamped-free shaft: w_k = (2k-1) pi / 2 sqrt(GJ / (rhoJ L^2)); the sine
    functions are the exact modes, 1e-10."""
    GJ, rhoJ = 30.0, 0.05
    m = fixed_base(modes=2, torsion_modes=3, GJ=GJ, rhoJ=rhoJ)
    lin = m.linearize()
    idx = [k for k, nme in enumerate(m.state_names[:len(m.coords)]) if nme.startswith("b_t")]
    import scipy.linalg as sl
    ev = np.sqrt(sl.eigh(lin.K[np.ix_(idx, idx)], lin.M[np.ix_(idx, idx)], eigvals_only=True))
    ref = (2 * np.arange(1, 4) - 1) * np.pi / 2 * np.sqrt(GJ / (rhoJ * L ** 2))
    assert np.allclose(ev, ref, rtol=1e-10)


def test_modal_damping_ratio():
    """Modal damping on the clamped-free modes: every bending eigenvalue has
    damping ratio zeta (1e-10) and frequency w_n sqrt(1 - zeta^2)."""
    m = fixed_base(modes=4, shape="clamped_free", zeta=0.03)
    an = m.linearize().analysis()
    assert len(an["modes"]) == 8
    for md in an["modes"]:
        assert md["damping_ratio"] == pytest.approx(0.03, rel=1e-10)
    lam = np.array(shapes.clamped_free_roots(4))
    wn = np.sort(np.concatenate([(lam / L) ** 2 * np.sqrt(EI / RHOA), (lam / L) ** 2 * np.sqrt(2 * EI / RHOA)]))
    assert np.allclose([md["frequency_rad_s"] for md in an["modes"]], wn, rtol=1e-10)


def test_rayleigh_damping_ratio():
    """Rayleigh damping C = a M + b K: zeta_n = a/(2 w_n) + b w_n / 2 (1e-10)."""
    a, b = 0.2, 1e-3
    m = fixed_base(modes=3, shape="clamped_free", alpha_m=a, beta_k=b)
    for md in m.linearize().analysis()["modes"]:
        w = md["frequency_rad_s"]
        assert md["damping_ratio"] == pytest.approx(a / (2 * w) + b * w / 2, rel=1e-10)


def test_modal_damping_needs_eigenfunctions():
    from generator.core.errors import ModelDefinitionError
    with pytest.raises(ModelDefinitionError, match="Rayleigh"):
        fixed_base(modes=3, shape="polynomial", zeta=0.01)
