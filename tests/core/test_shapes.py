"""Tests of generator.core.shapes (admissible functions, shape integrals) and of
the Ritz solver generator.core.ritz on shape Grams.

Every test names its independent reference and why its tolerance is what it
is.  "CS scale" below is the Cauchy-Schwarz bound of a Gram entry,
sqrt(int|w| a_i^2 * int|w| b_j^2): a quadrature error relative to it is the
relative error of the integral for the entries that matter and does not blow up
for entries that are zero by orthogonality.
"""
import math

import mpmath
import numpy as np
import pytest
import sympy as sp

from generator.core import shapes as S
from generator.core.errors import DomainError
from generator.core.ritz import ritz_convergence, ritz_deterministic
from generator.core.shapes import beams, quadrature
from shape_oracles import gram_sympy, textbook_exprs, textbook_template

EPS = np.finfo(float).eps


def _cs_scale(fa, fb, da, db, weight=None):
    wa = S.Weight(weight)
    absw = (lambda x: abs(float(wa(x)))) if wa.poly is None else None
    ga = np.abs(np.diag(S.gram(fa, fa, da, da, absw if absw else weight)))
    gb = np.abs(np.diag(S.gram(fb, fb, db, db, absw if absw else weight)))
    return np.sqrt(np.outer(ga, gb))


def _as_float(M):
    return np.array(M.evalf(30).tolist(), dtype=float)


# ---------------------------------------------------------------------------
# Roots and coefficients against published constants
# ---------------------------------------------------------------------------
# Blevins, "Formulas for Natural Frequency and Mode Shape", table 8-1.  The
# tolerance is half a unit in the last printed digit: the printed value is
# the correctly rounded one, so the true value lies within that.
BLEVINS_CF_LAMBDA = ["1.87510407", "4.69409113", "7.85475744", "10.99554073", "14.13716839"]
BLEVINS_CF_SIGMA = ["0.734095514", "1.018467319", "0.999224497", "1.000033553", "0.999998550"]
BLEVINS_FF_MU = ["4.73004074", "7.85320462", "10.9956078", "14.1371655"]
# free-free delta_k to 6 decimals, as listed in docs/shapes.md ("Known values").
GUIDE_FF_DELTA = ["0.982502", "1.000777", "0.999966", "1.000001"]


def _half_ulp_decimal(s):
    return 0.5 * 10.0 ** -len(s.split(".")[1])


@pytest.mark.parametrize("n", range(1, 6))
def test_clamped_free_lambda_sigma_blevins(n):
    lam = S.clamped_free_roots(5)[n - 1]
    sig = S.clamped_free_sigma(5)[n - 1]
    ref_l, ref_s = BLEVINS_CF_LAMBDA[n - 1], BLEVINS_CF_SIGMA[n - 1]
    assert abs(lam - float(ref_l)) <= _half_ulp_decimal(ref_l)
    assert abs(sig - float(ref_s)) <= _half_ulp_decimal(ref_s)
    fam = S.ClampedFree(5)
    assert fam.roots[n - 1] == lam and fam.coefficient[n - 1] == sig


@pytest.mark.parametrize("n", range(1, 5))
def test_free_free_and_clamped_clamped_mu_blevins(n):
    mu = S.free_free_roots(4)[n - 1]
    ref = BLEVINS_FF_MU[n - 1]
    assert abs(mu - float(ref)) <= _half_ulp_decimal(ref)
    # Blevins table 8-1: clamped-clamped has the same roots and its sigma equals
    # the free-free delta.
    assert S.clamped_clamped_roots(4)[n - 1] == mu
    assert S.clamped_clamped_sigma(4)[n - 1] == S.free_free_delta(4)[n - 1]
    dref = GUIDE_FF_DELTA[n - 1]
    assert abs(S.free_free_delta(4)[n - 1] - float(dref)) <= _half_ulp_decimal(dref)


@pytest.mark.parametrize("kind", ["clamped-free", "free-free"])
@pytest.mark.parametrize("n", [1, 2, 5, 12, 20, 40])
def test_roots_are_correctly_rounded_doubles(kind, n):
    """Reference: mpmath.findroot at 60 digits on the *original* equation
    1 +- cos(l) cosh(l) = 0 (not the sech-scaled form used by the module),
    from the asymptotic value; the double must be its correct rounding
    (exact equality).  The raw bracketed root must be within 4 ulp (its stopping
    tolerance is 4 eps relative)."""
    s = 1 if kind == "clamped-free" else -1
    c = 2 * n - 1 if s > 0 else 2 * n + 1
    with mpmath.workdps(60 + int(c * 1.6 / 2.3)):  # cosh(l) ~ e^l: enough digits
        ref = mpmath.findroot(lambda l: 1 + s * mpmath.cos(l) * mpmath.cosh(l),
                              mpmath.mpf(c) * mpmath.pi / 2 + (-1) ** n * 0.01 * s)
        assert abs(ref - c * mpmath.pi / 2) < 1.0
        ref_float = float(ref)
    assert S.characteristic_root(kind, n) == ref_float
    assert abs(beams._bracket_root(kind, n) - ref_float) <= 4 * np.spacing(ref_float)


