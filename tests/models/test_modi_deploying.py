"""modi_deploying (Modi et al. 1983, AIAA 83-0432) against conservation laws,
closed forms of docs/deploy.md ("Test references"), the fixed-length
appendage models and rigid_libration as limits, and finite differences."""
import functools
import subprocess
import sys
import time

import casadi as ca
import numpy as np
import pytest

import generator
from generator.components import deploy
from generator.core import shapes
from generator.components.beam import add_beam
from generator.core.errors import DomainError, ModelDefinitionError
from generator import Model
from generator.components.plate import add_plate
from generator import Deployment, Frame, Section, TipBody

SMALL = dict(n_beams=1, n_plates=1, beam_modes=1, plate_modes_length=1, plate_modes_width=2)
SOFT = dict(L0=2.0, L1=4.0, EI_v=20.0, EI_w=30.0, D=20.0)      # low frequencies: fast tests


@functools.lru_cache(maxsize=None)
def _load(items):
    return generator.load("modi_deploying", **dict(items))


def model(**opts):
    return _load(tuple(sorted(opts.items())))


def outputs(m, t, x, p, u=()):
    y = np.array(m.functions()["outputs"](t, x, list(u), p)).ravel()
    return dict(zip(m.output_names, y))


def test_headline_configuration_54_states_and_derivation_time():
    """Defaults = the paper's worked case: six beams, two modes per direction,
    prescribed Kepler orbit: 3 + 2 s N_b = 27 coordinates, 54 first-order
    equations (Modi et al. sec. 4.6; docs/deploy.md).  Building the model from its file and
    deriving the equations takes seconds (measured ~3.5 s here; bound 60 s)."""
    t0 = time.perf_counter()
    m = generator.load("modi_deploying")
    eq = m.equations()
    elapsed = time.perf_counter() - t0
    print(f"modi_deploying headline: model file to equations in {elapsed:.2f} s")
    assert eq.nx == 54 and eq.q.numel() == 27
    assert m.state_names[:3] == ["body_gamma", "body_beta", "body_alpha"]
    assert elapsed < 60.0
    assert m.stiff and m.independent == "t"


def test_equation_count_with_orbit_coordinates():
    """With R_c and theta as coordinates the count is 5 + p r N_p + 2 s N_b
    (Modi et al. sec. 4.6; docs/deploy.md): two plates with p = r = 2 and two beams with
    s = 2 give 5 + 8 + 8 = 21 coordinates, 42 states."""
    m = generator.load("modi_deploying", n_plates=2, n_beams=2, orbit="coordinates")
    p, r, Np, s, Nb = 2, 2, 2, 2, 2
    assert len(m.coords) == 5 + p * r * Np + 2 * s * Nb
    assert m.state_names[:2] == ["orbit_R", "orbit_theta"]
    assert m.equations().nx == 2 * (5 + p * r * Np + 2 * s * Nb)


def test_orbit_coordinates_follow_kepler():
    """orbit=coordinates (R_c, theta integrated with T_orb = 1/2 M (R_dot^2 +
    R^2 theta_dot^2), -mu M/R and the gravity gradient), started at perigee of
    an e = 0.1 orbit: theta(t) and R(t) follow Kepler's equation solved
    independently (1e-8 rad, 1e-9 relative; the gravity-gradient coupling is
    ~I/(M R^2) = 1e-11), and the eccentricity-forced pitch libration equals
    the prescribed-orbit model's (1e-7 rad of 0.67 rad)."""
    import scipy.optimize as so
    P = dict(e=0.1, L0=20.0, L1=20.0)
    mc = model(beam_modes=0, orbit="coordinates")
    mp = model(beam_modes=0)
    tc = mc.simulate(3000.0, 100.0, params=P)
    tp = mp.simulate(3000.0, 100.0, params=P)
    e, mu, a = 0.1, 3.986004418e14, 7.0e6
    n = np.sqrt(mu / a ** 3)
    E = np.array([so.brentq(lambda x: x - e * np.sin(x) - n * t, -1, n * t + 1, xtol=1e-15) for t in tc.t])
    th = 2 * np.arctan(np.sqrt((1 + e) / (1 - e)) * np.tan(E / 2))
    th = np.where(th < -1e-12, th + 2 * np.pi, th)
    assert np.max(np.abs(tc.state("orbit_theta") - th)) < 1e-8
    assert np.max(np.abs(tc.state("orbit_R") - a * (1 - e * np.cos(E)))) < 1e-9 * a
    assert np.max(np.abs(tc.state("body_alpha") - tp.state("body_alpha"))) < 1e-7
    assert np.max(np.abs(tp.state("body_alpha"))) > 0.5


