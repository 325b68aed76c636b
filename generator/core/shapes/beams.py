"""Beam eigenfunctions: the frequency equations, their roots and the stable
form of the mode shapes (docs/shapes.md, secs. 1-2).

* :class:`ClampedFree` -- cantilever eigenfunctions
  psi_n = cosh lx - cos lx - sigma_n (sinh lx - sin lx), 1 + cos l cosh l = 0
  (Modi et al. 1983 eq. (7); Blevins, *Formulas for Natural Frequency and Mode
  Shape*, table 8-1, case "clamped-free").
* :class:`FreeFree` -- 1, sqrt(3)(1-2x) (rigid translation and rotation) and
  cosh mx + cos mx - delta_k (sinh mx + sin mx), 1 - cos m cosh m = 0
  (Modi et al. eq. (8); Blevins table 8-1, "free-free").
* :class:`ClampedClamped` -- cosh mx - cos mx - sigma_k (sinh mx - sin mx), same
  roots as free-free (Blevins table 8-1, "clamped-clamped").

The roots are bracketed (mpmath's Illinois solver) on the sech-scaled equation and polished by
Newton in mpmath (:func:`characteristic_root`).  The eigenfunctions are
evaluated in the *stable form* (docs/shapes.md, sec. 2)

    psi(x) = A e^{-l(1-x)} + B e^{-lx} + C cos lx + S sin lx

with A = (1 - sigma)/2 * e^{l} computed without cancellation, so every term is
O(1) and nothing overflows for any mode number.  The textbook form loses
about l/ln(10) digits (all of them beyond n ~ 13) because cosh lx - sigma sinh lx
is a difference of two numbers of size e^{l}/2.
"""
import functools
import math
import numbers

import mpmath
import numpy as np
import sympy as sp

from ..errors import DomainError, FlexgenError
from .families import Concat, Family, Polynomials

# Characteristic equations:
#  clamped-free:          1 + cos l cosh l = 0   <=>  cos l + sech l = 0
#  free-free / cl-cl:     1 - cos m cosh m = 0   <=>  cos m - sech m = 0
# Dividing by cosh keeps the function O(1) and its slope ~ -sin ~ +-1, so a
# root is determined to the accuracy of cos itself (no overflow for any n).
_KINDS = {"clamped-free": +1, "free-free": -1, "clamped-clamped": -1}


def _kind(kind):
    k = str(kind).lower().replace("_", "-")
    if k not in _KINDS:
        raise DomainError(f"unknown beam family {kind!r}; use one of {sorted(_KINDS)}")
    return k


def _bracket(kind, n):
    """The root n lies in ((2n-1)pi/2 -+ pi/2) for clamped-free and in
    ((2n+1)pi/2 -+ pi/2) for free-free: the asymptotic value +- a quarter wave,
    on whose ends cos = +-1 dominates the O(e^{-l}) sech term."""
    c = (2 * n - 1) if _KINDS[kind] > 0 else (2 * n + 1)
    mid = c * math.pi / 2
    return mid - math.pi / 2, mid + math.pi / 2


def _bracket_root(kind, n):
    """Root n of the characteristic equation in double precision, by the
    bracketing Illinois (modified regula falsi) solver of mpmath on the
    asymptotic bracket: a start for the Newton polish of :func:`_root_mp`,
    whose result does not depend on it."""
    s = _KINDS[kind]
    a, b = _bracket(kind, n)
    f = lambda l: mpmath.cos(l) + s * mpmath.sech(l)  # noqa: E731
    with mpmath.workdps(17):
        return float(mpmath.findroot(f, (a, b), solver="illinois", tol=1e-20, maxsteps=200))


@functools.lru_cache(maxsize=None)
def _root_mp(kind, n, dps):
    """Root n to ``dps`` digits: Newton in mpmath from the bracketed root."""
    s = _KINDS[kind]
    with mpmath.workdps(dps + 10):
        l = mpmath.mpf(_bracket_root(kind, n))
        tol = mpmath.mpf(10) ** (-(dps + 5))
        for _ in range(60):
            sech = mpmath.sech(l)
            f = mpmath.cos(l) + s * sech
            fp = -mpmath.sin(l) - s * sech * mpmath.tanh(l)
            step = f / fp
            l -= step
            if abs(step) < tol * l:
                break
        else:  # pragma: no cover - Newton from a 1-ulp start cannot fail
            raise FlexgenError(f"Newton refinement of {kind} root {n} did not converge")
        return +l


