"""generator.components.orbit against independent references: sympy's derivative of the
direction-cosine matrix (Modi et al. eq. (1)), scipy root finding and ODE
integration of Kepler's problem, mpmath's exact point-mass potential
(MacCullagh), and the chain rule of the change of independent variable."""
import functools
from types import SimpleNamespace

import casadi as ca
import mpmath
import numpy as np
import pytest
import scipy.integrate as si
import scipy.optimize as so
import sympy as sp

import generator
from generator.components import orbit as orb
from generator.core.errors import DomainError, ModelDefinitionError
from generator import Model

RNG = np.random.default_rng(20260501)


def f_of(expr_syms, outs):
    return ca.Function("f", list(expr_syms), list(outs))


def test_eq1_body_rates_from_direction_cosines():
    """Modi eq. (1): w from the generator (libration angles relative to the
    orbital frame rotating at Omega about X0) equals w from skew(w) = -C_dot C^T
    of the direction-cosine matrix C_bN = R1(a) R2(b) R3(g) R1(theta), differentiated
    by sympy along arbitrary angle histories: exact algebra, so 1e-13."""
    t = sp.Symbol("t")
    g, b, a, th = (sp.Function(n)(t) for n in ("g", "b", "a", "th"))

    def R(axis, x):
        c, s = sp.cos(x), sp.sin(x)
        return {1: sp.Matrix([[1, 0, 0], [0, c, s], [0, -s, c]]),
                2: sp.Matrix([[c, 0, -s], [0, 1, 0], [s, 0, c]]),
                3: sp.Matrix([[c, s, 0], [-s, c, 0], [0, 0, 1]])}[axis]
    C = R(1, a) * R(2, b) * R(3, g) * R(1, th)
    S = -C.diff(t) * C.T
    w_dc = sp.Matrix([S[2, 1], S[0, 2], S[1, 0]])
    state = {g: 0.3, b: -0.4, a: 1.1, th: 2.0}
    rates = {g.diff(t): 0.2, b.diff(t): -0.5, a.diff(t): 0.9, th.diff(t): 0.7}
    ref = np.array([float(v.subs(rates).subs(state)) for v in w_dc])

    m = Model("probe")
    fake = SimpleNamespace(theta=ca.SX.sym("theta"), theta_dot=ca.SX.sym("Om"))
    lib = orb.add_libration(m, fake, "body")
    F = f_of([m.q, m.v, fake.theta, fake.theta_dot], [lib.w, lib.l, lib.C_bN])
    w, l, CbN = F([0.3, -0.4, 1.1], [0.2, -0.5, 0.9], 2.0, 0.7)
    assert np.allclose(np.array(w).ravel(), ref, atol=1e-13)
    Cref = np.array(C.subs(state), dtype=float)
    assert np.allclose(np.array(CbN), Cref, atol=1e-14)
    # direction cosines of the local vertical (docs/orbit.md)
    s, c = np.sin, np.cos
    G, B, A = 0.3, -0.4, 1.1
    lmn = [s(G) * c(B), c(A) * c(G) + s(A) * s(B) * s(G), -s(A) * c(G) + c(A) * s(B) * s(G)]
    assert np.allclose(np.array(l).ravel(), lmn, atol=1e-15)
    assert m.state_names[:3] == ["body_gamma", "body_beta", "body_alpha"]


@pytest.mark.parametrize("e", [0.0, 0.1, 0.5, 0.9, 0.95])
def test_kepler_equation(e):
    """Kepler's equation E - e sin E = M solved by the fixed Newton iteration
    equals scipy's brentq root to 1e-13 (absolute, |E| up to 20) for mean
    anomalies over several revolutions; 8 of the 12 steps already suffice
    (the claim in generator.components.orbit)."""
    Ms = np.linspace(-20.0, 20.0, 401)
    Msym = ca.SX.sym("M")
    for iters in (8, orb.KEPLER_ITERATIONS):
        F = ca.Function("E", [Msym], [orb.eccentric_from_mean(Msym, e, iters)])
        E = np.array([float(F(x)) for x in Ms])
        ref = np.array([so.brentq(lambda x: x - e * np.sin(x) - M, M - 1.0, M + 1.0, xtol=1e-15)
                        for M in Ms])
        assert np.max(np.abs(E - ref)) < 1e-13


