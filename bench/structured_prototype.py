"""Issue 14, stage 2 de-risked: per-type functions built from the real beam
component, assembled by the block-arrow Schur elimination onto the hub.

A prototype benchmark, not the product path (docs/structured.md).  The
vehicle: a rigid hub (quaternion attitude, body rates w) with N identical
``add_beam`` beams (``modes`` per direction) whose roots and axes differ
(each radial; root and axes are the per-instance arguments).

* The *global* path is today's engine: one SX Lagrangian, ``eq.xdot``.
* The *structured* path builds one beam on a scratch model whose frame
  rates ``w``, root ``r0`` and parameters are local symbols (the same
  ``add_beam`` code), differentiates it once (M blocks, the Lagrange rows
  of its coordinates, its Euler-Poincare contribution ``-w x H_b`` to the
  hub rows), eliminates its block (``X = M_ee^-1 [M_eh, f_e]``), and
  evaluates that one Function per instance with ``map``; the hub block is
  factored last: ``S a_h = g``, then ``a_e = X_f - X_h a_h``.

Stage 3 the same way: a jvp from a per-type forward-mode Function (one
direction, against ``derivatives.jvp``) and the dense d(vdot)/d(w, eta,
eta_dot) from a per-type Jacobian Function (implicit differentiation at fixed accelerations, each
beam's block eliminated) plus the rank-3 coupling through the hub
acceleration, against the engine's ``Equations.jacobian`` (the quaternion
columns and q_dot rows, zero and trivial here, left out).

Both are compared at a random state (||new - engine||_inf relative) and
their C emitted by CasADi's code generator, compiled as bench/ctiming.py
does and timed in a C loop (bytes of the rhs unit, us per call).  Two
beams built separately give byte-identical serialized Functions: a type
is shared.  Usage: python bench/structured_prototype.py [N ...]
"""
import os
import sys

import casadi as ca
import numpy as np

import generator
from generator import Frame, Section, add_beam, add_rigid_body
from generator.core import derivatives, linalg

sys.path.insert(0, os.path.dirname(__file__))
import ctiming  # noqa: E402

MODES = 2
#: Largest N whose global (today's) dense Jacobian unit is compiled and timed:
#: it grows as n^2 and beyond ~55 states takes minutes to compile.
GLOBAL_JAC_MAX = 6
PARAMS = {"L": 10.0, "rhoA": 2.0, "EI": 400.0}
#: The hub's central inertia (kg m^2).
HUB_INERTIA = np.diag([300.0, 350.0, 400.0])


def _modal(j):
    """The coordinate names of beam j's modes: y1.., then z1.. (add_beam's order)."""
    return [f"b{j}_{d}{i}" for d in "yz" for i in range(1, MODES + 1)]


def _beam_params(m):
    return [m.parameter(k, v, "", k) for k, v in PARAMS.items()]


def _root(j, N):
    a = 2 * np.pi * j / N
    return (0.5 * np.cos(a), 0.5 * np.sin(a), 0.1 * j)


def _axes(j, N):
    """Beam j's axes C_BA: a1 radial (along the root direction), a3 = z."""
    a = 2 * np.pi * j / N
    return np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])


def global_model(N):
    m = generator.Model(f"hub_{N}_beams", "structured prototype")
    L, rhoA, EI = _beam_params(m)
    hub = add_rigid_body(m, Frame.fixed(), "hub", inertia=HUB_INERTIA, attitude="quaternion")
    for j in range(N):
        add_beam(m, hub.frame, f"b{j}", L=L, section=Section(rhoA, EI, EI), root=_root(j, N), axes=_axes(j, N),
                 modes=MODES, outputs=False)
    return m