@pytest.mark.parametrize("profile", ["constant_rate", "exponential", "s_curve", "input"])
def test_angular_momentum_conserved_gravity_off(profile):
    """Gravity off (mu = 0, so the orbital frame is inertial): the total
    angular momentum H = int r x V dm about the instantaneous mass centre,
    assembled independently of the equations (generator.components.deploy.Assembly), is
    constant in inertial axes along a deployment L0 = 2 -> L1 = 4 m of an
    asymmetric vehicle (one beam, one plate: the mass centre moves by 1.2 cm)
    that is tumbling and vibrating, for every profile, to integrator
    tolerance (1e-10 relative; rtol 1e-11).  constant_rate and exponential
    stop impulsively at t_deploy: the jump keeps the momenta continuous.
    With profile=input the driven length follows L0 + L_ddot t^2/2 (1e-12)."""
    m = model(**SMALL, profile=profile)
    P = dict(SOFT, mu=0.0)
    u = []
    kw = {}
    if profile == "input":
        kw["inputs"] = {"L_ddot": 0.04}
        u = [0.04]
    else:
        P["t_deploy"] = 10.0
    init = {"body_alpha_dot": 0.1, "body_beta_dot": 0.05, "body_gamma_dot": -0.03,
            "beam1_y1": 0.01, "plate1_h2_1": 0.005}
    tr = m.simulate(12.0, 0.5, params=P, init=init, **kw)
    p = m.param_vector(P)
    F = m.functions()["momentum"]
    h = np.array([np.array(F(t, x, p)).ravel() for t, x in zip(tr.t, tr.x)])
    assert np.max(np.abs(h - h[0])) < 1e-10 * np.linalg.norm(h[0])
    y0, y1 = outputs(m, 0.0, tr.x[0], p, u), outputs(m, tr.t[-1], tr.x[-1], p, u)
    if profile == "input":     # the driven coordinate (Model.drive) follows L0 + L_ddot t^2/2 exactly
        assert np.allclose(tr.state("deploy_L"), 2.0 + 0.02 * tr.t ** 2, rtol=1e-12)
        assert np.allclose(tr.state("deploy_L_dot"), 0.04 * tr.t, rtol=1e-12, atol=1e-14)
    L_end = tr.state("deploy_L")[-1] if profile == "input" else y1["L"]
    assert L_end > 3.9                                   # the deployment happened
    assert abs(np.hypot(y1["cm_y"], y1["cm_z"]) - np.hypot(y0["cm_y"], y0["cm_z"])) > 5e-3


def test_rigid_rods_deploying_in_spin():
    """Rigid rods (beam_modes = 0) deploying radially from a body spinning
    about x with gravity off: omega(t) = omega0 I(0)/I(t) (docs/deploy.md)
    with I_xx(t) = Ixx + 4 [rhoA ((r + L)^3 - r^3)/3 + rhoA (L1 - L) r^2]
    (the four beams along +-y, +-z; stowed mass at the roots), 1e-8."""
    m = model(beam_modes=0)
    P = dict(L0=2.0, L1=20.0, t_deploy=100.0, mu=0.0)
    pv = m.resolve_params(P)
    w0 = 0.05
    tr = m.simulate(150.0, 5.0, params=P, init={"body_alpha_dot": w0})
    p = m.param_vector(P)
    rA, r = pv["rhoA"], pv["r_hub"]
    L = np.array([outputs(m, t, x, p)["L"] for t, x in zip(tr.t, tr.x)])
    I = pv["Ixx"] + 4 * (rA * ((r + L) ** 3 - r ** 3) / 3 + rA * (20.0 - L) * r ** 2)
    assert np.max(np.abs(tr.state("body_alpha_dot") - w0 * I[0] / I)) < 1e-8 * w0
    assert L[-1] == 20.0 and tr.state("body_alpha_dot")[-1] < 0.4 * w0


def test_zero_modes_reproduce_rigid_libration():
    """Zero modes and constant length (L0 = L1): the right-hand side equals
    rigid_libration's with the total inertia Ixx + 4 rhoA ((r + L)^3 - r^3)/3
    etc. (closed-form rod inertia), eccentric orbit e = 0.2, at random states
    and times (1e-12 relative)."""
    m = model(beam_modes=0)
    P = dict(L0=20.0, L1=20.0, e=0.2)
    pv = m.resolve_params(P)
    rod = pv["rhoA"] * ((pv["r_hub"] + 20.0) ** 3 - pv["r_hub"] ** 3) / 3
    R = generator.load("rigid_libration")
    pr = R.param_vector({"Ixx": pv["Ixx"] + 4 * rod, "Iyy": pv["Iyy"] + 4 * rod,
                         "Izz": pv["Izz"] + 4 * rod, "e": 0.2})
    f1, f2 = m.functions()["rhs"], R.functions()["rhs"]
    rng = np.random.default_rng(3)
    for _ in range(4):
        t, x = rng.uniform(0, 6000), rng.normal(size=6) * 0.3
        a = np.array(f1(t, x, [], m.param_vector(P))[0]).ravel()
        b = np.array(f2(t, x, [], pr)[0]).ravel()
        assert np.max(np.abs(a - b)) < 1e-12 * np.max(np.abs(b))