@pytest.mark.parametrize("e", [0.0, 0.3, 0.9])
def test_true_and_eccentric_anomaly(e):
    """theta from E agrees with the half-angle formula tan(theta/2) =
    sqrt((1+e)/(1-e)) tan(E/2) (numpy, unwrapped) to 1e-13, across revolutions,
    and eccentric_from_true inverts it."""
    E = np.linspace(-12.0, 12.0, 241)
    x = ca.SX.sym("x")
    Ft = ca.Function("t", [x], [orb.true_from_eccentric(x, e)])
    Fe = ca.Function("e", [x], [orb.eccentric_from_true(x, e)])
    th = np.array([float(Ft(v)) for v in E])
    ref = 2 * np.arctan2(np.sqrt(1 + e) * np.sin(E / 2), np.sqrt(1 - e) * np.cos(E / 2))
    ref = np.unwrap(ref)
    ref += 2 * np.pi * np.round((E[120] - ref[120]) / (2 * np.pi))   # same branch at E = 0
    assert np.max(np.abs(th - ref)) < 1e-13
    assert np.max(np.abs(np.array([float(Fe(v)) for v in th]) - E)) < 1e-13


@functools.lru_cache(maxsize=None)
def kepler_functions(independent):
    m = Model("kepler_probe")
    e, mu, a = (m.parameter(n, 1.0, "", n) for n in ("e", "mu", "a"))
    o = orb.KeplerOrbit(m, e, mu, a, independent)
    d1 = ca.jacobian(o.theta, m.t)
    d2 = ca.jacobian(d1, m.t)
    return ca.Function("k", [m.t, m.p], [o.theta, o.theta_dot, o.theta_ddot, o.R, o.mu_R3, o.time,
                                         d1, d2, o.h, o.n, o.p])


MU, A = 3.986004418e14, 7.0e6


@pytest.mark.parametrize("e", [0.0, 0.2, 0.7])
def test_kepler_relations(e):
    """Prescribed orbit in time: theta(t) equals an independent scipy
    integration of theta_dot = sqrt(mu/p^3)(1 + e cos theta)^2 (rtol 1e-12, so
    1e-9 rad); the derivatives of the Newton-iterated theta(t) by CasADi AD
    equal the closed forms theta_dot and theta_ddot = -2 theta_dot^2 e sin/(1 + e cos)
    (1e-12 relative: AD of a converged iteration); R^2 theta_dot = h,
    mu/R^3 = theta_dot^2/(1 + e cos theta), theta(period) = 2 pi, and for
    e = 0: Omega = sqrt(mu/R^3)."""
    F = kepler_functions("time")
    p = [e, MU, A]
    P = 2 * np.pi * np.sqrt(A ** 3 / MU)
    ts = np.linspace(0.0, 1.5 * P, 37)
    vals = [np.array([float(v) for v in F(t, p)]) for t in ts]
    th, thd, thdd, R, muR3, time, d1, d2, h, n, pp = np.array(vals).T
    sl = np.sqrt(MU / pp[0] ** 3)
    ref = si.solve_ivp(lambda t, y: [sl * (1 + e * np.cos(y[0])) ** 2], (0, ts[-1]), [0.0],
                       t_eval=ts, rtol=1e-12, atol=1e-13).y[0]
    assert np.max(np.abs(th - ref)) < 1e-9
    assert np.allclose(d1, thd, rtol=1e-12, atol=0)
    assert np.allclose(d2, thdd, rtol=1e-10, atol=1e-12 * np.max(np.abs(thdd)) + 1e-30)
    assert np.allclose(R ** 2 * thd, h, rtol=1e-13)
    assert np.allclose(h, np.sqrt(MU * A * (1 - e ** 2)), rtol=1e-14)
    assert np.allclose(muR3, thd ** 2 / (1 + e * np.cos(th)), rtol=1e-13)
    assert np.allclose(muR3, MU / R ** 3, rtol=1e-13)
    assert np.allclose(time, ts, rtol=0, atol=1e-9)
    assert abs(float(F(P, p)[0]) - 2 * np.pi) < 1e-12
    if e == 0:
        assert np.allclose(thd, np.sqrt(MU / A ** 3), rtol=1e-14)


