"""Flat rectangular Kirchhoff plates on scikit-fem (docs/fe_body.md,
"Elements"): conforming Bogner-Fox-Schmit bicubic rectangles for the
bending (scikit-fem ``ElementQuadBFS``; corner DOFs w, w_x, w_y, w_xy) and
bilinear rectangles for the membrane (plane stress), in the plane z = z0 of
the body axes.

Node DOFs: membrane u1, u2 (components 1, 2), w (3), the rotations
r1 = w_y (4) and r2 = -w_x (5) (small rotations about the body axes, so that
plates and beams join at shared nodes), and the twist w_xy as a scalar DOF
(component 0, length power -1).

Energies (Kirchhoff, Leissa 1969 ch. 1), integrated by scikit-fem with the
deterministic 5 x 5 Gauss-Legendre rule:

    T = 1/2 int rho h (w_dot^2 + u1_dot^2 + u2_dot^2) dA
    U = 1/2 int D (w_xx^2 + w_yy^2 + 2 nu w_xx w_yy + 2 (1 - nu) w_xy^2) dA
        + 1/2 int N : eps dA,   D = E h^3 / (12 (1 - nu^2)),
    N = E h / (1 - nu^2) [(eps_xx + nu eps_yy), (eps_yy + nu eps_xx), (1 - nu) eps_xy]
    U_G = 1/2 int (N_xx w_x^2 + 2 N_xy w_x w_y + N_yy w_y^2) dA   (geometric stiffness)
"""
import numpy as np

from ..core.errors import DomainError
from ..core.shapes import gauss_legendre
from .fe_data import FEData, default_length_power
from ..core import lazy

sps = lazy.module("scipy.sparse")


def _skfem():
    import skfem
    from skfem import helpers
    return skfem, helpers


def _quadrature():
    g, w = gauss_legendre(5)
    X = np.array([np.repeat(g, g.size), np.tile(g, g.size)])
    W = np.repeat(w, w.size) * np.tile(w, w.size)
    return X, W


def _setup(data):
    """scikit-fem mesh and bases of the plate elements of ``data`` and the
    maps from their DOFs to the rows of ``data`` (with the signs of
    r2 = -w_x)."""
    skfem, _ = _skfem()
    pl = data.elements["plate"]
    en = np.asarray(pl["nodes"])
    verts = np.unique(en)
    local = {int(v): i for i, v in enumerate(verts)}
    p = data.nodes[verts][:, :2].T.copy()
    z = data.nodes[verts][:, 2]
    if np.ptp(z) > 1e-12 * max(1.0, np.abs(data.nodes).max()):
        raise DomainError(f"{data.source}: plate elements must lie in a plane z = const of the body axes")
    t = np.vectorize(local.get)(en).T.copy()
    mesh = skfem.MeshQuad(p, t)
    quad = _quadrature()
    bw = skfem.Basis(mesh, skfem.ElementQuadBFS(), quadrature=quad)
    bm = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementQuad1()), quadrature=quad)
    lut = {(int(a), int(c)): r for r, (a, c) in enumerate(data.dofs.tolist())}
    N = data.n_dofs

    def pmap(basis, comps, signs):
        rows, cols, vals = [], [], []
        for k, (comp, sgn) in enumerate(zip(comps, signs)):
            for v, dof in zip(verts, basis.nodal_dofs[k]):
                r = lut.get((int(v), comp))
                if r is None:
                    raise DomainError(f"{data.source}: plate node {data.node_ids[v]} has no DOF component {comp}")
                rows.append(r)
                cols.append(int(dof))
                vals.append(float(sgn))
        return sps.csr_matrix((vals, (rows, cols)), shape=(N, basis.N))
    Pw = pmap(bw, (3, 5, 4, 0), (1.0, -1.0, 1.0, 1.0))          # w, w_x = -r2, w_y = r1, w_xy
    Pm = pmap(bm, (1, 2), (1.0, 1.0))
    props = np.asarray(pl["props"], float)
    nq = quad[1].size
    fields = {k: np.repeat(props[:, j][:, None], nq, axis=1) for j, k in enumerate(("h", "E", "nu", "rho"))}
    return skfem, bw, bm, Pw, Pm, fields, float(z[0])


def _congruence(P, A):
    return (P @ sps.csr_matrix(A) @ P.T).tocsr()


def plate_matrices(data):
    """(M, K) of the plate elements of ``data``, N x N."""
    skfem, helpers = _skfem()
    _, bw, bm, Pw, Pm, f, _ = _setup(data)
    dd, ddot, trace, dot = helpers.dd, helpers.ddot, helpers.trace, helpers.dot

    @skfem.BilinearForm
    def bend(u, v, w):
        D = w["E"] * w["h"] ** 3 / (12 * (1 - w["nu"] ** 2))
        return D * ((1 - w["nu"]) * ddot(dd(u), dd(v)) + w["nu"] * trace(dd(u)) * trace(dd(v)))

    @skfem.BilinearForm
    def mass_w(u, v, w):
        return w["rho"] * w["h"] * u * v

    @skfem.BilinearForm
    def memb(u, v, w):
        eu, ev = helpers.sym_grad(u), helpers.sym_grad(v)
        C = w["E"] * w["h"] / (1 - w["nu"] ** 2)
        return C * ((1 - w["nu"]) * ddot(eu, ev) + w["nu"] * trace(eu) * trace(ev))

    @skfem.BilinearForm
    def mass_m(u, v, w):
        return w["rho"] * w["h"] * dot(u, v)
    M = _congruence(Pw, mass_w.assemble(bw, **f)) + \
        _congruence(Pm, mass_m.assemble(bm, **f))
    K = _congruence(Pw, bend.assemble(bw, **f)) + _congruence(Pm, memb.assemble(bm, **f))
    return M, K


