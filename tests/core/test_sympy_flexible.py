"""Cross-derivation of a flexible model with ``sympy.physics.mechanics``.

The vehicle: a rigid hub turning about its fixed centre O (3-2-1 Euler
angles psi, theta, phi as Lagrange coordinates, inertia diag(J1, J2, J3)) with
one Euler-Bernoulli cantilever (``generator.components.beam.add_beam``) clamped at
(R, 0, 0) along hub axis 1, 2 clamped-free modes in each bending direction
(toward hub axes 2 and 3), foreshortening on: 7 DOF.

flexgen forms the beam's energy from its point velocity
``V = w x p + p_dot`` through the slot/Gram machinery of
:mod:`generator.core.continuum` and truncates it to second order in the
deformation.  The SymPy reference writes the same Lagrangian *by hand in
modal form*, with the modal integrals as the only shared ingredient (the
numbers of :mod:`generator.core.shapes` for the same family):

    T_beam = 1/2 rhoA L [ |w x e1|^2 (R^2 + R L + L^2/3)
             + 2 sum_i (R m0_i + L m1_i) (w x e1).(w x a_i + a_i')
             + sum_ij G_ij (w x a_i + a_i').(w x a_j + a_j')
             - |w x e1|^2 / L sum_ij (P_i P_j + Q_i Q_j) (R F0_ij + L F1_ij) ],
    a_i = P_i e2 + Q_i e3,
    U = 1/2 (EI_chord / L^3) sum K_ij P_i P_j + 1/2 (EI_flap / L^3) sum K_ij Q_i Q_j,

where m0 = int phi, m1 = int x phi, G = int phi phi, K = int phi'' phi'',
F0 = int_0^1 int_0^x phi' phi' and F1 = int_0^1 x int_0^x phi' phi' (the
last term is 2 V0.V2 of the expansion |V0 + V1 + V2|^2, with V2 the
foreshortening velocity; Kane, Ryan & Banerjee 1987).  The hub's body rates
come from SymPy's own ``orient_body_fixed(..., "321")``, and
``LagrangesMethod`` forms M and f.

Tolerance: both sides are exact derivations of the same second-order
Lagrangian, evaluated in double precision at O(1) random states; the
differences are round-off (~1e-15 relative).  1e-10 relative (with a floor of
1e-10 times the largest entry) leaves five orders of margin while a wrong
modal integral, a dropped stiffening term or a wrong sign gives O(1e-3..1)
relative differences (see the mutant test).
"""
from functools import lru_cache

import casadi as ca
import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from generator.core import shapes
from generator.components.beam import add_beam, family
from generator.core.kinematics import body_rates_from_euler
from generator import Model
from generator import Frame, Section

RTOL = 1e-10
MODES = 2
PARAMS = ("J1", "J2", "J3", "L", "rhoA", "EI_chord", "EI_flap", "R")
t_ = me.dynamicsymbols._t


def _flexgen():
    m = Model("hub_beam_sym", "hub on a fixed point + one cantilever (sympy cross-check)")
    p = {n: m.parameter(n, 1.0, "", n, ">0") for n in PARAMS}
    th, thd = zip(*[m.coordinate("hub", n) for n in ("psi", "theta", "phi")])
    th, thd = ca.vertcat(*th), ca.vertcat(*thd)
    w = body_rates_from_euler("321", th, thd)
    m.add_kinetic_energy(0.5 * (p["J1"] * w[0] ** 2 + p["J2"] * w[1] ** 2 + p["J3"] * w[2] ** 2))
    add_beam(m, Frame(w), "beam", L=p["L"], section=Section(p["rhoA"], p["EI_chord"], p["EI_flap"]),
             root=(p["R"], 0, 0), modes=MODES, shape="clamped_free", stiffening=True)
    return m


@lru_cache(maxsize=None)
def _model():
    return _flexgen()