def test_jacobi_integral_constant_length_circular_orbit():
    """Constant length (L0 = L1) in a circular orbit: no explicit time
    dependence in the orbital frame, so the Jacobi integral p.v - L is
    conserved by coupled libration and vibration with gravity gradient, to
    integrator accuracy: Adams at rtol 1e-12, atol 1e-14 (the drift, 4e-11
    relative to max|T| + max|V|, shrinks with the tolerance; BDF's numerical
    damping would add a secular drift), bound 2e-10."""
    m = model(**SMALL)
    P = dict(SOFT, L0=4.0, L1=4.0)
    tr = m.simulate(20.0, 0.5, params=P, init={"body_alpha": 0.2, "body_beta_dot": 1e-3,
                                                "beam1_y1": 0.02, "plate1_h1_1": -0.01},
                    method="adams", rtol=1e-12, atol=1e-14)
    J = tr.energy["jacobi"]
    scale = np.max(np.abs(tr.energy["T"])) + np.max(np.abs(tr.energy["V"]))
    assert np.max(np.abs(J - J[0])) < 2e-10 * scale
    assert np.ptp(tr.energy["E"]) > 1e-6 * scale        # T + V itself is not conserved


# ---- L_dot = 0 reproduces the fixed-length appendages -------------------------------------
def _spinning(deploying):
    """models/spinning_beam rebuilt, its length either the parameter L or a
    deployment profile from L to L (an expression of t with L_dot = 0)."""
    m = Model("spinning_beam", "")
    L = m.parameter("L", 10.0, "m", "beam length", ">0")
    rhoA = m.parameter("rhoA", 2.0, "kg/m", "", ">0")
    EIf = m.parameter("EI_flap", 400.0, "N*m^2", "", ">0")
    EIc = m.parameter("EI_chord", 800.0, "N*m^2", "", ">0")
    R = m.parameter("R", 1.0, "m", "", ">=0")
    Om = m.parameter("Omega", 1.0, "rad/s", "")
    kw = {}
    if deploying:
        prof = deploy.deployment_profile("s_curve", m.t, L, L, 5.0)
        L, kw = prof.L, {"deployment": Deployment(rate=prof.L_dot)}
    add_beam(m, Frame(ca.vertcat(0, 0, Om)), "beam", L=L, section=Section(rhoA, EIc, EIf), root=(R, 0, 0),
             modes=3, **kw)
    return m


def _plate(deploying):
    m = Model("cantilever_plate", "")
    a = m.parameter("a", 1.0, "m", "", ">0")
    b = m.parameter("b", 0.7, "m", "", ">0")
    Om = m.parameter("Omega", 0.3, "rad/s", "")
    kw = {}
    if deploying:
        prof = deploy.deployment_profile("constant_rate", m.t, a, a, 5.0)
        a, kw = prof.L, {"deployment": Deployment(rate=prof.L_dot)}
    add_plate(m, Frame(ca.vertcat(Om, 0.2 * Om, 0)), "plate", a=a, b=b, rho_h=27.0, D=6400.0, nu=0.3,
              root=(0.5, 0, 0), modes_length=2, modes_width=3, **kw)
    return m


@pytest.mark.parametrize("build", [_spinning, _plate])
def test_constant_length_reproduces_fixed_length_appendage(build):
    """A deploying appendage whose profile runs from L to L (L(t) an
    expression of t, L_dot = 0) gives the same mass matrix and forcing as
    the fixed-length component (spinning_beam, a spinning cantilever plate)
    at random (t, x): the convective slots multiply L_dot = 0, so 1e-12
    relative.  The spinning beam also equals the catalogue spinning_beam."""
    fixed, dep = build(False), build(True)
    assert dep.parts[-1][2].endswith("deploying") or "deploying" in dep.parts[-1][2]
    ef, ed = fixed.equations(), dep.equations()
    Ff = ca.Function("f", [ef.t, ef.x, ef.p], [ef.M, ef.f])
    Fd = ca.Function("d", [ed.t, ed.x, ed.p], [ed.M, ed.f])
    rng = np.random.default_rng(11)
    p = fixed.param_vector()
    for _ in range(4):
        t, x = rng.uniform(0, 10), rng.normal(size=ef.nx) * 0.05
        Mf, ff = (np.array(v, float) for v in Ff(t, x, p))
        Md, fd = (np.array(v, float) for v in Fd(t, x, p))
        assert np.allclose(Md, Mf, rtol=0, atol=1e-12 * np.max(np.abs(Mf)))
        assert np.allclose(fd, ff, rtol=0, atol=1e-12 * np.max(np.abs(ff)))
    if build is _spinning:
        cat = generator.load("spinning_beam", modes=3).equations()
        x = rng.normal(size=ef.nx) * 0.05
        a = np.array(ca.Function("c", [cat.x, cat.p], [cat.f])(x, p), float)
        b = np.array(ca.Function("c", [ef.x, ef.p], [ef.f])(x, p), float)
        assert np.allclose(a, b, rtol=0, atol=1e-13 * np.max(np.abs(a)))


