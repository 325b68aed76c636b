"""Samin 1975: exact linearization about steady spin and energy-momentum stability.

Works on any model written in Samin's form: one attitude with body rates
``w`` (the reference frame) and deformation coordinates ``beta`` (all other
Lagrange coordinates), no explicit time.  The mass integrals are Taylor
coefficients of the model's own energies (Samin sec. 1; docs/samin.md):

* ``J(beta) = d2T/dw2``: ``I = diag J(0)``, ``Lambda0..2`` the gradients of
  ``J12, J13, J23``, ``Lambda3`` of ``J33``, ``Pi = 1/2 d2 J33 / d beta2``
  (which contains the second-order displacement terms);
* ``h = dT/dw`` at ``w = 0``: ``zeta_alpha = dh_alpha/d beta_dot``,
  ``Phi_ij = d2 h3 / d beta_i d beta_dot_j``;
* ``M_d = d2 T / d beta_dot2`` at ``w = 0``; ``K_d``, ``F0`` from U_d = V.

All are SX expressions of the parameters, so stability margins have exact
parameter sensitivities.  From them: the angle-form matrices M, G, K of
Samin sec. 2, the testing function matrix K' and the Schur complement

    S = Pi_d - L1 L1^T/(I3 - I1) - L2 L2^T/(I3 - I2) + L3 L3^T/I3,
    Pi_d = K_d/w0^2 - Pi,

with K' > 0 <=> I3 > I1, I3 > I2, S > 0 (derived, not printed in the paper:
docs/samin.md, "Derived results").
"""
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..core.declarations import finite_number
from ..core.errors import ModelDefinitionError, OperatingPointError, UnknownNameError, UnsupportedModelError


@dataclass
class MassIntegrals:
    """Samin's coefficients as numbers (or SX in the parameters)."""
    I: np.ndarray
    Lambda: np.ndarray        # n x 4: Lambda0, Lambda1, Lambda2, Lambda3
    Pi: np.ndarray
    Z: np.ndarray             # n x 3: zeta1, zeta2, zeta3
    Phi: np.ndarray
    Md: np.ndarray
    Kd: np.ndarray
    F0: np.ndarray
    w0: float
    beta: list

    @property
    def Gamma(self):
        return self.Phi.T - self.Phi

    @property
    def Pi_d(self):
        return self.Kd / self.w0 ** 2 - self.Pi


def check_applicable(model, params=None):
    """Raise :class:`UnsupportedModelError` saying why the energy-momentum
    test does not apply to ``model``: it needs Samin's form, one body-rate
    attitude (the reference frame) in steady spin about axis 3 with w1 = w2
    = 0, no frame constraints, no explicit time, and every other coordinate
    a deformation at rest in the frame (not cyclic, zero rate)."""
    name = model.name
    n_att = len(model.attitudes)
    if n_att != 1:
        raise UnsupportedModelError(
            f"stability: the energy-momentum test (Samin 1975) needs a vehicle with one body-rate attitude "
            f"(its reference frame) spinning about axis 3; {name} has "
            f"{'no body-rate attitude' if not n_att else f'{n_att} of them'} (use linearize for its eigenvalues)")
    if model.constraints:
        raise UnsupportedModelError(f"stability: {name} has frame constraints; the mass integrals are defined "
                                    "in the attached frame (use frame=attached)")
    eq = model.equations()
    if ca.depends_on(eq.xdot, eq.t):
        raise UnsupportedModelError(f"stability: the equations of {name} depend on time explicitly (a "
                                    "prescribed motion); the energy-momentum test needs a steady spin")
    att = model.attitudes[0]
    qn = {att.q[k].name() for k in range(att.q.numel())}
    from ..core.linearize import operating_point_expr
    xt, _, rate = operating_point_expr(model, eq)
    x0 = np.array(ca.Function("x0", [eq.t, eq.p], [xt])(0.0, model.param_vector(params)), float).ravel()
    names = model.state_names
    w = [x0[names.index(att.w[k].name())] for k in range(3)]
    if w[0] != 0 or w[1] != 0:
        raise UnsupportedModelError(f"stability: {name} does not spin about its axis 3 at the operating point "
                                    f"(w1 = {w[0]:g}, w2 = {w[1]:g}); the test needs w1 = w2 = 0")
    for c, (q, v) in zip([c for c in model.coords if c.name not in qn], model.lagrange_coordinates):
        rate_v = x0[names.index(v.name())]
        if c.cyclic or rate_v != 0:
            raise UnsupportedModelError(
                f"stability: coordinate {c.name!r} of {name} is {'cyclic' if c.cyclic else 'moving'} "
                f"({v.name()} = {rate_v:g} at the operating point), not a deformation at rest in the "
                "frame; the energy-momentum test applies to deformable vehicles in steady spin")