def _beam_local(outside=False):
    """One beam from the real component on a scratch model: local symbols and
    its per-type mass blocks and forcing (module docstring).  ``outside``:
    the beam is built in its own axes (axes = identity, root and frame rates
    in beam axes, r_A = C_BA^T r0, w_A = C_BA^T w); the assembly rotates
    (docs/structured.md).  Otherwise root and axes are per-instance symbols."""
    m = generator.Model("scratch", "one beam, local symbols")
    L, rhoA, EI = _beam_params(m)
    w, r0, C = ca.SX.sym("w", 3), ca.SX.sym("r0", 3), ca.SX.sym("C_BA", 3, 3)
    b = add_beam(m, Frame(w=w), "b", L=L, section=Section(rhoA, EI, EI), root=r0, axes=None if outside else C,
                 modes=MODES, outputs=False)
    eta, etad = ca.vertcat(b.P, b.Q), ca.vertcat(b.Pd, b.Qd)
    p = ca.vertcat(L, rhoA, EI)
    if not outside:
        r0 = ca.vertcat(r0, ca.reshape(C, 9, 1))        # the per-instance placement: root and axes
    T, U = b.T, b.U
    z = ca.vertcat(w, etad)
    Mz = ca.hessian(T, z)[0]
    Mhh, Mhe, Mee = Mz[:3, :3], Mz[:3, 3:], Mz[3:, 3:]
    pe, H = ca.gradient(T, etad), ca.gradient(T, w)
    fe = ca.gradient(T - U, eta) - ca.jtimes(pe, eta, etad)                 # Lagrange rows of eta
    fh = -ca.cross(w, H) - ca.jtimes(H, eta, etad)                          # Euler-Poincare, Samin 1975 sec. 1
    return dict(w=w, eta=eta, etad=etad, r0=r0, p=p, Mhh=Mhh, Mhe=Mhe, Mee=Mee, fe=fe, fh=fh)


def beam_type(outside=False):
    """The per-type elimination Function of one beam: (S_b, g_b, X) with
    X = M_ee^-1 [M_eh, f_e] (unrolled LDL^T), S_b and g_b its Schur terms."""
    b = _beam_local(outside)
    X = linalg.ldl_solve(linalg.ldl(b["Mee"]), ca.horzcat(b["Mhe"].T, b["fe"]))
    Sb = b["Mhh"] - ca.mtimes(b["Mhe"], X[:, :3])
    gb = b["fh"] - ca.mtimes(b["Mhe"], X[:, 3])
    F = ca.Function("beam_eliminate", [b["w"], b["eta"], b["etad"], b["r0"], b["p"]], [Sb, gb, X])
    return F, b["eta"].numel()


def beam_jacobian_type(outside=False):
    """The per-type Jacobian Function of one beam (stage 3, implicit
    differentiation at fixed accelerations a_h, a_e): with the local residuals
    R_e = M_ee a_e + M_eh a_h - f_e and R_h = M_he a_e + M_hh a_h - f_h and
    z = (w, eta, eta_dot): E = -M_ee^-1 dR_e/dz, P = -dR_h/dz - M_he E (its
    Schur term), X_h = M_ee^-1 M_eh."""
    b, ah, ae, z, Re, Rh, fac, Xh = _residuals(outside)
    E = linalg.ldl_solve(fac, -ca.jacobian(Re, z))
    P = -ca.jacobian(Rh, z) - ca.mtimes(b["Mhe"], E)
    return ca.Function("beam_jacobian", [b["w"], b["eta"], b["etad"], b["r0"], b["p"], ah, ae], [P, E, Xh])


def _residuals(outside):
    """The local residuals at fixed accelerations (beam_jacobian_type) and
    the factor of M_ee: (beam, a_h, a_e, z, R_e, R_h, LDL^T of M_ee, X_h)."""
    b = _beam_local(outside)
    ne = b["eta"].numel()
    ah, ae = ca.SX.sym("ah", 3), ca.SX.sym("ae", ne)
    z = ca.vertcat(b["w"], b["eta"], b["etad"])
    Re = ca.mtimes(b["Mee"], ae) + ca.mtimes(b["Mhe"].T, ah) - b["fe"]
    Rh = ca.mtimes(b["Mhe"], ae) + ca.mtimes(b["Mhh"], ah) - b["fh"]
    fac = linalg.ldl(b["Mee"])
    return b, ah, ae, z, Re, Rh, fac, linalg.ldl_solve(fac, b["Mhe"].T)


def beam_jvp_type(outside=False):
    """The per-type jvp Function of one beam (one direction dz of its local
    z = (w, eta, eta_dot), forward mode): r_e = -dR_e/dz dz, r_h = -dR_h/dz dz;
    returns E = M_ee^-1 r_e, P = r_h - M_he E and X_h = M_ee^-1 M_eh."""
    b, ah, ae, z, Re, Rh, fac, Xh = _residuals(outside)
    dz = ca.SX.sym("dz", z.numel())
    E = linalg.ldl_solve(fac, -ca.jtimes(Re, z, dz))
    P = -ca.jtimes(Rh, z, dz) - ca.mtimes(b["Mhe"], E)
    return ca.Function("beam_jvp", [b["w"], b["eta"], b["etad"], b["r0"], b["p"], ah, ae, dz], [P, E, Xh])