# ---- mass centre and inertia --------------------------------------------------------
@pytest.mark.parametrize("opts", [{}, {"n_plates": 2, "n_beams": 2}])
def test_symmetric_deployment_keeps_mass_centre_and_products_zero(opts):
    """Opposite appendages deploying together, undeflected: C stays at O_r
    and the products of inertia vanish through the deployment (1e-14); for
    the six beams the inertia is the closed form Ixx + 4 [rhoA ((r + L)^3 -
    r^3)/3 + rhoA (L1 - L) r^2] (1e-12), the mass is conserved (1e-13)."""
    m = model(**opts)
    p = m.param_vector()
    pv = m.resolve_params()
    x = np.zeros(m.equations().nx)
    for t in (0.0, 150.0, 300.0, 599.0, 700.0):
        y = outputs(m, t, x, p)
        assert max(abs(y["cm_x"]), abs(y["cm_y"]), abs(y["cm_z"])) < 1e-14
        assert max(abs(y["I_xy"]), abs(y["I_xz"]), abs(y["I_yz"])) < 1e-14 * y["I_xx"]
        if not opts:
            L, rA, r = y["L"], pv["rhoA"], pv["r_hub"]
            I = 4 * (rA * ((r + L) ** 3 - r ** 3) / 3 + rA * (pv["L1"] - L) * r ** 2)
            for ax in "xyz":
                assert abs(y[f"I_{ax}{ax}"] - (pv[f"I{ax}{ax}"] + I)) < 1e-12 * y["I_xx"]
            assert abs(y["mass"] - (pv["M_r"] + 6 * rA * pv["L1"])) < 1e-13 * y["mass"]


def test_antisymmetric_deflection_shifts_mass_centre_linearly():
    """Beams +z and -z (a2 = x for both) deflected by the same P in mode 1
    (antisymmetric about O_r) shift C along x by 2 rhoA L P int psi_1 / M with
    int_0^1 psi_1 = 2 sigma_1/lambda_1 (docs/shapes.md), exactly
    linear in P (1e-12); the mirror deflection (-P on -z) leaves C at O_r."""
    m = model()
    pv = m.resolve_params()
    p = m.param_vector()
    names = m.state_names
    lam, sig = shapes.clamped_free_roots(1)[0], shapes.clamped_free_sigma(1)[0]
    for t in (0.0, 300.0):
        cx = []
        for P in (1e-2, 2e-2):
            x = np.zeros(len(names))
            x[names.index("beam3_y1")] = P
            x[names.index("beam4_y1")] = P
            y = outputs(m, t, x, p)
            M = pv["M_r"] + 6 * pv["rhoA"] * pv["L1"]
            ref = 2 * pv["rhoA"] * y["L"] * P * 2 * sig / lam / M
            assert abs(y["cm_x"] - ref) < 1e-12 * abs(ref)
            assert abs(y["cm_y"]) < 1e-16 and abs(y["cm_z"]) < 1e-16
            cx.append(y["cm_x"])
            x[names.index("beam4_y1")] = -P
            y = outputs(m, t, x, p)
            assert max(abs(y["cm_x"]), abs(y["cm_y"]), abs(y["cm_z"])) < 1e-16
        assert abs(cx[1] - 2 * cx[0]) < 1e-12 * abs(cx[1])


def test_single_beam_mass_centre_closed_form():
    """One uniform beam deploying from its root with the stowed mass at the
    root: C - C0 = rhoA (L^2 - L0^2)/(2M) e_xi (docs/deploy.md), 1e-13."""
    m = model(n_beams=1)
    pv = m.resolve_params()
    p = m.param_vector()
    x = np.zeros(m.equations().nx)
    M = pv["M_r"] + pv["rhoA"] * pv["L1"]
    c0 = outputs(m, 0.0, x, p)["cm_y"]
    for t in (100.0, 300.0, 650.0):
        y = outputs(m, t, x, p)
        ref = pv["rhoA"] * (y["L"] ** 2 - pv["L0"] ** 2) / (2 * M)
        assert abs(y["cm_y"] - c0 - ref) < 1e-13 * max(abs(ref), 1e-3)
        assert abs(y["cm_x"]) < 1e-16 and abs(y["cm_z"]) < 1e-16


def test_material_rate_convective_term():
    """The deflection's material rate P_dot psi(x) + P psi'(x) (L_dot/L)(1 - x)
    (Modi et al. sec. 4.2; docs/deploy.md): at mid-span d V/d P_i = psi_i'(1/2) L_dot/(2L)
    (transverse, non-rotating beam, no stiffening), and at the tip the
    convective term vanishes; the axial velocity is L_dot everywhere (1e-14)."""
    m = Model("probe")
    L = m.parameter("L", 3.0, "m", "")
    Ld = m.parameter("Ld", 0.7, "m/s", "")
    bm = add_beam(m, Frame.fixed(), "b", L=L, deployment=Deployment(rate=Ld), section=Section(1.0, 1.0, 1.0),
                  modes=3,
                  stiffening=False)
    el = bm.elements[0]
    fam = shapes.ClampedFree(3)
    for xs in (0.5, 1.0):
        V = el.dom.evaluate(el.V, (xs,))
        dV = ca.Function("dv", [m.p, m.q, m.v], [ca.jacobian(V, bm.P), V])
        J, Vv = dV([3.0, 0.7], np.zeros(6), np.zeros(6))
        ref = fam.values(np.array([xs]), 1)[:, 0] * 0.7 / 3.0 * (1 - xs)
        assert np.allclose(np.array(J)[1], ref, atol=1e-14)      # a2 = body y
        assert abs(float(Vv[0]) - 0.7) < 1e-15


