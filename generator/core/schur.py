"""The block-arrow elimination of the structured path (docs/structured.md):
per-type SX functions of one instance in local symbols and the MX graphs
that call them, for the rhs, its jvp and its vjp.

Per instance, in its own axes, with the local arguments
``l = (w, eta, eta_dot, t, pi, q_e, alpha)`` (frame rates, coordinates,
speeds, time, per-instance arguments, applied forces on its speeds, frame
angular acceleration) and its accelerations ``a_e``:

    r_e = M_ee a_e + M_ew alpha - f_e,    f_e = dL/deta - d/dt|_a dT/deta_dot - dR/deta_dot + q_e
    r_w = M_we a_e + M_ww alpha - f_w,    f_w = -w x H - d/dt|_a H - dR/dw,  H = dT/dw

(Lagrange's equations of its coordinates, and its reaction on the frame,
Euler-Poincare, Samin 1975 sec. 1; ``d/dt|_a`` is the time derivative at
zero accelerations, through the coordinates, the time and the arguments
that vary in time at their rates ``pi_dot``: a deploying length, Modi et
al. 1983 sec. 4.2).  The frame's angular acceleration is
``alpha = B a_h + alpha_0`` with ``B = C^T E`` (``w = E(q) v + w_0``, ``C``
the instance's axes) and ``alpha_0 = C^T dw/dt|_a``.  The hub rows are
``R_h = M0 a_h - f0 + sum_k B_k^T r_w^k`` (``M0``, ``f0``: the energies
outside the instances, and the applied forces).

rhs: ``X = M_ee^-1 [M_ew, f_e - M_ew alpha_0]`` per instance, the Schur
system ``(M0 + sum B^T S_k B) a_h = f0 + sum B^T g_k`` with
``S_k = M_ww - M_we X_w``, ``g_k = f_w - M_ww alpha_0 - M_we X_f``, factored
last, then ``a_e = X_f - X_w B a_h``.

jvp (implicit differentiation at fixed accelerations, ``M da = -dR``):
per instance ``Y = -M_ee^-1 dr_e`` and ``Q = -dr_w - M_we Y``; on the hub
``S da_h = -dr0 - sum dB^T r_w + sum B^T Q``; then ``da_e = Y - X_w B da_h``.

A coupling across the instances (:meth:`Model.add_coupling`, the shifting
mass centre): ``-|Z|^2/2 mass`` goes through an auxiliary velocity ``u``
(Koenig: ``u = -Z/mass``), part of each coupled instance's frame velocity
``(w, u)`` (``nw = 6``) and leading the hub unknowns ``(a_u, a_h)``;
``Y^T W Y/2`` through the gathered argument ``lambda = W Y`` in ``pi``.  The
factored matrix is M augmented by ``u``, positive definite exactly when M
is (NV + 3 pivots); mass_matrix and forcing eliminate ``u`` back out
(docs/structured.md, "Couplings across the instances").

vjp (M is symmetric: ``lambda = M^-1 vbar`` by the same elimination, then
``z_bar = qdot_z^T qbar - R_z^T lambda``): per instance
``Y = M_ee^-1 vbar_e``; on the hub ``S lambda_h = vbar_h - sum B^T X_w^T vbar_e``;
``lambda_e = Y - X_w B lambda_h``; then each instance's reverse-mode
product ``l_bar = r_e,l^T lambda_e + r_w,l^T B lambda_h`` and, on the hub,
the reverse of the gathering and of ``M0 a_h - f0 + sum B^T r_w``.
"""
import functools

import casadi as ca
import numpy as np

from . import linalg
from .lagrange import mass_and_forcing

#: The local arguments of every per-type function, in order (module docstring).
LOCAL = ("w", "eta", "eta_dot", "t", "pi", "q_e", "alpha")
#: Those that vary with (x, u, p): the directions of the jvp and the
#: adjoints of the vjp (time is not differentiated).
VARYING = ("w", "eta", "eta_dot", "pi", "q_e", "alpha")
#: The arguments of the functions of the position and speeds only (mass
#: matrix, energy, momentum).
POSITION = ("w", "eta", "eta_dot", "t", "pi")


class Local:
    """One instance's equations in local symbols (module docstring), built
    from its :class:`~generator.core.declarations.LocalForm`."""

    def __init__(self, loc, field=()):
        w3, eta, etad, t = loc.w, loc.eta, loc.eta_dot, loc.t
        self.ne = ne = eta.numel()
        # a coupled instance (a Coupling's share z): its frame velocity is (w, u),
        # u the auxiliary velocity of the hub (Koenig), entering T as u . z
        # merge repeated subexpressions before differentiating: the
        # derivatives of identical copies are not identical (their seeds
        # differ), so they are merged only if the copies are first
        T, V, R = (_cse(e) for e in (loc.T, loc.V, loc.R))
        if loc.z is not None:
            u = ca.SX.sym("u", 3)
            T = T + ca.dot(u, loc.z)
            w = ca.vertcat(w3, u)
        else:
            w = w3
        self.w3, self.nw = w3, w.numel()
        nw = self.nw
        self.sym = dict(w=w, eta=eta, eta_dot=etad, t=t, pi=loc.pi, q_e=ca.SX.sym("q_e", ne),
                        alpha=ca.SX.sym("alpha", nw))
        self.args = [self.sym[k] for k in LOCAL]
        self._T, self._V, self._R = T, V, R
        zd = ca.vertcat(w, etad)
        Mz = ca.jacobian(_cse(ca.gradient(T, zd)), zd)          # d/dz of the momenta (H, p_e)
        self.Mww, self.Mwe, self.Mee = Mz[:nw, :nw], Mz[:nw, nw:], Mz[nw:, nw:]
        # d/dt|_a: along the coordinates, time and the time-varying arguments
        self.pi_dot = ca.SX.zeros(loc.pi.numel()) if loc.pi_dot is None else ca.SX(loc.pi_dot)
        along, rate = ca.vertcat(eta, t, loc.pi), ca.vertcat(etad, 1, self.pi_dot)
        alpha = self.sym["alpha"]
        # (f_w, f_e) at zero accelerations as minus the gradient in lambda of
        # lambda . (d/dt|_a p + dR/dz) + H . (lambda_w x w) - lambda_e . dL/deta
        # (Euler-Poincare on the rotation only): one reverse sweep over a
        # scalar costs fewer operations than d/dt|_a of the momenta (12 %)
        lam = ca.SX.sym("lambda", nw + ne)
        lp = _cse(ca.jtimes(T, zd, lam))
        phi = ca.jtimes(lp, along, rate) + ca.jtimes(T, w3, ca.cross(lam[:3], w3)) \
            - ca.jtimes(T - V, eta, lam[nw:]) + ca.jtimes(R, zd, lam)
        f0 = -ca.gradient(_cse(phi), lam)
        self.fw0, self.fe0 = f0[:nw], f0[nw:] + self.sym["q_e"]
        self.fe = self.fe0 - ca.mtimes(self.Mwe.T, alpha)
        self.fw = self.fw0 - ca.mtimes(self.Mww, alpha)
        self.fac = linalg.ldl(self.Mee)
        self.a_e = ca.SX.sym("a_e", ne)
        self.r_e = ca.mtimes(self.Mee, self.a_e) - self.fe
        self.r_w = ca.mtimes(self.Mwe, self.a_e) - self.fw
        # the field entries of pi (functions of the hub's coordinates): their
        # generalized force dL/dpi, lifted onto the hub rows by d pi_dot/dv_H
        self.field, self.nf = list(field), len(field)
        self.g = ca.gradient(_cse(loc.T - loc.V), ca.vertcat(*[loc.pi[k] for k in field])) if field else None

    def _plain(self, name, outs, names_out):
        """A per-type Function of (w, eta, eta_dot, t, pi) only."""
        ins = [self.sym[k] for k in POSITION]
        return ca.Function(name, ins, ca.cse([ca.SX(o) for o in outs]), list(POSITION), list(names_out))

    def mass(self):
        """(w, eta, eta_dot, t, pi) -> M_ee, M_we, M_ww, X_w = M_ee^-1 M_ew, the
        pivots and diagonal of M_ee, and the Schur term M_ww - M_we X_w."""
        Xw = linalg.ldl_solve(self.fac, self.Mwe.T)
        return self._plain("type_mass", [self.Mee, self.Mwe, self.Mww, Xw, ca.vertcat(*self.fac.pivots),
                                         ca.diag(self.Mee), self.Mww - ca.mtimes(self.Mwe, Xw)],
                           ["M_ee", "M_we", "M_ww", "X_w", "pivots", "diag_Mee", "S"])

    def energy(self):
        """(w, eta, eta_dot, t, pi) -> T, V, H . w + p_e . eta_dot and H = dT/dw
        (the first is ``p_v . v`` once the part of ``w`` that is not a speed
        is taken off, :meth:`Assembly.energy`)."""
        loc_T = self._T
        H, pe = ca.gradient(loc_T, self.sym["w"]), ca.gradient(loc_T, self.sym["eta_dot"])
        pv = ca.dot(H[:3], self.w3) + ca.dot(pe, self.sym["eta_dot"])
        return self._plain("type_energy", [loc_T, self._V, pv, H], ["T", "V", "pv", "H"])

    def _field(self, outs, names):
        """``outs`` and ``names`` with the field force ``g`` appended (when the type has field entries)."""
        return (outs + [self.g], names + ["g_field"]) if self.nf else (outs, names)

    def varying(self):
        return ca.vertcat(*[self.sym[k] for k in VARYING])

    def function(self, name, extra_in, outs, names_in, names_out):
        outs = ca.cse([ca.SX(o) for o in outs])
        return ca.Function(name, self.args + list(extra_in), outs, list(LOCAL) + list(names_in), list(names_out))

    def eliminate(self, forcing=True):
        """The rhs per-type Function: ``S``, ``g``, ``X`` (ne x (nw + 1)), the pivots
        and diagonal of ``M_ee``, and ``M_ww`` (alpha stands for alpha_0);
        with ``forcing`` also ``f_e``, ``f_w`` and ``M_we``, which it computes
        anyway: the forcing function calls the same Function, so a unit
        holds it once (C skips the stores of outputs the rhs does not ask for)."""
        X = linalg.ldl_solve(self.fac, ca.horzcat(self.Mwe.T, self.fe))
        nw = self.nw
        S = self.Mww - ca.mtimes(self.Mwe, X[:, :nw])
        g = self.fw - ca.mtimes(self.Mwe, X[:, nw])
        outs, names = self._field([S, g, X, ca.vertcat(*self.fac.pivots), ca.diag(self.Mee), self.Mww],
                                  ["S", "g", "X", "pivots", "diag_Mee", "M_ww"])
        if forcing:
            outs, names = outs + [self.fe, self.fw, self.Mwe], names + ["f_e", "f_w", "M_we"]
        return self.function("type", [], outs, [], names)

    @functools.cached_property
    def eliminate_tangent(self):
        """The rhs per-type Function with, in the direction ``dl`` of the
        varying arguments but alpha (known before the hub solve), the
        tangents of the mass blocks and of the alpha-free forcing, and
        ``M_ee^-1``: what :meth:`jvp_finish` needs once the accelerations are
        known (one pass over the local graph for the rhs and the jvp).
        Built once (the jvp's rhs pass and its finishing step both use it)."""
        F = self.eliminate(forcing=False)
        y = ca.vertcat(*[self.sym[k] for k in VARYING[:-1]])
        dy = ca.SX.sym("dl", y.numel())
        d = [ca.jtimes(e, y, dy) for e in (self.Mee, self.Mwe, self.Mww, self.fe0, self.fw0)]
        Minv = linalg.ldl_solve(self.fac, ca.SX.eye(self.ne))
        outs = F.call(self.args) + [Minv, self.Mwe, self.fw0] + d + ([ca.jtimes(self.g, y, dy)] if self.nf else [])
        return self.function("type_t", [dy], outs, ["dl"], list(F.name_out()) + [
            "M_ee_inv", "M_we", "f_w0", "dM_ee", "dM_we", "dM_ww", "df_e0", "df_w0"] + (["dg_field"] if self.nf else []))

    def jvp_finish(self):
        """(a_e, alpha, d alpha, and the outputs of eliminate_tangent) ->
        Y = -M_ee^-1 dr_e, Q = -dr_w - M_we Y, r_w (module docstring).  Its
        inputs have the patterns of the :attr:`eliminate_tangent` outputs
        they take: no densifying copies, and no products with structural zeros."""
        ne, nw = self.ne, self.nw
        a_e, al, dal = ca.SX.sym("a_e", ne), ca.SX.sym("alpha", nw), ca.SX.sym("d_alpha", nw)

        def sym(name):
            return ca.SX.sym(name, self.eliminate_tangent.sparsity_out(name))
        Minv, Mwe, Mww, fw0 = sym("M_ee_inv"), sym("M_we"), sym("M_ww"), sym("f_w0")
        dMee, dMwe, dMww = sym("dM_ee"), sym("dM_we"), sym("dM_ww")
        dfe0, dfw0 = sym("df_e0"), sym("df_w0")
        dre = ca.mtimes(dMee, a_e) + ca.mtimes(dMwe.T, al) + ca.mtimes(Mwe.T, dal) - dfe0
        drw = ca.mtimes(dMwe, a_e) + ca.mtimes(dMww, al) + ca.mtimes(Mww, dal) - dfw0
        Y = -ca.mtimes(Minv, dre)
        Q = -drw - ca.mtimes(Mwe, Y)
        rw = ca.mtimes(Mwe, a_e) + ca.mtimes(Mww, al) - fw0
        ins = [a_e, al, dal, Minv, Mwe, Mww, fw0, dMee, dMwe, dMww, dfe0, dfw0]
        names = ["a_e", "alpha", "d_alpha", "M_ee_inv", "M_we", "M_ww", "f_w0", "dM_ee", "dM_we", "dM_ww",
                 "df_e0", "df_w0"]
        return ca.Function("finish", ins, ca.cse([Y, Q, rw]), names, ["Y", "Q", "r_w"])

    def jac(self, mask):
        """(l, a_e) -> P = -M_ee^-1 dr_e/dl, Q = -dr_w/dl - M_we P, r_w, for
        the columns of the varying arguments with ``pi`` restricted to the
        entries ``mask`` (those that depend on the parameters: a numeric root
        or axis has no column)."""
        pi = self.sym["pi"]
        y = ca.vertcat(self.sym["w"], self.sym["eta"], self.sym["eta_dot"], *[pi[k] for k in mask])
        ne = self.ne
        # r is linear in q_e (-I on r_e) and alpha (M_ew, M_ww): those columns in closed form
        nw, nf = self.nw, self.nf
        # one sweep over r_e, r_w and g (merged first: they share most of their graph)
        J = _smaller_jacobian(_cse(ca.vertcat(self.r_e, self.r_w, *([self.g] if nf else []))), y, self.args + [self.a_e])
        Je = ca.horzcat(J[:ne, :], -ca.SX.eye(ne), self.Mwe.T)
        Jw = ca.horzcat(J[ne:ne + nw, :], ca.SX.zeros(nw, ne), self.Mww)
        P = linalg.ldl_solve(self.fac, -Je)
        Q = -Jw - ca.mtimes(self.Mwe, P)
        outs, names = [P, Q, self.r_w], ["P", "Q", "r_w"]
        if nf:                # dg/dl (g holds no q_e and no alpha)
            outs.append(ca.horzcat(J[ne + nw:, :], ca.SX.zeros(nf, ne + nw)))
            names.append("Q_field")
        return self.function("type_jac", [self.a_e], outs, ["a_e"], names)

    def solve(self):
        """(l, b) -> M_ee^-1 b."""
        b = ca.SX.sym("b", self.ne)
        return self.function("type_solve", [b], [linalg.ldl_solve(self.fac, b)], ["b"], ["y"])

    def vjp(self):
        """(l, a_e, lambda_e, lambda_w) -> l_bar (the varying arguments), r_w.

        ``l_bar = d phi/dl`` and ``r_w = d phi/d lambda_w`` for the scalar
        ``phi = lambda_e . r_e + lambda_w . r_w``, written from T, V and R by
        directional derivatives rather than from the mass blocks (20 % fewer
        operations than reverse mode over the explicit residual):
        ``lambda . (M a + dp/dq q_dot + dp/dt)`` is the derivative of
        ``lambda . p`` along ``(a, eta_dot, 1)``, ``lambda_w . (w x H)`` is
        ``dT/dw . (lambda_w x w)``."""
        s = self.sym
        w, eta, etad, t = s["w"], s["eta"], s["eta_dot"], s["t"]
        le, lw = ca.SX.sym("lambda_e", self.ne), ca.SX.sym("lambda_w", self.nw)
        zd, lam, az = ca.vertcat(w, etad), ca.vertcat(lw, le), ca.vertcat(s["alpha"], self.a_e)
        lp = _cse(ca.jtimes(self._T, zd, lam))
        w3 = self.w3
        phi = ca.jtimes(lp, ca.vertcat(zd, eta, t, s["pi"]), ca.vertcat(az, etad, 1, self.pi_dot)) \
            + ca.jtimes(self._T, w3, ca.cross(lw[:3], w3)) \
            - ca.jtimes(self._T - self._V, eta, le) + ca.jtimes(self._R, zd, lam) - ca.dot(le, s["q_e"])
        extra, names = [self.a_e, le, lw], ["a_e", "lambda_e", "lambda_w"]
        if self.nf:           # the hub rows' -B_pi^T g: -lambda_g . g, lambda_g = B_pi lambda_h
            lg = ca.SX.sym("lambda_g", self.nf)
            phi = phi - ca.dot(lg, self.g)
            extra, names = extra + [lg], names + ["lambda_g"]
        z = self.varying()
        g = ca.gradient(_cse(phi), ca.vertcat(z, lw))
        return self.function("type_vjp", extra, [g[:z.numel()], g[z.numel():]], names, ["l_bar", "r_w"])


