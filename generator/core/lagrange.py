"""Equations of motion from energies: Lagrange and Euler-Poincare/Boltzmann-Hamel.

For speeds ``v`` (Lagrange rates ``q_dot`` and/or body rates ``w`` of
attitudes, with ``q_dot = K(q) v``) and ``L(q, v, t) = T - V`` the engine forms

* generalized momenta ``p_v = dT/dv`` and the mass matrix ``M = d2T/dv2``;
* for a Lagrange speed ``q_i_dot``:  ``d/dt dL/dq_i_dot - dL/dq_i = Q_i``;
* for the body rates ``w`` of an attitude ``a`` (Samin 1975 sec. 1, the
  Euler-Liouville form ``dH/dt + w x H = L``):
  ``d/dt dT/dw + w x dT/dw - W(a)^T dL/da = Q_w``;
* the total derivative ``d/dt p_v = M v_dot + dp_v/dq q_dot + dp_v/dt`` so that
  ``M v_dot = f(t, q, v, u, p)``, with ``f`` including ``-dR/dv`` (Rayleigh)
  and the applied forces;
* constraints ``A v_dot = r`` at acceleration level (holonomic ones
  differentiated twice, velocity ones once, optional Baumgarte terms) adjoined
  as ``M v_dot = f + A^T lambda``.

``M`` is never inverted symbolically: the explicit ODE solves it with an
unrolled LDL^T (:mod:`generator.core.linalg`), and Jacobians of the ODE come from
implicit differentiation ``M da = d(f) - d(M) a`` (:class:`ImplicitForm`;
docs/design.md, "Keep M and f separate" and "Jacobians by implicit
differentiation").  docs/engine.md states the equations and their sources.

:func:`derive` is the pipeline; each step is one function below, in the order
it runs: :func:`_check_description`, :func:`_forcing` (with
:func:`_structural_forces`), :func:`_apply_drives`, :func:`_constraint_rows`,
:func:`_implicit_form`, :func:`_momentum`, :func:`_outputs`.
"""
from dataclasses import dataclass

import casadi as ca

from .errors import ModelDefinitionError
from .linalg import KKT


@dataclass
class ImplicitForm:
    """The acceleration-level equations with the accelerations ``a`` and the
    multipliers ``y`` held fixed, and the factors the ODE solves them with:

        R1(t, q, v, u, p; a, y) = M a + A^T y - f = 0,
        R2(t, q, v, u, p; a)    = A a - r         = 0.

    At the solution ``a = vdot`` and ``y = -lambda``.  Derivatives of the ODE
    differentiate R1, R2 at fixed (a, y) and solve with ``kkt``: d(vdot) from
    ``KKT [da; dy] = -[dR1; dR2]`` (implicit function theorem; no
    differentiation through the LDL^T).  Used by :meth:`Equations.jacobian`,
    :mod:`generator.core.derivatives` (jvp, vjp, pivot scales) and the
    linearization (``R1`` at ``y = 0`` is ``M a - f``, whose speed and
    coordinate Jacobians are ``C`` and ``K``)."""
    kkt: KKT      # LDL^T factors of M (or M + rho A^T A) and of the Schur complement
    a: ca.SX      # held-fixed accelerations: symbols "vdot" (nv)
    y: ca.SX      # held-fixed multipliers y = -lambda: symbols "mult" (nc)
    R1: ca.SX     # M a + A^T y - f   (nv)
    R2: ca.SX     # A a - r           (nc)

    def at_solution(self, e, eq):
        """``e`` with ``a`` and ``y`` replaced by the ODE's ``vdot`` and
        ``-lambda`` (shared nodes, so nothing is recomputed)."""
        return ca.substitute([e], [self.a, self.y], [eq.vdot, -eq.lam])[0]