def _fs_along_particles(L, Ld, Z, Zd, h=1e-5):
    """Reference for int_0^1 x^k Dfs/Dt dx, k = 0, 1, 2: fs(x) = Z^T F(x) Z/(2L),
    F_ij(x) = int_0^x psi_i' psi_j' (numpy's 40-point Gauss-Legendre on [0, x],
    exact to rounding for these smooth integrands), followed along the
    particle paths xi = x L + L_dot t with L(t) = L + L_dot t, Z(t) = Z + Z_dot t,
    and differentiated by central differences in t (40-point Gauss in x)."""
    fam = shapes.ClampedFree(Z.shape[-1])
    xs, ws = np.polynomial.legendre.leggauss(40)
    xs, ws = 0.5 * (xs + 1), 0.5 * ws

    def F(x):
        d = fam(x * xs, 1)                          # (n, 40)
        return x * (d * ws) @ d.T

    def fs(x, t):
        Lt, Zt = L + Ld * t, Z + Zd * t
        G = F((x * L + Ld * t) / Lt)
        return sum(z @ G @ z for z in np.atleast_2d(Zt)) / (2 * Lt)
    return [sum(w * x ** k * (fs(x, h) - fs(x, -h)) / (2 * h) for x, w in zip(xs, ws))
            for k in range(3)]


def test_foreshortening_material_rate():
    """The material rate of the foreshortening of a deploying beam and plate
    (the axial velocity of a particle is L_dot - Dfs/Dt) against finite
    differences of fs along the particle paths xi_dot = L_dot
    (_fs_along_particles): the moments int x^k Dfs/Dt for k = 0, 1, 2 and the
    total axial momentum of the material, rho L (L_dot - int Dfs/Dt), to
    1e-9 relative (central-difference error ~1e-11)."""
    from generator.components.beam import _fs_rate_moment
    L, Ld = 3.0, 0.7
    P, Pd = np.array([0.05, -0.02]), np.array([0.3, 0.1])
    m = Model("probe_fs")
    bm = add_beam(m, Frame.fixed(), "b", L=L, deployment=Deployment(rate=Ld), section=Section(1.0, 1.0, 1.0),
                  modes=2)
    el = bm.elements[0]
    q, v = np.r_[P, 0, 0], np.r_[Pd, 0, 0]
    ref = _fs_along_particles(L, Ld, P, Pd)
    for k in range(3):
        e = _fs_rate_moment(el.dom, bm.fam, (k,), bm.P, bm.Q, bm.Pd, bm.Qd, L, Ld)
        assert abs(float(ca.Function("f", [m.q, m.v], [e])(q, v)) - ref[k]) < 1e-9 * abs(ref[k])
    ax = float(ca.Function("g", [m.q, m.v], [el.integral(lambda r, V: V[0])])(q, v))
    assert abs(ax - L * (Ld - ref[0])) < 1e-9 * abs(ax)
    # plate: width functions orthonormal on [0, 1], so int dzeta of fs sums the rows of H
    mp = Model("probe_fs_plate")
    H = np.array([[0.04, -0.01], [0.02, 0.03]])
    Hd = np.array([[0.2, 0.1], [-0.1, 0.3]])
    pl = add_plate(mp, Frame.fixed(), "pl", a=L, deployment=Deployment(rate=Ld), b=0.8, rho_h=1.0, D=1.0, nu=0.3,
                   modes_length=2, modes_width=2)
    el = pl.elements[0]
    ref = _fs_along_particles(L, Ld, H, Hd)
    ax = float(ca.Function("g", [mp.q, mp.v], [el.integral(lambda r, V: V[0])])(H.ravel(), Hd.ravel()))
    assert abs(ax - L * 0.8 * (Ld - ref[0])) < 1e-9 * abs(ax)


def test_modal_stiffness_grows_like_L_cubed():
    """The beam's modal stiffness is EI lambda_n^4/L^3 (Modi et al. sec. 4.5):
    K of the linearization with gravity off at L = 2 and 4 m (1e-10
    relative), so it grows like L^-3 as L -> 0 (the reason for BDF)."""
    m = model(n_beams=2, beam_modes=2)
    lam = shapes.clamped_free_roots(2)
    names = m.state_names
    for Lv in (2.0, 4.0):
        lin = m.linearize(params=dict(L0=Lv, L1=Lv, mu=0.0))
        pv = lin.params
        for i in range(2):
            k = names.index(f"beam1_y{i + 1}")
            ref = pv["EI_v"] * lam[i] ** 4 / Lv ** 3
            assert abs(lin.K[k, k] - ref) < 1e-10 * ref


