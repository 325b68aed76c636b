"""A flexible body from finite-element data (docs/fe_body.md).

:func:`add_fe_body` reduces an :class:`~generator.components.fe_data.FEData`
(read by :mod:`.fe_data` / :mod:`.fe_readers` or built by :mod:`.fe_build`)
to ``modes`` fixed- or free-interface modes (:mod:`.fe_reduce`) and adds

* the kinetic energy of the FE mass matrix in the moving frame, exactly to
  second order in the modal coordinates eta (floating frame of reference,
  Shabana 2005 ch. 5; Wallrapp 1994 for the invariants):
  V = Phi_t a + (Phi_R + sum_k eta_k S_k) w + Phi eta_dot, so
  ``T = 1/2 y^T B^T M B y`` with ``y = [a; w; eta_dot; eta_1 w; ..;
  eta_n w]``; a = v_O + w x R is the velocity of the FE origin (R = root),
  w the parent's angular velocity, both in the body's axes;
* with ``stiffening``, the second-order displacement u2, quadratic in eta,
  through its mass moments p = int u2 dm and P_bc = int x_b u2_c dm, which
  by virtual work with the stress of the unit inertia load rho x_b e_c are
  ``P_bc = -1/2 eta^T KG_bc eta`` (``p_c`` with b = 0): the terms
  ``a . (w x p) + w^T (tr P I - P) w + a . p_dot + w . (int x x u2_dot dm)``
  of T (the velocity of u2 included), as foreshortening does for
  :func:`~generator.components.beam.add_beam`;
* the strain energy ``U = 1/2 sum omega_k^2 eta_k^2`` and modal (``zeta``)
  or Rayleigh (``alpha_m``, ``beta_k``) damping.

Only the invariants enter the equations, so the operation count of the
generated code does not depend on the mesh.
"""
from dataclasses import dataclass
import math

import casadi as ca
import numpy as np

from ..core.errors import DomainError, ValueTypeError
from . import fe_reduce
from .fe_data import FEData, read_fe_native


@dataclass(frozen=True)
class FEDamping:
    """Damping of an FE body: modal damping ratios ``zeta`` (a number or
    symbol for every mode, or a list with one per mode), or Rayleigh damping
    C = alpha_m M + beta_k K (modal: alpha_m + beta_k omega_k^2)."""
    zeta: object = None
    alpha_m: object = None
    beta_k: object = None


@dataclass
class FEBody:
    """What :func:`add_fe_body` registered: the modal coordinates ``eta``
    and speeds ``eta_dot``, the frequencies (rad/s), the reduction (modes,
    invariants), the energies and the output expressions."""
    name: str
    eta: ca.SX
    eta_dot: ca.SX
    frequencies: np.ndarray
    reduction: object
    data: FEData
    T: ca.SX
    U: ca.SX
    axes: ca.DM
    root: ca.SX
    displacements: dict
    mass: float = 0.0
    rigid_first_moment: ca.SX = None      # int r dm of the undeformed body about the parent origin (parent axes)
    first_moment: ca.SX = None            # its change with the deformation, to second order (parent axes)

    @property
    def invariants(self):
        return self.reduction.invariants

    def node_displacement(self, node_label):
        """Linear displacement (3, FE axes) of a node as an expression of eta."""
        return _node_disp(self.data, self.reduction.Phi, self.eta, node_label, self.name)


def _node_disp(data, Phi, eta, label, name):
    idx = np.nonzero(data.node_ids == label)[0]
    if not idx.size:
        raise DomainError(f"FE body {name!r}: no node {label} (outputs)")
    out = []
    for c in (1, 2, 3):
        rows = np.nonzero((data.dofs[:, 0] == idx[0]) & (data.dofs[:, 1] == c))[0]
        if rows.size:
            coef = fe_reduce.fe_dd.round_sig(Phi[rows[0]], fe_reduce.DIGITS)
            out.append(sum(float(coef[k]) * eta[k] for k in range(eta.numel()) if coef[k] != 0.0) + 0)
        else:
            out.append(ca.SX(0))
    return ca.vertcat(*out)


