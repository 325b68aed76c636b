"""Modal reduction of an FE body and its floating-frame invariants
(docs/fe_body.md, "Reduction", "Invariants", "Determinism").

Modes: fixed-interface (the attachment DOFs clamped: Craig-Bampton's normal
modes for a body clamped to a rigid parent) or free-interface (no DOF
clamped; the six rigid-body modes of the parent frame, exactly in the null
space of K, are dropped).  scipy's shift-invert Lanczos (``eigsh``) finds
them; each eigenpair is then refined by Newton steps on

    F(x, lam) = [(K - lam M) x ; (1 - x^T M x)/2] = 0

with residuals in double-double (:mod:`.fe_dd`), normalized with its
largest-magnitude entry positive: machine-independent modes phi_k with
phi^T M phi = I and eigenvalues lam_k = omega_k^2.

Invariants (body axes, origin at the FE origin): with the nodal fields of a
unit frame translation (Phi_t: translational rows I), a unit frame rotation
(Phi_R: translational rows -skew(x_n), rotational rows I) and, per mode, the
field omega x u_k (S_k: translational and rotational rows -skew(phi_k,n)),
the nodal velocity is V = Phi_t a + (Phi_R + sum eta_k S_k) omega + Phi eta_dot
and T = 1/2 V^T M V needs only the Gram matrix of [Phi_t Phi_R Phi S_1..S_n]
in M.  Geometric stiffness: per unit inertia load rho x_b e_c (b = 0:
uniform) the static response with the attachment clamped gives the stress,
its geometric stiffness KG_bc and the modal matrix phi^T KG_bc phi.  Every
constant is rounded to 12 significant digits.
"""
from dataclasses import dataclass
import math

import numpy as np

from ..core.errors import DomainError, ModelDefinitionError
from . import fe_dd
from .fe_data import LOAD_CASES
from ..core import lazy

sps = lazy.module("scipy.sparse")
spla = lazy.module("scipy.sparse.linalg")

DIGITS = 12
#: relative size of a Newton correction at which a refinement has converged: far below the
#: double rounding of the result, above the double-double residual floor (~1e-32 cond)
_TOL = 1e-20


@dataclass
class Invariants:
    """Floating-frame modal invariants of a reduced FE body (module
    docstring): ``gram`` is B^T M B for B = [Phi_t Phi_R Phi S_1 .. S_n]
    ((6 + 4n) square), so that T = 1/2 y^T gram y with y = [a; w; eta_dot;
    eta_1 w; ..; eta_n w]; ``omega2`` (n,) the eigenvalues; ``KG`` (4, 3, n,
    n) the modal geometric stiffness of the unit loads rho x_b e_c (or None).
    Blocks by name: ``Mtt`` (mass I), ``MtR`` (-skew(first moment)), ``MRR``
    (inertia about the origin), ``Lt``, ``LR`` (3 x n modal participation),
    ``Ct(k)``, ``CR(k)`` (first-order inertia variation), ``SS(k, l)``
    (second order), ``G(k)`` (3 x n, gyroscopic)."""
    gram: np.ndarray
    omega2: np.ndarray
    KG: np.ndarray = None

    @property
    def n(self):
        return self.omega2.size

    def block(self, a, b):
        """Block of ``gram`` between the named column groups a, b in "t",
        "R", "P" (modes) or an int k (S_k)."""
        n = self.n

        def sl(x):
            if x == "t":
                return slice(0, 3)
            if x == "R":
                return slice(3, 6)
            if x == "P":
                return slice(6, 6 + n)
            return slice(6 + n + 3 * x, 9 + n + 3 * x)
        return self.gram[sl(a), sl(b)]

    Mtt = property(lambda self: self.block("t", "t"))
    MtR = property(lambda self: self.block("t", "R"))
    MRR = property(lambda self: self.block("R", "R"))
    Lt = property(lambda self: self.block("t", "P"))
    LR = property(lambda self: self.block("R", "P"))

    def Ct(self, k):
        return self.block("t", k)

    def CR(self, k):
        return self.block("R", k)

    def SS(self, k, m):
        return self.block(k, m)

    def G(self, k):
        return self.block(k, "P")

    @property
    def mass(self):
        return float(np.trace(self.Mtt)) / 3.0

    @property
    def first_moment(self):
        A = self.MtR                                  # -skew(c)
        return -np.array([A[2, 1], A[0, 2], A[1, 0]])