def _cse(e):
    """``e`` (SX) with its repeated subexpressions merged."""
    return ca.cse(ca.SX(e))


def _smaller_jacobian(e, y, ins):
    """de/dy by CasADi's choice or by one reverse sweep per row of ``e``,
    whichever takes fewer operations as a function of ``ins`` (the choice is
    made for forward mode on the number of columns alone)."""
    J = ca.jacobian(e, y)
    # on the structural pattern of de/dy (reverse mode's own pattern is wider)
    Jr = ca.project(ca.jtimes(e, y, ca.DM.eye(e.numel()), True).T, J.sparsity())
    return J if _ops(ins, J) <= _ops(ins, Jr) else Jr


def _ops(ins, e):
    return ca.Function("ops", ins, ca.cse([ca.SX(e)])).n_instructions()


def coupling(m, inst, H):
    """``B = C^T E_H``: the instance's frame rates in its axes as a function
    of the hub speeds (``C^T w = B v_H + ...``), or ``None`` for a frame
    that moves with no speed (a prescribed rotation)."""
    E = ca.sparsify(ca.jacobian(inst.w, m.v)[:, H])
    if E.nnz() == 0:
        return None
    return ca.mtimes(inst.C.T, E)


def field_coupling(m, inst, field, H):
    """``B_pi = d pi_dot/d v_H`` for the field entries ``field`` of the
    instance's arguments (their rates are linear in the speeds: functions of
    the coordinates), so that the hub rows get ``B_pi^T dL/dpi``: the
    generalized force of the energies' dependence on the hub's coordinates,
    ``(dq_dot/dv)^T (dpi/dq)^T dL/dpi``.  ``None`` without field entries."""
    if not field:
        return None
    val = ca.vertcat(*[inst.local.pi_value[k] for k in field])
    rate = ca.jtimes(val, ca.vertcat(m.q, m.t), ca.vertcat(m.qdot(), 1))
    return ca.jacobian(rate, m.v)[:, H]


def _columns(m, pl, Qa, Bs, a_h=None, u=None):
    """Per type, the local arguments of its instances as matrices (one column
    each), in the order of :data:`VARYING`: alpha is alpha_0 (``a_h`` None)
    or ``B a_h + alpha_0`` (``Bs``: per type, each instance's extended
    :func:`coupling`).  ``u``: the auxiliary velocity of a coupling (hub
    axes), the last three frame rates of a coupled type (its rate is
    unknown: no alpha_0)."""
    out, q, v = [], m.q, m.v
    for ty, Bt in zip(pl.types, Bs):
        cols = {k: [] for k in VARYING}
        aux = ty.equations.nw > 3
        for inst, B in zip(ty.members, Bt):
            w = ca.mtimes(inst.C.T, inst.w)
            cols["w"].append(ca.vertcat(w, ca.mtimes(inst.C.T, u)) if aux else w)
            cols["eta"].append(ca.vertcat(*[q[i] for i in inst.coords]))
            cols["eta_dot"].append(ca.vertcat(*[v[i] for i in inst.speeds]))
            cols["pi"].append(inst.local.pi_value)
            cols["q_e"].append(ca.vertcat(*[Qa[i] for i in inst.speeds]))
            alpha = ca.mtimes(inst.C.T, inst.wdot)
            alpha = ca.vertcat(alpha, ca.SX.zeros(3)) if aux else alpha
            cols["alpha"].append(alpha if a_h is None or B is None else alpha + ca.mtimes(B, a_h))
        out.append([ca.densify(ca.horzcat(*cols[k])) for k in VARYING])    # dense: no integer work in C
    # merged across the instances before anything differentiates them: their
    # copies of the hub's terms (the frame's acceleration, the gathered u)
    # then have one adjoint, not one per instance
    flat = ca.cse([c for cs in out for c in cs])
    n = len(VARYING)
    return [flat[n * j:n * j + n] for j in range(len(out))]


