"""Element library of the FE builders and of the geometric stiffness
(docs/fe_body.md, "Elements").

* **Beam**: a 2-node Euler-Bernoulli frame element, six DOFs per node
  (translations u1 u2 u3 and rotations r1 r2 r3, body axes).  In local axes
  (t along the element, local 2 and 3 from the reference vector) the axial
  displacement and the twist are linear, the deflections cubic (Hermite):
  ``v = H1 v_i + H2 l r3_i + H3 v_j + H4 l r3_j`` toward local 2 (slope
  v' = r3) and ``w`` toward local 3 with slope w' = -r2.  Every property
  (rhoA, EA, EI_2, EI_3, GJ, rhoJ) varies linearly along an element (tapered
  beams).  Matrices are integrals of the energies
  ``T = 1/2 int (rhoA |u_dot|^2 + rhoJ r1_dot^2)``,
  ``U = 1/2 int (EA u1'^2 + EI_2 v''^2 + EI_3 w''^2 + GJ r1'^2)``
  by 5-point Gauss-Legendre (exact for these polynomial integrands).
  Geometric stiffness of an axial force N(s):
  ``U_G = 1/2 int N (v'^2 + w'^2) ds``.
* **Plate**: Kirchhoff bending on conforming Bogner-Fox-Schmit rectangles
  (scikit-fem ``ElementQuadBFS``: w, w_x, w_y, w_xy at the corners) plus a
  bilinear membrane (plane stress), in the plane z = const of the body axes:
  ``U = 1/2 D int (w_xx^2 + w_yy^2 + 2 nu w_xx w_yy + 2 (1 - nu) w_xy^2) +
  1/2 int N : eps``, D = E h^3/(12 (1 - nu^2)); geometric stiffness
  ``U_G = 1/2 int (N_xx w_x^2 + 2 N_xy w_x w_y + N_yy w_y^2) dA`` of the
  membrane stress resultants N.

All arithmetic that feeds constants is elementwise (fixed order), with
deterministic quadrature (:func:`generator.core.shapes.gauss_legendre`).
"""
import numpy as np

from ..core.shapes import gauss_legendre
from .fe_dd import dsum
from ..core import lazy

sps = lazy.module("scipy.sparse")

_NG = 5


def _bmm(A, B):
    """Batched matrix product with a fixed summation order (no BLAS)."""
    return dsum(A[..., :, :, None] * B[..., None, :, :], axis=-2)


def _axes(xi, xj, ref):
    """(length, R): element lengths and rotations R (E, 3, 3) whose rows are
    the local axes in body components."""
    d = xj - xi
    le = np.sqrt(dsum((d * d).T, axis=0))
    t = d / le[:, None]
    r = ref - dsum((ref * t).T, axis=0)[:, None] * t
    rn = np.sqrt(dsum((r * r).T, axis=0))
    if np.any(rn < 1e-9 * np.maximum(1.0, np.sqrt(dsum((ref * ref).T, axis=0)))):
        raise ValueError("a beam element's reference vector is parallel to the element")
    e2 = r / rn[:, None]
    e3 = np.stack([t[:, 1] * e2[:, 2] - t[:, 2] * e2[:, 1], t[:, 2] * e2[:, 0] - t[:, 0] * e2[:, 2],
                   t[:, 0] * e2[:, 1] - t[:, 1] * e2[:, 0]], axis=1)
    return le, np.stack([t, e2, e3], axis=1)


def _transform(R):
    """12 x 12 block-diagonal rotation (E, 12, 12): local DOFs = T global."""
    E = R.shape[0]
    T = np.zeros((E, 12, 12))
    for k in range(4):
        T[:, 3 * k:3 * k + 3, 3 * k:3 * k + 3] = R
    return T


