"""FE bodies built from Euler-Bernoulli frame elements against independent
references: exact cantilever frequencies (Blevins), the exact torsion
frequencies, add_beam (the assumed-mode beam, its own Gram integrals) in the
same moving frame, and the spinning-beam models; the determinism of the
reduction.  Coordinates of add_beam are looked up through its Beam record,
never by name."""
import functools
import math

import casadi as ca
import numpy as np
import pytest

from generator import DomainError, Frame, Model, ModelDefinitionError, Section, add_beam
from generator.components import fe_reduce
from generator.components.fe_body import FEDamping, add_fe_body
from generator.components.fe_build import fe_beam
from generator.core import shapes

L, RHOA, EI2, EI3 = 10.0, 2.0, 800.0, 400.0      # spinning_beam defaults: EI_chord toward a2, EI_flap toward a3


@functools.lru_cache(maxsize=None)
def beam_data(ne, **kw):
    return fe_beam(L, ne, rhoA=RHOA, EI_2=EI2, EI_3=EI3, **kw)


def exact_cantilever(EI, n):
    lam = np.array(shapes.clamped_free_roots(n))
    return (lam / L) ** 2 * math.sqrt(EI / RHOA)


def test_frequencies_at_rest_converge_at_fourth_order():
    """Fixed-interface frequencies of a uniform cantilever, 4 per bending
    direction, against (lambda_n/L)^2 sqrt(EI/rhoA): cubic Hermite elements
    converge as h^4 (Strang & Fix); measured rate 3.9-4.0 between 10, 20 and
    40 elements, error 4e-6 at 40."""
    ref = np.sort(np.concatenate([exact_cantilever(EI2, 4), exact_cantilever(EI3, 4)]))
    err = []
    for ne in (10, 20, 40):
        lam, _ = fe_reduce.modes(beam_data(ne), 8)
        f = np.sqrt(lam)
        assert np.all(f >= ref * (1 - 1e-12))            # Rayleigh-Ritz: from above
        err.append(np.max(f / ref - 1))
    rates = np.log2(np.array(err[:-1]) / np.array(err[1:]))
    assert err[-1] < 1e-5
    assert np.all(rates > 3.7), rates


def test_torsion_frequencies_second_order():
    """Torsion of a clamped-free shaft: omega_k = (2k - 1) pi/2 sqrt(GJ/(rhoJ L^2));
    linear twist elements converge as h^2 (rate 1.95-2.05)."""
    GJ, rhoJ = 5.0e4, 0.5
    exact = (2 * np.arange(1, 3) - 1) * math.pi / 2 * math.sqrt(GJ / (rhoJ * L ** 2))
    err = []
    for ne in (10, 20, 40):
        d = fe_beam(L, ne, rhoA=RHOA, EI_2=1e9, EI_3=2e9, GJ=GJ, rhoJ=rhoJ)   # bending far above torsion
        lam, _ = fe_reduce.modes(d, 2)
        err.append(np.max(np.sqrt(lam) / exact - 1))
    rates = np.log2(np.array(err[:-1]) / np.array(err[1:]))
    assert err[-1] < 2e-3 and np.all(np.abs(rates - 2) < 0.1), (err, rates)


def test_tapered_beam_matches_add_beam_with_profiles():
    """A linearly tapered cantilever (rhoA and EI falling to half at the
    tip) against add_beam with the same profiles and 10 orthogonal
    polynomials (converged to ~1e-9 for the lowest three): FE error below
    1e-5 at 40 elements, converging at rate > 3.5."""
    prof = [1.0, -0.5]                                        # 1 - x/2 on [0, 1]
    m = Model("taper")
    add_beam(m, Frame.fixed(), "b", L=L, section=Section(RHOA, EI2, EI3, rhoA_profile=prof, EI_profile=prof),
             modes=10, shape="polynomial", stiffening=False)
    m.set_operating_point({}, kind="equilibrium")
    ev = m.linearize().eigenvalues
    ref = np.sort(ev.imag[ev.imag > 0])[:3]
    err = []
    for ne in (10, 20, 40):
        d = fe_beam(L, ne, rhoA=lambda x: RHOA * (1 - x / 2), EI_2=lambda x: EI2 * (1 - x / 2),
                    EI_3=lambda x: EI3 * (1 - x / 2))
        lam, _ = fe_reduce.modes(d, 3)
        err.append(np.max(np.abs(np.sqrt(lam) / ref - 1)))
    rates = np.log2(np.array(err[:-1]) / np.array(err[1:]))
    assert err[-1] < 1e-5 and np.all(rates > 3.5), (err, rates)