@dataclass
class Equations:
    """Symbolic equations of motion of a :class:`~generator.core.model.Model`,
    all CasADi SX in the model's symbols (``nv`` speeds, ``nc`` constraint rows):

    * ``model``: the model they were derived from;
    * ``t``, ``q``, ``v``, ``x = [q; v]``, ``u``, ``p``: time, coordinates,
      speeds, state, inputs, runtime parameters (symbol vectors);
    * ``qdot``: the kinematic map ``K(q) v``;
    * ``M``, ``f``: mass matrix and forcing of ``M v_dot = f + A^T lambda``
      (rows of driven speeds replaced by ``v_dot_k = acceleration``);
    * ``A``, ``r``: the constraints at acceleration level, ``A v_dot = r``
      (``nc x nv`` and ``nc``; Baumgarte terms included);
    * ``cpos``: the constraint residuals as declared (holonomic ``g(q, t)``,
      velocity ``a(q, v, t)``), one per row;
    * ``cvel``: the velocity-level residuals (``dg/dt`` for holonomic rows,
      ``a`` for velocity rows);
    * ``holonomic``: the residuals ``g`` of the holonomic rows only (what a
      projection onto the constraint manifold must zero);
    * ``vdot``, ``lam``: the accelerations and multipliers solved by the
      unrolled LDL^T, ``pivots`` its pivots (positive iff well posed);
    * ``xdot = [qdot; vdot]``: the explicit ODE;
    * ``T``, ``V``: kinetic and potential energy; ``jacobi = p_v . v - L``
      (the Jacobi integral);
    * ``h_inertial``, ``h_body``: angular momentum in inertial and body
      components (declared, or ``dT/dw`` of a single attitude; zeros
      otherwise), ``has_momentum``: whether they are meaningful;
    * ``y``: the model's declared outputs;
    * ``implicit``: the :class:`ImplicitForm` the derivatives are built on.
    """
    model: object
    t: ca.SX
    q: ca.SX
    v: ca.SX
    x: ca.SX
    u: ca.SX
    p: ca.SX
    qdot: ca.SX
    M: ca.SX
    f: ca.SX
    A: ca.SX
    r: ca.SX
    cpos: ca.SX
    cvel: ca.SX
    holonomic: ca.SX
    vdot: ca.SX
    lam: ca.SX
    pivots: ca.SX
    xdot: ca.SX
    T: ca.SX
    V: ca.SX
    jacobi: ca.SX
    h_inertial: ca.SX
    h_body: ca.SX
    has_momentum: bool
    y: ca.SX
    implicit: ImplicitForm

    @property
    def nx(self):
        return self.x.numel()

    @property
    def nc(self):
        return self.A.size1()

    def jacobian(self, wrt):
        """d(xdot)/d(wrt) by implicit differentiation, wrt an SX vector among
        x, u, p.  The q_dot rows are differentiated directly; the v_dot rows
        solve ``KKT [dv_dot; dY] = -[dR1; dR2]`` with the factors of the ODE
        (:class:`ImplicitForm`)."""
        key = str(wrt)
        cache = self.__dict__.setdefault("_jac_cache", {})
        if key not in cache:
            cache[key] = self._jacobian(wrt)
        return cache[key]

    def _jacobian(self, wrt):
        if wrt.numel() == 0:
            return ca.SX(self.nx, 0)
        imp = self.implicit
        dq = ca.jacobian(self.qdot, wrt)
        J1 = ca.jacobian(imp.R1, wrt)
        J2 = ca.jacobian(imp.R2, wrt) if self.nc else None
        X, _ = imp.kkt.solve(-J1, None if J2 is None else -J2)
        return ca.vertcat(dq, imp.at_solution(X, self))


@dataclass
class _Constraints:
    """The constraint rows of :func:`_constraint_rows` (fields as in
    :class:`Equations`)."""
    A: ca.SX
    r: ca.SX
    cpos: ca.SX
    cvel: ca.SX
    holonomic: ca.SX


def _check_symbols(model, expr, allowed, what):
    """Raise if ``expr`` uses a symbol outside ``allowed`` (e.g. a speed in V)."""
    names = {s.name() for s in allowed}
    for s in ca.symvar(ca.SX(expr)):
        if s.name() not in names:
            raise ModelDefinitionError(
                f"{what} of model {model.name} depends on {s.name()!r}, which is not allowed "
                "there (or not declared); declare it with Model.parameter/input/coordinate, "
                "or move the term where it belongs")


def _split(e):
    return [e[i] for i in range(e.numel())]


def _scope(m, speeds=False, inputs=False):
    """The symbols an expression of ``m`` may use: q, p, t, and optionally
    the speeds v and the inputs u."""
    out = _split(m.q) + _split(m.p) + [m.t]
    if speeds:
        out += _split(m.v)
    if inputs:
        out += _split(m.u)
    return out


def _along(e, q, qdot):
    """``(de/dq) qdot`` by forward mode (``jtimes``): the time derivative of
    ``e`` through the coordinates, without forming de/dq.  For the constraint
    rows this keeps ``r`` (second derivatives of g) about 4x smaller than
    ``jacobian(e, q) @ qdot``, and its x-Jacobian in the C code likewise."""
    if q.numel() == 0:
        return ca.SX.zeros(e.numel(), 1)
    return ca.jtimes(e, q, qdot)


def _check_description(m):
    """Check that each energy and force uses only the symbols its physics
    allows (T(q, v, t), V(q, t), R(q, v, t), Q(q, v, u, t); parameters
    anywhere) and return the applied generalized forces Q."""
    _check_symbols(m, m.T, _scope(m, speeds=True), "T (kinetic energy)")
    _check_symbols(m, m.V, _scope(m), "V (potential energy, no speeds or inputs)")
    _check_symbols(m, m.R, _scope(m, speeds=True), "R (Rayleigh dissipation)")
    Qa = m.generalized_forces
    _check_symbols(m, Qa, _scope(m, speeds=True, inputs=True), "force (applied generalized force)")
    return Qa