def setup(data, cache=None):
    """:func:`_setup`, kept in ``cache`` (a dict) across load cases."""
    if cache is None:
        return _setup(data)
    if "plate" not in cache:
        cache["plate"] = _setup(data)
    return cache["plate"]


def plate_load(data, b, c, cache=None):
    """Consistent load (N,) of the body force rho h x_b e_c (b = 0: e_c)."""
    skfem, helpers = _skfem()
    _, bw, bm, Pw, Pm, f, z0 = setup(data, cache)

    def mag(w):
        if b == 0:
            return 1.0 + 0 * w.x[0]
        return w.x[b - 1] if b < 3 else z0 + 0 * w.x[0]
    if c == 3:
        @skfem.LinearForm
        def load(v, w):
            return w["rho"] * w["h"] * mag(w) * v
        return Pw @ load.assemble(bw, **f)

    @skfem.LinearForm
    def load_m(v, w):
        return w["rho"] * w["h"] * mag(w) * v[c - 1]
    return Pm @ load_m.assemble(bm, **f)


def plate_geometric(data, d, b, c, cache=None):
    """Geometric stiffness (N x N) of the membrane stress of the static
    displacement ``d`` (N,) of load case (b, c)."""
    skfem, helpers = _skfem()
    _, bw, bm, Pw, Pm, f, _ = setup(data, cache)
    um = Pm.T @ d
    g = bm.interpolate(um).grad                     # (2, 2, nelems, nq)
    exx, eyy, exy = g[0, 0], g[1, 1], 0.5 * (g[0, 1] + g[1, 0])
    C = f["E"] * f["h"] / (1 - f["nu"] ** 2)
    Nxx, Nyy, Nxy = C * (exx + f["nu"] * eyy), C * (eyy + f["nu"] * exx), C * (1 - f["nu"]) * exy

    @skfem.BilinearForm
    def geo(u, v, w):
        gu, gv = u.grad, v.grad
        return w["Nxx"] * gu[0] * gv[0] + w["Nxy"] * (gu[0] * gv[1] + gu[1] * gv[0]) + w["Nyy"] * gu[1] * gv[1]
    return _congruence(Pw, geo.assemble(bw, Nxx=Nxx, Nyy=Nyy, Nxy=Nxy))


def fe_plate(a, b, nx, ny, *, h, E, nu, rho, origin=(0.0, 0.0, 0.0), first_label=1, clamp="x0", name="plate"):
    """A rectangular plate of ``nx`` x ``ny`` BFS elements: x in [0, a] from
    its root edge, y in [-b/2, b/2], z = 0, shifted by ``origin``.  Nodes are
    labelled ``first_label + i + (nx + 1) j`` (i along x, j along y);
    ``clamp="x0"`` attaches every DOF of the edge x = 0 (a cantilever),
    ``None`` none.  Returns the :class:`~generator.components.fe_data.FEData`."""
    from .fe_build import assemble_elements
    where = f"FE plate {name!r}"
    for k, v in (("nx", nx), ("ny", ny)):
        if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
            raise DomainError(f"{where}: {k} must be an integer >= 1, got {v!r}")
    for k, v in (("a", a), ("b", b), ("h", h), ("E", E), ("rho", rho)):
        if not (np.isfinite(float(v)) and float(v) > 0):
            raise DomainError(f"{where}: {k} must be > 0, got {v!r}")
    if not -1.0 < float(nu) < 0.5:
        raise DomainError(f"{where}: nu must be in (-1, 0.5), got {nu!r}")
    xs = np.arange(nx + 1) / nx * a
    ys = -b / 2 + np.arange(ny + 1) / ny * b
    X, Y = np.meshgrid(xs, ys)                     # (ny+1, nx+1): node i + (nx+1) j
    nodes = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)]) + np.asarray(origin, float)[None, :]
    idx = np.arange(X.size).reshape(ny + 1, nx + 1)
    quads = np.array([[idx[j, i], idx[j, i + 1], idx[j + 1, i + 1], idx[j + 1, i]]
                      for j in range(ny) for i in range(nx)], dtype=np.int64)
    dofs = np.array([[n, c] for n in range(X.size) for c in (0, 1, 2, 3, 4, 5)], dtype=np.int64)
    lp = default_length_power(dofs[:, 1])
    lp[dofs[:, 1] == 0] = -1.0                     # w_xy: 1/m
    props = np.tile([float(h), float(E), float(nu), float(rho)], (len(quads), 1))
    N = len(dofs)
    data = FEData(nodes, first_label + np.arange(X.size), dofs, sps.csr_matrix((N, N)), sps.csr_matrix((N, N)),
                  np.zeros(0, dtype=np.int64), lp, {"plate": {"nodes": quads, "props": props}}, None, where)
    data = assemble_elements(data)
    if clamp == "x0":
        data.attach = np.nonzero(np.isin(dofs[:, 0], idx[:, 0]))[0]
    elif clamp is not None:
        raise DomainError(f"{where}: clamp must be 'x0' or None, got {clamp!r}")
    return data.check(where)