def structured_jvp(N, F, FV, ne, outside=False):
    """MX d(vdot) = J dz for one direction dz = (dw, deta (ne x N), detad (ne x N))."""
    w = ca.MX.sym("w", 3)
    eta, etad = ca.MX.sym("eta", ne, N), ca.MX.sym("etad", ne, N)
    dw, deta, detad = ca.MX.sym("dw", 3), ca.MX.sym("deta", ne, N), ca.MX.sym("detad", ne, N)
    p = ca.MX.sym("p", 3)
    ah, ae, S, Cs, J = _hub_terms(F, N, w, eta, etad, p, outside)
    dz = ca.vertcat(_to_beam_axes(dw, Cs), deta, detad)
    P, E, Xh = FV.map(N)(_to_beam_axes(w, Cs), eta, etad, _placements(N, outside), ca.repmat(p, 1, N),
                         _to_beam_axes(ah, Cs), ae, dz)
    Ps, Xhs = ca.horzsplit(P, 1), ca.horzsplit(Xh, 3)
    dRh0 = ca.jtimes(ca.cross(w, ca.mtimes(J, w)), w, dw)
    Yh = ca.solve(S, -dRh0 + sum(ca.mtimes(C, Pk) for C, Pk in zip(Cs, Ps)))
    Ye = E - ca.horzcat(*[ca.mtimes(Xk, ca.mtimes(C.T, Yh)) for C, Xk in zip(Cs, Xhs)])
    return ca.Function("structured_jvp", [w, eta, etad, p, dw, deta, detad], [ca.vertcat(Yh, ca.vec(Ye))])


def _placements(N, outside=False):
    """Per-instance arguments, one column per beam: root (3) and axes C_BA
    column-major (9); with ``outside`` the root in beam axes C_BA^T r0 (3)."""
    if outside:
        return ca.DM(np.array([_axes(j, N).T @ np.array(_root(j, N)) for j in range(N)]).T)
    return ca.DM(np.array([np.concatenate([_root(j, N), _axes(j, N).ravel(order="F")]) for j in range(N)]).T)


def _rotations(N, outside):
    """C_BA of each beam (identity when the function carries its own axes)."""
    return [ca.DM(_axes(j, N)) if outside else ca.DM.eye(3) for j in range(N)]


def _to_beam_axes(v, Cs):
    """3 x N: C_k^T v for each beam k (v: MX 3-vector)."""
    return ca.horzcat(*[ca.mtimes(C.T, v) for C in Cs])


def _hub_terms(F, N, w, eta, etad, p, outside):
    """Per-beam elimination and the hub solve: (a_h, a_e (ne x N), S, Xs, Cs)."""
    J = ca.DM(HUB_INERTIA)
    Cs = _rotations(N, outside)
    Sb, gb, X = F.map(N)(_to_beam_axes(w, Cs), eta, etad, _placements(N, outside), ca.repmat(p, 1, N))
    Sbs, gbs = ca.horzsplit(Sb, 3), ca.horzsplit(gb, 1)
    S = J + sum(ca.mtimes([C, Sk, C.T]) for C, Sk in zip(Cs, Sbs))
    g = -ca.cross(w, ca.mtimes(J, w)) + sum(ca.mtimes(C, gk) for C, gk in zip(Cs, gbs))
    ah = ca.solve(S, g)
    Xs = ca.horzsplit(X, 4)                                                 # [M_ee^-1 M_eh | M_ee^-1 f_e] per beam
    ae = ca.horzcat(*[Xk[:, 3] - ca.mtimes(Xk[:, :3], ca.mtimes(C.T, ah)) for Xk, C in zip(Xs, Cs)])
    return ah, ae, S, Cs, J