def _structural_forces(m, pv, dLdq):
    """The structural part ``Q_s`` of f, one row per speed (docs/engine.md,
    "What is differentiated"): ``dL/dq_i`` on the row of a Lagrange rate
    ``q_i_dot``; ``W(a)^T dL/da - w x H`` (``H = dT/dw``) on the rows of the
    body rates ``w`` of an attitude ``a`` (Euler-Poincare, Samin 1975 sec. 1)."""
    qi = {c.name: i for i, c in enumerate(m.coords)}
    vi = {s.name: i for i, s in enumerate(m.speeds)}
    Qs = [ca.SX(0)] * m.v.numel()
    for qs, vs in m.lagrange_coordinates:
        Qs[vi[vs.name()]] = dLdq[qi[qs.name()]]
    for att in m.attitudes:
        ia = [qi[att.q[k].name()] for k in range(att.q.numel())]
        iw = [vi[att.w[k].name()] for k in range(3)]
        dLda = ca.vertcat(*[dLdq[k] for k in ia])
        H = ca.vertcat(*[pv[k] for k in iw])
        term = ca.mtimes(att.W.T, dLda) - ca.cross(att.w, H)
        for r, k in enumerate(iw):
            Qs[k] = term[r]
    return ca.vertcat(*Qs) if Qs else ca.SX(0, 1)


def _forcing(m, qdot, L, pv, Qa, R=None):
    """``f = Q_s - dp_v/dq q_dot - dp_v/dt + Q_a - dR/dv`` (docs/engine.md):
    the total time derivative of the momenta ``p_v`` without its ``M v_dot``
    part, formed at fixed v by one forward sweep through (q, t) -- the same
    values as ``jacobian(p_v, q) q_dot + dp_v/dt`` without forming dp_v/dq.
    ``R``: the Rayleigh function (``m.R`` unless given; the structured path
    forms the forcing of part of the energies)."""
    q, v, t = m.q, m.v, m.t
    dLdq = ca.gradient(L, q)
    dpdt = ca.jtimes(pv, ca.vertcat(q, t), ca.vertcat(qdot, 1))
    Qs = _structural_forces(m, pv, dLdq)
    return Qs - dpdt + Qa - ca.gradient(m.R if R is None else R, v)


def _apply_drives(m, M, f):
    """Driven coordinates (:meth:`Model.drive`): the row of a driven speed k
    becomes ``v_dot_k = acceleration`` and its known acceleration moves to the
    right-hand side of the other rows (``f -= M[:, k] acc``).  Modifies and
    returns ``M``, ``f``."""
    vi = {s.name: i for i, s in enumerate(m.speeds)}
    for vs, acc in getattr(m, "drives", ()):
        _check_symbols(m, acc, _scope(m, speeds=True, inputs=True),
                       f"acceleration of driven speed {vs.name()!r}")
        k = vi[vs.name()]
        f = f - M[:, k] * acc
        f[k] = acc
        M[k, :] = 0
        M[:, k] = 0
        M[k, k] = 1
    return M, f


def _constraint_rows(m, qdot, baumgarte):
    """Constraints at acceleration level, ``A v_dot = r`` (docs/engine.md,
    "Constraints"): a holonomic ``g(q, t) = 0`` differentiated twice with
    ``a = dg/dt``, ``r = -(da/dt at v_dot = 0) - 2 alpha a - alpha^2 g``; a
    velocity constraint ``a(q, v, t) = 0`` (linear in v) once, with
    ``r = -(da/dt at v_dot = 0) - alpha a``.  ``A = da/dv`` in both cases."""
    q, v, t = m.q, m.v, m.t
    rows_a, rows_r, rows_pos, rows_vel, rows_hol = [], [], [], [], []
    for c in m.constraints:
        if c.kind == "holonomic":
            _check_symbols(m, c.expr, _scope(m), f"holonomic constraint {c.name!r} (no speeds)")
            g = c.expr
            a = _along(g, q, qdot) + ca.jacobian(g, t)
            stab = 2 * baumgarte * a + baumgarte ** 2 * g
            rows_pos.append(g)
            rows_hol.append(g)
        else:
            _check_symbols(m, c.expr, _scope(m, speeds=True), f"velocity constraint {c.name!r}")
            a = c.expr
            if ca.depends_on(ca.jacobian(a, v), v):
                raise ModelDefinitionError(
                    f"velocity constraint {c.name!r} of model {m.name} is not linear in the speeds")
            stab = baumgarte * a
            rows_pos.append(a)
        rows_vel.append(a)
        Ak = ca.jacobian(a, v)
        adot0 = _along(a, q, qdot) + ca.jacobian(a, t)
        rows_a.append(Ak)
        rows_r.append(-adot0 - stab)

    def stack(rows, empty):
        return ca.vertcat(*rows) if rows else empty
    col = ca.SX(0, 1)
    return _Constraints(A=stack(rows_a, ca.SX(0, v.numel())), r=stack(rows_r, col),
                        cpos=stack(rows_pos, col), cvel=stack(rows_vel, col),
                        holonomic=stack(rows_hol, col))


