"""Deterministic arithmetic for the finite-element reduction (docs/fe_body.md,
"Determinism").

Every constant an FE body prints into generated C must be bit-identical on
every machine.  LAPACK, BLAS, ARPACK and sparse direct solvers are not (their
summation order, blocking and FMA use differ between builds and CPUs); numpy
*elementwise* operations are (each is one IEEE-754 correctly rounded
operation).  So:

* sums of products that feed constants are formed here from elementwise
  operations in a fixed order (:func:`dsum`, :func:`gram`);
* eigenpairs and static solutions from scipy are only starting points:
  they are refined by Newton steps whose residuals are evaluated in
  double-double arithmetic (Dekker 1971: ``two_sum``, ``two_prod`` without
  FMA), with the machine-dependent scipy factorization only preconditioning
  the correction.  The iteration converges to the exact solution of the
  (exactly represented) discrete problem to ~1e-30 relative, far below the
  double rounding of the result, so the rounded result does not depend on
  the starting point or on the preconditioner.
"""
import numpy as np
from ..core import lazy

sps = lazy.module("scipy.sparse")

_SPLIT = 134217729.0          # 2^27 + 1 (Dekker's splitter for doubles)


def two_sum(a, b):
    """(s, e) with s = fl(a + b) and a + b = s + e exactly (Knuth)."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def _split(a):
    c = _SPLIT * a
    hi = c - (c - a)
    return hi, a - hi


def two_prod(a, b):
    """(p, e) with p = fl(a b) and a b = p + e exactly (Dekker, no FMA)."""
    p = a * b
    ah, al = _split(a)
    bh, bl = _split(b)
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def dd_add(ah, al, bh, bl):
    """Double-double sum (hi, lo)."""
    s, e = two_sum(ah, bh)
    e = e + (al + bl)
    return two_sum(s, e)


def dd_mul(ah, al, bh, bl):
    """Double-double product (hi, lo)."""
    p, e = two_prod(ah, bh)
    e = e + (ah * bl + al * bh)
    return two_sum(p, e)


class Padded:
    """A sparse matrix as rows padded to equal length: column indices and
    values (N, w), zeros where a row is shorter.  Products with it are a loop
    over the w slots of elementwise operations: a fixed order everywhere."""

    def __init__(self, A):
        A = sps.csr_matrix(A)
        A.sum_duplicates()
        A.sort_indices()
        n = A.shape[0]
        counts = np.diff(A.indptr)
        w = int(counts.max()) if n else 0
        self.cols = np.zeros((n, w), dtype=np.int64)
        self.vals = np.zeros((n, w))
        for r in range(n):
            a, b = A.indptr[r], A.indptr[r + 1]
            self.cols[r, :b - a] = A.indices[a:b]
            self.vals[r, :b - a] = A.data[a:b]
        self.shape = A.shape

    def dd_matvec(self, xh, xl=None):
        """(y_hi, y_lo) = A x in double-double (x given as hi + lo)."""
        n = self.shape[0]
        yh, yl = np.zeros(n), np.zeros(n)
        for k in range(self.cols.shape[1]):
            v, c = self.vals[:, k], self.cols[:, k]
            ph, pl = two_prod(v, xh[c])
            if xl is not None:
                pl = pl + v * xl[c]
            yh, yl = dd_add(yh, yl, ph, pl)
        return yh, yl

    def matvec(self, x):
        """A x in doubles, summed in slot order (deterministic)."""
        y = np.zeros(self.shape[0])
        for k in range(self.cols.shape[1]):
            y = y + self.vals[:, k] * x[self.cols[:, k]]
        return y


def dd_tree_sum(h, l, axis=0):
    """Double-double sum of the arrays (h + l) along ``axis`` by pairwise
    halving in a fixed order."""
    h, l = np.moveaxis(np.asarray(h, float), axis, 0), np.moveaxis(np.asarray(l, float), axis, 0)
    while h.shape[0] > 1:
        if h.shape[0] % 2:
            z = np.zeros((1,) + h.shape[1:])
            h, l = np.concatenate([h, z]), np.concatenate([l, z])
        h, l = dd_add(h[0::2], l[0::2], h[1::2], l[1::2])
    if h.shape[0] == 0:
        return np.zeros(h.shape[1:]), np.zeros(h.shape[1:])
    return h[0], l[0]


def dd_dot(ah, al, bh, bl):
    """Double-double inner product of two dd vectors."""
    ph, pl = dd_mul(ah, al, bh, bl)
    return dd_tree_sum(ph, pl)


def dsum(a, axis=0):
    """Sum along ``axis`` by pairwise halving of elementwise additions (a
    fixed order, unlike a BLAS or SIMD reduction)."""
    a = np.moveaxis(np.asarray(a, float), axis, 0)
    while a.shape[0] > 1:
        if a.shape[0] % 2:
            a = np.concatenate([a, np.zeros((1,) + a.shape[1:])])
        a = a[0::2] + a[1::2]
    return a[0] if a.shape[0] else np.zeros(a.shape[1:])


def gram(A, B, block=128):
    """A^T B (A: N x p, B: N x q) with a fixed summation order: elementwise
    products of row blocks, pairwise sums inside a block, blocks summed in
    order."""
    A, B = np.asarray(A, float), np.asarray(B, float)
    out = np.zeros((A.shape[1], B.shape[1]))
    for s in range(0, A.shape[0], block):
        prod = A[s:s + block, :, None] * B[s:s + block, None, :]
        out = out + dsum(prod, axis=0)
    return out


def round_sig(a, digits=12):
    """Round every entry to ``digits`` significant decimal digits (through
    the decimal string: exact and machine independent)."""
    a = np.asarray(a, float)
    f = np.vectorize(lambda v: float(f"{v:.{digits - 1}e}") if v != 0 else 0.0, otypes=[float])
    return f(a) if a.size else a