def test_sigma_stable_equals_textbook_forms():
    """docs/shapes.md, known values: sigma = (cosh+cos)/(sinh+sin) = (sinh-sin)/(cosh+cos)
    (and delta = (cosh-cos)/(sinh-sin) = (sinh+sin)/(cosh-cos)); evaluated
    here at 50 digits as the reference.  The module's value must be the
    correctly rounded double of both (they are the same number)."""
    with mpmath.workdps(50):
        for n in range(1, 31):
            l = S.characteristic_root("clamped-free", n, dps=50)
            a = (mpmath.cosh(l) + mpmath.cos(l)) / (mpmath.sinh(l) + mpmath.sin(l))
            b = (mpmath.sinh(l) - mpmath.sin(l)) / (mpmath.cosh(l) + mpmath.cos(l))
            assert abs(a - b) < mpmath.mpf(10) ** -30
            assert S.clamped_free_sigma(n)[-1] == float(a)
            m = S.characteristic_root("free-free", n, dps=50)
            a = (mpmath.cosh(m) - mpmath.cos(m)) / (mpmath.sinh(m) - mpmath.sin(m))
            b = (mpmath.sinh(m) + mpmath.sin(m)) / (mpmath.cosh(m) - mpmath.cos(m))
            assert abs(a - b) < mpmath.mpf(10) ** -30
            assert S.free_free_delta(n)[-1] == float(a)
    # and the double-precision stable formula (used by the fast path) is within
    # 2 ulp of it for every n (the naive double formula is too, up to overflow
    # at l > 710, n >= 227; the stable one has no overflow):
    fam = S.ClampedFree(300)
    ref = S.clamped_free_sigma(300)
    assert max(abs(a - b) for a, b in zip(fam.coefficient, ref)) <= 2 * EPS


# ---------------------------------------------------------------------------
# Orthonormality, stable versus naive evaluation
# ---------------------------------------------------------------------------
FAMILIES_20 = {
    "clamped-free": lambda: S.ClampedFree(20),
    "free-free": lambda: S.FreeFree(20),
    "free-free-elastic": lambda: S.FreeFree(20, rigid=False),
    "clamped-clamped": lambda: S.ClampedClamped(20),
    "legendre": lambda: S.Legendre(20),
    "orthopoly-clamped": lambda: S.OrthoPolynomials(20, 2),
}


@pytest.mark.parametrize("name", sorted(FAMILIES_20))
def test_orthonormal_up_to_20(name):
    """Reference: the exact orthonormality int_0^1 f_i f_j = delta_ij of the
    eigenfunctions (self-adjoint beam operator, normalization of Modi eqs.
    (7)-(8), Blevins table 8-1) and of the Jacobi-based polynomials (A&S
    22.2.1).  Tolerance 1e-12 as required by the issue; achieved ~1e-16 (the
    quadrature converges to 1e-14 relative and values are correctly rounded)."""
    fam = FAMILIES_20[name]()
    G, info = S.gram_info(fam)
    assert len(fam) == 20
    assert np.abs(G - np.eye(20)).max() <= 1e-12
    assert info["agreement"] <= S.TOL
    # the fast numpy path is as good: plain trapezoid-free check on the same nodes
    x, w = S.gauss_legendre(info["order"])
    F = fam(x)
    Gf = (F * w) @ F.T
    assert np.abs(Gf - np.eye(20)).max() <= 1e-12


def _naive_clamped_free(lam, sig, x):
    return np.cosh(lam * x) - np.cos(lam * x) - sig * (np.sinh(lam * x) - np.sin(lam * x))