def test_anomaly_form_inverts_time_form():
    """With theta independent, the physical time t(theta) = (E - e sin E)/n is
    the inverse of theta(t) (1e-9 s over two orbits) and theta_dot, R are the
    same functions of theta (1e-13)."""
    Ft, Fa = kepler_functions("time"), kepler_functions("anomaly")
    p = [0.4, MU, A]
    for th in np.linspace(-1.0, 4 * np.pi, 23):
        ta = Fa(th, p)
        t = float(ta[5])
        tt = Ft(t, p)
        assert abs(float(tt[0]) - th) < 1e-12
        assert abs(float(tt[1]) - float(ta[1])) < 1e-13 * float(ta[1])
        assert abs(float(tt[3]) - float(ta[3])) < 1e-13 * float(ta[3])


def _maccullagh_error(rk, mk, Rvec):
    R = np.linalg.norm(Rvec)
    l = Rvec / R
    with mpmath.workdps(40):
        Rm = [mpmath.mpf(float(v)) for v in Rvec]
        U = -sum(MU * mpmath.mpf(float(m_)) / mpmath.sqrt(sum((Rm[i] + mpmath.mpf(float(r[i]))) ** 2
                                                              for i in range(3)))
                 for m_, r in zip(mk, rk))
        Mtot = sum(mpmath.mpf(float(m_)) for m_ in mk)
        gg_exact = float(U + MU * Mtot / mpmath.sqrt(sum(x ** 2 for x in Rm)))
    J = (mk[:, None, None] * np.einsum("ki,kj->kij", rk, rk)).sum(0)
    I = np.trace(J) * np.eye(3) - J
    gg = float(orb.gravity_gradient(MU / R ** 3, ca.DM(J), ca.DM(l)))
    gi = float(orb.gravity_gradient_inertia(MU / R ** 3, ca.DM(I), ca.DM(l)))
    assert abs(gg - gi) < 1e-12 * abs(gg)
    return abs(gg - gg_exact) / abs(gg)


def test_maccullagh_against_exact_point_mass_potential():
    """MacCullagh's potential -mu M/R + mu/(2R^3)(tr J - 3 l^T J l) against the
    exact -sum mu m_k/|R + r_k| of a cloud of point masses about its mass
    centre (mpmath, 40 digits).  The neglected term is third order: relative
    to the gravity-gradient part it is below 2 r_max/R, and it halves when R
    doubles (0.45..0.55), which a wrong second-order term would not do.  The
    inertia form (products as -int xy dm) gives the same number (1e-12)."""
    rk = RNG.normal(size=(7, 3)) * 5.0
    mk = RNG.uniform(1.0, 3.0, 7)
    rk -= (mk[:, None] * rk).sum(0) / mk.sum()
    Rvec = np.array([1.0, 2.0, -0.5])
    Rvec *= 7.0e6 / np.linalg.norm(Rvec)
    e1 = _maccullagh_error(rk, mk, Rvec)
    e2 = _maccullagh_error(rk, mk, 2 * Rvec)
    rmax = np.max(np.linalg.norm(rk, axis=1))
    assert e1 < 2 * rmax / 7.0e6
    assert 0.45 < e2 / e1 < 0.55