# ---------------------------------------------------------------------------
def spinning_pair(ne, stiffening, modes=4, spin=None):
    """One model with add_beam (clamped-free, ``modes`` per direction) and the
    FE cantilever (``2 modes`` fixed-interface modes: ``modes`` per
    direction), both on the hub spinning at Omega (or ``spin(m, Omega)``)
    about axis 3, roots at R; the two do not couple."""
    m = Model("pair")
    Om = m.parameter("Omega", 1.0, "rad/s", "spin", "real")
    R = m.parameter("R", 1.0, "m", "hub radius", ">=0")
    w = ca.vertcat(0, 0, Om if spin is None else spin(m, Om))
    fr = Frame(w, name="hub")
    beam = add_beam(m, fr, "b", L=L, section=Section(RHOA, EI2, EI3), root=(R, 0, 0), modes=modes,
                    stiffening=stiffening)
    body = add_fe_body(m, fr, "f", data=beam_data(ne), modes=2 * modes, root=(R, 0, 0), stiffening=stiffening,
                       outputs={"tip": ne + 1})
    m.set_operating_point({}, kind="equilibrium")
    return m, beam, body


def split_freqs(m, beam, body, Om, R=1.0):
    """Frequencies of the beam block and of the FE block (they do not couple)."""
    lin = m.linearize(params={"Omega": Om, "R": R})
    names = m.state_names
    out = []
    for coords in (ca.vertcat(beam.P, beam.Q), body.eta):
        idx = [names.index(coords[k].name()) for k in range(coords.numel())]
        n = len(names) // 2
        idx = idx + [i + n for i in idx]
        A = lin.A[np.ix_(idx, idx)]
        ev = np.linalg.eigvals(A)
        half = ev[(ev.imag > 1e-12) | ((np.abs(ev.imag) <= 1e-12) & (ev.real > 0))]
        w2 = np.sort(np.real(-half ** 2))                      # omega^2 (< 0: unstable, spin softening)
        out.append(np.sign(w2) * np.sqrt(np.abs(w2)))
    return out


@pytest.mark.parametrize("stiffening", [False, True])
def test_fe_cantilever_reproduces_spinning_beam(stiffening):
    """4 modes per direction, at rest and spinning at 0.5, 1 and 2.5 rad/s:
    the FE frequencies tend to add_beam's (the spinning_beam model) as the
    mesh is refined.  Measured: at rest h^4 (4e-6 at 40 elements); spinning
    without stiffening h^2 (the nodal representation of w x u in the axial
    consistent mass; 3.3e-4 at 40 elements, 2.5 rad/s), with stiffening rate
    >= 2 (6e-5).  Asserted: error < 1e-3 at 40 elements and rate > 1.8."""
    err = {Om: [] for Om in (0.0, 0.5, 1.0, 2.5)}
    for ne in (10, 20, 40):
        m, beam, body = spinning_pair(ne, stiffening)
        for Om in err:
            fb, ff = split_freqs(m, beam, body, Om)
            err[Om].append(np.max(np.abs(ff / fb - 1)))
    for Om, e in err.items():
        rates = np.log2(np.array(e[:-1]) / np.array(e[1:]))
        assert e[-1] < (1e-5 if Om == 0 else 1e-3), (Om, e)
        assert np.all(rates > (3.7 if Om == 0 else 1.8)), (Om, e, rates)