def _coordinates(m, name, n, freqs):
    eta, etad = zip(*[m.coordinate(name, f"eta{k + 1}", "kg^0.5*m",
                                   f"{name} modal coordinate {k + 1} ({freqs[k]:.6g} rad/s at rest)")
                      for k in range(n)])
    return ca.vertcat(*eta), ca.vertcat(*etad)


def _dm(a):
    return ca.sparsify(ca.DM(np.asarray(a, float)))


def _second_order(inv, eta, eta_d):
    """(p, P, p_dot, P_dot): mass moments of u2 and their rates."""
    KG = inv.KG
    p, pd = [], []
    for c in range(3):
        A = _dm(KG[0, c])
        p.append(-0.5 * ca.bilin(A, eta, eta))
        pd.append(-ca.bilin(A, eta, eta_d))
    P = ca.SX.zeros(3, 3)
    Pd = ca.SX.zeros(3, 3)
    for b in range(3):
        for c in range(3):
            A = _dm(KG[b + 1, c])
            P[b, c] = -0.5 * ca.bilin(A, eta, eta)
            Pd[b, c] = -ca.bilin(A, eta, eta_d)
    return ca.vertcat(*p), P, ca.vertcat(*pd), Pd


def kinetic_energy(inv, w, a, eta, eta_d, stiffening):
    """T of the FE body (module docstring) for the angular velocity ``w``
    and the origin velocity ``a`` (body axes)."""
    n = inv.n
    z = ca.vertcat(*[eta[k] * w for k in range(n)]) if n else ca.SX(0, 1)
    y = ca.vertcat(a, w, eta_d, z)
    T = 0.5 * ca.bilin(_dm(inv.gram), y, y)
    if stiffening:
        p, P, pd, Pd = _second_order(inv, eta, eta_d)
        pi_dot = ca.vertcat(Pd[1, 2] - Pd[2, 1], Pd[2, 0] - Pd[0, 2], Pd[0, 1] - Pd[1, 0])
        T = T + ca.dot(a, ca.cross(w, p)) + ca.trace(P) * ca.dot(w, w) - ca.bilin(P, w, w) \
            + ca.dot(a, pd) + ca.dot(w, pi_dot)
    return T


def _damping(name, dmp, freqs, eta_d):
    if dmp is None:
        return 0
    n = len(freqs)
    R = 0
    if dmp.zeta is not None:
        z = list(dmp.zeta) if isinstance(dmp.zeta, (list, tuple, np.ndarray)) else [dmp.zeta] * n
        if len(z) != n:
            raise DomainError(f"FE body {name!r}: zeta has {len(z)} entries for {n} modes")
        for k in range(n):
            if isinstance(z[k], (int, float)) and not (math.isfinite(z[k]) and z[k] >= 0):
                raise DomainError(f"FE body {name!r}: zeta of mode {k + 1} must be >= 0, got {z[k]!r}")
            R = R + z[k] * float(freqs[k]) * eta_d[k] ** 2
    if dmp.alpha_m is not None or dmp.beta_k is not None:
        al = 0 if dmp.alpha_m is None else dmp.alpha_m
        be = 0 if dmp.beta_k is None else dmp.beta_k
        for k in range(n):
            R = R + 0.5 * (al + be * float(freqs[k]) ** 2) * eta_d[k] ** 2
    return R


def _placement(frame, root, axes, name):
    A = ca.DM.eye(3) if axes is None else ca.DM(axes)
    if A.shape != (3, 3):
        raise DomainError(f"FE body {name!r}: axes must be 3x3, got {A.shape}")
    An = np.array(A)
    if not np.allclose(An.T @ An, np.eye(3), atol=1e-12) or np.linalg.det(An) < 0:
        raise DomainError(f"FE body {name!r}: axes must be a proper rotation matrix (columns: the FE axes)")
    R = ca.vertcat(*root) if isinstance(root, (list, tuple)) else ca.SX(root)
    if R.shape != (3, 1):
        raise DomainError(f"FE body {name!r}: root must be a 3-vector")
    wA = ca.mtimes(A.T, frame.w)
    vO = ca.DM.zeros(3) if frame.v is None else ca.mtimes(A.T, frame.v)
    RA = ca.mtimes(A.T, R)
    return A, R, wA, vO + ca.cross(wA, RA)