@dataclass
class Reduction:
    """Modes (``Phi``: N x n over all DOFs, zero on clamped ones), their
    eigenvalues, the interface kind and the invariants."""
    Phi: np.ndarray
    eigenvalues: np.ndarray
    interface: str
    invariants: Invariants
    deterministic: bool


# ---------------------------------------------------------------------------
def _where(data, where):
    return where or (f"FE body {data.source!r}" if data.source else "FE body")


def _free_dofs(data, interface, where=None):
    where = _where(data, where)
    if interface == "fixed":
        if data.attach.size == 0:
            raise DomainError(f"{where}: fixed-interface modes need attachment DOFs")
        keep = np.ones(data.n_dofs, dtype=bool)
        keep[data.attach] = False
        return np.nonzero(keep)[0]
    if interface == "free":
        return np.arange(data.n_dofs)
    raise DomainError(f"{where}: interface must be 'fixed' or 'free', got {interface!r}")


def _eigsh(Mf, Kf, k, sigma, where, rigid=None):
    """The ``k`` eigenpairs nearest ``sigma`` (shift-invert Lanczos).  With
    ``rigid`` (N x 6 rigid-body modes) the operator is projected on their
    M-orthogonal complement, so that only elastic modes come out (a Krylov
    space misses copies of a multiple eigenvalue such as the six zeros)."""
    n = Mf.shape[0]
    try:
        lu = spla.splu((Kf - sigma * Mf).tocsc())
    except RuntimeError:
        raise DomainError(f"{where}: K is singular on the free DOFs: the attachment does not hold the body "
                          "(check the attachment DOFs, or use interface='free')") from None
    solve = lu.solve
    v0 = np.ones(n) / math.sqrt(n)
    if rigid is not None:
        MR = Mf @ rigid
        G = np.linalg.inv(rigid.T @ MR)

        def project(x):
            return x - rigid @ (G @ (MR.T @ x))
        solve = lambda b: project(lu.solve(b))      # noqa: E731
        v0 = project(v0 + np.arange(n) / n)
    op = spla.LinearOperator((n, n), matvec=solve, dtype=float)
    lam, X = spla.eigsh(Kf, k=k, M=Mf, sigma=sigma, which="LM", OPinv=op, v0=v0, tol=1e-13)
    order = np.argsort(lam)
    return lam[order], X[:, order]


def _refine(Kp, Mp, Kf, Mf, lam0, x0, where, k):
    """Newton refinement (module docstring) of one eigenpair in
    double-double; returns (lam, x) as doubles, x M-normalized, sign fixed."""
    n = x0.size
    x0 = x0 / math.sqrt(float(x0 @ (Mf @ x0)))
    Mx = Mf @ x0
    J = sps.bmat([[Kf - lam0 * Mf, -Mx[:, None]], [-Mx[None, :], None]], format="csc")
    lu = spla.splu(J)
    xh, xl = x0.copy(), np.zeros(n)
    lh, ll = np.float64(lam0), np.float64(0.0)
    done = 0
    for it in range(12):
        kh, kl = Kp.dd_matvec(xh, xl)
        mh, ml = Mp.dd_matvec(xh, xl)
        ph, pl = fe_dd.dd_mul(np.full(n, lh), np.full(n, ll), mh, ml)
        r1h, r1l = fe_dd.dd_add(kh, kl, -ph, -pl)
        sh, sl = fe_dd.dd_dot(xh, xl, mh, ml)
        r2h, r2l = fe_dd.dd_add(np.float64(1.0), np.float64(0.0), -sh, -sl)
        rhs = -np.concatenate([r1h + r1l, [(r2h + r2l) / 2]])      # J d = -F, F2 = (1 - x^T M x)/2
        delta = lu.solve(rhs)
        xh, xl = fe_dd.dd_add(xh, xl, delta[:n], np.zeros(n))
        lh, ll = fe_dd.dd_add(lh, ll, np.float64(delta[n]), np.float64(0.0))
        small = np.max(np.abs(delta[:n])) <= _TOL * np.max(np.abs(xh)) and abs(delta[n]) <= _TOL * abs(lh)
        done = done + 1 if small else 0
        if done == 2:                 # converged, then one more step at the double-double floor
            break
    else:
        raise DomainError(f"{where}: the refinement of mode {k + 1} did not converge (is its frequency "
                          "repeated? give the body distinct stiffnesses, or deterministic=False)")
    big = int(np.argmax(np.abs(xh)))
    if xh[big] < 0:
        xh, xl = -xh, -xl
    # entries at the double-double floor are exact zeros (decoupled DOFs) to within round-off
    xh = np.where(np.abs(xh) <= 1e-18 * abs(xh[big]), 0.0, xh)
    return float(lh), xh