def test_true_anomaly_transform_is_the_chain_rule():
    """rigid_libration with theta as independent variable against the same
    model in time (e = 0.3, random state): q' = q_dot/theta_dot and
    q'' = (q_ddot theta_dot - q_dot theta_ddot)/theta_dot^3 with the closed-form
    Kepler rates; identical physics, so 1e-10 relative."""
    mt = generator.load("rigid_libration")
    ma = generator.load("rigid_libration", independent="anomaly")
    assert ma.independent == "theta" and mt.independent == "t"
    pa = ma.param_vector({"e": 0.3})
    pt = mt.param_vector({"e": 0.3})
    Fa, Ft = ma.functions()["rhs"], mt.functions()["rhs"]
    ko = kepler_functions("anomaly")
    for _ in range(3):
        th = RNG.uniform(0, 2 * np.pi)
        q = RNG.normal(size=3) * 0.3
        qp = RNG.normal(size=3) * 0.2
        vals = ko(th, [0.3, MU, A])
        thd, thdd, t = float(vals[1]), float(vals[2]), float(vals[5])
        xa = np.array(Fa(th, np.concatenate([q, qp]), [], pa)[0]).ravel()
        xt = np.array(Ft(t, np.concatenate([q, thd * qp]), [], pt)[0]).ravel()
        qdd = xt[3:]
        ref = (qdd * thd - thd * qp * thdd) / thd ** 3
        assert np.allclose(xa[:3], qp, rtol=1e-14)
        assert np.allclose(xa[3:], ref, rtol=1e-10, atol=1e-10 * np.max(np.abs(ref)))


def test_bad_input():
    """Unknown independent variable and an anomaly transform of a body-rate
    model are errors naming the option / model."""
    m = Model("probe2")
    e = m.parameter("e", 0.0, "", "e")
    with pytest.raises(DomainError, match="independent"):
        orb.KeplerOrbit(m, e, 1.0, 1.0, "mean")
    m.attitude("hub", "321")
    with pytest.raises(ModelDefinitionError, match="probe2"):
        orb.to_true_anomaly(m, ca.SX(1.0))


def test_gravity_gradient_of_a_rigid_rod_component():
    """add_beam(..., gravity=GravityGradient(n2, l)) adds MacCullagh's
    potential of the beam's own mass about the frame origin: for a rigid rod
    (modes=0) of mass per length rho A from r0 along a1, with a tip mass at
    r0 + L a1, J = rho A (L r0 r0^T + L^2/2 (r0 a1^T + a1 r0^T) + L^3/3 a1 a1^T)
    + m_tip r_tip r_tip^T, and V = n2/2 (tr J - 3 l^T J l).  Closed form
    against the component at a random unit l: exact algebra, 1e-12."""
    m = Model("rod_field", "")
    l = RNG.standard_normal(3)
    l /= np.linalg.norm(l)
    a1, a2 = np.array([0.0, 0.6, 0.8]), np.array([1.0, 0.0, 0.0])
    axes = np.column_stack([a1, a2, np.cross(a1, a2)])
    r0, L, rhoA, mt, n2 = np.array([0.3, -0.2, 0.5]), 4.0, 1.5, 0.7, 2.0e-6
    generator.add_beam(m, generator.Frame(ca.SX.zeros(3)), "rod", L=L, section=generator.Section(rhoA, 1.0, 1.0),
                       root=r0, axes=axes, modes=0, tip=generator.TipBody(mass=mt),
                       gravity=generator.GravityGradient(n2, ca.DM(l)))
    J = rhoA * (L * np.outer(r0, r0) + L ** 2 / 2 * (np.outer(r0, a1) + np.outer(a1, r0)) + L ** 3 / 3 * np.outer(a1, a1))
    rt = r0 + L * a1
    J += mt * np.outer(rt, rt)
    ref = 0.5 * n2 * (np.trace(J) - 3 * l @ J @ l)
    got = float(ca.evalf(ca.SX(m.V)))
    assert abs(got - ref) <= 1e-12 * abs(ref)


def test_gravity_argument_is_checked():
    m = Model("bad_field", "")
    with pytest.raises(generator.ValueTypeError, match=r"add_beam\('b'\): argument 'gravity' must be a generator.GravityGradient"):
        generator.add_beam(m, generator.Frame(ca.SX.zeros(3)), "b", L=1.0, section=generator.Section(1.0, 1.0, 1.0),
                           gravity=(1.0, 0.0, 0.0))
    with pytest.raises(generator.DomainError, match=r"gravity.mu_R3"):
        generator.add_beam(m, generator.Frame(ca.SX.zeros(3)), "b", L=1.0, section=generator.Section(1.0, 1.0, 1.0),
                           gravity=generator.GravityGradient(-1.0, (0.0, 1.0, 0.0)))