def test_stiffening_off_spin_softening_like_add_beam():
    """Without stiffening the chordwise frequency softens as w0^2 - Omega^2
    and the flapwise does not change (as spinning_beam's stiffening=off);
    stiffening raises the flapwise frequency above the static one."""
    m, beam, body = spinning_pair(40, False)
    f0 = split_freqs(m, beam, body, 0.0)[1]
    f1 = split_freqs(m, beam, body, 0.3)[1]
    flap0, chord0 = f0[0], f0[1]                               # EI3 < EI2: mode 1 flap, mode 2 chord
    assert abs(f1[0] - flap0) < 1e-9 * flap0
    assert abs(f1[1] ** 2 - (chord0 ** 2 - 0.3 ** 2)) < 2e-4 * chord0 ** 2
    ms, bs, fs = spinning_pair(40, True)
    assert split_freqs(ms, bs, fs, 1.0)[1][0] > 1.5 * flap0


def test_spin_up_response_matches_add_beam():
    """Prescribed spin-up Omega(t) = Omega (1 - exp(-t/tau)) through m.t,
    stiffening on: the chordwise tip deflection of the FE cantilever follows
    add_beam's over 30 s (Omega = 0.2 rad/s, tau = 5 s: a peak tip deflection
    of 1.4 m).  The difference, relative to the peak deflection, falls with
    the mesh as h^2 (measured 1.5e-4 at 20, 3.7e-5 at 40 elements); asserted
    < 1e-4 at 40 elements and falling by more than 3x."""
    tau = 5.0
    errs = []
    for ne in (20, 40):
        m, beam, body = spinning_pair(ne, True, spin=lambda m, Om: Om * (1 - ca.exp(-m.t / tau)))
        tr = m.simulate(30.0, 0.25, params={"Omega": 0.2})
        names = tr.names
        psi = shapes.ClampedFree(4).values(np.array([1.0]), 0)[:, 0]
        tip_b = sum(psi[k] * tr.x[:, names.index(beam.P[k].name())] for k in range(4))
        u = ca.Function("u", [body.eta], [body.displacements["tip"]])
        eta = tr.x[:, [names.index(body.eta[k].name()) for k in range(8)]]
        tip_f = np.array([float(u(e)[1]) for e in eta])
        peak = np.max(np.abs(tip_b))
        assert peak > 0.5                                       # the spin-up does excite the chordwise bending
        errs.append(np.max(np.abs(tip_f - tip_b)) / peak)
    assert errs[-1] < 1e-4 and errs[-1] < errs[0] / 3, errs


# ---------------------------------------------------------------------------
def _mode_map(body, beam, n):
    """eta = C [P; Q]: FE mode k is family function j toward a2 or a3, scaled
    by sqrt(rhoA L) (unit modal mass) with the sign of its tip deflection."""
    psi_tip = shapes.ClampedFree(n).values(np.array([1.0]), 0)[:, 0]
    data, Phi = body.data, body.reduction.Phi
    tip = data.nodes.shape[0] - 1
    C = np.zeros((2 * n, 2 * n))
    count = {2: 0, 3: 0}
    for k in range(2 * n):
        u = [Phi[data.dof_index(int(data.node_ids[tip]), c), k] for c in (2, 3)]
        c = 2 if abs(u[0]) > abs(u[1]) else 3
        j = count[c]
        count[c] += 1
        C[k, j + (0 if c == 2 else n)] = math.sqrt(RHOA * L) * np.sign(u[c - 2]) * np.sign(psi_tip[j])
    return C


def _taylor(T, q, qd, p, pv):
    """Value, gradient and Hessian of T in (q, qd) at 0 (T is quadratic)."""
    z = ca.vertcat(q, qd)
    H = ca.hessian(T, z)[0]
    g = ca.gradient(T, z)
    f = ca.Function("f", [z, p], [T, g, H])
    return [np.array(a) for a in f(np.zeros(z.numel()), pv)]


