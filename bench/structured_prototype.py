"""Issue 14, stage 2 de-risked: per-type functions built from the real beam
component, assembled by the block-arrow Schur elimination onto the hub.

A prototype benchmark, not the product path (docs/structured.md).  The
vehicle: a rigid hub (quaternion attitude, body rates w) with N identical
``add_beam`` beams (``modes`` per direction) whose roots differ.

* The *global* path is today's engine: one SX Lagrangian, ``eq.xdot``.
* The *structured* path builds one beam on a scratch model whose frame
  rates ``w``, root ``r0`` and parameters are local symbols (the same
  ``add_beam`` code), differentiates it once (M blocks, the Lagrange rows
  of its coordinates, its Euler-Poincare contribution ``-w x H_b`` to the
  hub rows), eliminates its block (``X = M_ee^-1 [M_eh, f_e]``), and
  evaluates that one Function per instance with ``map``; the hub block is
  factored last: ``S a_h = g``, then ``a_e = X_f - X_h a_h``.

Both are compared at a random state (||vdot_s - vdot_g||_inf relative) and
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
from generator.core import linalg

sys.path.insert(0, os.path.dirname(__file__))
import ctiming  # noqa: E402

MODES = 2
PARAMS = {"L": 10.0, "rhoA": 2.0, "EI": 400.0}


def _beam_params(m):
    return [m.parameter(k, v, "", k) for k, v in PARAMS.items()]


def _root(j, N):
    a = 2 * np.pi * j / N
    return (0.5 * np.cos(a), 0.5 * np.sin(a), 0.1 * j)


def global_model(N):
    m = generator.Model(f"hub_{N}_beams", "structured prototype")
    L, rhoA, EI = _beam_params(m)
    hub = add_rigid_body(m, Frame.fixed(), "hub", inertia=np.diag([300.0, 350.0, 400.0]), attitude="quaternion")
    for j in range(N):
        add_beam(m, hub.frame, f"b{j}", L=L, section=Section(rhoA, EI, EI), root=_root(j, N), modes=MODES,
                 outputs=False)
    return m


def beam_type():
    """The per-type Function of one beam, from the real component on a scratch model."""
    m = generator.Model("scratch", "one beam, local symbols")
    L, rhoA, EI = _beam_params(m)
    w, r0 = ca.SX.sym("w", 3), ca.SX.sym("r0", 3)
    b = add_beam(m, Frame(w=w), "b", L=L, section=Section(rhoA, EI, EI), root=r0, modes=MODES, outputs=False)
    eta, etad = ca.vertcat(b.P, b.Q), ca.vertcat(b.Pd, b.Qd)
    p = ca.vertcat(L, rhoA, EI)
    T, U = b.T, b.U
    z = ca.vertcat(w, etad)
    Mz = ca.hessian(T, z)[0]
    Mhh, Mhe, Mee = Mz[:3, :3], Mz[:3, 3:], Mz[3:, 3:]
    pe, H = ca.gradient(T, etad), ca.gradient(T, w)
    fe = ca.gradient(T - U, eta) - ca.jtimes(pe, eta, etad)                 # Lagrange rows of eta
    fh = -ca.cross(w, H) - ca.jtimes(H, eta, etad)                          # Euler-Poincare, Samin 1975 sec. 1
    X = linalg.ldl_solve(linalg.ldl(Mee), ca.horzcat(Mhe.T, fe))            # M_ee^-1 [M_eh, f_e], unrolled LDL^T
    Sb = Mhh - ca.mtimes(Mhe, X[:, :3])
    gb = fh - ca.mtimes(Mhe, X[:, 3])
    F = ca.Function("beam_eliminate", [w, eta, etad, r0, p], [Sb, gb, X])
    return F, eta.numel()


def structured_rhs(N, F, ne):
    """MX rhs of the hub + N beams: vdot = [w_dot; eta_dot_dot per beam]."""
    J = ca.DM(np.diag([300.0, 350.0, 400.0]))
    w = ca.MX.sym("w", 3)
    eta, etad = ca.MX.sym("eta", ne, N), ca.MX.sym("etad", ne, N)
    roots = ca.DM(np.array([_root(j, N) for j in range(N)]).T)
    p = ca.MX.sym("p", 3)
    Fm = F.map(N)
    Sb, gb, X = Fm(ca.repmat(w, 1, N), eta, etad, roots, ca.repmat(p, 1, N))
    S = J + sum(ca.horzsplit(Sb, 3))
    g = -ca.cross(w, ca.mtimes(J, w)) + ca.sum2(gb)
    ah = ca.solve(S, g)
    Xs = ca.horzsplit(X, 4)                                                 # [M_ee^-1 M_eh | M_ee^-1 f_e] per beam
    ae = [Xk[:, 3] - ca.mtimes(Xk[:, :3], ah) for Xk in Xs]
    return ca.Function("structured_rhs", [w, eta, etad, p], [ca.vertcat(ah, *ae)])


def compare(N, seed=3, timed=True):
    """``{"err", "shared", ...}`` for hub + N beams; with ``timed`` also the C
    unit sizes, ns per call and compile time of both rhs."""
    m = global_model(N)
    eq = m.equations()
    F, ne = beam_type()
    G = structured_rhs(N, F, ne)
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
    eta = np.array([[x[idx[f"b{j}_{d}{i}"]] for d in "yz" for i in range(1, MODES + 1)] for j in range(N)]).T
    etad = np.array([[v[sidx[f"b{j}_{d}{i}_dot"]] for d in "yz" for i in range(1, MODES + 1)] for j in range(N)]).T
    ps = np.array([PARAMS[k] for k in ("L", "rhoA", "EI")])
    vs = np.array(G(w, eta, etad, ps)).ravel()
    order = [sidx[f"hub_w{k}"] for k in (1, 2, 3)] + [sidx[f"b{j}_{d}{i}_dot"] for j in range(N)
                                                     for d in "yz" for i in range(1, MODES + 1)]
    err = np.max(np.abs(vs - vd[order])) / max(1.0, np.max(np.abs(vd)))
    same = beam_type()[0].serialize() == F.serialize()
    if not timed:
        return {"N": N, "states": eq.nx, "err": err, "shared": same}
    fglob = ca.Function("global_rhs", [eq.x, eq.p], [eq.vdot])
    ns, sizes, t_cc = ctiming.time_casadi_functions(
        {"structured": G, "global": fglob}, {"structured": [w, eta, etad, ps], "global": [x, pval]})
    return {"N": N, "states": eq.nx, "err": err, "shared": same, "sizes": sizes, "ns": ns, "t_cc": t_cc}

if __name__ == "__main__":
    Ns = [int(a) for a in sys.argv[1:]] or [2, 6, 12]
    print("| N beams | states | max rel. difference of vdot | one shared type | rhs C structured: KB, us "
          "| rhs C global: KB, us |")
    print("|---|---|---|---|---|---|")
    for N in Ns:
        r = compare(N)
        kb, us = r["sizes"], r["ns"]
        print(f"| {r['N']} | {r['states']} | {r['err']:.1e} | {r['shared']} | {kb['structured'] / 1024:.0f}, "
              f"{us['structured'] / 1e3:.2f} | {kb['global'] / 1024:.0f}, {us['global'] / 1e3:.2f} |", flush=True)