# ---- the LTV linearization and the nonlinear toggle ---------------------------------------
def test_nonlinear_off_is_the_ltv_linearization():
    """nonlinear=off (energies to second order in libration and deformation)
    gives exactly the linearization of the full equations along the nominal
    x = 0 during a deployment: M_off(t) = M(t, 0) and f_off(t, x) = f(t, 0) +
    df/dx(t, 0) x (1e-10), affine in x; generator.analysis.ltv's A(t) equals central
    differences of the nonlinear ODE (1e-6) and f0(t) its value at x0(t)."""
    from generator.analysis.ltv import ltv_function
    on, off = model(**SMALL), model(**SMALL, nonlinear="off")
    P = dict(SOFT, t_deploy=10.0, e=0.1)
    p = on.param_vector(P)
    e1, e0 = on.equations(), off.equations()
    F1 = ca.Function("on", [e1.t, e1.x, e1.p], [e1.M, e1.f, ca.jacobian(e1.f, e1.x)])
    F0 = ca.Function("off", [e0.t, e0.x, e0.p], [e0.M, e0.f])
    rng = np.random.default_rng(5)
    nx = e1.nx
    for t in (2.0, 6.5):
        M1, f1, J1 = (np.array(v, float) for v in F1(t, np.zeros(nx), p))
        x = rng.normal(size=nx) * 0.1
        M0, f0x = (np.array(v, float) for v in F0(t, x, p))
        _, f02 = (np.array(v, float) for v in F0(t, 2 * x, p))
        _, f00 = (np.array(v, float) for v in F0(t, np.zeros(nx), p))
        sc = np.max(np.abs(J1 @ x)) + np.max(np.abs(f1))
        assert np.allclose(M0, M1, rtol=0, atol=1e-10 * np.max(np.abs(M1)))
        assert np.allclose(f0x.ravel(), (f1.ravel() + J1 @ x), rtol=0, atol=1e-10 * sc)
        assert np.allclose(f02 - f00, 2 * (f0x - f00), rtol=0, atol=1e-10 * sc)
    L = ltv_function(on)
    ode = on.functions()["rhs"]
    x0, _, f0, A, _ = (np.array(v, float) for v in L(6.5, p))
    assert np.allclose(f0.ravel(), np.array(ode(6.5, x0, [], p)[0]).ravel(), rtol=1e-14, atol=0)
    h = 1e-6
    Afd = np.column_stack([(np.array(ode(6.5, x0.ravel() + h * ek, [], p)[0]) -
                            np.array(ode(6.5, x0.ravel() - h * ek, [], p)[0])).ravel() / (2 * h)
                           for ek in np.eye(nx)])
    assert np.allclose(A, Afd, rtol=1e-6, atol=1e-6 * np.max(np.abs(A)))
    assert np.max(np.abs(f0)) > 0                       # the deployment forces the nominal


def test_toggles():
    """The build-option toggles do what they say: cm_shift=off keeps C at O_r;
    inertia_change=off freezes the stowed mass (total mass M_r + rho (L + L1 - L0)
    grows); deploy_rate_terms=off changes the equations only by terms with
    L_dot (identical at constant length, different during deployment);
    stiffening=off removes the foreshortening (different equations)."""
    P = dict(SOFT, t_deploy=10.0)
    base = model(**SMALL)
    nx = base.equations().nx
    x = np.random.default_rng(2).normal(size=nx) * 0.05
    p = base.param_vector(P)
    pv = base.resolve_params(P)
    y = outputs(model(**SMALL, cm_shift="off"), 5.0, x, p)
    assert y["cm_x"] == 0 and y["cm_y"] == 0 and y["cm_z"] == 0
    assert abs(outputs(base, 5.0, x, p)["cm_y"]) > 1e-3
    yi = outputs(model(**SMALL, inertia_change="off"), 5.0, x, p)
    rho = pv["rhoA"] + pv["rho_h"] * pv["width"]
    assert abs(yi["mass"] - (pv["M_r"] + rho * (yi["L"] + pv["L1"] - pv["L0"]))) < 1e-12 * yi["mass"]
    assert abs(outputs(base, 5.0, x, p)["mass"] - (pv["M_r"] + rho * pv["L1"])) < 1e-12 * yi["mass"]

    def xdot(m, t, prm):
        return np.array(m.functions()["rhs"](t, x, [], m.param_vector(prm))[0]).ravel()
    norate = model(**SMALL, deploy_rate_terms="off")
    const = dict(P, L0=3.0, L1=3.0)
    assert np.allclose(xdot(norate, 5.0, const), xdot(base, 5.0, const), rtol=1e-13, atol=1e-15)
    assert not np.allclose(xdot(norate, 5.0, P), xdot(base, 5.0, P), rtol=1e-6)
    assert not np.allclose(xdot(model(**SMALL, stiffening="off"), 5.0, P), xdot(base, 5.0, P),
                           rtol=1e-6)