def structured_rhs(N, F, ne, outside=False):
    """MX rhs of the hub + N beams: vdot = [w_dot; eta_dot_dot per beam]."""
    w = ca.MX.sym("w", 3)
    eta, etad = ca.MX.sym("eta", ne, N), ca.MX.sym("etad", ne, N)
    p = ca.MX.sym("p", 3)
    ah, ae, _, _, _ = _hub_terms(F, N, w, eta, etad, p, outside)
    return ca.Function("structured_rhs", [w, eta, etad, p], [ca.vertcat(ah, ca.vec(ae))])


def structured_jacobian(N, F, FJ, ne, outside=False):
    """MX dense d(vdot)/d(w, eta_1, eta_dot_1, ..., eta_N, eta_dot_N): the
    per-instance Jacobians plus the rank-3 coupling through the hub
    acceleration (docs/structured.md, stage 3), never AD of the mapped graph.
    With ``outside`` the beam functions work in beam axes and the w columns
    and hub rows are rotated here (d/dw = d/dw_A C^T, hub rows C .)."""
    w = ca.MX.sym("w", 3)
    eta, etad = ca.MX.sym("eta", ne, N), ca.MX.sym("etad", ne, N)
    p = ca.MX.sym("p", 3)
    ah, ae, S, Cs, J = _hub_terms(F, N, w, eta, etad, p, outside)
    P, E, Xh = FJ.map(N)(_to_beam_axes(w, Cs), eta, etad, _placements(N, outside), ca.repmat(p, 1, N),
                         _to_beam_axes(ah, Cs), ae)
    nz = 3 + 2 * ne
    Ps, Es, Xhs = ca.horzsplit(P, nz), ca.horzsplit(E, nz), ca.horzsplit(Xh, 3)
    Ps = [ca.horzcat(ca.mtimes([C, Pk[:, :3], C.T]), ca.mtimes(C, Pk[:, 3:])) for C, Pk in zip(Cs, Ps)]
    Es = [ca.horzcat(ca.mtimes(Ek[:, :3], C.T), Ek[:, 3:]) for C, Ek in zip(Cs, Es)]
    Xhs = [ca.mtimes(Xk, C.T) for C, Xk in zip(Cs, Xhs)]
    dRh0 = ca.jacobian(ca.cross(w, ca.mtimes(J, w)), w)                    # the hub's own Euler rows
    rhs_h = ca.horzcat(-dRh0 + sum(Pk[:, :3] for Pk in Ps), *[Pk[:, 3:] for Pk in Ps])
    Yh = ca.solve(S, rhs_h)
    rows = [Yh]
    for j in range(N):
        own = [Es[j][:, :3]] + [Es[j][:, 3:] if k == j else ca.MX(ne, 2 * ne) for k in range(N)]
        rows.append(ca.horzcat(*own) - ca.mtimes(Xhs[j], Yh))
    return ca.Function("structured_jac", [w, eta, etad, p], [ca.vertcat(*rows)])