def _split(model):
    if len(model.attitudes) != 1:
        raise ModelDefinitionError(
            f"model {model.name}: Samin's analysis needs exactly one body-rate attitude "
            "(build it with form=rate and frame=attached)")
    att = model.attitudes[0]
    qn = {att.q[k].name() for k in range(att.q.numel())}
    beta = [(q, v) for q, v in model.lagrange_coordinates if q.name() not in qn]
    if model.constraints:
        raise ModelDefinitionError(f"model {model.name}: mass integrals are defined in an attached "
                                   "frame; use frame=attached")
    return att, [b for b, _ in beta], [v for _, v in beta]


def symbolic_integrals(model):
    """Function p -> (I, Lambda, Pi, Z, Phi, Md, Kd, F0) (SX expressions)."""
    att, beta, beta_d = _split(model)
    w = att.w
    b = ca.vertcat(*beta)
    bd = ca.vertcat(*beta_d)
    T, V = model.T, model.V
    zero_w = ca.DM.zeros(3)
    J = ca.hessian(T, w)[0]
    h = ca.substitute(ca.gradient(T, w), w, zero_w)
    Trel = ca.substitute(T, w, zero_w)
    at0 = lambda e: ca.substitute(ca.substitute(e, b, ca.DM.zeros(b.numel())),  # noqa: E731
                                  bd, ca.DM.zeros(bd.numel()))
    I = at0(ca.diag(J))
    off = at0(ca.vertcat(J[0, 1], J[0, 2], J[1, 2]))
    Lam = ca.horzcat(*[at0(ca.gradient(J[i, j], b)) for i, j in ((0, 1), (0, 2), (1, 2), (2, 2))])
    Pi = at0(0.5 * ca.hessian(J[2, 2], b)[0])
    Z = ca.horzcat(*[at0(ca.jacobian(h[k], bd).T) for k in range(3)])
    Phi = at0(ca.jacobian(ca.jacobian(h[2], bd).T, b))      # Phi_ij = d2 h3 / d beta_j... transposed below
    Md = at0(ca.hessian(Trel, bd)[0])
    Kd = at0(ca.hessian(V, b)[0])
    F0 = at0(ca.gradient(V, b))
    # jacobian(jacobian(h3, bd).T, b)[j, i] = d2 h3 / d bd_j d b_i ; Phi_ij = d2 h3 / d b_i d bd_j
    outs = [I, off, Lam, Pi, Z, Phi.T, Md, Kd, F0]
    return ca.Function("samin_integrals", [model.p], outs,
                       ["p"], ["I", "offdiag", "Lambda", "Pi", "Z", "Phi", "Md", "Kd", "F0"])


def spin_rate(model, params=None):
    """w0 = the body-rate component about axis 3 at the operating point."""
    lin = model.linearize(params=params)
    att = model.attitudes[0]
    w3 = lin.x0[model.state_names.index(att.w[2].name())]
    if not abs(w3) > 0:
        raise OperatingPointError(f"model {model.name}: no steady spin about axis 3 (w3 = 0)")
    return float(w3), lin


def mass_integrals(model, params=None):
    """Numeric :class:`MassIntegrals` at the given parameters, after checking that
    the equilibrium axes are principal and the prestress condition
    1/2 w0^2 Lambda3 = F0 holds (Samin sec. 2)."""
    w0, _ = spin_rate(model, params)
    F = symbolic_integrals(model)
    out = F(p=model.param_vector(params))
    I = np.array(out["I"]).ravel()
    off = np.array(out["offdiag"]).ravel()
    if np.max(np.abs(off)) > 1e-9 * np.max(np.abs(I)) or not np.all(np.isfinite(I)):
        raise ModelDefinitionError(f"model {model.name}: the equilibrium axes are not principal "
                                   f"(products of inertia {off})")
    n = len(_split(model)[1])

    def arr(key, shape):
        return np.array(out[key], float).reshape(shape)
    mi = MassIntegrals(I, arr("Lambda", (n, 4)), arr("Pi", (n, n)), arr("Z", (n, 3)), arr("Phi", (n, n)),
                       arr("Md", (n, n)), arr("Kd", (n, n)), arr("F0", (n,)), w0, [c for c in _split(model)[1]])
    resid = 0.5 * w0 ** 2 * mi.Lambda[:, 3] - mi.F0
    scale = max([1.0] + [float(np.max(np.abs(a))) for a in (mi.F0, w0 ** 2 * mi.Lambda) if a.size])
    if resid.size and np.max(np.abs(resid)) > 1e-8 * scale:
        raise OperatingPointError(f"model {model.name}: prestress condition 1/2 w0^2 Lambda3 = F0 "
                                  f"violated, residual {resid}")
    return mi