@pytest.mark.parametrize("stiffening", [False, True])
def test_energy_agrees_with_add_beam_to_second_order(stiffening):
    """In a general moving frame (angular velocity and origin velocity with
    all components, root off the axis, tilted axes) the FE body's kinetic
    energy has the same value, gradient and Hessian in (q, q_dot) as
    add_beam's -- foreshortening included -- once the FE modes are mapped on
    the clamped-free functions: relative difference (largest over value,
    gradient and Hessian entries) 6.3e-3 at 20 and 1.6e-3 at 40 elements
    without stiffening: rate 2, the mesh error of w x u in the axial
    consistent mass.  Asserted: < 2.5e-3 at 40 and falling as h^2."""
    n = 3
    rels = []
    for ne in (20, 40):
        m = Model("general")
        p = ca.vertcat(*[m.parameter(f"w{i}", 0.0, "rad/s", "w") for i in range(3)],
                       *[m.parameter(f"v{i}", 0.0, "m/s", "v") for i in range(3)])
        fr = Frame(p[:3], v=p[3:], name="body")
        c, s = math.cos(0.4), math.sin(0.4)
        axes = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        root = (0.7, -0.4, 0.3)
        beam = add_beam(m, fr, "b", L=L, section=Section(RHOA, EI2, EI3), root=root, axes=axes, modes=n,
                        stiffening=stiffening)
        body = add_fe_body(m, fr, "f", data=beam_data(ne), modes=2 * n, root=root, axes=axes,
                           stiffening=stiffening)
        C = ca.DM(_mode_map(body, beam, n))
        qb, qdb = ca.vertcat(beam.P, beam.Q), ca.vertcat(beam.Pd, beam.Qd)
        Tf = ca.substitute(body.T, ca.vertcat(body.eta, body.eta_dot), ca.vertcat(C @ qb, C @ qdb))
        pv = [0.3, -0.2, 0.5, 0.4, -0.1, 0.2]
        a = _taylor(beam.T, qb, qdb, p, pv)
        b = _taylor(Tf, qb, qdb, p, pv)
        rel = max(float(np.max(np.abs(x - y)) / np.max(np.abs(x))) for x, y in zip(a, b))
        rels.append(rel)
    assert rels[-1] < 2.5e-3 and rels[-1] < 0.3 * rels[0], rels


# ---------------------------------------------------------------------------
def test_reduction_is_machine_independent(monkeypatch):
    """The constants do not depend on scipy's eigensolver output: perturbing
    its eigenpairs by 1e-9 (far more than builds differ) leaves the modes,
    eigenvalues and every invariant bit-identical after the double-double
    refinement."""
    d = beam_data(60)
    r1 = fe_reduce.reduce(d, 6)
    orig = fe_reduce._eigsh

    def perturbed(*a):
        lam, X = orig(*a)
        rng = np.random.default_rng(7)
        return lam * (1 + 1e-9 * rng.standard_normal(lam.size)), X + 1e-9 * rng.standard_normal(X.shape)
    monkeypatch.setattr(fe_reduce, "_eigsh", perturbed)
    r2 = fe_reduce.reduce(d, 6)
    assert np.array_equal(r1.Phi, r2.Phi) and np.array_equal(r1.eigenvalues, r2.eigenvalues)
    assert np.array_equal(r1.invariants.gram, r2.invariants.gram)
    assert np.array_equal(r1.invariants.KG, r2.invariants.KG)
    g = r1.invariants.gram[r1.invariants.gram != 0]
    assert all(float(f"{v:.11e}") == v for v in g[:50])       # 12 significant digits


def test_invariants_rigid_part():
    """Mass, first moment and inertia of the undeformed beam from the
    invariants: rhoA L, rhoA L^2/2 along axis 1, rhoA L^3/3 about 2 and 3."""
    inv = fe_reduce.reduce(beam_data(10), 2, stiffening=False).invariants
    assert inv.mass == pytest.approx(RHOA * L, rel=1e-12)
    assert np.allclose(inv.first_moment, [RHOA * L ** 2 / 2, 0, 0], rtol=1e-12, atol=1e-9)
    assert np.allclose(np.diag(inv.MRR), [0, RHOA * L ** 3 / 3, RHOA * L ** 3 / 3], rtol=1e-12, atol=1e-9)