def test_true_anomaly_form_of_a_deployment():
    """independent=anomaly: the deployment runs on t(theta); the right-hand
    side is the time form's by the chain rule, q'' = (q_ddot theta_dot - q_dot
    theta_ddot)/theta_dot^3 (e = 0.2, random state during the deployment,
    1e-9 relative)."""
    mt, ma = model(**SMALL), model(**SMALL, independent="anomaly")
    assert ma.independent == "theta"
    P = dict(SOFT, e=0.2, t_deploy=3000.0, L1=20.0)
    yk = generator.load("rigid_libration", independent="anomaly")
    rng = np.random.default_rng(9)
    n = len(mt.coords)
    th = 0.7
    pk = yk.param_vector({"e": 0.2})
    k = dict(zip(yk.output_names, np.array(yk.functions()["outputs"](th, np.zeros(6), [], pk)).ravel()))
    t = k["time"]
    e = 0.2
    thd = k["orbit_rate"]
    thdd = -2 * thd ** 2 * e * np.sin(th) / (1 + e * np.cos(th))
    q, qp = rng.normal(size=n) * 0.05, rng.normal(size=n) * 0.02
    xa = np.array(ma.functions()["rhs"](th, np.concatenate([q, qp]), [], ma.param_vector(P))[0]).ravel()
    xt = np.array(mt.functions()["rhs"](t, np.concatenate([q, thd * qp]), [], mt.param_vector(P))[0]).ravel()
    ref = (xt[n:] * thd - thd * qp * thdd) / thd ** 3
    assert 0 < t < 3000.0
    assert np.allclose(xa[n:], ref, rtol=1e-9, atol=1e-9 * np.max(np.abs(ref)))


def test_cli_simulates_a_deployment():
    """``simulate modi_deploying`` (headline configuration) from the command
    line through a short deployment: CSV with t, 54 states, the outputs
    (12 beam tips, centre of mass, inertia, L, L_dot, mass, orbit angle and
    rate: 26), E; the pitch lags as the inertia grows (alpha < 0 at the
    end) and the beams reach L1 = 6 m."""
    run = [sys.executable, "-m", "generator", "--quiet", "simulate", "modi_deploying",
           "--set", "L0=4", "--set", "L1=6", "--set", "t_deploy=10", "--t-end", "10", "--dt", "5",
           "--csv"]
    out = subprocess.run(run, capture_output=True, text=True, check=True).stdout.splitlines()
    head = out[0].split(",")
    assert len(head) == 1 + 54 + 26 + 1 and head[3] == "body_alpha"
    assert head[55:57] == ["beam1_tip_y", "beam1_tip_z"] and head[-1] == "E"
    last = [float(v) for v in out[-1].split(",")]
    assert last[0] == 10.0 and last[3] < 0
    assert last[head.index("L")] == pytest.approx(6.0, rel=1e-12)


def test_bad_options():
    """Errors name the offending option or appendage."""
    with pytest.raises(DomainError, match="n_beams"):
        generator.load("modi_deploying", n_beams=7)
    with pytest.raises(DomainError, match="independent=anomaly"):
        generator.load("modi_deploying", orbit="coordinates", independent="anomaly")
    with pytest.raises(DomainError, match="profile=input"):
        generator.load("modi_deploying", profile="input", independent="anomaly")
    m = Model("probe3")
    L = deploy.deployment_profile("s_curve", m.t, 1.0, 2.0, 3.0).L
    with pytest.raises(ModelDefinitionError, match=r"TipBody\(inertia"):
        add_beam(m, Frame.fixed(), "b", L=L, section=Section(1.0, 1.0, 1.0), tip=TipBody(inertia=(1, 1, 1)))
    with pytest.raises(DomainError, match="profile"):
        deploy.deployment_profile("linear", m.t, 1.0, 2.0, 3.0)


#: The generated C against CasADi's virtual machine evaluating the same SX
#: graph: the operations are the same, so only rounding differs (relative to
#: max|f| or max|J| at that point).
TOL_C_VS_CASADI = 1e-12
#: Jacobi-integral drift over the 100 s at full length after the deployment,
#: relative to max|T| + max|V|: BDF at the CLI's rtol 1e-11 (measured 5.8e-13;
#: the bound leaves a factor ~17 for other machines' rounding and step choices).
TOL_JACOBI_AFTER_DEPLOYMENT = 1e-11


def _cli_generate(tmp_path, variant, *options):
    """``python -m generator generate modi_deploying [--option ...]`` into
    tmp_path; returns the variant's folder."""
    opts = [a for o in options for a in ("--option", o)]
    subprocess.run([sys.executable, "-m", "generator", "--quiet", "generate", "modi_deploying", *opts,
                    "-o", str(tmp_path)], check=True)
    return tmp_path / variant