def _static(Kp, Kf, lu, F, deterministic):
    """K_ff d = F, refined in double-double when ``deterministic``."""
    d = lu.solve(F)
    if not deterministic:
        return d
    dh, dl = d, np.zeros_like(d)
    done = 0
    for _ in range(12):
        kh, kl = Kp.dd_matvec(dh, dl)
        rh, rl = fe_dd.dd_add(F, np.zeros_like(F), -kh, -kl)
        delta = lu.solve(rh + rl)
        dh, dl = fe_dd.dd_add(dh, dl, delta, np.zeros_like(delta))
        done = done + 1 if np.max(np.abs(delta)) <= _TOL * max(np.max(np.abs(dh)), 1e-300) else 0
        if done == 2:
            return dh
    raise DomainError("the double-double refinement of a static load case did not converge "
                      "(K is too ill-conditioned); pass deterministic=False")


def modes(data, n, interface="fixed", deterministic=True, where=None):
    """``(eigenvalues (n,), Phi (N, n))``: the lowest ``n`` elastic modes
    (module docstring)."""
    where = _where(data, where)
    if not (isinstance(n, int) and not isinstance(n, bool) and n >= 1):
        raise DomainError(f"{where}: modes must be an integer >= 1, got {n!r}")
    f = _free_dofs(data, interface, where)
    Mf, Kf = data.M[f][:, f].tocsr(), data.K[f][:, f].tocsr()
    n_rigid = 6 if interface == "free" else 0
    if n + n_rigid + 2 > f.size:
        raise DomainError(f"{where}: {n} modes asked of a body with {f.size} free DOFs "
                          f"(at most {f.size - n_rigid - 2})")
    scale = float(Kf.diagonal().sum() / max(Mf.diagonal().sum(), 1e-300))
    sigma = 0.0 if interface == "fixed" else -1e-4 * scale
    rigid = None
    if n_rigid:
        Pt, PR, _ = nodal_fields(data, np.zeros((data.n_dofs, 0)))
        rigid = np.hstack([Pt, PR])
        res = np.abs(data.K @ rigid).max() / max(abs(data.K).max() * max(np.abs(data.nodes).max(), 1.0), 1e-300)
        if res > 1e-8:
            raise DomainError(f"{where}: rigid-body motion of the free body strains it (|K Phi_rigid| = "
                              f"{res:.3g} relative): the stiffness matrix is not that of an unsupported body")
    lam, X = _eigsh(Mf, Kf, n + 1, sigma, where, rigid)
    if lam[0] <= 0:
        raise DomainError(f"{where}: the lowest eigenvalue is {lam[0]:.3g} <= 0 (a mechanism or an "
                          "unstable preload)")
    gaps = np.diff(lam) / lam[1:]
    if deterministic:
        close = np.nonzero(gaps[:n] < 1e-8)[0]
        if close.size:
            i = int(close[0])
            raise DomainError(f"{where}: modes {i + 1} and {i + 2} have the same frequency "
                              f"({math.sqrt(lam[i]):.10g} rad/s): the modes are not unique, so their "
                              "constants cannot be machine independent; break the symmetry (e.g. "
                              "different bending stiffnesses), change the number of modes, or pass "
                              "deterministic=False")
    lam, X = lam[:n], X[:, :n]
    Phi = np.zeros((data.n_dofs, n))
    if deterministic:
        Kp, Mp = fe_dd.Padded(Kf), fe_dd.Padded(Mf)
        out = [_refine(Kp, Mp, Kf, Mf, lam[k], X[:, k], where, k) for k in range(n)]
        lam = np.array([o[0] for o in out])
        for k, o in enumerate(out):
            Phi[f, k] = o[1]
    else:
        for k in range(n):
            x = X[:, k] / math.sqrt(float(X[:, k] @ (Mf @ X[:, k])))
            big = int(np.argmax(np.abs(x)))
            Phi[f, k] = -x if x[big] < 0 else x
    return lam, Phi