def test_naive_formula_fails_where_stable_form_passes():
    """Demonstration required by the issue.  Same roots, same (correctly
    rounded) sigma, same Gauss nodes: only the evaluation formula differs.
    The textbook form cancels two terms of size e^{l}/2, losing ~l/ln(10)
    digits: orthonormality is lost at the 1e-12 level from n ~ 5 and entirely
    (errors O(0.1)) from n ~ 13.  The stable form stays at round-off."""
    fam = S.ClampedFree(20)
    lam = np.array(fam.roots)
    sig = np.array(S.clamped_free_sigma(20))
    x, w = S.gauss_legendre(64)
    P = np.array([_naive_clamped_free(l, s, x) for l, s in zip(lam, sig)])
    naive = (P * w) @ P.T
    stable = (fam(x) * w) @ fam(x).T
    err_naive = np.abs(naive - np.eye(20)).max()
    err_stable = np.abs(stable - np.eye(20)).max()
    assert err_stable <= 1e-13
    assert err_naive > 1e-2                      # measured ~0.37
    assert np.abs(naive[:4, :4] - np.eye(4)).max() < 1e-11   # fine at low n
    # tip value psi_n(1) = 2(-1)^(n+1) (docs/shapes.md): naive gives garbage at n=20
    tip_naive = _naive_clamped_free(lam[-1], sig[-1], 1.0)
    assert abs(tip_naive - 2 * (-1) ** 21) > 0.5
    assert abs(fam(1.0)[-1] - 2 * (-1) ** 21) < 1e-13


# ---------------------------------------------------------------------------
# Closed-form identities (independent references: textbook formulas)
# ---------------------------------------------------------------------------
def test_clamped_free_closed_forms():
    """Standard results for cantilever modes (docs/shapes.md, known values):
    psi_n(1) = 2(-1)^(n+1), int psi_n = 2 sigma_n/l_n, int x psi_n = 2/l_n^2,
    int psi_n''^2 = l_n^4; the boundary conditions psi(0) = psi'(0) = 0,
    psi''(1) = psi'''(1) = 0 check the derivative formulas.  Tolerance: a few
    eps times the size l^d of the d-th derivative (the values are correctly
    rounded; the closed forms are evaluated at 50 digits)."""
    n = 20
    fam = S.ClampedFree(n)
    lam = np.array(fam.roots)
    sig = np.array(fam.coefficient)
    k = np.arange(1, n + 1)
    tip = fam.values(1.0)
    assert np.abs(tip - 2.0 * (-1.0) ** (k + 1)).max() <= 4 * EPS
    for d in (0, 1):
        assert np.all(np.abs(fam.values(0.0, d)) <= 8 * EPS * lam ** d)
    for d in (2, 3):
        assert np.all(np.abs(fam.values(1.0, d)) <= 8 * EPS * lam ** d)
    assert np.abs(S.moment(fam, 0) - 2 * sig / lam).max() <= 1e-15
    assert np.abs(S.moment(fam, 1) - 2 / lam ** 2).max() <= 1e-15
    assert np.abs(np.diag(S.gram(fam, fam, 2, 2)) / lam ** 4 - 1).max() <= 1e-14


def test_free_free_closed_forms():
    """docs/shapes.md, known values: every elastic free-free function has zero mean and
    zero first moment (orthogonal to the rigid modes), phi(0) = 2,
    phi(1) = 2(-1)^(n+1); free ends: phi'' = phi''' = 0 at 0 and 1."""
    fam = S.FreeFree(20, rigid=False)
    mu = np.array(fam.roots)
    k = np.arange(1, 21)
    assert np.abs(fam.values(0.0) - 2).max() <= 4 * EPS
    assert np.abs(fam.values(1.0) - 2.0 * (-1.0) ** (k + 1)).max() <= 4 * EPS
    assert np.abs(S.moment(fam, 0)).max() <= 1e-15
    assert np.abs(S.moment(fam, 1)).max() <= 1e-15
    for d in (2, 3):
        for xe in (0.0, 1.0):
            assert np.all(np.abs(fam.values(xe, d)) <= 8 * EPS * mu ** d)
    cc = S.ClampedClamped(20)
    for xe in (0.0, 1.0):
        for d in (0, 1):
            assert np.all(np.abs(cc.values(xe, d)) <= 8 * EPS * np.array(cc.roots) ** d)