def angle_form(mi):
    """Samin sec. 2 angle form: (M, G, K) in z = [theta; beta]."""
    I1, I2, I3 = mi.I
    w0 = mi.w0
    L1, L2, L3 = mi.Lambda[:, 1], mi.Lambda[:, 2], mi.Lambda[:, 3]
    z1, z2 = mi.Z[:, 0], mi.Z[:, 1]
    I = np.diag(mi.I)
    M = np.block([[I, mi.Z.T], [mi.Z, mi.Md]])
    Go = np.array([[0, I3 - I1 - I2, 0], [I1 + I2 - I3, 0, 0], [0, 0, 0]])
    Ga = np.column_stack([z2 - L1, -z1 - L2, -L3])
    Ko = np.diag([I3 - I2, I3 - I1, 0.0])
    Ka = np.column_stack([-L2, L1, np.zeros_like(L1)])
    G = w0 * np.block([[Go, -Ga.T], [Ga, mi.Gamma]])
    K = w0 ** 2 * np.block([[Ko, Ka.T], [Ka, mi.Pi_d]])
    return M, G, K


def kprime(mi):
    """The energy-momentum testing-function matrix K' (Samin sec. 2) in
    y = [theta1, theta2, beta, beta_dot]."""
    I1, I2, I3 = mi.I
    w0 = mi.w0
    L1, L2 = mi.Lambda[:, 1], mi.Lambda[:, 2]
    n = len(L1)
    LIL = sum(np.outer(mi.Lambda[:, k + 1], mi.Lambda[:, k + 1]) / mi.I[k] for k in range(3))
    Kp = np.zeros((2 + 2 * n, 2 + 2 * n))
    Kp[0, 0] = I3 / I2 * (I3 - I2)
    Kp[1, 1] = I3 / I1 * (I3 - I1)
    Kp[0, 2:2 + n] = Kp[2:2 + n, 0] = -I3 / I2 * L2
    Kp[1, 2:2 + n] = Kp[2:2 + n, 1] = I3 / I1 * L1
    Kp[2:2 + n, 2:2 + n] = mi.Pi_d + LIL
    Kp[2 + n:, 2 + n:] = (mi.Md - mi.Z @ np.diag(1 / mi.I) @ mi.Z.T) / w0 ** 2
    return w0 ** 2 * Kp


def schur(mi):
    """S = Pi_d - L1 L1^T/(I3-I1) - L2 L2^T/(I3-I2) + L3 L3^T/I3 (docs/samin.md, "Derived results")."""
    I1, I2, I3 = mi.I
    L1, L2, L3 = mi.Lambda[:, 1], mi.Lambda[:, 2], mi.Lambda[:, 3]
    S = mi.Pi_d.astype(float).copy()
    for L, den in ((L1, I3 - I1), (L2, I3 - I2), (L3, -I3)):
        if not np.any(L):
            continue                 # the term vanishes (also when its margin is zero)
        if den == 0:
            return None              # S undefined: an external margin is exactly zero
        S -= np.outer(L, L) / den
    return S


def symbolic_schur(model):
    """S as a CasADi Function of p (for sensitivities)."""
    F = symbolic_integrals(model)
    p = ca.SX.sym("p", model.p.numel())
    I, _, Lam, Pi, _, _, _, Kd, _ = F(p)
    att = model.attitudes[0]
    from ..core.linearize import operating_point_expr
    xs, _, _ = operating_point_expr(model, model.equations())
    xs = ca.substitute(xs, ca.vertcat(model.t, model.p), ca.vertcat(0, p))
    w0 = xs[model.state_names.index(att.w[2].name())]
    S = Kd / w0 ** 2 - Pi
    for k, den in ((1, I[2] - I[0]), (2, I[2] - I[1])):
        S = S - ca.mtimes(Lam[:, k], Lam[:, k].T) / den
    S = S + ca.mtimes(Lam[:, 3], Lam[:, 3].T) / I[2]
    return ca.Function("S", [p], [S])


def margin_sensitivity(model, params=None):
    """``(lambda_min(S), d lambda_min / dp)`` with dlambda/dp = v^T (dS/dp) v
    (v the unit eigenvector), dS/dp by automatic differentiation."""
    Sf = symbolic_schur(model)
    p = np.array(model.param_vector(params), float)
    S = np.array(Sf(p), float)
    ev, V = np.linalg.eigh(0.5 * (S + S.T))
    v = V[:, 0]
    ps = ca.SX.sym("p", len(p))
    quad = ca.mtimes([ca.DM(v).T, Sf(ps), ca.DM(v)])
    grad = np.array(ca.Function("g", [ps], [ca.gradient(quad, ps)])(p), float).ravel()
    return float(ev[0]), dict(zip(model.param_names, grad))