def characteristic_root(kind, n, dps=None):
    """Root n (n >= 1) of the frequency equation of ``kind``:

    * "clamped-free": 1 + cos l cosh l = 0 (Modi et al. eq. (7); Blevins table 8-1);
    * "free-free" / "clamped-clamped": 1 - cos m cosh m = 0 (Modi et al. eq. (8)),
      the zero root (rigid modes) excluded.

    Bracketed around (2n-1)pi/2 resp. (2n+1)pi/2 (mpmath's Illinois solver),
    then polished by Newton in mpmath.  With ``dps=None`` the correctly rounded
    double is returned; otherwise an mpmath ``mpf`` with ``dps`` digits."""
    kind = _kind(kind)
    n = _check_index(n)
    if dps is None:
        return float(_root_mp(kind, n, 30))
    return _root_mp(kind, n, int(dps))


def _check_index(n):
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
        raise DomainError(f"mode index must be an integer >= 1, got {n!r}")
    return int(n)


def _eig_coeffs(kind, r, lib):
    """Coefficients (A, B, C, S, sigma) of the stable form
    psi = A e^{-r(1-x)} + B e^{-rx} + C cos rx + S sin rx (docs/shapes.md sec. 2).

    With e = e^{-r}: 2e^{-r}(cosh r + cos r) = 1 + e^2 + 2e cos r, etc., so
    sigma and 1 - sigma are ratios of O(1) numbers -- no cancellation.
    ``lib`` is ``math`` (double) or ``mpmath`` (at the current precision)."""
    e = lib.exp(-r)
    c, s = lib.cos(r), lib.sin(r)
    if kind == "clamped-free":
        # sigma = (cosh r + cos r)/(sinh r + sin r)         (Modi eq. (7), Blevins 8-1)
        den = 1 - e * e + 2 * e * s
        sig = (1 + e * e + 2 * e * c) / den
        a = (s - c - e) / den               # = (1 - sigma) e^{r} / 2
        return a, (1 + sig) / 2, -1, sig, sig
    # delta = (cosh m - cos m)/(sinh m - sin m)            (Modi eq. (8), Blevins 8-1)
    den = 1 - e * e - 2 * e * s
    dl = (1 + e * e - 2 * e * c) / den
    a = (c - s - e) / den                   # = (1 - delta) e^{m} / 2
    if kind == "free-free":
        return a, (1 + dl) / 2, 1, -dl, dl
    return a, (1 + dl) / 2, -1, dl, dl      # clamped-clamped


def _coeff_float(kind, n):
    """sigma_n (resp. delta_n) correctly rounded from 30-digit arithmetic."""
    with mpmath.workdps(30):
        return float(_eig_coeffs(kind, _root_mp(kind, n, 30), mpmath)[4])


def clamped_free_roots(n):
    """lambda_1..lambda_n of 1 + cos l cosh l = 0 (Blevins table 8-1)."""
    return tuple(characteristic_root("clamped-free", k) for k in range(1, n + 1))


def clamped_free_sigma(n):
    """sigma_k = (cosh l + cos l)/(sinh l + sin l), k = 1..n (Blevins table 8-1,
    Modi et al. eq. (7)), evaluated stably."""
    return tuple(_coeff_float("clamped-free", k) for k in range(1, n + 1))


def free_free_roots(n):
    """mu_1..mu_n of 1 - cos m cosh m = 0, zero root excluded (Blevins table 8-1)."""
    return tuple(characteristic_root("free-free", k) for k in range(1, n + 1))


def free_free_delta(n):
    """delta_k = (cosh m - cos m)/(sinh m - sin m) (Modi et al. eq. (8))."""
    return tuple(_coeff_float("free-free", k) for k in range(1, n + 1))


def clamped_clamped_roots(n):
    """Same roots as free-free (Blevins table 8-1)."""
    return free_free_roots(n)


def clamped_clamped_sigma(n):
    """sigma_k = (cosh m - cos m)/(sinh m - sin m) (Blevins table 8-1); equal to
    the free-free delta_k."""
    return free_free_delta(n)



def _dcos(k, v_cos, v_sin):
    """k-th derivative of cos(theta) from (cos theta, sin theta)."""
    return (v_cos, -v_sin, -v_cos, v_sin)[k % 4]


def _dsin(k, v_cos, v_sin):
    return (v_sin, v_cos, -v_sin, -v_cos)[k % 4]