def test_damping_ratios():
    """Modal zeta gives each mode the damping ratio zeta; Rayleigh damping
    (alpha_m + beta_k w^2)/(2 w)."""
    m = Model("damped")
    z = m.parameter("zeta", 0.02, "1", "damping ratio", ">=0")
    body = add_fe_body(m, Frame.fixed(), "f", data=beam_data(20), modes=4, stiffening=False,
                       damping=FEDamping(zeta=z))
    m.set_operating_point({}, kind="equilibrium")
    ev = np.linalg.eigvals(m.linearize().A)
    ev = ev[ev.imag > 0]
    assert ev.size == 4 and np.allclose(-ev.real / np.abs(ev), 0.02, rtol=1e-9)
    m2 = Model("rayleigh")
    b2 = add_fe_body(m2, Frame.fixed(), "f", data=beam_data(20), modes=4, stiffening=False,
                     damping=FEDamping(alpha_m=0.01, beta_k=0.001))
    m2.set_operating_point({}, kind="equilibrium")
    ev = np.linalg.eigvals(m2.linearize().A)
    ev = ev[ev.imag > 0]
    w = b2.frequencies
    want = np.sort((0.01 + 0.001 * w ** 2) / (2 * w))
    assert np.allclose(np.sort(-ev.real / np.abs(ev)), want, rtol=1e-9)


def test_bad_input_names_the_body_and_the_mode():
    d = beam_data(10)
    m = Model("bad")
    with pytest.raises(DomainError, match="'f'.*modes must be an integer"):
        add_fe_body(m, Frame.fixed(), "f", data=d, modes=0)
    with pytest.raises(DomainError, match="'g'.*60 modes asked of a body with 50 free DOFs"):
        add_fe_body(m, Frame.fixed(), "g", data=d, modes=60)
    sym = fe_beam(L, 10, rhoA=RHOA, EI_2=EI2, EI_3=EI2)          # equal stiffness: repeated frequencies
    with pytest.raises(DomainError, match="'h'.*modes 1 and 2 have the same frequency"):
        add_fe_body(m, Frame.fixed(), "h", data=sym, modes=2)
    free = fe_beam(L, 10, rhoA=RHOA, EI_2=EI2, EI_3=EI3, attach=None)
    with pytest.raises(DomainError, match="'k'.*need attachment DOFs"):
        add_fe_body(m, Frame.fixed(), "k", data=free, modes=2)
    import dataclasses
    bare = dataclasses.replace(d, elements={})
    with pytest.raises(ModelDefinitionError, match="'s'.*stiffening needs element data"):
        add_fe_body(m, Frame.fixed(), "s", data=bare, modes=2)
    with pytest.raises(DomainError, match="zeta of mode 1"):
        add_fe_body(m, Frame.fixed(), "z", data=d, modes=2, stiffening=False, damping=FEDamping(zeta=-1.0))
    with pytest.raises(DomainError, match="rhoA must be > 0"):
        fe_beam(L, 10, rhoA=0.0, EI_2=EI2, EI_3=EI3)


def test_free_interface_modes_are_free_free_beam_modes():
    """interface='free': the rigid-body modes are removed; the elastic ones
    are the free-free beam's, (lambda_n/L)^2 sqrt(EI/rhoA) with lambda_1 =
    4.7300 (Blevins table 8-1) to the mesh error, and orthogonal to rigid
    translation and rotation (Lt = LR = 0: mean axes)."""
    d = fe_beam(L, 40, rhoA=RHOA, EI_2=EI2, EI_3=EI3, GJ=1e5, rhoJ=0.01, attach=None)
    red = fe_reduce.reduce(d, 4, interface="free", stiffening=False)
    lam = np.array(shapes.free_free_roots(2))
    ref = np.sort(np.concatenate([(lam / L) ** 2 * math.sqrt(EI3 / RHOA), (lam / L) ** 2 * math.sqrt(EI2 / RHOA)]))
    assert np.allclose(np.sqrt(red.eigenvalues), ref, rtol=1e-5)
    inv = red.invariants
    assert np.max(np.abs(inv.Lt)) < 1e-9 and np.max(np.abs(inv.LR)) < 1e-8
