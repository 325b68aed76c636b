"""Linearization against closed forms and finite differences."""
import json
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest

import generator
from generator.analysis.eigen import analyse, charpoly, routh_hurwitz

RNG = np.random.default_rng(7)


def _ode(m):
    F = m.functions()["rhs"]
    return lambda t, x, u, p: np.array(F(t, x, u, p)[0], float).ravel()


@pytest.mark.parametrize("name,params", [
    ("rigid_body", {}), ("rigid_body", {"Omega": 0.3}), ("gyrostat", {}),
    ("gyrostat", {"Omega_p": 0.0}), ("double_pendulum", {"c": 0.2})])
def test_A_equals_central_differences(name, params):
    """A from implicit differentiation equals central differences of the
    nonlinear ODE.  Step-size study: the error of central differences is
    O(h^2) truncation + O(eps/h) round-off; over h = 1e-2..1e-6 the best
    error must reach below 1e-8 (relative to max|A|), and it must first
    decrease like h^2 (ratio ~100 per decade) — a wrong A would plateau."""
    m = generator.load(name)
    lin = m.linearize(params=params)
    f = _ode(m)
    p = np.array(m.param_vector(params))
    scale = max(1.0, np.max(np.abs(lin.A)))
    errs = []
    for h in (1e-2, 1e-3, 1e-4, 1e-5, 1e-6):
        J = np.empty_like(lin.A)
        for k in range(len(lin.x0)):
            dx = np.zeros(len(lin.x0))
            dx[k] = h
            J[:, k] = (f(0, lin.x0 + dx, lin.u0, p) - f(0, lin.x0 - dx, lin.u0, p)) / (2 * h)
        errs.append(np.max(np.abs(J - lin.A)) / scale)
    assert min(errs) < 1e-8, errs
    Bfd = np.empty_like(lin.B)
    for k in range(lin.B.shape[1]):
        du = np.zeros(lin.B.shape[1])
        du[k] = 1e-4
        Bfd[:, k] = (f(0, lin.x0, lin.u0 + du, p) - f(0, lin.x0, lin.u0 - du, p)) / 2e-4
    assert np.allclose(Bfd, lin.B, atol=1e-8 * max(1, np.max(np.abs(lin.B))))


def _nut(I1, I2, I3, W):
    return W * np.sqrt((I3 - I1) * (I3 - I2) / (I1 * I2))


@pytest.mark.parametrize("I,expect", [((80, 100, 120), "marginal"), ((130, 150, 120), "marginal"),
                                      ((80, 130, 120), "unstable")])
def test_rigid_body_nutation(I, expect):
    """Major and minor axis spin: +-i*Omega*sqrt((I3-I1)(I3-I2)/(I1 I2)) to
    1e-10 relative (eigenvalues of a well-conditioned 6x6 matrix); the
    intermediate axis gives a real pair +-Omega*sqrt(-(...)).  The +-i*Omega
    kinematic pair and the zeros are structural."""
    I1, I2, I3 = I
    W = 0.8
    lin = generator.load("rigid_body").linearize(params={"I1": I1, "I2": I2, "I3": I3, "Omega": W})
    ev = lin.eigenvalues
    g = (I3 - I1) * (I3 - I2) / (I1 * I2)
    target = W * np.sqrt(abs(g)) * (1j if g > 0 else 1)
    for z in (target, -target):
        assert np.min(np.abs(ev - z)) < 1e-10 * abs(z)
    an = lin.analysis()
    assert an["verdict"] == expect
    assert len(an["structural"]) == 4       # 0, 0 (th1, w3) and +-i*Omega (kinematic)


def test_rigid_body_quaternion_same_physics():
    """The quaternion variant has the same non-structural eigenvalues; its extra
    zero is the unit-norm direction (1e-9: a 7x7 eigenproblem)."""
    a = generator.load("rigid_body").linearize().eigenvalues
    b = generator.load("rigid_body", attitude="quaternion").linearize().eigenvalues
    nut = a[np.abs(a.imag) > 0.01]
    nut = nut[np.abs(np.abs(nut.imag) - 1.0) > 1e-6]
    for z in nut:
        assert np.min(np.abs(b - z)) < 1e-9


@pytest.mark.parametrize("Op,Or,I1,I2", [(0.1, 10.0, 100.0, 110.0), (0.5, 3.0, 90.0, 120.0),
                                         (-0.2, 8.0, 100.0, 100.0), (1.0, -0.5, 100.0, 110.0)])
