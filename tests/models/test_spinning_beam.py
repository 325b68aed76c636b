"""spinning_beam against an independent boundary-value solution and textbook
facts (tests/rotating_beam_ref.py solves the rotating-cantilever BVP by
shooting, with no assumed modes)."""
import functools

import numpy as np
import pytest
import scipy.linalg as sl

import generator
from generator.core import shapes
from rotating_beam_ref import rotating_cantilever

P0 = {"L": 10.0, "rhoA": 2.0, "EI_flap": 400.0, "EI_chord": 800.0, "R": 1.0, "Omega": 1.0}


@functools.lru_cache(maxsize=None)
def model(modes=4, stiffening="on", shape="clamped_free"):
    return generator.load("spinning_beam", modes=modes, stiffening=stiffening, shape=shape)


def freqs(m, params):
    """(flap, chord) frequencies from the generator's second-order form:
    chordwise coordinates beam_v*, flapwise beam_w*; they decouple."""
    lin = m.linearize(params=params)
    n = lin.M.shape[0] // 2
    D, G, Ks, Kc = lin.damping_split()
    assert np.allclose(Kc, 0, atol=1e-12)
    out = []
    for sl_ in (slice(n, 2 * n), slice(0, n)):
        ev = sl.eigh(Ks[sl_, sl_], lin.M[sl_, sl_], eigvals_only=True)
        out.append(np.sign(ev) * np.sqrt(np.abs(ev)))
    # the state-space eigenvalues agree (gyroscopic coupling only through axial motion)
    return out[0], out[1], lin


@pytest.mark.parametrize("Omega,R", [(0.5, 0.0), (1.0, 0.0), (1.0, 1.0), (2.5, 2.0)])
def test_frequencies_match_rotating_bvp(Omega, R):
    """Flapwise and chordwise frequencies (lowest three) with 12 orthogonal
    polynomials equal the BVP solution to 1e-8 relative: Ritz error measured
    ~1e-10 for mode 1 and 1e-8 for mode 3 at n = 10, lower at 12 (spectral),
    the reference is accurate to ~1e-12."""
    p = dict(P0, Omega=Omega, R=R)
    f, c, lin = freqs(model(12, "on", "polynomial"), p)
    rf = rotating_cantilever(p["L"], p["rhoA"], p["EI_flap"], Omega, R, "flap")
    rc = rotating_cantilever(p["L"], p["rhoA"], p["EI_chord"], Omega, R, "chord")
    assert np.allclose(f[:3], rf, rtol=1e-8)
    assert np.allclose(c[:3], rc, rtol=1e-8)
    ev = lin.eigenvalues
    for z in np.concatenate([rf, rc]):      # the state-space eigenvalues contain them too
        assert np.min(np.abs(ev - 1j * z)) < 1e-8 * z


def test_nonrotating_clamped_frequencies_exact():
    """Omega = 0: the clamped-free eigenfunctions are the exact modes,
    w_n = (lambda_n / L)^2 sqrt(EI / rhoA) to 1e-12 (Blevins table 8-1)."""
    f, c, _ = freqs(model(5), dict(P0, Omega=0.0))
    lam = np.array(shapes.clamped_free_roots(5))
    assert np.allclose(f, (lam / 10.0) ** 2 * np.sqrt(400.0 / 2.0), rtol=1e-12)
    assert np.allclose(c, (lam / 10.0) ** 2 * np.sqrt(800.0 / 2.0), rtol=1e-12)


def test_stiffening_off_spin_softening():
    """Without foreshortening: flapwise frequencies do not change with Omega
    (1e-10) and chordwise ones obey w^2 = w0^2 - Omega^2 (1e-10), going
    unstable once Omega exceeds the first chordwise w0 — the classic failure."""
    m = model(4, "off")
    f0, c0, _ = freqs(m, dict(P0, Omega=0.0))
    for Om in (0.5, 1.5):
        f, c, _ = freqs(m, dict(P0, Omega=Om))
        assert np.allclose(f, f0, rtol=1e-10)
        assert np.allclose(c ** 2 * np.sign(c), c0 ** 2 - Om ** 2, rtol=1e-10, atol=1e-10)
    w0 = c0[0]
    assert m.linearize(params=dict(P0, Omega=0.9 * w0)).analysis()["verdict"] == "marginal"
    assert m.linearize(params=dict(P0, Omega=1.1 * w0)).analysis()["verdict"] == "unstable"
    # with stiffening the same spin is stable
    assert model(4).linearize(params=dict(P0, Omega=1.1 * w0)).analysis()["verdict"] == "marginal"


def test_convergence_upper_bound_clamped_free():
    """Ritz with nested clamped-free bases: each frequency decreases
    monotonically toward the BVP value from above (Rayleigh-Ritz bound)."""
    p = dict(P0, Omega=2.0, R=0.5)
    rf = rotating_cantilever(p["L"], p["rhoA"], p["EI_flap"], 2.0, 0.5, "flap")
    prev = None
    for n in (3, 4, 6, 8):
        f, _, _ = freqs(model(n), p)
        assert np.all(f[:3] >= rf * (1 - 1e-12))
        if prev is not None:
            assert np.all(f[:3] <= prev[:3] * (1 + 1e-12))
        prev = f


def test_jacobi_integral_conserved():
    """Prescribed steady spin, no explicit time: the Jacobi integral is
    conserved along a nonlinear BDF simulation (1e-8 relative: stiff modes up
    to ~60 rad/s over 20 s at rtol 1e-11); T + V is not (energy is pumped by
    the prescribed hub)."""
    m = model(3)
    tr = m.simulate(20.0, 0.5, init={"beam_y1": 0.3, "beam_z1": 0.2, "beam_z2": -0.05})
    J, E = tr.energy["jacobi"], tr.energy["E"]
    assert np.max(np.abs(J - J[0])) < 1e-8 * np.max(np.abs(J))
    assert np.max(np.abs(E - E[0])) > 1e-4 * np.max(np.abs(E))


def test_linearization_equals_finite_differences():
    """A equals central differences of the nonlinear ODE (1e-7 relative to
    max|A| at h = 1e-5: truncation O(h^2 |f'''|) ~ 1e-9, round-off ~1e-10)."""
    m = model(2)
    lin = m.linearize()
    F = m.functions()["rhs"]
    p = m.param_vector()
    x0 = lin.x0 + 0.01
    h = 1e-5
    J = np.column_stack([(np.array(F(0, x0 + h * e, [], p)[0]).ravel()
                          - np.array(F(0, x0 - h * e, [], p)[0]).ravel()) / (2 * h)
                         for e in np.eye(len(x0))])
    Jc = np.array(m.functions()["jac"](0, x0, [], p)[0])
    assert np.allclose(J, Jc, atol=1e-7 * np.max(np.abs(Jc)))