def _make_shared(d, flags):
    """The variant's own Makefile, ``make -j2 shared`` with ``flags``: it must
    succeed without a single diagnostic; returns the loaded library."""
    from generator import codegen
    r = subprocess.run(["make", "-s", "-j2", "-C", str(d), "shared"] + flags, capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr.strip() == "", r.stderr[-3000:]
    return codegen.load(str(d), library=str(d / "build" / f"lib{d.name}.so"))


@pytest.mark.slow
def test_headline_c_generates_compiles_and_simulates_a_full_deployment(tmp_path):
    """The issue's done-when, end to end, for the headline variant (six
    beams, 54 states).  ``generate modi_deploying`` from the CLI writes it; its
    own Makefile (``make -j2 shared``: strict flags, -Werror, the large
    derivative units at -O1) compiles it without a diagnostic; the CLI's
    ``simulate`` runs the full deployment (L 2 -> 20 m over 600 s by the
    s-curve, then 100 s at full length, from a 0.02 rad roll).  Along that
    trajectory:

    * the compiled C rhs equals CasADi's at every output time, and the C
      Jacobians at the start, mid-deployment and end (TOL_C_VS_CASADI), so the
      C is right wherever the deployment takes the state, stiff start
      (L^-2 frequencies) included;
    * once the length is constant (t >= t_deploy, circular orbit) the Jacobi
      integral p.v - L, computed independently of the equations of motion
      from the energies, stays constant (TOL_JACOBI_AFTER_DEPLOYMENT);
    * the physics shows: the pitch lags as the inertia grows (alpha < 0) and
      the tips deflect."""
    import codegen_support as cs
    d = _cli_generate(tmp_path, "modi_deploying")
    # the simulation runs while gcc compiles (the jac unit is the long pole of
    # make -j2, so a core is free for most of the build)
    run = [sys.executable, "-m", "generator", "--quiet", "simulate", "modi_deploying",
           "--init", "body_gamma=0.02", "--t-end", "700", "--dt", "25", "--csv"]
    sim = subprocess.Popen(run, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lib = _make_shared(d, cs.make_flags(str(d), "modi_deploying"))
    finally:
        out, err = sim.communicate()
    assert sim.returncode == 0, err[-3000:]
    m = model()
    F = m.functions()
    p = np.array(m.param_vector(), float)
    x0, u0 = lib.operating_point(p)

    rows = out.splitlines()
    head = rows[0].split(",")
    data = np.array([[float(v) for v in ln.split(",")] for ln in rows[1:]])
    t_out, X = data[:, 0], data[:, [head.index(n) for n in m.state_names]]
    assert t_out[-1] == 700.0 and X[0, m.state_names.index("body_gamma")] == 0.02
    assert np.allclose(np.delete(X[0], m.state_names.index("body_gamma")),
                       np.delete(x0, m.state_names.index("body_gamma")), rtol=0, atol=1e-15)

    for t, x in zip(t_out, X):
        ref = np.array(F["rhs"](t, x, [], p)[0]).ravel()
        assert np.max(np.abs(lib.rhs(t, x, u0, p) - ref)) <= TOL_C_VS_CASADI * np.max(np.abs(ref)), t
    for k in (0, len(t_out) // 2, -1):
        Jref = np.array(F["jac"](t_out[k], X[k], [], p)[0])
        Jc = lib.jac(t_out[k], X[k], u0, p)[0]
        assert np.max(np.abs(Jc - Jref)) <= TOL_C_VS_CASADI * np.max(np.abs(Jref)), t_out[k]

    E = np.array([np.array(F["energy"](t, x, p)).ravel() for t, x in zip(t_out, X)])
    T, V, J = E[:, 0], E[:, 1], E[:, 3]
    after = t_out >= m.resolve_params()["t_deploy"]
    drift = np.ptp(J[after]) / (np.max(np.abs(T)) + np.max(np.abs(V)))
    assert drift < TOL_JACOBI_AFTER_DEPLOYMENT, drift
    assert np.ptp(J) > 1e3 * np.ptp(J[after])           # the deployment itself does work

    alpha = X[:, m.state_names.index("body_alpha")]
    assert alpha[-1] < 0 and np.max(np.abs(X[:, 3:m.equations().q.numel()])) > 1e-6


@pytest.mark.slow
def test_two_plates_two_beams_generates_and_compiles(tmp_path):
    """The issue's second configuration (two plates, two beams: 3 + 2*2*2 +
    2*2*2 = 19 DOF) from the CLI: ``generate modi_deploying --option
    n_plates=2 --option n_beams=2`` writes a complete variant (11 MB of C);
    its Makefile compiles every unit under the strict flags without a
    diagnostic (-O0 here: the optimised build of the same templates is the
    headline test's; this one is about the configuration); the C rhs and
    Jacobians equal CasADi's (TOL_C_VS_CASADI) at a mid-deployment state."""
    import codegen_support as cs
    d = _cli_generate(tmp_path, "modi_deploying_n_beams2_n_plates2", "n_plates=2", "n_beams=2")
    lib = _make_shared(d, [f"{k}={cs.STRICT} -O0" for k in ("CFLAGS", "CASADI_CFLAGS", "LARGE_CFLAGS")])
    m = model(n_plates=2, n_beams=2)
    assert lib.nx == m.equations().x.numel() == 38 and lib.state_names == m.state_names
    F = m.functions()
    p = np.array(m.param_vector(), float)
    x0, u0 = lib.operating_point(p)
    x = x0 + 0.01 * np.sin(np.arange(lib.nx))
    ref = np.array(F["rhs"](300.0, x, [], p)[0]).ravel()
    assert np.max(np.abs(lib.rhs(300.0, x, u0, p) - ref)) <= TOL_C_VS_CASADI * np.max(np.abs(ref))
    for Jc, Jref in zip(lib.jac(300.0, x, u0, p), F["jac"](300.0, x, [], p)):
        Jref = np.array(ca.densify(Jref), float)
        assert Jc.shape == Jref.shape
        if Jref.size:                                   # dfdu is empty: no inputs
            assert np.max(np.abs(Jc - Jref)) <= TOL_C_VS_CASADI * np.max(np.abs(Jref))