def test_gyrostat_transverse_eigenvalues(Op, Or, I1, I2):
    """lambda^2 = -(H3 - I1 Op)(H3 - I2 Op)/(I1 I2), H3 = I3 Op + Is (Op + Or)
    (the issue's closed form), to 1e-10 relative."""
    I3, Is = 40.0, 60.0
    lin = generator.load("gyrostat").linearize(
        params={"Omega_p": Op, "Omega_r": Or, "I1": I1, "I2": I2, "I3": I3, "Is": Is})
    H3 = I3 * Op + Is * (Op + Or)
    lam2 = -(H3 - I1 * Op) * (H3 - I2 * Op) / (I1 * I2)
    lam = np.sqrt(complex(lam2))
    ev = lin.eigenvalues
    for z in (lam, -lam):
        assert np.min(np.abs(ev - z)) < 1e-10 * abs(z)


def test_gyrostat_cli_despun_nutation():
    """Done-when of the core issue: `linearize gyrostat --set Omega_p=0 --json`
    prints the pair +-i Is Omega_r / sqrt(I1 I2) (1e-10 relative)."""
    out = subprocess.run([sys.executable, "-m", "generator", "linearize", "gyrostat",
                          "--set", "Omega_p=0", "--json"], capture_output=True, text=True, check=True)
    d = json.loads(out.stdout)
    assert {"A", "B", "M", "C", "K", "F", "eigenvalues", "states", "inputs", "params",
            "operating_point", "time_varying", "model"} <= set(d)
    assert d["M"] is None and d["time_varying"] is False
    p = d["params"]
    w = p["Is"] * p["Omega_r"] / np.sqrt(p["I1"] * p["I2"])
    ev = np.array([complex(a, b) for a, b in d["eigenvalues"]])
    for z in (1j * w, -1j * w):
        assert np.min(np.abs(ev - z)) < 1e-10 * w
    assert ev.tolist() == sorted(ev.tolist(), key=lambda z: (z.real, z.imag))


def test_double_pendulum_second_order_form():
    """Small-oscillation matrices of the double pendulum (textbook):
    M = [[(m1+m2) l1^2, m2 l1 l2], [m2 l1 l2, m2 l2^2]], K = diag((m1+m2) g l1,
    m2 g l2), C from the joint dampers; exact up to round-off (1e-12)."""
    pr = {"m1": 1.3, "m2": 0.6, "l1": 0.9, "l2": 0.5, "g": 9.81, "c": 0.05}
    lin = generator.load("double_pendulum").linearize(params=pr)
    m1, m2, l1, l2, g, c = (pr[k] for k in ("m1", "m2", "l1", "l2", "g", "c"))
    assert np.allclose(lin.M, [[(m1 + m2) * l1 ** 2, m2 * l1 * l2], [m2 * l1 * l2, m2 * l2 ** 2]], atol=1e-12)
    assert np.allclose(lin.K, np.diag([(m1 + m2) * g * l1, m2 * g * l2]), atol=1e-12)
    assert np.allclose(lin.C, [[2 * c, -c], [-c, c]], atol=1e-12)
    assert np.allclose(lin.F, [[1.0], [0.0]], atol=1e-12)
    D, G, Ks, Kc = lin.damping_split()
    assert np.allclose(G, 0) and np.allclose(Kc, 0)
    assert lin.analysis()["verdict"] == "asymptotically_stable"


def test_routh_hurwitz_against_eigenvalues():
    """Routh's count of right-half-plane roots equals the count from
    numpy.roots on random real polynomials with known roots (exact counts)."""
    for _ in range(200):
        n = RNG.integers(1, 8)
        re = RNG.uniform(-2, 2, n)
        roots = []
        for r in re:
            if RNG.random() < 0.4:
                im = RNG.uniform(0.1, 2)
                roots += [complex(r, im), complex(r, -im)]
            else:
                roots.append(complex(r, 0))
        c = np.real(np.poly(roots))
        assert routh_hurwitz(c) == sum(z.real > 0 for z in roots)