def _implicit_form(M, f, A, r):
    """Solve ``[M A^T; A 0] [v_dot; Y] = [f; r]`` by the unrolled KKT
    factorization (:class:`generator.core.linalg.KKT`), ``lambda = -Y``, and
    form the implicit residuals of :class:`ImplicitForm`.  Returns
    ``(vdot, lam, implicit)``."""
    kkt = KKT(M, A)
    vdot, Y = kkt.solve(f, r)
    lam = -Y
    a = ca.SX.sym("vdot", M.size1())
    y = ca.SX.sym("mult", A.size1())
    R1 = ca.mtimes(M, a) + ca.mtimes(A.T, y) - f
    R2 = ca.mtimes(A, a) - r
    return vdot, lam, ImplicitForm(kkt=kkt, a=a, y=y, R1=R1, R2=R2)


def _momentum(m, pv):
    """Angular momentum ``(h_inertial, h_body, has_momentum)``: as declared by
    :meth:`Model.set_angular_momentum`; else, for a single attitude, the body
    components ``H = dT/dw`` (Samin 1975 sec. 1) and ``C_BN^T H``; else zeros."""
    if m.h_inertial is not None:
        h_b = m.h_body if m.h_body is not None else ca.SX.zeros(3)
        return m.h_inertial, h_b, True
    if len(m.attitudes) == 1:
        vi = {s.name: i for i, s in enumerate(m.speeds)}
        att = m.attitudes[0]
        h_b = ca.vertcat(*[pv[vi[att.w[k].name()]] for k in range(3)])
        return ca.mtimes(att.C_BN.T, h_b), h_b, True
    zero = ca.SX.zeros(3)
    return zero, zero, False


def _outputs(m):
    """The declared outputs ``y(t, q, v, u, p)``, stacked, checked for their symbols."""
    y = ca.vertcat(*[e for _, e in m.outputs]) if m.outputs else ca.SX(0, 1)
    _check_symbols(m, y, _scope(m, speeds=True, inputs=True), "output")
    return y


def derive(model, baumgarte=0.0):
    """Form the equations of motion of ``model`` (module docstring).

    ``baumgarte`` is the Baumgarte rate alpha (1/s): the constraint rows
    become ``a_ddot + 2 alpha a_dot + alpha^2 g = 0`` (holonomic) and
    ``a_dot + alpha a = 0`` (velocity).  0 means exact index reduction.
    """
    m = model
    Qa = _check_description(m)
    qdot = m.qdot()
    L = m.T - m.V
    pv = ca.gradient(m.T, m.v)
    M = ca.hessian(m.T, m.v)[0]
    f = _forcing(m, qdot, L, pv, Qa)
    M, f = _apply_drives(m, M, f)
    con = _constraint_rows(m, qdot, baumgarte)
    vdot, lam, implicit = _implicit_form(M, f, con.A, con.r)
    jacobi = ca.dot(pv, m.v) - L
    h_in, h_b, has_h = _momentum(m, pv)
    y = _outputs(m)
    return Equations(model=m, t=m.t, q=m.q, v=m.v, x=ca.vertcat(m.q, m.v), u=m.u, p=m.p,
                     qdot=qdot, M=M, f=f, A=con.A, r=con.r, cpos=con.cpos, cvel=con.cvel,
                     holonomic=con.holonomic, vdot=vdot, lam=lam, pivots=implicit.kkt.pivots,
                     xdot=ca.vertcat(qdot, vdot), T=m.T, V=m.V, jacobi=jacobi,
                     h_inertial=h_in, h_body=h_b, has_momentum=has_h, y=y, implicit=implicit)


def mass_and_forcing(m, T, V, R, Qa):
    """``(M, f)`` of part of a model's energies (``T``, ``V``, ``R``) with the
    applied forces ``Qa``, over all the model's speeds: the terms of
    :func:`derive` before drives and constraints, for the structured path
    (:mod:`generator.core.structured`), which forms the rest per instance."""
    pv = ca.gradient(T, m.v)
    return ca.hessian(T, m.v)[0], _forcing(m, m.qdot(), T - V, pv, Qa, R)