class _BeamEigen(Family):
    """Elastic beam eigenfunctions in the stable exponential form."""

    def __init__(self, kind, n, name):
        super().__init__(n)
        self.kind = _kind(kind)
        self.name = name
        self.roots = tuple(characteristic_root(self.kind, k) for k in range(1, n + 1))
        # stable coefficients in double, from the correctly rounded roots
        self._cf = [tuple(float(c) for c in _eig_coeffs(self.kind, r, math))
                    for r in self.roots]
        self.coefficient = tuple(c[4] for c in self._cf)  # sigma_n or delta_n
        self.rate = self.roots[-1] if n else 0.0
        self.degree = 0
        self._cmp = {}

    def member_keys(self):
        return [(self.kind, k) for k in range(1, self.size + 1)]

    def _coeffs_mp(self, dps, dmax=4):
        key = (dps, dmax)
        if key not in self._cmp:
            with mpmath.workdps(dps + 6):
                out = []
                for k in range(1, self.size + 1):
                    r = _root_mp(self.kind, k, dps + 6)
                    a, b, c, s = _eig_coeffs(self.kind, r, mpmath)[:4]
                    out.append((+r, +a, +b, c, +s, mpmath.exp(-r),
                                [r ** d for d in range(dmax + 1)]))
            self._cmp[key] = out
        return self._cmp[key]

    def _eval_np(self, x, d):
        res = []
        for r, (a, b, c, s, _) in zip(self.roots, self._cf):
            ea, eb = np.exp(-r * (1.0 - x)), np.exp(-r * x)
            co, si = np.cos(r * x), np.sin(r * x)
            v = a * ea + (-1) ** d * b * eb + c * _dcos(d, co, si) + s * _dsin(d, co, si)
            res.append(r ** d * v)
        return res

    def _eval_mp(self, x, dmax):
        # f^(d) = r^d [a e^{-r(1-x)} + (-1)^d b e^{-rx} + c cos^(d)(rx) + s sin^(d)(rx)]
        out = [[None] * self.size for _ in range(dmax + 1)]
        cos_sin, exp = mpmath.mp.cos_sin, mpmath.exp
        for i, (r, a, b, c, s, er, rp) in enumerate(self._coeffs_mp(mpmath.mp.dps, dmax)):
            rx = r * x
            eb = exp(-rx)
            ea = er / eb                       # e^{-r(1-x)}, no cancellation
            co, si = cos_sin(rx)
            aea, beb = a * ea, b * eb
            ep, em = aea + beb, aea - beb
            sc, ss = s * co, s * si
            if c > 0:
                t0, t1 = co + ss, sc - si      # c cos + s sin and its derivative / r
            else:
                t0, t1 = ss - co, sc + si
            cyc = (ep + t0, em + t1, ep - t0, em - t1)
            out[0][i] = cyc[0]
            for d in range(1, dmax + 1):
                out[d][i] = rp[d] * cyc[d % 4]
        return out

class ClampedFree(_BeamEigen):
    """Clamped (x=0) - free (x=1) beam eigenfunctions, n of them:

    psi_n(x) = cosh l_n x - cos l_n x - sigma_n (sinh l_n x - sin l_n x),
    1 + cos l cosh l = 0, sigma_n = (cosh l_n + cos l_n)/(sinh l_n + sin l_n)

    (Modi et al. 1983 eq. (7); Blevins table 8-1).  Orthonormal on [0, 1];
    psi_n(1) = 2(-1)^(n+1); int psi_n''^2 = l_n^4.  ``roots`` = l_n,
    ``coefficient`` = sigma_n."""

    def __init__(self, n):
        super().__init__("clamped-free", n, "clamped-free")


class ClampedClamped(_BeamEigen):
    """Clamped-clamped beam eigenfunctions:
    cosh m x - cos m x - sigma (sinh m x - sin m x), 1 - cos m cosh m = 0,
    sigma = (cosh m - cos m)/(sinh m - sin m) (Blevins table 8-1)."""

    def __init__(self, n):
        super().__init__("clamped-clamped", n, "clamped-clamped")


class _FreeFreeElastic(_BeamEigen):
    def __init__(self, n):
        super().__init__("free-free", n, "free-free elastic")


class FreeFree(Concat):
    """Free-free beam functions (Modi et al. eq. (8); LST Note; Blevins 8-1):

    phi_1 = 1, phi_2 = sqrt(3)(1 - 2x)   (rigid translation and rotation)
    phi_(k+2) = cosh m_k x + cos m_k x - delta_k (sinh m_k x + sin m_k x),
    1 - cos m cosh m = 0, delta_k = (cosh m_k - cos m_k)/(sinh m_k - sin m_k).

    ``n`` is the total number of functions (the two rigid ones included when
    ``rigid`` is True).  Orthonormal on [0, 1]."""

    def __init__(self, n, rigid=True):
        x = sp.Symbol("x")
        if rigid:
            rig = Polynomials([sp.Integer(1), sp.sqrt(3) * (1 - 2 * x)][:min(n, 2)], x,
                              name="free-free rigid")
            el = _FreeFreeElastic(max(n - 2, 0))
            super().__init__(rig, el, name="free-free")
        else:
            el = _FreeFreeElastic(n)
            super().__init__(el, name="free-free elastic")
        self.roots = el.roots
        self.coefficient = el.coefficient
        self.rigid = bool(rigid)