class Assembly:
    """The MX graphs of one structured model (module docstring): built with
    the model's symbols once, each method adds one public function."""

    def __init__(self, eq, pl, name, prefix="", common=None):
        self.eq, self.pl, self.name, self.m = eq, pl, name, eq.model
        # the Functions that several public functions call alike (named
        # prefix + name, built once: emitted once in a unit that holds both)
        self.prefix, self.common = prefix, ({} if common is None else common)
        self.Qa = self.m.generalized_forces
        self.H = pl.hub
        self.t, self.x, self.u, self.p = (ca.MX.sym(k, s.numel())
                                          for k, s in (("t", eq.t), ("x", eq.x), ("u", eq.u), ("p", eq.p)))
        self.std = [self.t, self.x, self.u, self.p]
        self.std0 = [self.t, self.x, ca.MX.zeros(eq.u.numel()), self.p]     # for the functions of (t, x, p)
        self.locals = [ty.equations for ty in pl.types]
        # a coupling (Coupling): the auxiliary velocity u = -Z/mass leads the hub
        # unknowns, (a_u, a_h), so that the hub's pivots are those of M
        cp = self.m.coupling if any(L.nw > 3 for L in self.locals) else None
        self.cp, self.na = cp, (3 if cp is not None else 0)
        self.nHe = self.na + len(self.H)
        self.u = None if cp is None else -cp.Z / cp.mass
        # the gathered arguments: u, and lambda = W Y unless W is zero
        self.gathered = None if cp is None else (
            self.u if ca.SX(cp.W).is_zero() else ca.vertcat(self.u, ca.mtimes(cp.W, cp.Y)))
        self.B = [[self._extend(coupling(self.m, inst, self.H), inst, L.nw) for inst in ty.members]
                  for ty, L in zip(pl.types, self.locals)]
        self.Bp = [[self._extendp(field_coupling(self.m, inst, L.field, self.H)) for inst in ty.members]
                   for ty, L in zip(pl.types, self.locals)]
        # per type, the union sparsity of its instances' B: the mapped functions
        # that multiply by B (lift, couple, chain) skip its structural zeros
        self.Bsp = [_union([ca.SX(L.nw, self.nHe) if B is None else ca.sparsify(B) for B in Bs])
                    for Bs, L in zip(self.B, self.locals)]
        self.fj = [j for j, L in enumerate(self.locals) if L.nf]      # the types with field entries
        self._rhs = None

    def _extend(self, B, inst, nw):
        """An instance's ``B`` over the hub unknowns ``(a_u, a_h)``: its frame
        rates ``C^T E`` and, for a coupled type, ``C^T`` on ``a_u``."""
        if not self.na and B is None:
            return None
        nH = len(self.H)
        rot = ca.SX(3, nH) if B is None else B
        rows = [ca.horzcat(ca.SX(3, self.na), rot)]
        if nw > 3:
            rows.append(ca.horzcat(inst.C.T, ca.SX(3, nH)))
        return ca.vertcat(*rows)

    def _bblock(self, j):
        """Type j's B side by side (SX, on its union pattern)."""
        return ca.horzcat(*[ca.project(ca.SX(self.Bsp[j]) if B is None else ca.sparsify(B), self.Bsp[j])
                            for B in self.B[j]])

    def _extendp(self, Bp):
        return None if Bp is None else ca.horzcat(ca.SX.zeros(Bp.size1(), self.na), Bp)

    def _hub(self, a):
        """The hub speeds' part of a vector over the hub unknowns."""
        return a[self.na:]

    # ----- SX helpers ---------------------------------------------------
    def _columns(self, a_h=None):
        return _columns(self.m, self.pl, self.Qa, self.B, a_h, self.u)

    def _sx(self, name, extra_in, outs, names_in, names_out, full=None):
        eq = self.eq
        outs = ca.cse([ca.SX(o) for o in outs])
        return ca.Function(full or f"{self.name}_{name}", [eq.t, eq.x, eq.u, eq.p] + list(extra_in), outs,
                           ["t", "x", "u", "p"] + list(names_in), list(names_out))

    def _per_type(self, j, F, suffix, full=None):
        ty = self.pl.types[j]
        ins = F.sx_in()
        return ca.Function(full or f"{self.name}_{suffix}{j}", ins, F.call(ins), F.name_in(),
                           F.name_out()).map(len(ty.members))

    def _common(self, name, make):
        """The shared Function ``prefix + name``, built by ``make(full name)`` once."""
        full = self.prefix + name
        if full not in self.common:
            self.common[full] = make(full)
        return self.common[full]

    def _eliminated(self, j, cols):
        """Type j's :meth:`Local.eliminate` over its instances at ``cols``:
        one Function for every public function of a unit (rhs, forcing)."""
        return self._call_mapped(j, self._type_fn(j), cols)

    def _type_fn(self, j):
        """The mapped :meth:`Local.eliminate` of type j (one Function in every unit)."""
        return self._common(f"type{j}", lambda full: self._per_type(j, self.locals[j].eliminate(), "", full))

    def _call_type(self, j, F, suffix, cols, *extra):
        return self._call_mapped(j, self._per_type(j, F, suffix), cols, *extra)

    def _call_mapped(self, j, F, cols, *extra):
        """The mapped per-type Function ``F`` at type j's local arguments ``cols`` (and ``extra``)."""
        n = len(self.pl.types[j].members)
        w, eta, etad, pi, qe, alpha = cols
        return F.call([w, eta, etad, ca.repmat(self.t, 1, n), pi, qe, alpha, *extra])

    def _rest(self):
        """``(M0, f0)`` (SX) of the hub unknowns from the energies outside the
        instances and the applied forces; with a coupling, ``(a_u, a_h)``:
        ``mass I`` and ``-mass_dot u`` for ``u`` (its energy
        ``mass |u|^2 / 2``), and on the hub rows the generalized force of
        ``1/2 Y^T W Y`` at the gathered ``Y`` (``W`` varies with the hub's
        coordinates)."""
        if not hasattr(self, "_M0f0"):
            r, m, cp = self.pl.rest, self.m, self.cp
            V = r["V"]
            if cp is not None:
                Ys = ca.SX.sym("Y", 3)
                V = V + 0.5 * ca.dot(Ys, ca.mtimes(cp.W, Ys))
            M0, f0 = mass_and_forcing(m, r["T"], V, r["R"], self.Qa)
            M0, f0 = ca.SX(M0[self.H, :][:, self.H]), ca.SX(f0[self.H])
            if cp is not None:
                f0 = ca.substitute(f0, Ys, cp.Y)
                mdot = ca.jacobian(cp.mass, m.t)
                M0 = ca.diagcat(cp.mass * ca.SX.eye(3), M0)
                f0 = ca.vertcat(-mdot * self.u, f0)
            self._M0f0 = (M0, f0)
        return self._M0f0

    def _lift(self, vecs):
        """``sum_k B_k^T v_k`` (SX), ``vecs[j]`` an nw x n matrix per type."""
        out = ca.SX.zeros(self.nHe)
        for j in range(len(self.pl.types)):
            fa = self._frame_axes(j)
            if fa is not None:     # E^T sum C_k v_k: the frame's E (and its derivatives) once
                out = out + ca.mtimes(fa[2].T, ca.mtimes(ca.SX(fa[1]), ca.vec(vecs[j])))
                continue
            for c, B in enumerate(self.B[j]):
                if B is not None:
                    out = out + ca.mtimes(B.T, vecs[j][:, c])
        return out

    def _liftp(self, vecs):
        """``sum_k B_pi,k^T g_k`` (SX) over the field types, ``vecs`` their
        nf x n matrices in the order of :attr:`fj`."""
        out = ca.SX.zeros(self.nHe)
        for j, g in zip(self.fj, vecs):
            for c, Bp in enumerate(self.Bp[j]):
                out = out + ca.mtimes(Bp.T, g[:, c])
        return out

    def _downp(self, a):
        """Per field type, ``B_pi,k a`` for each instance (nf x n)."""
        return [ca.horzcat(*[ca.mtimes(Bp, a) for Bp in self.Bp[j]]) for j in self.fj]

    def _field_syms(self, base):
        return [ca.SX.sym(f"{base}_{j}", self.locals[j].nf, len(self.pl.types[j].members)) for j in self.fj]

    def _hub_residual(self, ah):
        """``(R, r_w, g)``: the hub rows ``M0 a_h - f0 + sum B^T r_w - sum B_pi^T g``
        (SX) at fixed per-instance reactions ``r_w`` and field forces ``g``
        (the symbols returned): their z-derivative is the explicit part
        ``dB^T r_w - dB_pi^T g`` plus that of ``M0 a_h - f0``."""
        rw_in, gf_in = self._syms("r_w", self._nw), self._field_syms("g_field")
        M0, f0 = self._rest()
        r0 = ca.mtimes(M0, ah) - f0
        return _cse(r0 + self._lift(rw_in) - self._liftp(gf_in)), rw_in, gf_in

    def _down(self, a):
        """Per type, ``B_k a`` for each instance (nw x n; zero for prescribed frames)."""
        return [ca.horzcat(*[ca.SX.zeros(L.nw) if B is None else ca.mtimes(B, a) for B in Bs])
                for Bs, L in zip(self.B, self.locals)]

    def _nw(self, j):
        return self.locals[j].nw

    def _syms(self, base, rows, times=1):
        return [ca.SX.sym(f"{base}_{j}", rows(j), times * len(ty.members)) for j, ty in enumerate(self.pl.types)]

    def _order(self):
        """The permutation from [hub speeds, instance speeds per type] to v:
        speed v is entry ``perm[v]`` of the stacked vector."""
        return _inverse(list(self.H) + [i for ty in self.pl.types for inst in ty.members for i in inst.speeds])

    def _stack(self, hub, per_type):
        return ca.vertcat(hub, *[ca.vec(a) for a in per_type])[self._order()]

    def _stack_aux(self, hub, per_type):
        """Pivots (or their scales) in the order of the speeds, then those of
        the auxiliary velocity (``hub`` over the hub unknowns)."""
        return ca.vertcat(self._stack(self._hub(hub), per_type), hub[:self.na])

    def _direct(self):
        """Per type, its arguments that need no gathering: ``eta`` and
        ``eta_dot`` when its instances' coordinates (speeds) are one run of x
        in order (their offset), ``q_e`` when the applied forces on its speeds
        are structurally zero (None).  Cached."""
        if not hasattr(self, "_directs"):
            nq, self._directs = self.eq.q.numel(), []
            for ty in self.pl.types:
                members, out = ty.members, {}
                for k, idx in (("eta", [i for inst in members for i in inst.coords]),
                               ("eta_dot", [nq + i for inst in members for i in inst.speeds])):
                    if idx and idx == list(range(idx[0], idx[0] + len(idx))):
                        out[k] = idx[0]
                if all(ca.SX(self.Qa[i]).is_zero() for inst in members for i in inst.speeds):
                    out["q_e"] = None
                self._directs.append(out)
        return self._directs

    def _take(self, j, k, src, gathered):
        """Type j's argument ``k`` (ne x n): the next of the ``gathered``
        outputs, or, by :meth:`_direct`, zeros or a run of ``src`` (x or its
        direction)."""
        direct, ne, n = self._direct()[j], self.locals[j].ne, len(self.pl.types[j].members)
        if k not in direct:
            return next(gathered)
        off = direct[k]
        return ca.MX.zeros(ne, n) if off is None else ca.reshape(src[off:off + ne * n], ne, n)

    def _gathered(self, std):
        """MX per type its local arguments (:data:`VARYING`; alpha is
        alpha_0) at ``std`` = (t, x, u, p), and qdot: one SX function
        (``gather``) shared by the public functions of a unit (rhs, forcing,
        and at u = 0 those of the position) for what :meth:`_direct` does
        not take from x; and the values of the hub solve's terms in
        (t, x, u, p) alone (:meth:`_hub_solve`), which share the gathering's
        (the orbit, the frame's rotation)."""
        eq, T = self.eq, self.pl.types
        direct = self._direct()

        def make(name):
            outs, names = [], []
            for j, cs in enumerate(self._columns()):
                for k, c in zip(VARYING, cs):
                    if k not in direct[j]:
                        outs.append(c)
                        names.append(f"{k}_{j}")
            return self._sx("", [], outs + [eq.qdot, self._hub_solve()[1]], [], names + ["qdot", "hub_std"], name)
        res = iter(self._common("gather", make).call(std))
        cols = [[self._take(j, k, std[1], res) for k in VARYING] for j in range(len(T))]
        return cols, next(res), next(res)

    def _gathered_tangent(self, dz):
        """As :meth:`_gathered` at (t, x, u, p), with per type the tangent
        ``dl`` (rows: VARYING but alpha) in the MX direction ``dz`` of (x, u, p)
        and that of alpha_0 (``d_alpha_0``: alpha_0 is known before the hub
        solve, and its terms, the frame's acceleration, share the
        tangents of the others)."""
        eq, T = self.eq, self.pl.types
        z = ca.vertcat(eq.x, eq.u, eq.p)
        dzs = ca.SX.sym("dz", z.numel())
        direct = self._direct()
        vals, tans, names, tnames = [], [], [], []
        for j, cs in enumerate(self._columns()):
            for k, c in zip(VARYING, cs):
                if k not in direct[j]:
                    vals.append(c)
                    names.append(f"{k}_{j}")
                    tans.append(ca.densify(ca.reshape(ca.jtimes(ca.vec(c), z, dzs), c.size1(), c.size2())))
                    tnames.append(f"d{k}_{j}")
        G = self._sx("gather_t", [dzs], vals + [eq.qdot] + tans + [self._hub_solve()[1]], ["dz"],
                     names + ["qdot"] + tnames + ["hub_std"])(*self.std, dz)
        val, qdot, tan = iter(G[:len(vals)]), G[len(vals)], iter(G[len(vals) + 1:-1])
        cols, dl, dal = [], [], []
        for j in range(len(T)):
            cols.append([self._take(j, k, self.x, val) for k in VARYING])
            dl.append(ca.vertcat(*[self._take(j, k, dz, tan) for k in VARYING[:5]]))
            dal.append(self._take(j, "alpha", dz, tan))
        return cols, qdot, dl, dal, G[-1]

    # ----- the public functions' graphs -----------------------------------
    def rhs(self, dz=None):
        """MX: xdot, pivots, pivot scales, and the intermediate values the
        derivatives reuse (cached).  With ``dz`` (an MX direction of
        (x, u, p)) the per-type pass also gives the tangents of
        :attr:`Local.eliminate_tangent` (key ``tangents``)."""
        if self._rhs is not None:
            return self._rhs
        eq, m, T = self.eq, self.m, self.pl.types
        if dz is None:
            cols, qdot, hub_std = self._gathered(self.std)
        else:
            cols, qdot, dl, dal, hub_std = self._gathered_tangent(dz)
        if dz is None:
            outs = [self._eliminated(j, cols[j]) for j in range(len(T))]
        else:
            outs = [self._call_type(j, L.eliminate_tangent, "type", cols[j], dl[j])
                    for j, L in enumerate(self.locals)]
        sums = self._lifted([(o[0], o[1], o[5]) for o in outs])     # sum B^T S B, sum B^T g, diag sum B^T M_ww B
        gf = [outs[j][6] for j in self.fj]
        Hout = self._hub_solve()[0](*self.std, *sums, *gf, hub_std)
        Hout = list(Hout[:3]) + list(Hout[4:]) + [Hout[3]]
        a_h = Hout[0]
        a_e = [self._back(j, "back", outs[j][2], None, Hout[3 + j]) for j in range(len(T))]
        xdot = ca.vertcat(qdot, self._stack(self._hub(a_h), a_e))
        pivots = self._stack_aux(Hout[1], [o[3] for o in outs])
        scale = self._stack_aux(Hout[2], [ca.fabs(o[4]) for o in outs])
        self._rhs = dict(xdot=xdot, pivots=pivots, scale=scale, a_h=a_h, a_e=a_e, X=[o[2] for o in outs],
                         S_hub=Hout[-1], M_ww=[o[5] for o in outs], cols=cols, g_field=gf,
                         a_w=[Hout[3 + j] for j in range(len(T))], d_alpha_0=None if dz is None else dal,
                         tangents=[o[6 + (self.locals[j].nf > 0):] for j, o in enumerate(outs)])
        return self._rhs

    def _hub_solve(self):
        """``(F, e)``: the hub solve ``(t, x, u, p, sum S, sum g, diag, g_field,
        hub_std) -> a_h, pivots, scales, S, B a_h`` per type, and ``e`` (SX),
        the values of its terms in (t, x, u, p) alone, ``hub_std``, which the
        gathering computes (:func:`casadi.extract_parametric`; the hub's
        forcing shares the gathering's orbit and rotation: 20 % fewer
        operations in the two at the headline).  One Function in every unit."""
        def make(full):
            T, nH, eq = self.pl.types, self.nHe, self.eq
            Si, gi, di = ca.SX.sym("S_i", nH, nH), ca.SX.sym("g_i", nH), ca.SX.sym("d_i", nH)
            gf_in = self._field_syms("g_field")
            M0, f0 = self._rest()
            S = M0 + Si
            fac = linalg.ldl(S)
            a = linalg.ldl_solve(fac, f0 + gi + self._liftp(gf_in))
            diag = ca.diag(M0) + di
            piv = ca.vertcat(*fac.pivots) if nH else ca.SX(0, 1)
            outs = ca.cse([ca.SX(o) for o in [a, piv, ca.fabs(diag), S] + self._down(a)])
            outs, syms, vals = ca.extract_parametric(outs, ca.vertcat(eq.t, eq.x, eq.u, eq.p))
            e = ca.vertcat(*syms) if syms else ca.SX(0, 1)
            F = self._sx("", [Si, gi, di] + gf_in + [e], outs,
                         ["S_instances", "g_instances", "diag_instances"] + [f"g_field_{j}" for j in self.fj]
                         + ["hub_std"], ["a_h", "pivots", "scale", "S"] + [f"a_w_{j}" for j in range(len(T))], full)
            return F, (ca.vertcat(*vals) if vals else ca.SX(0, 1))
        return self._common("hub", make)

    def _b_matrices(self, std):
        """MX per type: the instances' B (nw x nHe each, side by side, on
        the type's union pattern), gathered from ``std`` = (t, x, u, p)."""
        nT = len(self.B)
        calls = self.__dict__.setdefault("_bcalls", {})      # one call per (t, x, u, p) of this graph
        if id(std) not in calls:
            calls[id(std)] = self._common("gather_B", lambda full: self._sx(
                "", [], [self._bblock(j) for j in range(nT)], [], [f"B_{j}" for j in range(nT)], full)).call(std)
        return calls[id(std)]

    def _lifted(self, per_type, std=None):
        """MX ``[sum B^T A B, sum B^T b, diag sum B^T C B]`` over all instances
        for per-type ``(A, b, C)`` (nw x nw n, nw x n, nw x nw n): one mapped
        function per type, summed over its instances (no per-instance code)."""
        nH = self.nHe
        out = [ca.MX(nH, nH), ca.MX(nH, 1), ca.MX(nH, 1)]
        if not nH:
            return out
        std = self.std if std is None else std
        for j, (A, b, C) in enumerate(per_type):
            n, nw = len(self.pl.types[j].members), self.locals[j].nw
            fa = self._frame_axes(j)
            if fa is not None:     # the sums in the frame's axes, lifted once
                SA, Sb, SC = self._common(f"frame_lift{j}", lambda full: self._frame_lift(j, full)).call(
                    [*std, A, b, C])
                out = [out[0] + SA, out[1] + Sb, out[2] + SC]
                continue
            SA, Sb, SC = self._common(f"lift{j}", lambda full: self._per_type(
                j, self._lift_type(j), "", full)).call([A, b, C, self._b_matrices(std)[j]])
            out[0] = out[0] + ca.reshape(ca.sum2(ca.reshape(SA, nH * nH, n)), nH, nH)
            out[1] = out[1] + ca.sum2(Sb)
            out[2] = out[2] + ca.sum2(SC)
        return out

    def _frame_axes(self, j):
        """``(K, k, E)`` when every instance of type j has ``B = Ch^T E`` with
        one ``E`` (its frame's rates over the hub unknowns, in the frame's
        axes) and numeric axes ``Ch = diag(C, ...)`` for which the constant
        maps ``K vec(A) = vec(sum Ch A Ch^T)``, ``k b = sum Ch b`` take fewer
        operations than the mapped lift (signed permutations, as Modi's
        +-x, +-y, +-z beams: a few additions per instance); None otherwise.
        ``sum B^T A B = E^T (sum Ch A Ch^T) E`` is then lifted once."""
        cache = self.__dict__.setdefault("_faxes", {})
        if j not in cache:
            cache[j] = self._find_frame_axes(j)
        return cache[j]

    def _find_frame_axes(self, j):
        nw, members = self.locals[j].nw, self.pl.types[j].members
        Chs, Es = [], []
        for inst, B in zip(members, self.B[j]):
            C = ca.SX(inst.C)
            if B is None or not C.is_constant():
                return None
            Ch = np.kron(np.eye(nw // 3), np.array(ca.DM(C)))
            if not np.allclose(Ch @ Ch.T, np.eye(nw), rtol=0, atol=1e-14):
                return None
            Chs.append(Ch)
            Es.append(ca.sparsify(ca.SX(ca.mtimes(ca.DM(Ch), ca.SX(B)))))       # Ch B = Ch Ch^T E = E
        E = Es[0]
        if any(Ek.sparsity() != E.sparsity() or not ca.simplify(Ek - E).is_zero() for Ek in Es[1:]):
            return None
        K = ca.sparsify(ca.DM(np.hstack([np.kron(Ch, Ch) for Ch in Chs])))
        k = ca.sparsify(ca.DM(np.hstack(Chs)))
        if 2 * (2 * K.nnz() + k.nnz()) >= len(members) * self._lift_type(j).n_instructions():
            return None
        return K, k, E

    def _frame_lift(self, j, full):
        """(t, x, u, p, A, b, C) -> E^T A' E, E^T b', diag(E^T C' E) in the hub
        unknowns for the instances' side-by-side A, b, C, with ``A' = sum Ch
        A_k Ch^T`` and the like (:meth:`_frame_axes`): the constant maps in
        straight-line code (signed copies and additions; as a sparse product
        in the MX graph they cost a tenth of the rhs)."""
        K, k, E = self._frame_axes(j)
        nw, n = self.locals[j].nw, len(self.pl.types[j].members)
        # on the patterns of the elimination's S, g and M_ww: no densifying copies
        F = self._type_fn(j)
        As, bs, Cs = (ca.SX.sym(name, F.sparsity_out(out)) for name, out in (("A", "S"), ("b", "g"), ("C", "M_ww")))
        Ak, Ck = (_symmetric(ca.reshape(ca.mtimes(K, ca.vec(a)), nw, nw)) for a in (As, Cs))
        bk = ca.mtimes(k, ca.vec(bs))
        return self._sx("", [As, bs, Cs], [ca.densify(_symmetric(ca.mtimes([E.T, Ak, E]))),
                                            ca.densify(ca.mtimes(E.T, bk)),
                                            ca.densify(ca.diag(ca.mtimes([E.T, Ck, E])))],
                        ["A", "b", "C"], ["EtAE", "Etb", "diag_EtCE"], full)

    def _lift_type(self, j):
        """(A, b, C, B) -> B^T A B, B^T b, diag(B^T C B) for one instance of type j."""
        nw = self.locals[j].nw
        As, bs, Cs, Bs = ca.SX.sym("A", nw, nw), ca.SX.sym("b", nw), ca.SX.sym("C", nw, nw), ca.SX.sym("B", self.Bsp[j])
        return ca.Function("lift", [As, bs, Cs, Bs],
                           [ca.densify(e) for e in ca.cse([_symmetric(ca.mtimes([Bs.T, _symmetric(As), Bs])),
                                                           ca.mtimes(Bs.T, bs),
                                                           ca.diag(ca.mtimes([Bs.T, _symmetric(Cs), Bs]))])],
                           ["A", "b", "C", "B"], ["BtAB", "Btb", "diag_BtCB"])

    def _back(self, j, suffix, X, Y, b):
        """Per instance ``Y - X_w b`` (``Y`` None: ``X_f``), mapped."""
        ne, nw = self.locals[j].ne, self.locals[j].nw
        Xs, bs = ca.SX.sym("X", ca.SX(self._type_fn(j).sparsity_out("X"))[:, :nw + 1].sparsity()), ca.SX.sym("b", nw)
        if Y is None:
            F = ca.Function("back", [Xs, bs], [Xs[:, nw] - ca.mtimes(Xs[:, :nw], bs)], ["X", "b"], ["a_e"])
            return self._per_type(j, F, suffix)(X, b)
        Ys = ca.SX.sym("Y", ne)
        F = ca.Function("back", [Xs, Ys, bs], [Ys - ca.mtimes(Xs[:, :nw], bs)], ["X", "Y", "b"], ["a_e"])
        return self._per_type(j, F, suffix)(X, Y, b)

    def jvp(self, dx, du, dp):
        """MX d(xdot) for the MX directions (dx, du, dp): the rhs pass with
        tangents (:meth:`rhs` with ``dz``), then per instance
        :meth:`Local.jvp_finish` and the hub solve with the same Schur
        complement."""
        eq, m, T = self.eq, self.m, self.pl.types
        dzm = ca.vertcat(dx, du, dp)
        r = self.rhs(dzm)
        z = ca.vertcat(eq.x, eq.u, eq.p)
        dz = ca.SX.sym("dz", z.numel())
        ah = ca.SX.sym("a_h", self.nHe)
        # alpha = alpha_0 + B a_h once a_h is known, and its tangent at fixed
        # a_h: alpha_0's from the gathering, that of B a_h here
        bah = self._down(ah)
        dbah = [ca.densify(ca.reshape(ca.jtimes(ca.vec(b), z, dz), b.size1(), b.size2())) for b in bah]
        ga = self._sx("gather_alpha", [ah, dz], bah + dbah, ["a_h", "dz"],
                      [f"B_a_h_{j}" for j in range(len(T))] + [f"d_B_a_h_{j}" for j in range(len(T))])
        A = ga(*self.std, r["a_h"], dzm)
        A = [cs[5] + b for cs, b in zip(r["cols"], A[:len(T)])] + \
            [d0 + db for d0, db in zip(r["d_alpha_0"], A[len(T):])]
        outs, dgf = [], []
        for j, L in enumerate(self.locals):
            Mi, Mwe, fw0, dMee, dMwe, dMww, dfe0, dfw0 = r["tangents"][j][:8]
            if L.nf:
                dgf.append(r["tangents"][j][8])
            F = self._per_type(j, L.jvp_finish(), "finish")
            outs.append(F.call([r["a_e"][j], A[j], A[len(T) + j], Mi, Mwe, r["M_ww"][j], fw0,
                                dMee, dMwe, dMww, dfe0, dfw0]))
        S_in = [ca.SX.sym("S_hub", self.nHe, self.nHe)]
        Q_in = self._syms("Q", self._nw)
        Rh, rw_in, gf_in = self._hub_residual(ah)
        dgf_in = self._field_syms("dg_field")
        rho = -ca.jtimes(Rh, z, dz) + self._lift(Q_in) + self._liftp(dgf_in)
        fac = linalg.ldl(S_in[0])
        da = linalg.ldl_solve(fac, rho)
        dq = ca.jtimes(eq.qdot, z, dz) if eq.q.numel() else ca.SX(0, 1)
        hub = self._sx("hub_jvp", [ah, dz] + S_in + Q_in + rw_in + gf_in + dgf_in, [da, dq] + self._down(da),
                       ["a_h", "dz", "S_hub"] + [f"Q_{j}" for j in range(len(T))]
                       + [f"r_w_{j}" for j in range(len(T))] + [f"g_field_{j}" for j in self.fj]
                       + [f"dg_field_{j}" for j in self.fj],
                       ["da_h", "dqdot"] + [f"b_{j}" for j in range(len(T))])
        Hout = hub(*self.std, r["a_h"], dzm, r["S_hub"], *[o[1] for o in outs], *[o[2] for o in outs],
                   *r["g_field"], *dgf)
        da_e = [self._back(j, "back_jvp", r["X"][j], outs[j][0], Hout[2 + j]) for j in range(len(T))]
        return ca.vertcat(Hout[1], self._stack(self._hub(Hout[0]), da_e))

    def vjp(self, xbar):
        """MX (x_bar, u_bar, p_bar) for the MX adjoint ``xbar``."""
        eq, m, T = self.eq, self.m, self.pl.types
        r = self.rhs()
        nq, nx, nu = eq.q.numel(), eq.nx, eq.u.numel()
        vbar = xbar[nq:]
        perm = self._order()
        inv = [0] * len(perm)
        for v, k in enumerate(perm):
            inv[k] = v
        vb = vbar[inv]                                # [hub, instances per type] order
        nH = len(self.H)
        vb_h, k0, vb_e = vb[:nH], nH, []
        for j, ty in enumerate(T):
            n, ne = len(ty.members), self.locals[j].ne
            vb_e.append(ca.reshape(vb[k0:k0 + n * ne], ne, n))
            k0 += n * ne
        Y = [self._call_type(j, L.solve(), "type_solve", r["cols"][j], vb_e[j])[0]
             for j, L in enumerate(self.locals)]
        # hub: S lambda_h = vbar_h - sum B^T X_w^T vbar_e
        s_in = [self._proj(j, r["X"][j], vb_e[j]) for j in range(len(T))]
        nHe = self.nHe
        Sh = ca.SX.sym("S_hub", nHe, nHe)
        sv_in = self._syms("s", self._nw)
        vh = ca.SX.sym("vbar_h", nH)
        fac = linalg.ldl(Sh)
        lam_h = linalg.ldl_solve(fac, ca.vertcat(ca.SX.zeros(self.na), vh) - self._lift(sv_in))
        hub = self._sx("hub_vjp_solve", [vh, Sh] + sv_in, [lam_h] + self._down(lam_h) + self._downp(lam_h),
                       ["vbar_h", "S_hub"] + [f"s_{j}" for j in range(len(T))],
                       ["lambda_h"] + [f"b_{j}" for j in range(len(T))] + [f"b_field_{j}" for j in self.fj])
        Hout = hub(*self.std, vb_h, r["S_hub"], *s_in)
        lam_g = dict(zip(self.fj, Hout[1 + len(T):]))
        lam_e = [self._back(j, "back_vjp", r["X"][j], Y[j], Hout[1 + j]) for j in range(len(T))]
        lbar, rw = [], []
        full = self._full_columns(r)
        for j, L in enumerate(self.locals):
            o = self._call_type(j, L.vjp(), "type_vjp", full[j], r["a_e"][j], lam_e[j], Hout[1 + j],
                                *([lam_g[j]] if L.nf else []))
            lbar.append(o[0])
            rw.append(o[1])
        # the reverse of the gathering and of the hub residual, at fixed a_h
        z = ca.vertcat(eq.x, eq.u, eq.p)
        ah = ca.SX.sym("a_h", nHe)
        lh = ca.SX.sym("lambda_h", nHe)
        qb = ca.SX.sym("qbar", nq)
        cols = self._columns(ah)
        sizes = [sum(c.size1() for c in cs) for cs in cols]
        lb_in = [ca.SX.sym(f"l_bar_{j}", sizes[j], len(ty.members)) for j, ty in enumerate(T)]
        Rh, rw_in, gf_in = self._hub_residual(ah)
        # one reverse sweep over the scalar whose gradient is z_bar: the hub
        # residual and the gathering share their terms (the orbit, the frame's
        # rotation), whose adjoints are then accumulated once
        phi = -ca.dot(lh, Rh)
        for j, cs in enumerate(cols):
            stacked = ca.vertcat(*cs)               # rows: the VARYING arguments, stacked per instance column
            phi = phi - ca.dot(ca.vec(stacked), ca.vec(lb_in[j]))
        if nq:
            phi = phi + ca.dot(eq.qdot, qb)
        zbar = ca.gradient(_cse(phi), z)
        out = self._sx("hub_vjp", [ah, lh, qb] + lb_in + rw_in + gf_in, [zbar[:nx], zbar[nx:nx + nu], zbar[nx + nu:]],
                       ["a_h", "lambda_h", "qbar"] + [f"l_bar_{j}" for j in range(len(T))]
                       + [f"r_w_{j}" for j in range(len(T))] + [f"g_field_{j}" for j in self.fj],
                       ["x_bar", "u_bar", "p_bar"])
        return out(*self.std, r["a_h"], Hout[0], xbar[:nq], *lbar, *rw, *r["g_field"])

    def _full_columns(self, r):
        """MX: the local arguments at the solution, alpha = alpha_0 + B a_h
        (``B a_h`` per instance from the hub solve: nothing is gathered again)."""
        return [list(cs[:5]) + [cs[5] + aw] for cs, aw in zip(r["cols"], r["a_w"])]

    def jac(self):
        """MX d(xdot)/d(x, u, p) as one dense nx x (nx + nu + np) matrix,
        assembled from the per-type local Jacobians (module docstring):
        each instance's block through its own columns, the hub's coupling of
        rank dim(a_h) through dense products.  With a coupling, the gathered
        arguments ``g = (u, lambda)`` depend on every instance's own columns:
        their rows of ``dl/dz`` are left out, and their part is the rank-6
        term ``[B^T Q; P] C_g dg/dz`` (``C_g``: the instance's axes, ``g`` in
        the hub's; ``dg/dz`` once, not per instance)."""
        eq, m, T = self.eq, self.m, self.pl.types
        r = self.rhs()
        full = self._full_columns(r)
        masks = [[k for k in range(L.sym["pi"].numel())
                  if any(ca.depends_on(inst.local.pi_value[k], ca.vertcat(eq.p, eq.x)) for inst in ty.members)]
                 for L, ty in zip(self.locals, T)]
        nls = [2 * L.nw + 3 * L.ne + len(mk) for L, mk in zip(self.locals, masks)]
        # the rows of l that hold the gathered (u, lambda), per type (empty: not coupled)
        grows = []
        for L, ty, mk in zip(self.locals, T, masks):
            gi = ty.members[0].gathered
            grows.append([] if L.nw == 3 else [3, 4, 5] + [L.nw + 2 * L.ne + mk.index(k) for k in gi if k in mk])
        jfs = [L.jac(masks[j]) for j, L in enumerate(self.locals)]
        outs = [self._call_type(j, F, "type_jac", full[j], r["a_e"][j]) for j, F in enumerate(jfs)]
        self.local_jac = [o for oj in outs for o in oj]          # the two-stage jac's middle stage (functions)
        z = ca.vertcat(eq.x, eq.u, eq.p)
        nz, nq, nH = z.numel(), eq.q.numel(), self.nHe
        own = []
        for ty in T:
            for inst in ty.members:
                own += list(inst.coords) + [nq + i for i in inst.speeds]
        shared = [k for k in range(nz) if k not in set(own)]
        ah = ca.SX.sym("a_h", nH)
        cols = self._columns(ah)
        Rh, rw_in, gf_in = self._hub_residual(ah)
        Sh = ca.SX.sym("S_hub", nH, nH)
        # the derivatives with respect to the shared columns and to the own ones apart
        # (each by its own sweep: the full dz and slices cost up to twice as much)
        z_sh, z_own = ca.vertcat(*[z[k] for k in shared]), ca.vertcat(*[z[k] for k in own])
        D_own = ca.jacobian(Rh, z_own)
        # per instance: G = dl/dz split into the shared columns and its own,
        # each on the union pattern of its type, and B (nw x nH); the chain
        # rule itself is one mapped function per type
        ls = [[ca.vertcat(*[cc[:, c] for cc in cs[:3]], *[cs[3][k, c] for k in masks[j]],
                          *[cc[:, c] for cc in cs[4:]]) for c in range(len(T[j].members))]
              for j, cs in enumerate(cols)]
        # the shared columns of every instance in one sweep: the hub's terms
        # they all hold (alpha_0, the gathered u) are differentiated once
        # per type, the constant maps D_c with dl_c/dz_sh = D_c dl_0/dz_sh when the
        # instances' rows are signed copies of the first's: its rows only, D_c in the chain
        dmaps = [_signed_copies(lj, z_sh, ah, grows[j]) for j, lj in enumerate(ls)]
        dsps = [None if dm is None else _union(dm) for dm in dmaps]
        flat = [lk for lj, dm in zip(ls, dmaps) for lk in (lj if dm is None else lj[:1])]
        ng = 0 if self.cp is None else self.gathered.numel()      # and those of the gathered (u, lambda)
        # with the hub residual's: one sweep over the terms they share
        nR = Rh.numel()
        G_all = ca.jacobian(ca.vertcat(Rh, *flat, *([self.gathered] if ng else [])), z_sh)
        D_sh, G_all = G_all[:nR, :], G_all[nR:, :]
        offs = np.cumsum([0] + [lk.numel() for lk in flat])
        gs, go, bs, chains = [], [], [], []
        k_own, k_inst = 0, 0
        for j, ty in enumerate(T):
            Gs, Go = [], []
            nl = nls[j] - self.locals[j].ne - self.locals[j].nw
            keep = [i for i in range(nl) if i not in set(grows[j])]
            sel = ca.DM(ca.Sparsity.triplet(nl, nl, keep, keep), 1.0)
            for c, inst in enumerate(ty.members):
                Go_k = ca.jacobian(ls[j][c], z_own[k_own:k_own + 2 * len(inst.speeds)])
                if grows[j]:           # the gathered rows: in the rank-6 term, shared and own columns
                    Go_k = ca.vertcat(ca.mtimes(sel, Go_k[:nl, :]), Go_k[nl:, :])
                Go.append(Go_k)
                k_own += 2 * len(inst.speeds)
                if dmaps[j] is not None and c:
                    continue
                Gs_k = G_all[int(offs[k_inst]):int(offs[k_inst + 1]), :]
                k_inst += 1
                Gs.append(ca.vertcat(ca.mtimes(sel, Gs_k[:nl, :]), Gs_k[nl:, :]) if grows[j] else Gs_k)
            ps, po = _union(Gs), _union(Go)
            gs.append(ca.horzcat(*[ca.project(g, ps) for g in Gs]))
            go.append(ca.horzcat(*[ca.project(g, po) for g in Go]))
            bs.append(self._bblock(j))
            chains.append(self._chain(j, jfs[j], ps, po, nH, grows[j], dsps[j]))
        Sinv = linalg.ldl_solve(linalg.ldl(Sh), ca.SX.eye(nH)) if nH else ca.SX(0, 0)
        # dqdot/dz transposed, its rows in the order [shared, own] of the
        # other blocks: the assembly below works on J^T (columns: cheap copies)
        dq = ca.jacobian(eq.qdot, z)[:, shared + own].T if nq else ca.SX(nz, 0)
        bps = [ca.horzcat(*self.Bp[j]) for j in self.fj]
        extra, extra_names = [], []
        if self.cp is not None:        # dg/dz_shared, dg/dz_own and each coupled instance's C^T
            extra = [ca.densify(G_all[G_all.size1() - ng:, :]), ca.densify(ca.jacobian(self.gathered, z_own))]
            extra += [ca.horzcat(*[inst.C.T for inst in ty.members]) for ty, gr in zip(T, grows) if gr]
            extra_names = ["dg_shared", "dg_own"] + [f"C_T_{j}" for j, gr in enumerate(grows) if gr]
        hub = self._sx("hub_jac", [ah] + rw_in + [Sh] + gf_in, [-D_sh, -D_own, Sinv, dq] + gs + go + bs
                       + bps + extra, ["a_h"] + [f"r_w_{j}" for j in range(len(T))] + ["S_hub"]
                       + [f"g_field_{j}" for j in self.fj],
                       ["R_shared", "R_own", "S_inv", "dqdot_T"] + [f"G_shared_{j}" for j in range(len(T))]
                       + [f"G_own_{j}" for j in range(len(T))] + [f"B_{j}" for j in range(len(T))]
                       + [f"B_field_{j}" for j in self.fj] + extra_names)
        Ho = hub(*self.std, r["a_h"], *[o[2] for o in outs], r["S_hub"], *r["g_field"])
        nT = len(T)
        k_ex = 4 + 3 * nT + len(self.fj)
        bp_out = dict(zip(self.fj, Ho[4 + 3 * nT:k_ex]))
        ct_out = dict(zip([j for j, gr in enumerate(grows) if gr], Ho[k_ex + 2:]))
        Rsh, Row, Si, dqT = (ca.densify(a) for a in Ho[:4])
        YsT, Yo, UT, Ro, UgT, Vg = [], [], [], [], [], 0
        for j in range(nT):
            n, ne = len(T[j].members), self.locals[j].ne
            field = [outs[j][3], bp_out[j]] if self.locals[j].nf else []
            cg = [ct_out[j]] if grows[j] else []
            dm = [] if dmaps[j] is None else [ca.MX(ca.horzcat(*[ca.project(D, dsps[j]) for D in dmaps[j]]))]
            res = chains[j].call([outs[j][0], outs[j][1], Ho[4 + j], Ho[4 + nT + j],
                                  Ho[4 + 2 * nT + j], r["X"][j]] + field + cg + dm)
            ysT, yo, rs, ro, uT = res[:5]
            YsT.append(ysT)                       # [Y_1^T ... Y_n^T]: the stacked rows, transposed
            UT.append(uT)
            Yo += ca.horzsplit(yo, list(range(0, 2 * ne * n + 1, 2 * ne)))
            Ro.append(ro)
            if dmaps[j] is None:
                Rsh = Rsh + ca.reshape(ca.sum2(ca.reshape(rs, nH * len(shared), n)), nH, len(shared))
            else:                                 # (sum_k B_k^T Q_k D_k) G_shared: one product per type
                nl = rs.size2() // n
                Rsh = Rsh + ca.mtimes(ca.reshape(ca.sum2(ca.reshape(rs, nH * nl, n)), nH, nl), Ho[4 + j])
            if self.cp is not None:
                if grows[j]:
                    UgT.append(res[5])
                    Vg = Vg + ca.reshape(ca.sum2(ca.reshape(res[6], nH * ng, n)), nH, ng)
                else:
                    UgT.append(ca.MX.zeros(ng, ne * n))
        Um = ca.horzcat(*UT).T
        # the columns [shared, own] side by side, and the rank-6 updates as
        # outer products (:func:`_mac_rank`)
        R = ca.horzcat(Rsh, Row + ca.horzcat(*Ro))
        Y = ca.horzcat(ca.horzcat(*YsT).T, ca.densify(ca.diagcat(*Yo)))
        if self.cp is not None:
            Dg, Ug = ca.horzcat(Ho[k_ex], Ho[k_ex + 1]), ca.horzcat(*UgT).T
            R, Y = _mac_rank(Vg, Dg, R), _mac_rank(Ug, Dg, Y)
        dah = _mac_rank(Si, R, ca.MX.zeros(R.shape))
        na = self.na
        # J^T = [dqdot^T, dv/dz^T] side by side (a vertcat of MX is three
        # transposed copies), v = [hub, instances] -> v and then, in J,
        # [shared, own] -> z: contiguous runs of columns (no index tables)
        JvT = _runs(ca.horzcat(dah[na:, :].T, _mac_rank(-Um, dah, Y).T), self._order(), 1)
        return ca.densify(_runs(ca.horzcat(dqT, JvT).T, _inverse(shared + own), 1))

    def _chain(self, j, jf, ps, po, nH, grows=(), dsp=None):
        """The mapped chain rule of type j: (P, Q, G_shared, G_own, B, X
        [, Q_field, B_field] [, C^T] [, D]) -> Y_shared^T, Y_own, B^T Q G_shared
        (with ``D``: B^T Q D), B^T Q G_own, (X_w B)^T [, (P_g C_g)^T, B^T Q_g C_g] with Y = P G
        (``ps``, ``po``: the patterns of the G blocks; with field entries
        ``B^T Q`` has ``B_pi^T dg/dl`` too; ``grows``: the columns of the
        gathered ``(u, lambda)``, ``C_g = diag(C^T, C^T)``; ``jf``: the type's
        local Jacobian function, whose output patterns P, Q and Q_field keep;
        ``dsp``: the pattern of the instances' maps ``D`` of
        :func:`_signed_copies`, when ``G_shared`` is the first instance's,
        the same for all: each instance's is ``D G_shared``, and the products
        are taken as ``(P D) G_shared``)."""
        ne, nf, nw = self.locals[j].ne, self.locals[j].nf, self.locals[j].nw
        P, Q = ca.SX.sym("P", jf.sparsity_out(0)), ca.SX.sym("Q", jf.sparsity_out(1))
        nl = P.size2()
        Gs, Go = ca.SX.sym("Gs", ps), ca.SX.sym("Go", po)
        B, X = ca.SX.sym("B", self.Bsp[j]), ca.SX.sym("X", ne, nw + 1)
        ins, names = [P, Q, Gs, Go, B, X], ["P", "Q", "G_shared", "G_own", "B", "X"]
        lifts = [(B, Q)]
        if nf:
            Qg, Bp = ca.SX.sym("Q_field", jf.sparsity_out(3)), ca.SX.sym("B_field", nf, nH)
            lifts.append((Bp, Qg))
            ins, names = ins + [Qg, Bp], names + ["Q_field", "B_field"]

        def lifted(G, D=None):     # B^T Q G (+ B_pi^T Q_field G): the narrow products first
            return sum((ca.mtimes(Bk.T, ca.mtimes(Qk if D is None else ca.mtimes(Qk, D), G)) for Bk, Qk in lifts),
                       ca.SX(nH, G.size2()))
        D = None if dsp is None else ca.SX.sym("D", dsp)
        # with signed copies the instances' B^T Q D are summed before the one
        # product with the shared G (:meth:`jac`): W_shared here, not R_shared
        outs = [ca.mtimes(P if D is None else ca.mtimes(P, D), Gs).T, ca.mtimes(P, Go),
                lifted(Gs) if D is None else lifted(ca.SX.eye(nl), D), lifted(Go), ca.mtimes(X[:, :nw], B).T]
        onames = ["Y_shared_T", "Y_own", "R_shared" if D is None else "W_shared", "R_own", "U_T"]
        if grows:
            Ct = ca.SX.sym("C_T", 3, 3)
            Cg = ca.diagcat(*[Ct] * (len(grows) // 3))
            sel = ca.DM(ca.Sparsity.triplet(nl, len(grows), list(grows), list(range(len(grows)))), 1.0)
            ins, names = ins + [Ct], names + ["C_T"]
            outs += [ca.mtimes(P[:, grows], Cg).T, lifted(ca.mtimes(sel, Cg))]
            onames += ["U_g_T", "V_g"]
        if D is not None:
            ins, names = ins + [D], names + ["D"]
        F = ca.Function("chain", ins, [ca.densify(o) for o in ca.cse(outs)], names, onames)
        return self._per_type(j, F, "chain")

    def _position_call(self, j, F):
        """A per-type Function of (w, eta, eta_dot, t, pi) over the instances."""
        T = self.pl.types
        if not hasattr(self, "_posG"):     # the rhs's gathering (one Function in the unit) at u = 0
            self._posG = self._gathered(self.std0)[0]
        w, eta, etad, pi = self._posG[j][:4]
        n = len(T[j].members)
        return self._per_type(j, F, F.name()).call([w, eta, etad, ca.repmat(self.t, 1, n), pi])

    def _square(self, hub_block, coupling, diag_blocks, inv_mass=None):
        """The dense nv x nv matrix [[hub, C], [C^T, blockdiag]] in v order;
        with a coupling the rows and columns of ``u`` lead and are
        eliminated, ``K_rr - K_ru K_ur / mass`` (``K_uu = mass I``: ``T`` is
        linear in ``u``; ``inv_mass`` = 1/mass): the mass matrix of the
        speeds (Koenig's ``-|Z|^2/2 mass``, rank 3)."""
        Mb = ca.diagcat(*[b for blocks in diag_blocks for b in blocks])
        M = ca.densify(ca.vertcat(ca.horzcat(hub_block, coupling), ca.horzcat(coupling.T, ca.densify(Mb))))
        na = self.na
        if na:
            Kc = M[:na, na:]
            M = M[na:, na:] - inv_mass * ca.mtimes(Kc.T, Kc)
        order = self._order()
        return ca.densify(_runs(_runs(ca.densify(M), order, 0), order, 1))

    def mass_matrix(self):
        """MX: M (dense, v order), its pivots and their scales (those of the rhs)."""
        T = self.pl.types
        nH, na = self.nHe, self.na
        outs = [self._position_call(j, L.mass()) for j, L in enumerate(self.locals)]
        zero = [ca.MX.zeros(L.nw, len(ty.members)) for L, ty in zip(self.locals, T)]
        Mi, _, di = self._lifted([(o[2], zero[j], o[2]) for j, o in enumerate(outs)], self.std0)
        Si = self._lifted([(o[6], zero[j], o[6]) for j, o in enumerate(outs)], self.std0)[0]
        Bm = self._b_matrices(self.std0)
        cpl = []
        for j, (L, o) in enumerate(zip(self.locals, outs)):
            Bs, Mwe = ca.SX.sym("B", self.Bsp[j]), ca.SX.sym("M_we", L.nw, L.ne)
            F = ca.Function("couple", [Bs, Mwe], [ca.densify(ca.mtimes(Bs.T, Mwe))], ["B", "M_we"], ["M_he"])
            cpl.append(self._per_type(j, F, "couple").call([Bm[j], o[1]])[0])
        M0, _ = self._rest()
        Ms, Ss, ds = ca.SX.sym("M_i", nH, nH), ca.SX.sym("S_i", nH, nH), ca.SX.sym("d_i", nH)
        fac = linalg.ldl(M0 + Ss)
        piv = ca.vertcat(*fac.pivots) if nH else ca.SX(0, 1)
        hub = self._sx("hub_mass", [Ms, Ss, ds], [M0 + Ms, piv, ca.fabs(ca.diag(M0) + ds)]
                       + ([1 / self.cp.mass] if na else []),
                       ["M_instances", "S_instances", "diag_instances"],
                       ["M_hh", "pivots", "scale"] + (["inv_mass"] if na else []))
        Ho = hub.call([*self.std0, Mi, Si, di])
        ne = [L.ne for L in self.locals]
        blocks = [ca.horzsplit(o[0], list(range(0, ne[j] * len(T[j].members) + 1, ne[j]))) for j, o in enumerate(outs)]
        M = self._square(ca.densify(Ho[0]), ca.densify(ca.horzcat(*cpl)), blocks, Ho[3] if na else None)
        pivots = self._stack_aux(Ho[1], [o[4] for o in outs])
        scale = self._stack_aux(Ho[2], [ca.fabs(o[5]) for o in outs])
        return M, pivots, scale

    def forcing(self):
        """MX: f of M v_dot = f (v order).  With a coupling the row of ``u``
        is eliminated as in :meth:`_square`, ``f_r - K_ru f_u / mass``
        (``K_uu = mass I``): per instance the rows of
        ``u`` in its mass blocks, times ``C^T f_u / mass``."""
        T = self.pl.types
        cols = self._gathered(self.std)[0]
        outs = []
        for j, L in enumerate(self.locals):    # f_e, f_w[, g_field], M_uw, M_ue: from the rhs's per-type Function
            o, k = self._eliminated(j, cols[j]), 7 if L.nf else 6
            outs.append([o[k], o[k + 1]] + ([o[6]] if L.nf else []) + [o[5][3:, :], o[k + 2][3:, :]])
        _, f0 = self._rest()
        fw_in = self._syms("f_w", self._nw)
        gf_in = self._field_syms("g_field")
        fh = f0 + self._lift(fw_in) + self._liftp(gf_in)
        na = self.na
        c = ca.vertcat(fh[:na] / self.cp.mass, ca.SX.zeros(len(self.H))) if na else None
        hub = self._sx("hub_forcing", fw_in + gf_in, [fh] + (self._down(c) if na else []),
                       [f"f_w_{j}" for j in range(len(T))] + [f"g_field_{j}" for j in self.fj],
                       ["f_h"] + ([f"d_{j}" for j in range(len(T))] if na else []))
        ho = hub.call([*self.std, *[o[1] for o in outs], *[outs[j][2] for j in self.fj]])
        if not na:
            return self._stack(ho[0], [o[0] for o in outs])
        f_e, r = [], []
        for j, (L, o) in enumerate(zip(self.locals, outs)):
            if L.nw == 3:
                f_e.append(o[0])
                r.append(ca.MX.zeros(3, len(T[j].members)))
                continue
            fe, Muw, Mue, d = ca.SX.sym("f_e", L.ne), ca.SX.sym("M_uw", 3, L.nw), ca.SX.sym("M_ue", 3, L.ne), \
                ca.SX.sym("d", L.nw)
            F = ca.Function("unshift", [fe, Muw, Mue, d], [fe - ca.mtimes(Mue.T, d[3:]), ca.mtimes(Muw.T, d[3:])],
                            ["f_e", "M_uw", "M_ue", "d"], ["f_e_speeds", "r"])
            k = 2 + (1 if L.nf else 0)
            fo = self._per_type(j, F, "unshift").call([o[0], o[k], o[k + 1], ho[1 + j]])
            f_e.append(fo[0])
            r.append(fo[1])
        r_in = self._syms("r", self._nw)
        fh_in = ca.SX.sym("f_h", self.nHe)
        hub2 = self._sx("hub_unshift", [fh_in] + r_in, [self._hub(fh_in - self._lift(r_in))],
                        ["f_h_aux"] + [f"r_{j}" for j in range(len(T))], ["f_h"])
        return self._stack(hub2.call([*self.std, ho[0], *r])[0], f_e)

    def energy(self):
        """MX: [T, V, T + V, Jacobi] and the body momentum rows ``dT/dv_H``.
        With a coupling the instances' energies hold ``u . z`` and
        ``lambda . y``: the hub adds ``mass |u|^2/2`` (their sum is then
        ``-|Z|^2/2 mass``) and ``-Y^T W Y/2``; their momenta are those of the
        true energies (``dL/du = 0`` at ``u``)."""
        T = self.pl.types
        outs = [self._position_call(j, L.energy()) for j, L in enumerate(self.locals)]
        r = self.pl.rest
        v = self.m.v
        pv0 = ca.gradient(r["T"], v)
        ins = [ca.SX.sym(f"{k}_{j}", rows(j), len(ty.members))
               for k, rows in (("T", lambda j: 1), ("V", lambda j: 1), ("pv", lambda j: 1), ("H", self._nw))
               for j, ty in enumerate(T)]
        nT = len(T)
        Tk, Vk, pvk, Hk = (ins[i * nT:(i + 1) * nT] for i in range(4))
        Tt = r["T"] + sum((ca.sum2(a) for a in Tk), ca.SX(0))
        Vt = r["V"] + sum((ca.sum2(a) for a in Vk), ca.SX(0))
        if self.cp is not None:
            cp = self.cp
            Tt = Tt + 0.5 * cp.mass * ca.dot(self.u, self.u)
            Vt = Vt - 0.5 * ca.dot(cp.Y, ca.mtimes(cp.W, cp.Y))
        pvv = ca.dot(pv0, v) + sum((ca.sum2(a) for a in pvk), ca.SX(0))
        for j, ty in enumerate(T):            # p_e . eta_dot + H . w counts H . (C^T w_0), w_0 = w - E v, too
            for c, inst in enumerate(ty.members):
                w0 = inst.w - ca.mtimes(ca.jacobian(inst.w, v), v)
                if not (ca.SX(w0).is_zero()):
                    pvv = pvv - ca.dot(Hk[j][:3, c], ca.mtimes(inst.C.T, w0))
        pH = ca.SX(pv0[self.H]) + self._hub(self._lift(Hk))
        hub = self._sx("hub_energy", ins, [ca.vertcat(Tt, Vt, Tt + Vt, pvv - (Tt - Vt)), pH],
                       [f"{k}_{j}" for k in ("T", "V", "pv", "H") for j in range(nT)], ["e", "p_h"])
        return hub.call([*self.std0, *[o[0] for o in outs], *[o[1] for o in outs], *[o[2] for o in outs],
                         *[o[3] for o in outs]])

    def momentum(self, p_h):
        """MX h_inertial = C_BN^T dT/dw of the model's single attitude (whose
        rates are hub speeds), or None when the model declares its momentum
        or has another structure (the straight-line function then stays)."""
        m = self.m
        if m.h_inertial is not None or len(m.attitudes) != 1:
            return None
        att = m.attitudes[0]
        v = m.v
        vi = {v[i].name(): i for i in range(v.numel())}
        pos = {v: k for k, v in enumerate(self.H)}
        rows = [pos.get(vi[att.w[k].name()]) for k in range(3)]
        if None in rows:
            return None
        ph = ca.SX.sym("p_h", len(self.H))
        f = self._sx("hub_momentum", [ph], [ca.mtimes(att.C_BN.T, ph[rows])], ["p_h"], ["h_inertial"])
        return f.call([*self.std0, p_h])[0]

    def _proj(self, j, X, vb):
        """Per instance ``X_w^T vbar_e`` (3 x n), mapped."""
        ne, nw = self.locals[j].ne, self.locals[j].nw
        Xs, v = ca.SX.sym("X", ne, nw + 1), ca.SX.sym("v", ne)
        F = ca.Function("proj", [Xs, v], [ca.mtimes(Xs[:, :nw].T, v)], ["X", "v"], ["s"])
        return self._per_type(j, F, "proj")(X, vb)


#: Depth to which :func:`_signed_copies` compares two expressions.
_COPY_DEPTH = 2


def _signed_copies(lj, z, ah, grows=()):
    """For the local argument vectors ``lj`` of a type's instances (linear in
    the hub accelerations ``ah``: ``alpha = alpha_0 + B a_h``), the constant
    matrices ``D_c`` with ``d l_c/dz = D_c d l_0/dz``, when every row of
    each ``l_c`` that depends on ``z`` is plus or minus a row of ``l_0``: its
    part at ``a_h = 0`` and its ``a_h`` coefficients are, as expressions,
    those of the row times the sign (rows of the gathered ``grows`` with
    rows of ``grows``).  Instances along signed-permutation axes of one frame
    with the same other arguments are such copies (Modi's six beams).  The
    two rows are then the same function, so ``D_c`` holds exactly (to
    rounding: the first instance's graph is differentiated).  None
    otherwise, or for one instance."""
    if len(lj) < 2:
        return None
    n = lj[0].numel()
    # merged first: copies built apart (each instance's frame acceleration) become one node
    base = _cse(ca.substitute(ca.vertcat(*lj), ah, ca.SX.zeros(ah.numel())))
    coef = _cse(ca.jacobian(ca.vertcat(*lj), ah))
    parts = [(base[c * n:(c + 1) * n], coef[c * n:(c + 1) * n, :]) for c in range(len(lj))]
    (b0, k0), gr = parts[0], set(grows)
    dep0 = [r for r in range(n) if ca.depends_on(lj[0][r], z)]

    def same(bc, kc, r, r2, s):
        return ca.is_equal(bc[r], s * b0[r2], _COPY_DEPTH) and all(
            ca.is_equal(kc[r, i], s * k0[r2, i], _COPY_DEPTH) for i in range(ah.numel()))
    maps = [ca.DM(ca.Sparsity.triplet(n, n, dep0, dep0), 1.0)]
    for c, (bc, kc) in enumerate(parts[1:], 1):
        rows, cols, vals = [], [], []
        for r in range(n):
            if not ca.depends_on(lj[c][r], z):
                continue
            hit = next(((r2, s) for r2 in dep0 if (r2 in gr) == (r in gr) for s in (1.0, -1.0)
                        if same(bc, kc, r, r2, s)), None)
            if hit is None:
                return None
            rows.append(r)
            cols.append(hit[0])
            vals.append(hit[1])
        maps.append(ca.DM.triplet(rows, cols, ca.DM(vals), n, n))     # values in the triplets' order
    return maps


def _symmetric(X):
    """SX ``X`` with its upper triangle the lower one's expressions: the sums
    and congruences of symmetric blocks (S, M_ww) compute each pair once."""
    return ca.tril(X) + ca.tril(X, False).T


def _mac_rank(U, D, Z):
    """MX ``Z + U D`` for a narrow ``U`` (dense m x r, r small) as ``r`` outer
    products accumulated in place: CasADi's dense product runs its inner
    loop over ``r`` with a strided ``U`` and the sum in memory, the outer
    products over the contiguous columns of ``Z`` (2-3x faster at the
    headline's 24 x 12 x 68)."""
    for k in range(U.size2()):
        Z = ca.mac(U[:, k], D[k, :], Z)
    return Z


def _union(mats):
    """The union of the sparsity patterns of same-shape matrices."""
    sp = mats[0].sparsity()
    for a in mats[1:]:
        sp = sp + a.sparsity()
    return sp


def _inverse(order):
    """``perm`` with ``perm[order[k]] = k``."""
    perm = [0] * len(order)
    for k, v in enumerate(order):
        perm[v] = k
    return perm


def _runs(J, src, axis):
    """``J`` with its rows (``axis`` 0) or columns (1) reordered, the new
    k-th taken from ``src[k]``, assembled from maximal contiguous runs."""
    pieces, k = [], 0
    while k < len(src):
        e = k + 1
        while e < len(src) and src[e] == src[e - 1] + 1:
            e += 1
        a, b = src[k], src[k] + (e - k)
        pieces.append(J[a:b, :] if axis == 0 else J[:, a:b])
        k = e
    if not pieces:
        return J
    return ca.vertcat(*pieces) if axis == 0 else ca.horzcat(*pieces)


def _forward_values(r):
    """The MX values of the forward pass :meth:`Assembly.rhs` that the jac
    and the vjp reuse, in a fixed order: the hub solve's outputs and, per
    type, the gathered arguments (those not taken from x) and the
    elimination's outputs."""
    vals = [r["a_h"], r["S_hub"], r["pivots"], r["scale"]] + list(r["g_field"])
    for j, cs in enumerate(r["cols"]):
        vals += [c for c in cs if c.is_output()] + [r["a_e"][j], r["X"][j], r["a_w"][j]]
    return vals


#: The stages of the code generator's two-stage functions (:func:`functions`,
#: ``split``): function -> the earlier stages whose outputs it takes, in order,
#: and the name of each stage's output (its input in the later stages).
STAGES = {"jac": ("forward", "jac_local"), "jac_local": ("forward",), "vjp": ("forward",)}
STAGE_OUTPUT = {"forward": "fw", "jac_local": "fl"}


def _stacked(vals):
    """The structural non-zeros of ``vals`` stacked: a dense vector, whose
    pattern CasADi's C gives in one line (a sparse one is an array of all
    its rows: 15 KB for the headline's jac_local output)."""
    return ca.vertcat(*[v.nz[:] for v in vals])


def _staged(groups, outs, std, extra, prefix, name, names_in, names_out):
    """A later stage of a public function: ``outs`` (MX of ``std`` and
    ``extra``) with the values of each earlier stage (``groups``: (its name,
    its values) in the order of :data:`STAGES`) read from one more input, their
    entries stacked, so that each stage is emitted once (:func:`functions`,
    ``split``)."""
    ins, vals, pieces = [], [], []
    for stage, vs in groups:
        s = ca.MX.sym(STAGE_OUTPUT[stage], sum(v.nnz() for v in vs))
        ins.append(s)
        k = 0
        for v in vs:           # each value on its own pattern, from its non-zeros (no copy)
            vals.append(v)
            pieces.append(ca.MX(v.sparsity(), s[k:k + v.nnz()]))
            k += v.nnz()
    # graph_substitute leaves an output that is itself a substituted value (the pivots)
    staged = [next((q for v, q in zip(vals, pieces) if ca.is_equal(o, v)), o) for o in outs]
    staged = ca.graph_substitute(staged, vals, pieces)
    return ca.Function(prefix + name, std + list(extra) + ins, staged,
                       names_in + [STAGE_OUTPUT[g] for g, _ in groups], names_out)


def functions(eq, pl, prefix, jac=True, split=None):
    """The structured rhs, jvp, vjp and (``jac``) dense jac as MX Functions
    named ``prefix + name``, with the inputs and outputs of the straight-line
    ones (:mod:`generator.core.functions`).

    ``split`` (a dict): filled with the code generator's staged form of the
    jac and the vjp, which otherwise emit the forward pass (gathering,
    per-type elimination, hub solve) again in their units: ``forward``
    ``(t, x, u, p) -> fw``, the forward values stacked; ``vjp`` with one more
    input ``fw``; ``jac_local`` ``(t, x, u, p, fw) -> fl``, the per-type local
    Jacobians (a unit of their own: the jac's units then stay small enough
    for -O2), and ``jac`` with the inputs ``fw`` and ``fl``
    (:data:`STAGES`, :func:`_staged`).  Each equals the Function of the same
    name here at the earlier stages' outputs."""
    common = {}

    def assembly(name):
        return Assembly(eq, pl, prefix + name, prefix, common)
    A = assembly("rhs")
    r = A.rhs()
    std, names = A.std, ["t", "x", "u", "p"]
    out = {"rhs": ca.Function(prefix + "rhs", std, [r["xdot"], r["pivots"], r["scale"]], names,
                              ["xdot", "pivots", "pivot_scale"])}
    J = assembly("jvp")
    d = [ca.MX.sym(k, s.numel()) for k, s in (("dx", eq.x), ("du", eq.u), ("dp", eq.p))]
    dxdot = J.jvp(*d)
    rj = J.rhs()
    out["jvp"] = ca.Function(prefix + "jvp", J.std + d, [rj["xdot"], dxdot, rj["pivots"], rj["scale"]],
                             names + ["dx", "du", "dp"], ["xdot", "dxdot", "pivots", "pivot_scale"])
    V = assembly("vjp")
    rv = V.rhs()
    xb = ca.MX.sym("xdot_bar", eq.nx)
    vouts, vnames = list(V.vjp(xb)) + [rv["pivots"], rv["scale"]], ["x_bar", "u_bar", "p_bar", "pivots", "pivot_scale"]
    out["vjp"] = ca.Function(prefix + "vjp", V.std + [xb], vouts, names + ["xdot_bar"], vnames)
    if split is not None:
        fv = _forward_values(r)
        split["forward"] = ca.Function(prefix + "forward", std, [_stacked(fv)], names, [STAGE_OUTPUT["forward"]])
        split["vjp"] = _staged([("forward", _forward_values(rv))], vouts, V.std, [xb], prefix, "vjp",
                               names + ["xdot_bar"], vnames)
    E = assembly("mass_matrix")
    M, piv, sc = E.mass_matrix()
    t3 = [E.t, E.x, E.p]
    out["mass_matrix"] = ca.Function(prefix + "mass_matrix", t3, [M, piv, sc], ["t", "x", "p"],
                                     ["M", "pivots", "pivot_scale"])
    E = assembly("forcing")
    out["forcing"] = ca.Function(prefix + "forcing", E.std, [E.forcing()], names, ["f"])
    E = assembly("energy")
    e, p_h = E.energy()
    out["energy"] = ca.Function(prefix + "energy", [E.t, E.x, E.p], [e], ["t", "x", "p"], ["e"])
    E = assembly("momentum")
    h = E.momentum(E.energy()[1])
    if h is not None:
        out["momentum"] = ca.Function(prefix + "momentum", [E.t, E.x, E.p], [h], ["t", "x", "p"], ["h_inertial"])
    if not jac:
        return out
    Jb = assembly("jac")
    rj = Jb.rhs()
    J = Jb.jac()
    nx, nu = eq.nx, eq.u.numel()
    jouts, jnames = [J[:, :nx], J[:, nx:nx + nu], J[:, nx + nu:], rj["pivots"], rj["scale"]], \
        ["dfdx", "dfdu", "dfdp", "pivots", "pivot_scale"]
    out["jac"] = ca.Function(prefix + "jac", Jb.std, jouts, names, jnames)
    if split is not None:
        fv, lv = _forward_values(rj), Jb.local_jac
        split["jac_local"] = _staged([("forward", fv)], [_stacked(lv)], Jb.std, [], prefix, "jac_local", names,
                                     [STAGE_OUTPUT["jac_local"]])
        split["jac"] = _staged([("forward", fv), ("jac_local", lv)], jouts, Jb.std, [], prefix, "jac", names, jnames)
    return out