def modal_integrals(n=MODES):
    """The shared ingredient: modal integrals of the clamped-free family."""
    fam = family("clamped_free", n)
    return {"m0": shapes.moment(fam, 0), "m1": shapes.moment(fam, 1), "G": shapes.gram(fam),
            "K": shapes.gram(fam, fam, 2, 2), "F0": shapes.foreshortening_gram(fam),
            "F1": shapes.foreshortening_gram(fam, weight=[0, 1])}


def sympy_lagrangian(I, n=MODES):
    """T - V of the hub + beam in modal form (module docstring), SymPy."""
    q_hub = me.dynamicsymbols("hub_psi hub_theta hub_phi")
    P = me.dynamicsymbols(" ".join(f"beam_y{i + 1}" for i in range(n)))
    Q = me.dynamicsymbols(" ".join(f"beam_z{i + 1}" for i in range(n)))
    P, Q = list(np.atleast_1d(P)), list(np.atleast_1d(Q))
    J1, J2, J3, L, rhoA, EIc, EIf, R = sm.symbols(PARAMS)
    N, B = me.ReferenceFrame("N"), me.ReferenceFrame("B")
    B.orient_body_fixed(N, q_hub, "321")
    wv = B.ang_vel_in(N)
    e1, e2, e3 = B.x, B.y, B.z
    a = [P[i] * e2 + Q[i] * e3 for i in range(n)]
    c = [wv.cross(a[i]) + a[i].dt(B) for i in range(n)]
    we1 = wv.cross(e1)
    w2 = we1.dot(we1)
    Tb = w2 * (R ** 2 + R * L + L ** 2 / 3)
    U = 0
    for i in range(n):
        Tb += 2 * (R * I["m0"][i] + L * I["m1"][i]) * we1.dot(c[i])
        for j in range(n):
            Tb += I["G"][i, j] * c[i].dot(c[j])
            Tb -= w2 / L * (P[i] * P[j] + Q[i] * Q[j]) * (R * I["F0"][i, j] + L * I["F1"][i, j])
            U += 0.5 * I["K"][i, j] * (EIc * P[i] * P[j] + EIf * Q[i] * Q[j]) / L ** 3
    w = [wv.dot(e) for e in (e1, e2, e3)]
    T = 0.5 * (J1 * w[0] ** 2 + J2 * w[1] ** 2 + J3 * w[2] ** 2) + 0.5 * rhoA * L * Tb
    return T - U, list(q_hub) + P + Q


def _integral_symbols(n=MODES):
    """Symbols standing for the modal integrals (values supplied at evaluation)."""
    return {"m0": [sm.Symbol(f"m0_{i}") for i in range(n)],
            "m1": [sm.Symbol(f"m1_{i}") for i in range(n)],
            **{k: sm.Matrix(n, n, lambda i, j: sm.Symbol(f"{k}_{min(i, j)}{max(i, j)}"))
               for k in ("G", "K", "F0", "F1")}}


def _integral_values(I, n=MODES):
    out = {}
    for k in ("m0", "m1"):
        out.update({f"{k}_{i}": float(I[k][i]) for i in range(n)})
    for k in ("G", "K", "F0", "F1"):
        out.update({f"{k}_{i}{j}": float(I[k][i, j]) for i in range(n) for j in range(i, n)})
    return out


@lru_cache(maxsize=None)
def _derived():
    """LagrangesMethod on the modal Lagrangian, the integrals kept symbolic so
    that one derivation serves the reference and its mutants."""
    Isym = _integral_symbols()
    Lag, qs = sympy_lagrangian(Isym)
    lm = me.LagrangesMethod(Lag, qs)
    lm.form_lagranges_equations()
    qd = [q.diff(t_) for q in qs]
    names = ["hub_psi", "hub_theta", "hub_phi"] + [f"beam_y{i + 1}" for i in range(MODES)] \
        + [f"beam_z{i + 1}" for i in range(MODES)]
    sub = {d: sm.Symbol(nm + "_dot") for d, nm in zip(qd, names)}
    sub.update({q: sm.Symbol(nm) for q, nm in zip(qs, names)})
    M = lm.mass_matrix.xreplace(sub)
    f = lm.forcing.xreplace(sub)
    ints = sorted(_integral_values(modal_integrals()))
    syms = [sm.Symbol(s) for s in names + [nm + "_dot" for nm in names]] + list(sm.symbols(PARAMS)) \
        + [sm.Symbol(s) for s in ints]
    assert (M.free_symbols | f.free_symbols) <= set(syms)
    return (sm.lambdify(syms, M, modules="numpy", cse=True),
            sm.lambdify(syms, f, modules="numpy", cse=True), ints)