def critical_value(model, name, lo, hi, params=None):
    """The value of parameter ``name`` in [lo, hi] where lambda_min(S) = 0
    (det S = 0 on the stability boundary), by Brent's method."""
    from scipy.optimize import brentq
    if name not in model.param_names:
        raise UnknownNameError("parameter", name, model.param_names, model.name)
    lo = finite_number(lo, f"the lower end of the --critical interval of {name}")
    hi = finite_number(hi, f"the upper end of the --critical interval of {name}")
    if not lo < hi:
        raise OperatingPointError(f"--critical {name}: the interval needs LO < HI, got {lo:g}:{hi:g}")
    base = dict(params or {})
    model.param(name).check(lo)
    model.param(name).check(hi)

    def f(x):
        S = schur(mass_integrals(model, dict(base, **{name: x})))
        if S is None or not S.size:
            raise OperatingPointError(f"S is undefined or empty at {name} = {x:g}: no stability boundary")
        return float(np.linalg.eigvalsh(0.5 * (S + S.T))[0])
    fl, fh = f(lo), f(hi)
    if fl * fh > 0:
        raise OperatingPointError(f"lambda_min(S) has the same sign at {name} = {lo:g} and {hi:g} "
                                  f"({fl:.3g}, {fh:.3g}): no stability boundary in that interval")
    return brentq(f, lo, hi, xtol=1e-12, rtol=1e-13)


def damping_complete(model, params=None, tol=1e-9):
    """Mueller's completeness of damping: every non-structural mode of the
    undamped linearization is touched by the dissipation (v_v^H D v_v > 0).
    With incomplete damping, asymptotic stability does not follow from K' > 0."""
    lin = model.linearize(params=params)
    eq = model.equations()
    p = model.param_vector(params)
    D = np.array(ca.Function("D", [eq.x, eq.p], [ca.hessian(model.R, eq.v)[0]])(lin.x0, p), float)
    M = np.array(model.functions()["mass_matrix"](0.0, lin.x0, p)[0], float)
    nq = eq.q.numel()
    Au = lin.A.copy()
    Au[nq:, nq:] += np.linalg.solve(M, D)
    ev, V = np.linalg.eig(Au)
    an_tol = 1e-7 * max(1.0, np.max(np.abs(ev)))
    rates = lin.structural_rates
    for z, vec in zip(ev, V.T):
        if abs(z) <= an_tol or any(abs(abs(z.imag) - abs(r)) <= an_tol and abs(z.real) <= an_tol for r in rates):
            continue
        vv = vec[nq:]
        if np.linalg.norm(vv) <= 1e-9 * np.linalg.norm(vec):
            continue                 # a kinematic eigenvalue (attitude coordinates only): no mode
        if np.real(np.conj(vv) @ D @ vv) <= tol * max(1.0, np.max(np.abs(D))) * np.vdot(vec, vec).real:
            return False
    return True


def stability(model, attached=None, params=None):
    """The energy-momentum verdict (CLI ``stability``): external major-axis
    conditions with margins, S and its eigenvalues, whether K' is positive
    definite, the eigenvalue verdict of ``model`` itself (any frame),
    damping completeness and whether the two agree.  A model the test does
    not apply to raises :class:`UnsupportedModelError` with the reason
    (:func:`check_applicable`); S is None when an external margin is zero
    with a coupling through it."""
    attached = attached or model
    check_applicable(attached, params)
    mi = mass_integrals(attached, params)
    I1, I2, I3 = mi.I
    S = schur(mi)
    Sev = np.linalg.eigvalsh(0.5 * (S + S.T)) if S is not None else None
    with np.errstate(divide="ignore", invalid="ignore"):
        Kp = kprime(mi)
    if not np.all(np.isfinite(Kp)):
        raise UnsupportedModelError(f"stability: the testing function K' of {model.name} is not finite at "
                                    "these parameters (a zero inertia or spin rate)")
    kev = np.linalg.eigvalsh(0.5 * (Kp + Kp.T))
    kdef = bool(np.all(kev > 1e-10 * np.max(np.abs(kev))))
    verdict = model.linearize(params=params).analysis()["verdict"]
    complete = damping_complete(attached, params)
    if kdef:
        agree = verdict == "asymptotically_stable" if complete else verdict != "unstable"
    else:
        agree = verdict == "unstable" if complete else True
    return {
        "model": model.name,
        "external": [{"condition": "I3 > I1", "margin": float(I3 - I1)},
                     {"condition": "I3 > I2", "margin": float(I3 - I2)}],
        "S": None if S is None else S.tolist(), "S_eigenvalues": None if Sev is None else Sev.tolist(),
        "Kprime_definite": kdef, "Kprime_eigenvalues": kev.tolist(),
        "eigen_verdict": verdict, "damping_complete": complete, "agree": bool(agree),
        "I": mi.I.tolist(), "omega0": mi.w0,
    }