def test_j_integral_identities():
    """docs/shapes.md, known values: J1 + J2 = psi'(1) psi(1) (integration by parts with
    psi(0) = 0), J2 symmetric; for free-free functions J3 + J4 = [phi' phi]_0^1,
    the J3 rows of the rigid modes vanish.  Tolerance 1e-13 of the CS scale
    (two quadratures of 1e-14 each plus correctly rounded end values)."""
    f = S.ClampedFree(12)
    J1 = S.gram(f, f, 2, 0)
    J2 = S.gram(f, f, 1, 1)
    lam = np.array(f.roots)
    rhs = np.outer(f.values(1.0, 1), f.values(1.0))
    scale = np.outer(lam ** 2, np.ones(12)) + 1
    assert np.abs((J1 + J2 - rhs) / scale).max() <= 1e-13
    assert np.array_equal(J2, J2.T)
    p = S.FreeFree(10)
    J3 = S.gram(p, p, 2, 0)
    J4 = S.gram(p, p, 1, 1)
    ends = np.outer(p.values(1.0, 1), p.values(1.0)) - np.outer(p.values(0.0, 1), p.values(0.0))
    mu = np.concatenate([[1, 1], p.roots])
    assert np.abs((J3 + J4 - ends) / np.outer(mu ** 2, np.ones(10))).max() <= 1e-13
    assert np.all(J3[:2] == 0) and np.all(J4[0] == 0)


# ---------------------------------------------------------------------------
# Quadrature against sympy
# ---------------------------------------------------------------------------
def _sympy_user_family():
    x = sp.Symbol("x")
    # static tip-load deflection and a trigonometric admissible function
    return S.SympyFamily([x ** 2 * (3 - x) / 2, 1 - sp.cos(sp.pi * x / 2),
                          x ** 2 * sp.exp(-x)], x, rate=math.pi / 2)


SYMPY_CASES = {
    # name: (fa, fb, da, db, weight)
    "cf20-mass": (lambda: S.ClampedFree(20), None, 0, 0, None),
    "cf10-EI(1+x)-stiffness": (lambda: S.ClampedFree(10), None, 2, 2, [1, 1]),
    "cf10-(1-x)a'b": (lambda: S.ClampedFree(10), "same", 1, 0, [1, -1]),
    "cf10-(1-x)^2a'b'": (lambda: S.ClampedFree(10), None, 1, 1, [1, -2, 1]),
    "cf8-d4-weighted": (lambda: S.ClampedFree(8), "same", 4, 0, [1, 2, 3]),
    "ff12-rhoA(x)": (lambda: S.FreeFree(12), None, 0, 0, [2, -1, 0.5]),
    "ff10-d3": (lambda: S.FreeFree(10), None, 3, 3, None),
    "cc10-x-cf10": (lambda: S.ClampedClamped(10), lambda: S.ClampedFree(10), 1, 1, None),
    "orthopoly8-x-cf6": (lambda: S.OrthoPolynomials(8, 2), lambda: S.ClampedFree(6), 0, 2, None),
    "monomials-stiffness": (lambda: S.Monomials(range(2, 10)), None, 2, 2, [3, -1]),
    "sympy-user-x-cf6": (_sympy_user_family, lambda: S.ClampedFree(6), 1, 1, [1, -1]),
    "foreshortening-cf10": (lambda: S.ClampedFree(10), None, 1, 1,
                            S.Weight([1, 0.5]).tail()),
}


@pytest.mark.parametrize("case", sorted(SYMPY_CASES))
def test_quadrature_equals_sympy(case):
    """Reference: shape_oracles.gram_sympy -- the textbook (not the stable) form with roots and
    sigma carried to 30 + 2 l_max/ln(10) + 20 digits, differentiated and
    rewritten into exponentials by sympy and integrated term by term with
    sympy's closed form of int_0^1 x^p e^{kx}; exact rationals for
    polynomials.  Tolerance 1e-13 of the CS scale (issue requirement; the
    quadrature is converged to 1e-14 and achieves ~2e-16)."""
    fa_f, fb_f, da, db, w = SYMPY_CASES[case]
    fa = fa_f()
    fb = fa if fb_f is None or fb_f == "same" else fb_f()
    G = S.gram(fa, fb, da, db, w)
    R = _as_float(gram_sympy(fa, fb, da, db, w))
    scale = _cs_scale(fa, fb, da, db, w)
    # where the scale is 0 (derivatives of rigid modes) both must be exactly 0
    err = np.abs(G - R) / np.where(scale > 0, scale, 1.0)
    assert np.all(G[scale == 0] == 0) and np.all(R[scale == 0] == 0)
    assert err.max() <= 1e-13, (case, err.max())


def test_polynomial_grams_exact():
    """Exact rational references (sympy): int_0^1 x^(i+j) = 1/(i+j+1) (the
    Hilbert matrix) and the orthonormal Legendre family gives exactly I."""
    mo = S.Monomials(range(0, 8))
    R = gram_sympy(mo)
    assert R == sp.Matrix(8, 8, lambda i, j: sp.Rational(1, i + j + 1))
    assert np.abs(S.gram(mo) - np.array(R.tolist(), dtype=float)).max() <= EPS
    L = gram_sympy(S.OrthoPolynomials(8, 2))
    assert L == sp.eye(8)
    ff = gram_sympy(S.FreeFree(2))      # the two rigid modes, exactly
    assert ff == sp.eye(2)