def compare(N, seed=3, timed=True, outside=False):
    """``{"err", "shared", ...}`` for hub + N beams; with ``timed`` also the C
    unit sizes, ns per call and compile time of both rhs.  ``outside``: the
    beam functions in beam axes, rotated by the assembly."""
    m = global_model(N)
    eq = m.equations()
    F, ne = beam_type(outside)
    G = structured_rhs(N, F, ne, outside)
    rng = np.random.default_rng(seed)
    x = 0.05 * rng.standard_normal(eq.nx)
    nq = eq.q.numel()
    x[:4] = [1.0, 0, 0, 0] + 0.01 * rng.standard_normal(4)
    x[:4] /= np.linalg.norm(x[:4])
    pval = np.array(m.param_vector(), float)
    fg = ca.Function("g", [eq.x, eq.p], [eq.vdot])
    vd = np.array(fg(x, pval)).ravel()
    names = [s.name for s in m.coords]
    speeds = [s.name for s in m.speeds]
    v = x[nq:]
    w = v[:3]
    idx = {n: k for k, n in enumerate(names)}
    sidx = {n: k for k, n in enumerate(speeds)}
    eta = np.array([[x[idx[n]] for n in _modal(j)] for j in range(N)]).T
    etad = np.array([[v[sidx[n + "_dot"]] for n in _modal(j)] for j in range(N)]).T
    ps = np.array([PARAMS[k] for k in ("L", "rhoA", "EI")])
    vs = np.array(G(w, eta, etad, ps)).ravel()
    order = [sidx[f"hub_w{k}"] for k in (1, 2, 3)] + [sidx[n + "_dot"] for j in range(N) for n in _modal(j)]
    err = np.max(np.abs(vs - vd[order])) / max(1.0, np.max(np.abs(vd)))
    same = beam_type(outside)[0].serialize() == F.serialize()
    GJ = structured_jacobian(N, F, beam_jacobian_type(outside), ne, outside)
    cols = [nq + sidx[f"hub_w{k}"] for k in (1, 2, 3)]
    for j in range(N):
        cols += [idx[n] for n in _modal(j)] + [nq + sidx[n + "_dot"] for n in _modal(j)]
    rows = [nq + k for k in order]
    fjac = ca.Function("global_jac", [eq.x, eq.p], [eq.jacobian(eq.x)])
    Jg = np.array(fjac(x, pval))[np.ix_(rows, cols)]
    Js = np.array(GJ(w, eta, etad, ps))
    jerr = np.max(np.abs(Js - Jg)) / max(1.0, np.max(np.abs(Jg)))
    GV = structured_jvp(N, F, beam_jvp_type(outside), ne, outside)
    seed = rng.standard_normal(len(cols))
    dxg = np.zeros(eq.nx)
    dxg[cols] = seed
    dx_s, u0 = ca.SX.sym("dx", eq.nx), ca.SX.zeros(eq.u.numel())
    fjvp = ca.Function("global_jvp", [eq.x, eq.p, dx_s],
                       [derivatives.jvp(eq, dx_s, u0, ca.SX.zeros(eq.p.numel()))[nq:]])
    vg = np.array(fjvp(x, pval, dxg)).ravel()[order]
    nb = 2 * ne
    dw = seed[:3]
    blocks = seed[3:].reshape(N, nb)
    deta, detad = blocks[:, :ne].T, blocks[:, ne:].T
    vsj = np.array(GV(w, eta, etad, ps, dw, deta, detad)).ravel()
    verr = np.max(np.abs(vsj - vg)) / max(1.0, np.max(np.abs(vg)))
    if not timed:
        return {"N": N, "states": eq.nx, "err": err, "jerr": jerr, "verr": verr, "shared": same}
    funs = {"structured": G, "global": ca.Function("global_rhs", [eq.x, eq.p], [eq.vdot]), "structured_jac": GJ,
            "structured_jvp": GV, "global_jvp": fjvp}
    vals = {"structured": [w, eta, etad, ps], "global": [x, pval], "structured_jac": [w, eta, etad, ps],
            "structured_jvp": [w, eta, etad, ps, dw, deta, detad], "global_jvp": [x, pval, dxg]}
    if N <= GLOBAL_JAC_MAX:
        funs["global_jac"], vals["global_jac"] = fjac, [x, pval]
    ns, sizes, t_cc = ctiming.time_casadi_functions(funs, vals)
    return {"N": N, "states": eq.nx, "err": err, "jerr": jerr, "verr": verr, "shared": same, "sizes": sizes,
            "ns": ns, "t_cc": t_cc}

if __name__ == "__main__":
    Ns = [int(a) for a in sys.argv[1:]] or [2, 6, 12, 24]
    print("| N beams | states | axes | vdot, d(vdot)/dx, jvp vs engine (max rel.) | one shared type "
          "| rhs C structured: KB, us | rhs C today: KB, us | jvp C structured: KB, us, / rhs "
          "| jvp C today: KB, us, / rhs | jac C structured: KB, us | jac C today: KB, us |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for N in Ns:
        for outside in (False, True):
            r = compare(N, outside=outside)
            kb, us = r["sizes"], r["ns"]

            def cell(k, base=None):
                if k not in us:
                    return "(not built)"
                out = f"{kb[k] / 1024:.0f}, {us[k] / 1e3:.2f}"
                return out + (f", {us[k] / us[base]:.1f}x" if base else "")
            print(f"| {r['N']} | {r['states']} | {'rotated outside' if outside else 'argument'} "
                  f"| {r['err']:.1e}, {r['jerr']:.1e}, {r['verr']:.1e} | {r['shared']} | {cell('structured')} "
                  f"| {cell('global')} | {cell('structured_jvp', 'structured')} | {cell('global_jvp', 'global')} "
                  f"| {cell('structured_jac')} | {cell('global_jac')} |", flush=True)