# ---------------------------------------------------------------------------
def _skew_rows(vec3):
    """-skew(v) for an (n, 3) array of vectors: (n, 3, 3)."""
    v = np.asarray(vec3, float)
    z = np.zeros(v.shape[0])
    return -np.stack([np.stack([z, -v[:, 2], v[:, 1]], 1), np.stack([v[:, 2], z, -v[:, 0]], 1),
                      np.stack([-v[:, 1], v[:, 0], z], 1)], 1)


def rotation_rule(data):
    """Per node, the projector P (n_nodes, 3, 3) in the rotational rows of
    the field w x u: its nodal rotations are w x (P theta).  Rotation DOFs
    of elements are slopes of the interpolated displacement, so the slopes
    of w x u decide (docs/fe_body.md, "The field w x u"): along a beam of
    axis t, P = I - t t^T (the twist does not move the centroidal line, and
    w x theta_perp gives both the slopes (w.t) t x theta and the spin of a
    tilted section); on a Kirchhoff plate the slopes of the normal
    component of w x u vanish with the membrane displacement, P = 0.  Nodes
    of other (or no) elements, and nodes where beams of different axes
    meet, rotate as rigid triads, P = I."""
    nn = data.nodes.shape[0]
    P = np.tile(np.eye(3), (nn, 1, 1))
    axes = {}
    if "beam" in data.elements:
        en = np.asarray(data.elements["beam"]["nodes"])
        d = data.nodes[en[:, 1]] - data.nodes[en[:, 0]]
        t = d / np.sqrt(fe_dd.dsum((d * d).T, axis=0))[:, None]
        for e, (i, j) in enumerate(en.tolist()):
            for nd in (i, j):
                axes.setdefault(nd, []).append(t[e])
    if "plate" in data.elements:
        for nd in np.unique(np.asarray(data.elements["plate"]["nodes"])).tolist():
            if nd not in axes:
                P[nd] = 0.0
    for nd, ts in axes.items():
        if all(np.allclose(ts[0], x) or np.allclose(ts[0], -x) for x in ts):
            P[nd] = np.eye(3) - np.outer(ts[0], ts[0])
    return P


def nodal_fields(data, Phi):
    """(Phi_t, Phi_R, S) as N x 3 arrays (S: list of N x 3, one per mode):
    the nodal values of a unit frame translation, a unit frame rotation and
    the fields w x u_k (translational rows -skew(u_k), rotational rows
    -skew(P theta_k), :func:`rotation_rule`)."""
    N = data.n_dofs
    node, comp = data.dofs[:, 0], data.dofs[:, 1]
    trans, rot = (comp >= 1) & (comp <= 3), comp >= 4
    c = np.where(trans, comp - 1, np.where(rot, comp - 4, 0))
    Pt, PR = np.zeros((N, 3)), np.zeros((N, 3))
    Pt[trans, c[trans]] = 1.0
    sk = _skew_rows(data.nodes[node])                   # (N, 3, 3): -skew(x_node)
    PR[trans] = sk[trans, c[trans]]
    PR[rot, c[rot]] = 1.0
    S = []
    nn = data.nodes.shape[0]
    Prot = rotation_rule(data) if Phi.shape[1] else None
    for k in range(Phi.shape[1]):
        ut, ur = np.zeros((nn, 3)), np.zeros((nn, 3))
        ut[node[trans], c[trans]] = Phi[trans, k]
        ur[node[rot], c[rot]] = Phi[rot, k]
        ur = fe_dd.dsum(np.moveaxis(Prot * ur[:, None, :], 2, 0), axis=0)     # P theta per node
        St, Sr = _skew_rows(ut), _skew_rows(ur)
        Sk = np.zeros((N, 3))
        Sk[trans] = St[node[trans], c[trans]]
        Sk[rot] = Sr[node[rot], c[rot]]
        S.append(Sk)
    return Pt, PR, S


def _chop(G, rel=1e-10):
    """Entries below rel sqrt(|G_ii G_jj|) are round-off of exact zeros
    (symmetry): set them to 0 so the generated code has no terms for them."""
    d = np.sqrt(np.abs(np.diag(G)))
    G = np.where(np.abs(G) <= rel * np.outer(d, d), 0.0, G)
    return G