# ---------------------------------------------------------------------------
# Axial-load and foreshortening integrals
# ---------------------------------------------------------------------------
def test_axial_gram_seltzer_six_fifths():
    """Seltzer 1973 sec. 2.3 (docs/seltzer1973.md): with constant tension the geometric stiffness of a
    cubic (static tip-load) shape is 6/5 of the straight-line (rope) value:
    int_0^1 phi'^2 = 6/5 for phi = (3x^2 - x^3)/2, = 1 for phi = x.  Exact
    rational references; tolerance 2 eps."""
    x = sp.Symbol("x")
    fam = S.Polynomials([x, (3 * x ** 2 - x ** 3) / 2], x)
    K = S.axial_gram(fam, N=1.0)
    assert abs(K[0, 0] - 1) <= 2 * EPS and abs(K[1, 1] - 1.2) <= 2 * EPS


def test_foreshortening_exchange_of_integration_order():
    """int_0^1 w(x) (int_0^x a'b' ds) dx against an explicit nested Gauss
    quadrature of the left-hand side (independent of the Wbar(s) exchange),
    for a callable non-polynomial weight, and against the polynomial path.
    Tolerance 1e-13 of the CS scale (each side converged to ~1e-15)."""
    fam = S.ClampedFree(6)
    w = lambda x: 1.0 + 0.5 * math.sin(2.0 * x)     # noqa: E731
    F = S.foreshortening_gram(fam, weight=w)
    # nested: outer 60-point rule in x, inner 60-point rule on [0, x]
    xo, wo = S.gauss_legendre(60)
    xi, wi = S.gauss_legendre(60)
    lhs = np.zeros((6, 6))
    for xk, wk in zip(xo, wo):
        s = xk * xi
        d = fam(s, 1)
        inner = xk * (d * wi) @ d.T
        lhs += wk * w(xk) * inner
    scale = np.sqrt(np.outer(np.diag(S.gram(fam, fam, 1, 1)), np.diag(S.gram(fam, fam, 1, 1))))
    assert (np.abs(F - lhs) / scale).max() <= 1e-13
    # polynomial weight given as coefficients and as a callable agree
    Fp = S.foreshortening_gram(fam, weight=[1, 2, 3])
    Fc = S.foreshortening_gram(fam, weight=lambda x: 1 + 2 * x + 3 * x * x)
    assert (np.abs(Fp - Fc) / scale).max() <= 1e-14
    # uniform weight: Wbar(s) = 1 - s, and one_minus_x_gram is the same integral
    assert np.array_equal(S.foreshortening_gram(fam), S.axial_gram(fam, N=[1, -1]))
    assert np.array_equal(S.one_minus_x_gram(fam, fam, 1, 1, 1), S.axial_gram(fam, N=[1, -1]))


# ---------------------------------------------------------------------------
# Ritz
# ---------------------------------------------------------------------------
def _pencil_bound(M, K, ev):
    """First-order bound on the eigenvalue error of the pencil (K, M) from
    symmetric perturbations of size eps*||K|| and eps*||M|| (round-off in the
    Gram entries; ritz_deterministic itself works at 32 digits and rounds
    once): |d ev| <= c eps (||K|| + |ev| ||M||) ||M^-1||, with c = 16 covering
    the O(n) growth factors for n <= 20."""
    n2 = lambda A: np.linalg.norm(A, 2)                            # noqa: E731
    return 16 * EPS * (n2(K) + np.abs(ev) * n2(M)) * n2(np.linalg.inv(M))


def test_clamped_free_ritz_with_own_eigenfunctions():
    """Reference: l_n^2 (Blevins table 8-1; frequency = l_n^2 sqrt(EI/(rho A L^4))).
    With the exact eigenfunctions the Grams are M = I and K = diag(l^4)
    (checked to 1e-14 of the CS scale), so the Ritz frequencies are l_n^2 up
    to the round-off of the Gram entries, which is absolute, ~eps ||K|| =
    eps l_max^4: with 5 functions that is < 1e-14 relative; with 20 the low
    modes may carry ~eps l_20^4 / l_n^4 -- bounded by _pencil_bound."""
    f = S.ClampedFree(20)
    M, K = S.beam_matrices(f)
    lam4 = np.array(f.roots) ** 4
    assert np.abs(M - np.eye(20)).max() <= 1e-14
    assert np.abs(K / np.sqrt(np.outer(lam4, lam4)) - np.eye(20)).max() <= 1e-14
    ev5, _ = ritz_deterministic(M[:5, :5], K[:5, :5])
    assert np.abs(np.sqrt(ev5) / np.sqrt(lam4[:5]) - 1).max() <= 1e-14
    ev, modes = ritz_deterministic(M, K)
    assert np.all(np.abs(ev - lam4) <= _pencil_bound(M, K, lam4))
    assert np.abs(np.sqrt(ev) / np.sqrt(lam4) - 1).max() <= 1e-12
    assert np.abs(modes.T @ M @ modes - np.eye(20)).max() <= 1e-13
    assert np.abs(np.abs(modes) - np.eye(20)).max() <= 1e-12