def _shapes(xi, le):
    """Shape-function rows at local coordinates xi (G,) for elements of
    lengths le (E,): dict of (E, G, 12) arrays for u1, v, w, r1 and the
    derivatives d/ds (v1, vv1, ww1 first, vv2, ww2 second, u11, r11)."""
    E, G = le.size, xi.size
    L = le[:, None]
    x = np.broadcast_to(xi[None, :], (E, G))
    z = np.zeros((E, G, 12))
    out = {k: z.copy() for k in ("u", "v", "w", "r", "u1", "r1", "v1", "w1", "v2", "w2")}
    h = [1 - 3 * x ** 2 + 2 * x ** 3, L * (x - 2 * x ** 2 + x ** 3), 3 * x ** 2 - 2 * x ** 3, L * (-x ** 2 + x ** 3)]
    h1 = [(-6 * x + 6 * x ** 2) / L, 1 - 4 * x + 3 * x ** 2, (6 * x - 6 * x ** 2) / L, -2 * x + 3 * x ** 2]
    h2 = [(-6 + 12 * x) / L ** 2, (-4 + 6 * x) / L, (6 - 12 * x) / L ** 2, (-2 + 6 * x) / L]
    lin, lin1 = [1 - x, x], [-1 / L + 0 * x, 1 / L + 0 * x]
    for n, off in enumerate((0, 6)):
        out["u"][:, :, off] = lin[n]
        out["u1"][:, :, off] = lin1[n]
        out["r"][:, :, off + 3] = lin[n]
        out["r1"][:, :, off + 3] = lin1[n]
        for key, hh in (("v", h), ("v1", h1), ("v2", h2)):
            out[key][:, :, off + 1] = hh[2 * n]
            out[key][:, :, off + 5] = hh[2 * n + 1]
        for key, hh in (("w", h), ("w1", h1), ("w2", h2)):
            out[key][:, :, off + 2] = hh[2 * n]
            out[key][:, :, off + 4] = -hh[2 * n + 1]
    return out


def _outer_int(f, A, B, le, wts):
    """int f A^T B ds over each element: f (E, G), A, B (E, G, 12)."""
    return dsum(((f * wts[None, :] * le[:, None])[:, :, None, None] * A[:, :, :, None] * B[:, :, None, :]),
                axis=1)


def beam_matrices(xi, xj, ref, props):
    """Element mass and stiffness (E, 12, 12) in body axes.  ``props`` (E, 2, 6):
    rhoA, EA, EI_2, EI_3, GJ, rhoJ at the two ends."""
    le, R = _axes(xi, xj, ref)
    g, wts = gauss_legendre(_NG)
    S = _shapes(g, le)
    P = props[:, 0, None, :] * (1 - g)[None, :, None] + props[:, 1, None, :] * g[None, :, None]  # (E, G, 6)
    rhoA, EA, EI2, EI3, GJ, rhoJ = (P[:, :, k] for k in range(6))
    Me = (_outer_int(rhoA, S["u"], S["u"], le, wts) + _outer_int(rhoA, S["v"], S["v"], le, wts)
          + _outer_int(rhoA, S["w"], S["w"], le, wts) + _outer_int(rhoJ, S["r"], S["r"], le, wts))
    Ke = (_outer_int(EA, S["u1"], S["u1"], le, wts) + _outer_int(EI2, S["v2"], S["v2"], le, wts)
          + _outer_int(EI3, S["w2"], S["w2"], le, wts) + _outer_int(GJ, S["r1"], S["r1"], le, wts))
    T = _transform(R)
    Tt = np.swapaxes(T, 1, 2)
    return _bmm(Tt, _bmm(Me, T)), _bmm(Tt, _bmm(Ke, T))


def _field_at(xi, xj, s, b, c):
    """The acceleration field x_b e_c (b = 0: e_c) at local coordinates s
    (E, G) of each element, body components (E, G, 3)."""
    x = xi[:, None, :] * (1 - s[..., None]) + xj[:, None, :] * s[..., None]
    mag = np.ones(s.shape) if b == 0 else x[:, :, b - 1]
    out = np.zeros(s.shape + (3,))
    out[..., c - 1] = mag
    return out


def beam_load(xi, xj, ref, props, b, c):
    """Consistent element load vectors (E, 12), body axes, of the body force
    rhoA a with the unit field a = x_b e_c (b = 0: e_c)."""
    le, R = _axes(xi, xj, ref)
    g, wts = gauss_legendre(_NG)
    S = _shapes(g, le)
    rhoA = props[:, 0, None, 0] * (1 - g)[None, :] + props[:, 1, None, 0] * g[None, :]
    q = _field_at(xi, xj, np.broadcast_to(g, (le.size, g.size)), b, c)        # (E, G, 3) body
    ql = dsum(R[:, None, :, :] * q[:, :, None, :], axis=-1)                   # local (E, G, 3)
    f = (rhoA * wts[None, :] * le[:, None])[:, :, None]
    Fl = dsum(f * (S["u"] * ql[:, :, 0:1] + S["v"] * ql[:, :, 1:2] + S["w"] * ql[:, :, 2:3]), axis=1)
    T = _transform(R)
    return dsum(T * Fl[:, :, None], axis=1)                                   # T^T F