def invariants(data, lam, Phi, KGmodal=None):
    """The :class:`Invariants` of modes ``Phi`` with eigenvalues ``lam``,
    computed in a fixed summation order and rounded to 12 digits."""
    n = Phi.shape[1]
    Pt, PR, S = nodal_fields(data, Phi)
    B = np.hstack([Pt, PR, Phi] + S)
    Mp = fe_dd.Padded(data.M)
    MB = np.column_stack([Mp.matvec(B[:, j]) for j in range(B.shape[1])])
    Gm = fe_dd.gram(B, MB)
    Gm = _chop(0.5 * (Gm + Gm.T))
    modal = Gm[6:6 + n, 6:6 + n]
    if np.max(np.abs(modal - np.eye(n))) > 1e-8:
        raise ModelDefinitionError(f"{data.source!r}: the modes are not mass-normalized "
                                   f"(max |Phi^T M Phi - I| = {np.max(np.abs(modal - np.eye(n))):.3g})")
    if KGmodal is not None:
        KGmodal = np.array(KGmodal, float)
        for b in range(4):            # round-off of exact zeros, relative to the cases of the same b
            top = max(float(np.max(np.abs(KGmodal[b]))), 1e-300)
            KGmodal[b] = np.where(np.abs(KGmodal[b]) <= 1e-10 * top, 0.0, KGmodal[b])
        KGmodal = fe_dd.round_sig(KGmodal, DIGITS)
    return Invariants(fe_dd.round_sig(Gm, DIGITS), fe_dd.round_sig(np.asarray(lam, float), DIGITS), KGmodal)


def unit_load_geometric(data, deterministic=True, where=None):
    """{(b, c): N x N geometric stiffness} of the stress of the twelve unit
    inertia loads rho x_b e_c (b = 0: uniform), from the element data: the
    static response with the attachment clamped (double-double refined when
    ``deterministic``).  Users may store these as the ``KG`` of a body."""
    where = _where(data, where)
    if not data.elements:
        raise ModelDefinitionError(
            f"{where}: stiffening needs element data (the builders and the native format "
            "carry it) or the geometric stiffness of the twelve unit loads (KG); pass stiffening=False")
    from .fe_build import element_geometric, element_load
    f = _free_dofs(data, "fixed", where)
    Kf = data.K[f][:, f].tocsc()
    lu = spla.splu(Kf)
    Kp = fe_dd.Padded(Kf) if deterministic else None
    out, cache = {}, {}
    for b, c in LOAD_CASES:
        F = element_load(data, b, c, cache)
        d = np.zeros(data.n_dofs)
        d[f] = _static(Kp, Kf, lu, F[f], deterministic)
        out[(b, c)] = element_geometric(data, d, b, c, cache)
    return out


def geometric_modal(data, Phi, interface, deterministic=True, where=None):
    """(4, 3, n, n) modal geometric stiffness of the twelve unit inertia
    loads: from ``data.KG`` if given, else from the element data
    (:func:`unit_load_geometric`)."""
    where = _where(data, where)
    n = Phi.shape[1]
    out = np.zeros((4, 3, n, n))
    if data.KG is None:
        if data.elements and interface != "fixed":
            raise ModelDefinitionError(
                f"{where}: stiffening from element data needs the fixed interface (the stress "
                "of the inertia loads is carried by the attachment); give KG, or stiffening=False")
        KG = unit_load_geometric(data, deterministic, where)
    else:
        KG = data.KG
    for (b, c), A in KG.items():
        out[b, c - 1] = _project(A, Phi)
    return out


def _project(A, Phi):
    Ap = fe_dd.Padded(A)
    APhi = np.column_stack([Ap.matvec(Phi[:, j]) for j in range(Phi.shape[1])])
    G = fe_dd.gram(Phi, APhi)
    return 0.5 * (G + G.T)


def reduce(data, n, interface="fixed", stiffening=True, deterministic=True, where=None):
    """Modes, eigenvalues and invariants of ``data`` (a :class:`Reduction`)."""
    lam, Phi = modes(data, n, interface, deterministic, where)
    KG = geometric_modal(data, Phi, interface, deterministic, where) if stiffening else None
    return Reduction(Phi, lam, interface, invariants(data, lam, Phi, KG), deterministic)