def _reference(mutant=None):
    """(M(args), f(args)) of the SymPy derivation with the modal integrals of
    the family, or a mutant of them."""
    I = modal_integrals()
    if mutant == "F1":
        I["F1"] = 0.0 * I["F1"]            # drop part of the centrifugal stiffening
    if mutant == "m1":
        I["m1"] = I["m1"] * (1 + 1e-3)     # a 0.1 % wrong modal integral
    Mf, ff, ints = _derived()
    vals = _integral_values(I)
    tail = [vals[k] for k in ints]
    return (lambda *a: Mf(*a, *tail)), (lambda *a: ff(*a, *tail))


def _samples(seed, n=5):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        p = {"J1": rng.uniform(2, 6), "J2": rng.uniform(2, 6), "J3": rng.uniform(2, 6),
             "L": rng.uniform(1, 4), "rhoA": rng.uniform(0.5, 2), "EI_chord": rng.uniform(5, 50),
             "EI_flap": rng.uniform(5, 50), "R": rng.uniform(0.2, 1.5)}
        q = np.concatenate([rng.uniform(-1.2, 1.2, 3), 0.1 * p["L"] * rng.standard_normal(2 * MODES)])
        v = rng.uniform(-1, 1, 3 + 2 * MODES)
        yield p, np.concatenate([q, v])


def _close(a, b, what):
    scale = max(float(np.max(np.abs(b))), 1e-300)
    np.testing.assert_allclose(a, b, rtol=RTOL, atol=RTOL * scale, err_msg=what)


def _both(ref, p, x):
    m = _model()
    F = m.functions()
    pv = [p[n] for n in m.param_names]
    M = np.array(F["mass_matrix"](0.0, x, pv)[0])
    f = np.array(F["forcing"](0.0, x, [], pv)).ravel()
    Mf, ff = ref
    args = list(x) + [p[n] for n in PARAMS]
    return M, f, np.asarray(Mf(*args), float), np.asarray(ff(*args), float).ravel()


def test_state_layout_matches():
    m = _model()
    assert m.state_names[:7] == ["hub_psi", "hub_theta", "hub_phi", "beam_y1", "beam_y2",
                                 "beam_z1", "beam_z2"]
    assert m.param_names == list(PARAMS)


def test_mass_matrix_and_forcing_match_sympy():
    """M and f at random states and parameters agree to 1e-10 (docstring)."""
    ref = _reference()
    for k, (p, x) in enumerate(_samples(11)):
        M, f, Ms, fs = _both(ref, p, x)
        _close(M, Ms, f"sample {k}: mass matrix")
        _close(f, fs, f"sample {k}: forcing")
        assert np.max(np.abs(f)) > 1e-2          # non-trivial forcing


@pytest.mark.parametrize("mutant", ["F1", "m1"])
def test_mutated_reference_is_detected(mutant):
    """A reference missing the x-weighted foreshortening integral, or with one
    modal integral 0.1 % off, disagrees by far more than the tolerance: the
    comparison really sees the stiffening and the coupling terms."""
    ref = _reference(mutant)
    worst = 0.0
    for p, x in _samples(11, n=3):
        M, f, Ms, fs = _both(ref, p, x)
        worst = max(worst, np.max(np.abs(M - Ms)) / np.max(np.abs(Ms)),
                    np.max(np.abs(f - fs)) / np.max(np.abs(fs)))
    assert worst > 1e3 * RTOL