def test_free_free_ritz_two_rigid_modes():
    """docs/hybrid_beam.md, test references: Ritz with free-free functions gives exactly two zero
    frequencies and mu_n^2 (22.3733, 61.6728, 120.903 ...).  The rigid modes'
    second derivatives are exactly zero, so K has two zero rows/columns; the
    computed zero eigenvalues are zero to within eps ||K||."""
    f = S.FreeFree(22)
    M, K = S.beam_matrices(f)
    ev, _ = ritz_deterministic(M, K)
    assert np.all(K[:2] == 0) and np.all(K[:, :2] == 0)
    assert np.abs(ev[:2]).max() <= 64 * EPS * np.linalg.norm(K, 2)
    mu4 = np.array(f.roots) ** 4
    freq = np.sqrt(np.clip(ev, 0, None))
    assert np.all(np.abs(ev[2:] - mu4) <= _pencil_bound(M, K, mu4))
    assert np.abs(freq[2:] / np.sqrt(mu4) - 1).max() <= 1e-12
    ev7, _ = ritz_deterministic(M[:7, :7], K[:7, :7])
    assert np.abs(np.sqrt(np.clip(ev7[2:], 0, None)) / np.sqrt(mu4[:5]) - 1).max() <= 1e-14
    for ref, v in zip(["22.3733", "61.6728", "120.903"], freq[2:5]):
        assert abs(v - float(ref)) <= _half_ulp_decimal(ref)


def _mp_generalized_eigs(M, K, N):
    """Generalized eigenvalues of the leading N x N blocks (mpmath, 50 digits)."""
    Mm = mpmath.matrix([[mpmath.mpf(sp.Rational(M[i, j]).p) / sp.Rational(M[i, j]).q
                         for j in range(N)] for i in range(N)])
    Km = mpmath.matrix([[mpmath.mpf(sp.Rational(K[i, j]).p) / sp.Rational(K[i, j]).q
                         for j in range(N)] for i in range(N)])
    Li = mpmath.inverse(mpmath.cholesky(Mm))
    return sorted(mpmath.eigsy(Li * Km * Li.T, eigvals_only=True))


def test_polynomial_ritz_converges_from_above_exact():
    """Rayleigh-Ritz theory (LST Note eqs. (14)-(17); Poincare separation): with
    nested bases x^2..x^(N+1) each Ritz frequency is an upper bound of l_n^2
    and non-increasing in N.  Checked in exact arithmetic: sympy's exact
    rational Gram matrices, eigenvalues in mpmath at 50 digits (no round-off
    to hide behind), and the float pipeline (quadrature + ritz_deterministic)
    reproduces them within the perturbation bound of _pencil_bound (x^2.. is an
    ill-conditioned basis: cond(M) ~ 1e11 at N = 8)."""
    N = 8
    mo = S.Monomials(range(2, N + 2))
    Mx, Kx = gram_sympy(mo), gram_sympy(mo, mo, 2, 2)
    M, K = S.beam_matrices(mo)
    with mpmath.workdps(50):
        lam2 = [S.characteristic_root("clamped-free", k, dps=50) ** 2 for k in range(1, N + 1)]
        prev = None
        for n in range(1, N + 1):
            w = [mpmath.sqrt(e) for e in _mp_generalized_eigs(Mx, Kx, n)]
            for i in range(n):
                assert w[i] > lam2[i]                       # upper bound
                if prev is not None and i < n - 1:
                    assert w[i] < prev[i]                   # strictly decreasing
            fl, _ = ritz_deterministic(M[:n, :n], K[:n, :n])
            ex = np.array([float(v ** 2) for v in w])
            assert np.all(np.abs(fl - ex) <= _pencil_bound(M[:n, :n], K[:n, :n], ex))
            prev = w
        assert abs(prev[0] / lam2[0] - 1) < 1e-14      # measured 1.2e-15
        assert abs(prev[1] / lam2[1] - 1) < 1e-7