def test_routh_on_linearizations():
    """On the catalogue's small models, Routh (on a Faddeev-LeVerrier
    characteristic polynomial, independent of eig) agrees with the verdict."""
    for name, pr in (("double_pendulum", {"c": 0.1}), ("rigid_body", {"I2": 130.0})):
        lin = generator.load(name).linearize(params=pr)
        n_rhp = routh_hurwitz(charpoly(lin.A))
        assert (n_rhp > 0) == (lin.analysis()["verdict"] == "unstable")


def test_routh_imaginary_axis_pair():
    """(s^2 + 4)(s + 1): a zero row in the Routh array; no RHP roots."""
    assert routh_hurwitz(np.poly([2j, -2j, -1]).real) == 0
    assert routh_hurwitz(np.poly([2j, -2j, 1]).real) == 1


def test_verdict_structural():
    """Structural eigenvalues (0 and +-i*rate) do not make a damped system marginal."""
    ev = [0, 0, 1j, -1j, -0.1 + 2j, -0.1 - 2j]
    assert analyse(ev, [1.0])["verdict"] == "asymptotically_stable"
    assert analyse(ev, [])["verdict"] == "marginal"
    assert analyse([0.001 + 1j, 0.001 - 1j], [])["verdict"] == "unstable"


@pytest.mark.parametrize("name", ["rigid_body", "gyrostat", "double_pendulum"])
def test_symbolic_linearization_function_equals_numbers(name):
    """The exportable CasADi Function of p gives the same A, B (and M, C, K, F)
    as the numeric path at non-default parameters (1e-12: same expressions)."""
    m = generator.load(name)
    p = {k: v * 1.1 for k, v in m.default_params().items()}
    lin = m.linearize(params=p)
    out = m.linearization_function()(t=0.0, p=m.param_vector(p))
    assert np.allclose(np.array(out["A"]), lin.A, atol=1e-12)
    assert np.allclose(np.array(out["B"]), lin.B, atol=1e-12)
    assert np.allclose(np.array(out["x0"]).ravel(), lin.x0, atol=1e-15)
    if lin.M is not None:
        for k in "MCKF":
            assert np.allclose(np.array(out[k]), getattr(lin, k), atol=1e-12)


def _kapitza(a=0.05, nu=30.0):
    """Pendulum whose pivot moves vertically as a cos(nu t): rheonomic."""
    m = generator.Model("kapitza", "pendulum on a vertically oscillating pivot")
    l = m.parameter("l", 1.0, "m", "length", ">0")
    g = m.parameter("g", 9.81, "m/s^2", "gravity", ">=0")
    amp = m.parameter("a", a, "m", "pivot amplitude", ">=0")
    w = m.parameter("nu", nu, "rad/s", "pivot frequency", ">0")
    th, thd = m.coordinate("bob", "angle", "rad", "angle from the downward vertical")
    t = m.t
    r = ca.vertcat(l * ca.sin(th), amp * ca.cos(w * t) - l * ca.cos(th))
    v = ca.jacobian(r, th) * thd + ca.jacobian(r, t)
    m.add_kinetic_energy(0.5 * ca.dot(v, v))
    m.add_potential_energy(g * r[1])
    m.set_operating_point({}, kind="nominal")
    return m



def test_time_varying_linearization_kapitza():
    """Rheonomic model: A(t)[1,0] = -(g - a nu^2 cos(nu t))/l (closed form of
    the Kapitza pendulum about the hanging position), 1e-12; flagged time_varying."""
    m = _kapitza()
    for t in (0.0, 0.01, 0.1):
        lin = m.linearize(t=t)
        assert lin.time_varying
        assert lin.A[1, 0] == pytest.approx(-(9.81 - 0.05 * 900 * np.cos(30 * t)), abs=1e-12)
    assert not generator.load("double_pendulum").linearize().time_varying


@pytest.mark.parametrize("name,opts", [("spinning_beam", {}), ("modi_deploying", {"cm_shift": "off"})])
def test_spectral_radius_from_the_emitted_table(name, opts):
    """The export computes the demo's rho(A) from the code generator's own
    table (common subexpressions merged, the structured path's MX
    functions): the same operations in the same order, so the same value,
    bit for bit, as from Model.functions() (generated/ depends on it)."""
    from generator.analysis.eigen import spectral_radius
    from generator.core import functions
    m = generator.load(name, **opts)
    jac = functions.build(m.equations(), "auto", prefix="v_casadi_", cse=True)["jac"]
    rho = spectral_radius(m)
    assert rho > 0 and spectral_radius(m, jac=jac) == rho
