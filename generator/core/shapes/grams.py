"""Gram matrices and moments of shape families by deterministic Gauss-Legendre
quadrature (docs/shapes.md, sec. 3).

* :func:`gram` -- int_0^1 w(x) a_i^(da)(x) b_j^(db)(x) dx;
* :func:`moment` -- int_0^1 w(x) x^k a_i^(d)(x) dx;
* :func:`one_minus_x_gram` -- int w (1-x)^p a^(da) b^(db)  (the deployment
  integrals of Modi et al. sec. 4.3);
* :func:`axial_gram` -- int_0^1 N(s) a'(s) b'(s) ds for any axial load N;
* :func:`foreshortening_gram` -- int_0^1 w(x) (int_0^x a' b' ds) dx
  = int_0^1 Wbar(s) a'(s) b'(s) ds, Wbar(s) = int_s^1 w;
* :func:`beam_matrices` -- the Ritz mass and stiffness matrices of a beam.

The nodes, weights and integrand values are computed in mpmath (pure Python
integer arithmetic, the same on every machine) and rounded once to double; the
products are IEEE multiplications and the sums are :func:`math.fsum`
(correctly rounded).  Hence the results are bit-for-bit reproducible across
machines and BLAS builds -- they get printed into generated C.  The order is
increased until two successive orders agree to ``tol`` (1e-14) relative to
the Cauchy-Schwarz bound sqrt(int|w| a_i^2 int|w| b_j^2).
"""
import math

import numpy as np

from ..errors import DomainError
from .families import Monomials
from .quadrature import QuadratureConvergenceError, gauss_legendre
from .weights import Weight

#: default agreement of two successive quadrature orders (relative)
TOL = 1e-14
#: the highest Gauss-Legendre order :func:`gram` tries
MAX_ORDER = 1200


def _take(fam, n):
    if n is None:
        return len(fam)
    if n > len(fam) or n < 0:
        raise DomainError(f"{fam!r} has {len(fam)} functions, {n} requested")
    return int(n)


def _initial_order(fa, fb, w, da, db):
    """A-priori Gauss-Legendre order.  The integrand is a sum of
    x^P e^{kx} terms with |k| <= c = rate_a + rate_b and P <= deg_a + deg_b + deg_w.
    The m-point error for e^{kx} on [0,1] is |k|^{2m} (m!)^4/((2m+1)((2m)!)^3)
    ~ (e|k|/(8m))^{2m} (Davis & Rabinowitz eq. (2.7.12) + Stirling), which drops
    below 1e-16 from about m = 0.35 c + 12; polynomials of degree P are exact
    from m = P/2 + 1."""
    rates = [fa.rate, fb.rate]
    degs = [fa.degree, fb.degree, w.degree]
    if any(r is None for r in rates) or any(g is None for g in degs):
        c = sum(r for r in rates if r) or 0.0
        return max(24, int(math.ceil(0.35 * c)) + 12)
    c = rates[0] + rates[1]
    P = sum(degs)
    m = P // 2 + 1
    if c > 0:
        m = max(m, int(math.ceil(0.35 * c + 0.5 * P)) + 12)
    return m


def _gram_at(fa, fb, da, db, w, m, na, nb, symmetric):
    _, wq = gauss_legendre(m)
    c = wq * w.nodes(m)                       # IEEE products, elementwise
    A = fa.table(m, da)[:na]
    B = fb.table(m, db)[:nb]
    ca = c * A                                # (na, m)
    G = np.empty((na, nb))
    fsum = math.fsum
    for i in range(na):
        P = ca[i] * B                         # (nb, m) IEEE products
        jr = range(i, nb) if symmetric else range(nb)
        for j in jr:
            G[i, j] = fsum(P[j].tolist())
    if symmetric:
        iu = np.triu_indices(na, 1)
        G[(iu[1], iu[0])] = G[iu]
    ac = np.abs(c)
    sa = np.array([fsum((ac * r * r).tolist()) for r in A])
    sb = sa if symmetric else np.array([fsum((ac * r * r).tolist()) for r in B])
    return G, np.sqrt(np.outer(sa, sb))