def test_polynomial_ritz_convergence_table():
    """Well-conditioned clamped polynomials (OrthoPolynomials(N, 2), same span
    as x^2..x^(N+1)): the convergence table is monotone from above and
    reaches l_n^2.  Round-off allowance: the eigenvalue error from the Gram
    entries <= 16 eps ||K||, relative to omega^2 (M = I here), halved for omega."""
    N = 16
    f = S.OrthoPolynomials(N, 2)
    M, K = S.beam_matrices(f)
    lam2 = np.array(S.clamped_free_roots(5)) ** 2
    tab = ritz_convergence(M, K, n_modes=5, exact=lam2)
    F = tab.frequencies
    for j in range(5):
        col = F[j:, j]
        rtol = 8 * EPS * np.linalg.norm(K, 2) / lam2[j] ** 2
        assert np.all(col[1:] <= col[:-1] * (1 + rtol))
        assert np.all(col >= lam2[j] * (1 - rtol))
    assert np.abs(F[-1] / lam2 - 1).max() < 1e-7                # measured <= 9e-11
    assert tab.is_monotone(rtol=1e-9)
    assert "mode  1" in tab.format()


# ---------------------------------------------------------------------------
# User families, determinism, API details
# ---------------------------------------------------------------------------
def test_user_families_reproduce_builtin():
    """A SympyFamily of the textbook expressions (at 60 digits, so the mpmath
    path has digits to spare for the cancellation) and a CallableFamily
    wrapping the fast path give the built-in Grams: references are the
    built-ins, tolerance 1e-13 of the CS scale (1e-15 from the double roots
    inside the callables times l)."""
    x = sp.Symbol("x")
    cf = S.ClampedFree(4)
    sf = S.SympyFamily(textbook_exprs(cf, x, 50), x, rate=cf.rate, dps=50)
    G, Gs = S.gram(cf, cf, 2, 2), S.gram(sf, sf, 2, 2)
    sc = np.sqrt(np.outer(np.diag(G), np.diag(G)))
    assert (np.abs(G - Gs) / sc).max() <= 1e-13
    fns = [(lambda i: (lambda t, d: cf(np.asarray(t), d)[i]))(i) for i in range(4)]
    cb = S.CallableFamily(fns, max_derivative=4, rate=cf.rate, degree=0)
    Gc = S.gram(cb, cb, 2, 2)
    assert (np.abs(G - Gc) / sc).max() <= 1e-13
    with pytest.raises(DomainError):
        cb(0.5, 5)


def test_kinetic_energy_basis_concat():
    """docs/design.md, 'Kinetic energy of a continuum': s(x) = [1, x, phi_1..phi_n];
    G_ab = int s_a s_b.  References: int 1 = 1, int x = 1/2, int x^2 = 1/3,
    int psi = 2 sigma/l, int x psi = 2/l^2 (closed forms)."""
    cf = S.ClampedFree(5)
    s = S.Concat(S.Monomials([0, 1]), cf)
    G = S.gram(s)
    lam, sig = np.array(cf.roots), np.array(cf.coefficient)
    assert abs(G[0, 0] - 1) <= EPS and abs(G[0, 1] - 0.5) <= EPS and abs(G[1, 1] - 1 / 3) <= EPS
    assert np.abs(G[0, 2:] - 2 * sig / lam).max() <= 1e-15
    assert np.abs(G[1, 2:] - 2 / lam ** 2).max() <= 1e-15
    assert np.abs(G[2:, 2:] - np.eye(5)).max() <= 1e-15