def beam_geometric(xi, xj, ref, props, d, b, c):
    """Element geometric stiffness (E, 12, 12), body axes, of the axial force
    produced by the load case (b, c) with element displacements ``d`` (E, 12,
    body axes).  N(s) = N(0) - int_0^s q_t, N(0) = N_c + F_i from the element
    equilibrium (exact for statically determinate trees)."""
    le, R = _axes(xi, xj, ref)
    g, wts = gauss_legendre(_NG)
    S = _shapes(g, le)
    T = _transform(R)
    dl = dsum(T * d[:, None, :], axis=2)                                      # local displacements
    EA = props[:, :, 1]
    k = (EA[:, 0] + EA[:, 1]) / 2 / le                                        # int EA / l^2 (linear EA)
    Nc = k * (dl[:, 6] - dl[:, 0])
    Fi = dsum(T * beam_load(xi, xj, ref, props, b, c)[:, None, :], axis=2)[:, 0]   # local axial load at i

    def q_axial(s):
        rhoA = props[:, 0, None, 0] * (1 - s) + props[:, 1, None, 0] * s
        q = _field_at(xi, xj, s, b, c)
        return rhoA * dsum((R[:, None, 0, :] * q).T, axis=0).T                 # (E, G) along t
    gi, wi = gauss_legendre(_NG)
    E = le.size
    inner = np.zeros((E, g.size))
    for h in range(gi.size):                                                  # int_0^s q_t
        s = np.broadcast_to(g[None, :] * gi[h], (E, g.size))
        inner = inner + wi[h] * q_axial(s) * (g[None, :] * le[:, None])
    N = (Nc + Fi)[:, None] - inner
    Kg = _outer_int(N, S["v1"], S["v1"], le, wts) + _outer_int(N, S["w1"], S["w1"], le, wts)
    Tt = np.swapaxes(T, 1, 2)
    return _bmm(Tt, _bmm(Kg, T))


def scatter(mats, rows, N):
    """Assemble element matrices (E, n, n) whose local DOF k sits at global row
    ``rows[e, k]`` (-1: dropped) into an N x N CSR matrix (duplicates summed
    in element order)."""
    E, n, _ = mats.shape
    I = np.repeat(rows[:, :, None], n, axis=2)
    J = np.repeat(rows[:, None, :], n, axis=1)
    keep = (I >= 0) & (J >= 0)
    A = sps.coo_matrix((mats[keep], (I[keep], J[keep])), shape=(N, N))
    return _sum_duplicates(A)


def scatter_vec(vecs, rows, N):
    out = np.zeros(N)
    E, n = vecs.shape
    for e in range(E):                       # element order: deterministic
        for k in range(n):
            if rows[e, k] >= 0:
                out[rows[e, k]] += vecs[e, k]
    return out


def _sum_duplicates(A):
    """COO -> CSR with duplicates summed in the order they appear (a stable
    sort and a sequential segmented sum: machine independent)."""
    order = np.lexsort((np.arange(A.nnz), A.col, A.row))
    r, c, v = A.row[order], A.col[order], A.data[order]
    if r.size == 0:
        return sps.csr_matrix(A.shape)
    new = np.ones(r.size, dtype=bool)
    new[1:] = (r[1:] != r[:-1]) | (c[1:] != c[:-1])
    seg = np.cumsum(new) - 1
    vals = np.zeros(int(seg[-1]) + 1)
    np.add.at(vals, seg, v)                  # unbuffered, sequential in index order
    return sps.csr_matrix((vals, (r[new], c[new])), shape=A.shape)


def beam_rows(data, enodes):
    """Global rows (E, 12) of the beam elements' local DOFs (-1 where the
    DOF is not in the table)."""
    lut = {(int(a), int(c)): r for r, (a, c) in enumerate(data.dofs.tolist())}
    rows = np.full((len(enodes), 12), -1, dtype=np.int64)
    for e, (i, j) in enumerate(np.asarray(enodes).tolist()):
        for n, node in enumerate((i, j)):
            for k in range(6):
                rows[e, 6 * n + k] = lut.get((node, k + 1), -1)
    return rows