def gram_info(fa, fb=None, da=0, db=0, weight=None, n=None, order=None, tol=TOL,
              max_order=MAX_ORDER):
    """:func:`gram` plus a dict with the quadrature ``order`` used and the
    achieved relative ``agreement`` of the last two orders."""
    fb = fa if fb is None else fb
    w = Weight(weight)
    na, nb = (n, n) if not isinstance(n, (tuple, list)) else n
    na, nb = _take(fa, na), _take(fb, nb)
    symmetric = fa is fb and da == db and na == nb
    if order is not None:
        G, _ = _gram_at(fa, fb, da, db, w, int(order), na, nb, symmetric)
        return G, {"order": int(order), "agreement": None}
    m = _initial_order(fa, fb, w, da, db)
    m = 4 * ((m + 3) // 4)
    prev = None
    while True:
        G, S = _gram_at(fa, fb, da, db, w, m, na, nb, symmetric)
        if prev is not None:
            diff = np.abs(G - prev)
            with np.errstate(divide="ignore", invalid="ignore"):
                rel = np.where(diff == 0, 0.0, diff / np.where(S > 0, S, 1e-300))
            agree = float(rel.max()) if rel.size else 0.0
            if agree <= tol:
                # entries the quadrature cannot tell from zero (below tol
                # relative to their Cauchy-Schwarz bound) are exact zeros:
                # orthogonal shapes give a structurally diagonal Gram matrix
                return np.where(np.abs(G) <= tol * S, 0.0, G), {"order": m, "agreement": agree}
        prev = G
        if m >= max_order:
            raise QuadratureConvergenceError(
                f"gram({fa.name}, {fb.name}, da={da}, db={db}): Gauss-Legendre orders "
                f"up to {max_order} do not agree to {tol:g}; is the weight smooth?")
        m = min(max_order, m + max(8, 4 * ((m // 8 + 3) // 4)))


def gram(fa, fb=None, da=0, db=0, weight=None, n=None, order=None, tol=TOL,
         max_order=MAX_ORDER):
    """G_ij = int_0^1 w(x) a_i^(da)(x) b_j^(db)(x) dx, a numpy array (na, nb).

    ``fb`` defaults to ``fa``; ``weight`` is anything :class:`Weight` accepts
    (rho*A(x), E*I(x) as a callable on [0, 1] or ascending polynomial
    coefficients); ``n`` (int or (na, nb)) uses only the first functions.
    Deterministic Gauss-Legendre: order chosen a priori from the families' rate
    and degree (see _initial_order) and raised until two successive orders
    agree to ``tol`` relative to sqrt(int|w|a_i^2 int|w|b_j^2); the entries
    are math.fsum sums of IEEE products (bit-for-bit reproducible).  With
    ``order`` given, exactly that many nodes and no check.

    E.g. mass ``gram(f, weight=rhoA)``, stiffness ``gram(f, f, 2, 2, EI)``,
    Modi's J^1 = ``gram(f, f, 2, 0)``, J^2 = ``gram(f, f, 1, 1)`` (Modi et al.
    sec. 4.5), the kinetic-energy basis Gram (docs/design.md,
    "Kinetic energy of a continuum") with
    ``Concat(Monomials([0, 1]), f)``."""
    return gram_info(fa, fb, da, db, weight, n, order, tol, max_order)[0]


def moment(fam, k=0, d=0, weight=None, n=None, tol=TOL):
    """Vector int_0^1 w(x) x^k a_i^(d)(x) dx (e.g. k=0: int psi_n = 2 sigma_n/l_n,
    k=1: int x psi_n = 2/l_n^2 for clamped-free; docs/shapes.md, known values)."""
    return gram(fam, Monomials([k]), da=d, db=0, weight=weight, n=(n, 1) if n is not None
                else None, tol=tol)[:, 0]


def one_minus_x_gram(fa, fb=None, power=1, da=1, db=0, weight=None, n=None, tol=TOL):
    """int_0^1 w(x) (1-x)^power a^(da) b^(db) dx; the defaults give
    int (1-x) a' b, and power=2, da=db=1 gives int (1-x)^2 a' b' -- the
    convective (deploying-length) integrals of Modi et al. sec. 4.3."""
    p = Weight([1])
    for _ in range(int(power)):
        p = p * Weight([1, -1])
    return gram(fa, fb, da, db, Weight(weight) * p, n, tol=tol)


def axial_gram(fa, fb=None, N=None, n=None, tol=TOL):
    """int_0^1 N(s) a'(s) b'(s) ds for a given axial load N(s) (callable,
    polynomial coefficients, sympy expression): the geometric stiffness
    ("axial-load-weighted" Gram) of a pre-stressed beam, N > 0 in tension."""
    return gram(fa, fb, 1, 1, weight=N, n=n, tol=tol)


def foreshortening_gram(fa, fb=None, weight=None, n=None, tol=TOL):
    """int_0^1 w(x) (int_0^x a'(s) b'(s) ds) dx = int_0^1 Wbar(s) a'(s) b'(s) ds,
    Wbar(s) = int_s^1 w (exchange of the order of integration over the triangle
    0 <= s <= x <= 1).  With w = rho*A(x) this is the foreshortening mass
    integral; with w = rho*A(x)(r0 + x) times Omega^2 it is the centrifugal
    geometric stiffness of a beam spinning about an axis through its root
    offset r0 (Seltzer 1973 sec. 2.3, "rotating rope")."""
    return axial_gram(fa, fb, Weight(weight).tail(), n=n, tol=tol)


def beam_matrices(fam, rhoA=None, EI=None, n=None, tol=TOL):
    """(M, K) = (int rhoA a_i a_j, int EI a_i'' a_j'') on [0, 1] (LST Note
    eq. (16)): Ritz frequencies then come out in units of sqrt(EI/(rhoA L^4))
    for uniform properties."""
    return gram(fam, weight=rhoA, n=n, tol=tol), gram(fam, fam, 2, 2, weight=EI, n=n, tol=tol)