def add_fe_body(m, frame, name, *, data, modes, root=(0, 0, 0), axes=None, interface="fixed",
                stiffening=True, damping=None, outputs=None, deterministic=True):
    """Add the FE body ``name`` on the body whose motion is ``frame`` (a
    :class:`~generator.core.kinematics.Frame`), reduced to ``modes`` modes
    (coordinates ``<name>_eta1..``, unit modal mass).  ``data``: an
    :class:`~generator.components.fe_data.FEData` or the path of a native
    ``.npz`` file; ``root``, ``axes``: the FE origin and axes (columns) in
    the parent's axes; ``interface``: ``"fixed"`` (attachment DOFs clamped,
    Craig-Bampton normal modes) or ``"free"`` (free-free modes, rigid-body
    modes removed); ``stiffening``: the second-order displacement from the
    geometric stiffness (module docstring); ``damping``: :class:`FEDamping`;
    ``outputs``: {label: node label} adds ``<name>_<label>_u1..u3``, the
    node's displacement in FE axes; ``deterministic``: refine the modes in
    double-double so that every constant is machine independent.  Bodies
    given the same ``data`` object share one reduction (do not change the
    data in between).  Returns the :class:`FEBody`."""
    if isinstance(data, str):
        data = read_fe_native(data)
    if not isinstance(data, FEData):
        raise ValueTypeError(f"FE body {name!r}: data must be FEData or a native .npz path, got {type(data).__name__}")
    if stiffening not in (True, False):
        raise ValueTypeError(f"FE body {name!r}: stiffening must be True or False, got {stiffening!r}")
    where = f"FE body {name!r}" + (f" ({data.source})" if data.source else "")
    cache = data.__dict__.setdefault("_reductions", {})      # bodies that share data share the reduction
    key = (modes, interface, stiffening, deterministic)
    if key not in cache:
        cache[key] = fe_reduce.reduce(data, modes, interface, stiffening, deterministic, where)
    red = cache[key]
    inv = red.invariants
    freqs = np.sqrt(np.clip(inv.omega2, 0.0, None))
    eta, eta_d = _coordinates(m, name, modes, freqs)
    A, R, wA, a = _placement(frame, root, axes, name)
    T = kinetic_energy(inv, wA, a, eta, eta_d, stiffening)
    U = 0.5 * sum(float(inv.omega2[k]) * eta[k] ** 2 for k in range(modes))
    m.add_kinetic_energy(T)
    m.add_potential_energy(U)
    Rd = _damping(name, damping, freqs, eta_d)
    if not (isinstance(Rd, int) and Rd == 0):
        m.add_dissipation(Rd)
    disp = {}
    for label, node in (outputs or {}).items():
        u = _node_disp(data, red.Phi, eta, node, name)
        disp[label] = u
        for c in range(3):
            m.add_output(f"{name}_{label}_u{c + 1}", u[c], "m", f"{name} node {node} displacement along FE axis {c + 1}")
    m.part(name, "FE body", f"{data.n_dofs} DOFs, {modes} {interface}-interface modes"
           + (", geometric stiffening" if stiffening else ", no stiffening"))
    mass = float(np.trace(inv.block("t", "t"))) / 3.0
    c0, dc = first_moments(inv, eta, stiffening)
    return FEBody(name, eta, eta_d, freqs, red, data, T, U, A, R, disp, mass,
                  mass * R + ca.mtimes(A, c0), ca.mtimes(A, dc))


def first_moments(inv, eta, stiffening):
    """(c0, dc): first moment int x dm of the undeformed body about the FE
    origin and its change ``Lt eta + p(eta)`` (FE axes; p = int u2 dm with
    stiffening)."""
    A = inv.block("t", "R")                   # -skew(c0)
    c0 = ca.DM([-A[2, 1], -A[0, 2], -A[1, 0]])
    dc = ca.mtimes(_dm(inv.block("t", "P")), eta)
    if stiffening:
        dc = dc + _second_order(inv, eta, ca.SX.zeros(eta.numel()))[0]
    return c0, dc