def test_deterministic_golden_values():
    """Bit-for-bit reproducibility.  Golden float.hex values recorded once: the
    pipeline (mpmath nodes and integrands rounded once, IEEE products,
    math.fsum) involves no libm, BLAS or SIMD-order dependence, so these
    must match on any machine.  A failure means either the algorithm was
    changed on purpose (update the values and say so) or a platform
    dependence crept in.  Changed on purpose in issue 14: entries the
    quadrature cannot tell from zero (orthogonality: G[0, 1] was 2.7e-17,
    G[3, 4] 1.3e-17, K[0, 2] 1.9e-16) are exact zeros, so the golden
    off-diagonal values are now those of the non-orthogonal Grams J^2 and
    int (1 + x) a_i a_j, recorded from the same pipeline."""
    cf = S.ClampedFree(5)
    G, K = S.gram(cf), S.gram(cf, cf, 2, 2)
    J, W = S.gram(cf, cf, 1, 1), S.gram(cf, weight=[1.0, 1.0])
    assert [v.hex() for v in (G[0, 0], K[4, 4], J[0, 1], J[3, 4], W[0, 1], W[3, 4])] == [
        "0x1.0000000000000p+0", "0x1.380fa9dedf6f6p+15", "-0x1.d84fe05cf0790p+2", "-0x1.85c1d305bb910p+5",
        "-0x1.3a670aaeebaa5p-3", "-0x1.9887e6a2a2900p-3"]
    assert G[0, 1] == G[3, 4] == K[0, 2] == 0.0          # orthogonal: exact zeros
    x, w = S.gauss_legendre(7)
    assert (x[1].hex(), w[1].hex()) == ("0x1.08ac0c838bc54p-3", "0x1.1e6b1713d8644p-3")
    assert [v.hex() for v in cf.values([0.3], 2).ravel()] == [
        "0x1.09ec817f90bf4p+2", "-0x1.bf1bdb196b811p+3", "-0x1.447da4217b69bp+6",
        "-0x1.805cbf639c04bp+6", "0x1.68e96544de6b6p+6"]
    # exact symmetry and truncation consistency
    assert np.array_equal(G, G.T)
    assert np.array_equal(S.gram(S.ClampedFree(5), n=3), G[:3, :3])


def test_gauss_legendre_rule():
    """Reference: exactness of the m-point rule for x^k, k <= 2m-1 (checked in
    mpmath at 40 digits on the unrounded rule) and numpy's leggauss (whose
    weights are themselves only ~1e-11 accurate at m = 150, hence 1e-10)."""
    for m in (1, 2, 5, 64, 151):
        xm, wm = quadrature.gauss_legendre_mp(m)
        with mpmath.workdps(40):
            for k in sorted({0, 1, m, 2 * m - 1}):
                err = sum(wi * xi ** k for xi, wi in zip(xm, wm)) - mpmath.mpf(1) / (k + 1)
                assert abs(err) < mpmath.mpf(10) ** -36
        x, w = S.gauss_legendre(m)
        xn, wn = np.polynomial.legendre.leggauss(m)
        assert np.abs(x - (xn + 1) / 2).max() <= 4 * EPS
        assert np.abs(w / (wn / 2) - 1).max() <= 1e-10
        assert np.all(np.diff(x) > 0)


def test_derivatives_against_sympy_textbook_form():
    """Values and derivatives up to order 4 of the stable forms against sympy
    diff of the textbook forms evaluated in mpmath at 80 digits, at n = 1, 7,
    20 for the three beam families.  Tolerance 4 eps of l^d (correctly
    rounded deterministic path, doubled for the reference's own rounding) and
    8 eps l^(d+1) for the numpy fast path: its phase l*x carries the relative
    error eps of the double root (and of libm), i.e. an absolute phase error
    ~eps*l, times |d psi^(d)/d(lx)| <= ~2 l^d."""
    x = sp.Symbol("x")
    pts = [0.0, 0.137, 0.5, 0.92, 1.0]
    for fam in (S.ClampedFree(20), S.FreeFree(20, rigid=False), S.ClampedClamped(20)):
        tmpl = textbook_template(fam, x, 80)     # textbook form in symbols (L, S) + values
        expr, params = tmpl[0][0], tmpl[0][1]
        for d in range(5):
            fd = sp.lambdify((x,) + params, sp.diff(expr, x, d), "mpmath")
            det = fam.values(pts, d)
            fast = fam(np.array(pts), d)
            for i in (0, 6, 19):
                lam = fam.roots[i]
                with mpmath.workdps(80):
                    vals = tmpl[i][2]
                    ref = np.array([float(fd(mpmath.mpf(p), *vals)) for p in pts])
                assert np.abs(det[i] - ref).max() <= 4 * EPS * lam ** d * 2
                assert np.abs(fast[i] - ref).max() <= 8 * EPS * lam ** (d + 1)


def test_errors():
    with pytest.raises(DomainError):
        S.characteristic_root("pinned-free", 1)
    with pytest.raises(DomainError):
        S.characteristic_root("clamped-free", 0)
    with pytest.raises(DomainError):
        S.gram(S.ClampedFree(3), n=4)
    with pytest.raises(S.QuadratureConvergenceError):
        # a kink at x = 0.5: Gauss-Legendre converges only algebraically
        S.gram(S.Legendre(2), weight=lambda t: abs(t - 0.5), tol=1e-15, max_order=100)
    with pytest.raises(DomainError):
        ritz_deterministic(np.zeros((2, 2)), np.eye(2))
    with pytest.raises(DomainError):
        ritz_deterministic(np.eye(2), np.eye(3))
