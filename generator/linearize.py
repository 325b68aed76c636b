"""Exact first-order linearization about an operating point, and its analysis.

The operating point is declared by the model (``Model.set_operating_point``)
as expressions of the parameters at t = 0: an equilibrium, or a steady motion
in which cyclic coordinates advance at constant rate, ``x0(t) = x0 + t*xdot0``
(cyclic rows only).  State-space matrices come from the implicit Jacobian of
the ODE (:meth:`Equations.jacobian`); for models whose speeds are all
Lagrange rates the second-order form ``M dq'' + C dq' + K dq = F du`` is
also returned, with ``C = D + G`` (symmetric damping, skew gyroscopic) and
``K = Ks + Kc`` (symmetric, circulatory).
"""
from dataclasses import dataclass, field
import math

import casadi as ca
import numpy as np

from .errors import ConstraintError, OperatingPointError, SingularMassMatrixError, UnknownNameError

#: Relative tolerance under which an eigenvalue counts as structural (0 or
#: +-i*rate for a declared kinematic rate) and under which a real part counts
#: as zero: STRUCTURAL_TOL * max(1, spectral radius).
STRUCTURAL_TOL = 1e-7
#: Pivot threshold of the LDL^T of M, relative to max |diag M|.
PIVOT_TOL = 1e-12

VERDICTS = ("asymptotically_stable", "marginal", "unstable")


def _fun(name, ins, outs):
    return ca.Function(name, ins, outs)


def operating_point_expr(model, eq):
    """``(x0(t, p), u0(p), rate(p))`` as SX: the declared point with cyclic
    coordinates advanced at their steady rates."""
    op = model.operating_point
    if op is None:
        x0, u0, kind = {}, {}, "equilibrium"
    else:
        x0, u0 = op.x, op.u
    names, inames = model.state_names, model.input_names
    for k in x0:
        if k not in names:
            raise UnknownNameError("state", k, names, f"the operating point of {model.name}")
    for k in u0:
        if k not in inames:
            raise UnknownNameError("input", k, inames, f"the operating point of {model.name}")
    xs = ca.vertcat(*[ca.SX(x0.get(n, 0.0)) for n in names])
    us = ca.vertcat(*[ca.SX(u0.get(n, 0.0)) for n in inames]) if inames else ca.SX(0, 1)
    nq = eq.q.numel()
    qd0 = ca.substitute(eq.qdot, eq.x, xs) if nq else ca.SX(0, 1)
    cyc = ca.vertcat(*[(1.0 if c.cyclic else 0.0) for c in model.coords] + [0.0] * eq.v.numel())
    rate = ca.vertcat(qd0, ca.SX.zeros(eq.v.numel())) * cyc
    return xs + eq.t * rate, us, rate


@dataclass
class Linearization:
    model: str
    states: list
    inputs: list
    params: dict
    t: float
    x0: np.ndarray
    u0: np.ndarray
    A: np.ndarray
    B: np.ndarray
    M: np.ndarray = None
    C: np.ndarray = None
    K: np.ndarray = None
    F: np.ndarray = None
    time_varying: bool = False
    structural_rates: list = field(default_factory=list)
    tangent: np.ndarray = None    # constrained models: orthonormal basis of the constraint tangent space

    @property
    def A_reduced(self):
        """A restricted to the tangent space of the constraints (the physical
        dynamics: the finite eigenvalues of the DAE); A itself otherwise."""
        if self.tangent is None:
            return self.A
        N = self.tangent
        return N.T @ self.A @ N

    @property
    def eigenvalues(self):
        Ar = self.A_reduced
        ev = np.linalg.eigvals(Ar) if Ar.size else np.zeros(0, complex)
        return np.array(sorted(ev, key=lambda z: (round(z.real, 12), round(z.imag, 12))))

    def analysis(self):
        return analyse(self.eigenvalues, self.structural_rates)

    def damping_split(self):
        """``(D, G, Ks, Kc)`` of the second-order form, or None."""
        if self.C is None:
            return None
        return (0.5 * (self.C + self.C.T), 0.5 * (self.C - self.C.T),
                0.5 * (self.K + self.K.T), 0.5 * (self.K - self.K.T))

    def to_dict(self):
        """The documented JSON object of ``python -m generator linearize``."""
        def mat(a):
            return None if a is None else [[_num(v) for v in row] for row in np.atleast_2d(a)]
        an = self.analysis()
        d = {
            "model": self.model, "states": self.states, "inputs": self.inputs,
            "params": {k: _num(v) for k, v in self.params.items()},
            "operating_point": {"x": dict(zip(self.states, map(_num, self.x0))),
                                "u": dict(zip(self.inputs, map(_num, self.u0)))},
            "A": mat(self.A), "B": [[_num(v) for v in row] for row in self.B] if self.B.size
            else [[] for _ in self.states],
            "M": mat(self.M), "C": mat(self.C), "K": mat(self.K),
            "F": None if self.F is None else [[_num(v) for v in row] for row in self.F],
            "eigenvalues": [[_num(z.real), _num(z.imag)] for z in self.eigenvalues],
            "time_varying": self.time_varying, "t": self.t,
            "verdict": an["verdict"], "structural": an["structural"],
            "modes": an["modes"], "tolerance": an["tolerance"],
        }
        return d


def _num(v):
    v = float(v) + 0.0   # no -0.0 in the JSON
    return v if math.isfinite(v) else None


def analyse(ev, structural_rates=()):
    """Classify eigenvalues: structural ones (0, and +-i*rate for each declared
    kinematic rate), oscillatory modes (frequency, damping ratio) and a verdict
    among :data:`VERDICTS`."""
    ev = np.asarray(ev, complex)
    scale = max(1.0, float(np.max(np.abs(ev)))) if ev.size else 1.0
    tol = STRUCTURAL_TOL * scale
    structural = np.zeros(ev.size, bool)
    for k, z in enumerate(ev):
        if abs(z) <= tol:
            structural[k] = True
        for r in structural_rates:
            if r != 0 and abs(z.real) <= tol and abs(abs(z.imag) - abs(r)) <= tol:
                structural[k] = True
    phys = ev[~structural]
    if np.any(phys.real > tol):
        verdict = "unstable"
    elif np.all(phys.real < -tol):
        verdict = "asymptotically_stable"
    else:
        verdict = "marginal"
    modes = []
    for z in phys:
        if z.imag > tol:
            wn = abs(z)
            modes.append({"frequency_rad_s": wn, "frequency_hz": wn / (2 * math.pi),
                          "damped_rad_s": z.imag, "damping_ratio": -z.real / wn})
    return {"verdict": verdict, "tolerance": tol,
            "structural": [[float(z.real), float(z.imag)] for z in ev[structural]],
            "modes": sorted(modes, key=lambda d: d["frequency_rad_s"])}


def linearize(model, params=None, t=0.0, inputs=None, check=True, eq=None):
    """Linearize ``model`` about its operating point at time ``t``.

    ``params``: name -> value overrides; ``inputs``: overrides of the nominal
    inputs.  Raises :class:`OperatingPointError` if the point is not an
    equilibrium / steady motion (residual reported), and
    :class:`SingularMassMatrixError` if M is singular there.
    """
    eq = eq or model.equations()
    pv = model.resolve_params(params)
    p = np.array([pv[n] for n in model.param_names], float)
    xt, u0s, _ = operating_point_expr(model, eq)
    fop = _fun("op", [eq.t, eq.p], [xt, u0s])
    x0, u0 = (np.array(a, float).ravel() for a in fop(t, p))
    if inputs:
        for k, val in inputs.items():
            if k not in model.input_names:
                raise UnknownNameError("input", k, model.input_names, model.name)
            u0[model.input_names.index(k)] = float(val)
    F = model.functions()
    check_mass_matrix(model, F, t, x0, p)
    xdot = np.array(F["ode"](t, x0, u0, p)[0], float).ravel()
    if check and model.operating_point is not None and model.operating_point.kind != "nominal":
        check_steady(model, eq, xdot, x0)
        check_constraints(model, eq, t, x0, p)
    dfdx, dfdu, _ = F["jac"](t, x0, u0, p)
    A, B = np.array(dfdx, float), np.array(dfdu, float).reshape(len(x0), -1)
    pv = dict(pv, **{s.name: s.value for s in model.structurals})
    lin = Linearization(model.name, model.state_names, model.input_names, pv, float(t), x0, u0, A, B,
                        time_varying=is_time_varying(model, eq) and _varies(model, eq, p),
                        structural_rates=[float(ca.Function("r", [eq.p], [r])(p))
                                          for r in model.structural_rates])
    if model.angle_form and eq.nc == 0 and eq.q.numel() == eq.v.numel():
        lin.M, lin.C, lin.K, lin.F = second_order(eq, t, x0, u0, p, xdot)
    if eq.nc:
        lin.tangent = tangent_basis(eq, t, x0, p)
    return lin


def tangent_basis(eq, t, x0, p):
    """Orthonormal basis of {dx : dg/dx dx = 0 (holonomic rows), da/dx dx = 0
    (velocity-level rows)} at x0: the directions the constrained ODE keeps."""
    rows = ca.vertcat(ca.jacobian(eq.chol, eq.x), ca.jacobian(eq.cvel, eq.x))
    Cx = np.array(ca.Function("cx", [eq.t, eq.x, eq.p], [rows])(t, x0, p), float)
    import scipy.linalg as sl
    return sl.null_space(Cx, rcond=1e-10)


def check_constraints(model, eq, t, x0, p):
    """The operating point must satisfy the constraints (position and
    velocity level): raise :class:`OperatingPointError` naming the worst row."""
    if not eq.nc:
        return
    f = ca.Function("c", [eq.t, eq.x, eq.p], [eq.cpos, eq.cvel])
    res = np.concatenate([np.array(a, float).ravel() for a in f(t, x0, p)])
    rows = [c.name for c in model.constraints for _ in range(c.expr.numel())]
    rows = rows + rows
    tol = 1e-8 * (1.0 + float(np.dot(x0, x0)))
    k = int(np.argmax(np.abs(res)))
    if not abs(res[k]) <= tol:
        raise OperatingPointError(
            f"the operating point of {model.name} violates constraint {rows[k]!r}: residual "
            f"{res[k]:.3g} (tolerance {tol:.1e}); fix the declared point or the constraint")


def symbolic(model, eq=None):
    """The linearization as a CasADi Function of ``(t, p)`` (exportable):
    outputs ``x0, u0, A, B`` and, for models whose speeds are all Lagrange
    rates, ``M, C, K, F`` (empty otherwise).  Built by substituting the
    operating point ``x0(t, p)``, ``u0(p)`` into the implicit Jacobian."""
    eq = eq or model.equations()
    xt, u0s, _ = operating_point_expr(model, eq)
    outs = [xt, u0s, eq.jacobian(eq.x), eq.jacobian(eq.u)]
    names = ["x0", "u0", "A", "B"]
    if model.angle_form and eq.nc == 0 and eq.q.numel() == eq.v.numel():
        R1 = ca.substitute(eq.R1, eq.y_sym, ca.SX.zeros(eq.y_sym.numel()))
        outs += [eq.M, ca.jacobian(R1, eq.v), ca.jacobian(R1, eq.q), -ca.jacobian(R1, eq.u)]
        names += ["M", "C", "K", "F"]
    a0 = eq.vdot
    outs = ca.substitute(outs, [eq.a_sym], [a0])
    outs = ca.substitute(outs, [eq.x, eq.u], [xt, u0s])
    return ca.Function("linearization", [eq.t, eq.p], outs, ["t", "p"], names)


def check_mass_matrix(model, F, t, x0, p, where="at the operating point"):
    """Raise :class:`SingularMassMatrixError` naming the speed whose LDL^T
    pivot is not positive at x0 (:class:`ConstraintError` naming the
    constraint row of a failed pivot of A Mt^-1 A^T).  Each block of pivots is
    tested against the diagonal of the matrix it factors
    (:func:`generator.derivatives.pivot_scales`), exactly as the generated C."""
    piv = np.array(F["ode"](t, x0, np.zeros(len(model.input_names)), p)[1], float).ravel()
    scales = [max(1e-300, float(s)) for s in np.array(F["pivot_scale"](t, x0, p), float).ravel()]
    nv = len(model.speeds)
    for k, d in enumerate(piv[:nv]):
        if not (d > PIVOT_TOL * scales[0]):
            raise SingularMassMatrixError(
                f"mass matrix of {model.name} is singular or not positive definite {where}: "
                f"LDL^T pivot {d:.3g} at speed {model.speeds[k].name!r} "
                "(check the inertia parameters of that part)")
    rows = [(c.name, j, c.expr.numel()) for c in model.constraints for j in range(c.expr.numel())]
    for k, d in enumerate(piv[nv:]):
        if not (d > PIVOT_TOL * scales[-1]):
            name, j, n = rows[k] if k < len(rows) else ("?", 0, 1)
            which = f"{name!r}" + (f" (row {j + 1} of {n})" if n > 1 else "")
            raise ConstraintError(
                f"constraints of {model.name} are redundant or inconsistent: pivot {d:.3g} of "
                f"A M^-1 A^T {where} at constraint row {k}, constraint {which} depends on the rows "
                "before it; remove it or make the constraints independent")


def check_steady(model, eq, xdot, x0):
    """The speeds must not accelerate and non-cyclic coordinates not move
    (quaternion components, which rotate under steady spin, are exempt: the
    linearization then holds at the instant t)."""
    nq = eq.q.numel()
    names = model.state_names
    res = []
    for k, c in enumerate(model.coords):
        if not (c.cyclic or c.rotating):
            res.append((names[k], xdot[k]))
    res += [(names[nq + k], xdot[nq + k]) for k in range(eq.v.numel())]
    tol = 1e-8 * (1.0 + float(np.dot(x0, x0)))
    bad = [(n, r) for n, r in res if not abs(r) <= tol]
    if bad:
        worst = ", ".join(f"d({n})/dt = {r:.3g}" for n, r in sorted(bad, key=lambda a: -abs(a[1]))[:4])
        raise OperatingPointError(
            f"the operating point of {model.name} is not an equilibrium or steady motion: "
            f"residual {worst} (tolerance {tol:.1e}); fix the parameters or the declared point")


def _varies(model, eq, p):
    """A model may declare ``model.time_variation``, an expression of p that
    is 0 exactly when its linearization along the operating point is
    constant although the equations depend on t symbolically (e.g. the
    eccentricity of a prescribed Kepler orbit)."""
    g = getattr(model, "time_variation", None)
    if g is None:
        return True
    return float(ca.Function("tv", [eq.p], [ca.SX(g)])(p)) != 0.0


def is_time_varying(model, eq):
    """True when the Jacobian along the operating point depends on t."""
    if "_time_varying" in eq.__dict__:
        return eq._time_varying
    xt, u0s, _ = operating_point_expr(model, eq)
    J = ca.horzcat(eq.jacobian(eq.x), eq.jacobian(eq.u))
    J = ca.substitute(J, ca.vertcat(eq.x, eq.u), ca.vertcat(xt, u0s))
    eq._time_varying = bool(ca.depends_on(J, eq.t))
    return eq._time_varying


def second_order(eq, t, x0, u0, p, xdot):
    """``M, C, K, F`` from the residual ``R1 = M a - f`` at a = vdot0."""
    nq = eq.q.numel()
    a0 = xdot[nq:]
    R1 = ca.substitute(eq.R1, eq.y_sym, ca.SX.zeros(eq.y_sym.numel()))
    Fn = _fun("so", [eq.t, eq.x, eq.u, eq.p, eq.a_sym],
              [eq.M, ca.jacobian(R1, eq.v), ca.jacobian(R1, eq.q), -ca.jacobian(R1, eq.u)])
    M, C, K, F = (np.array(a, float) for a in Fn(t, x0, u0, p, a0))
    return M, C, K, F.reshape(nq, -1)


# ----- Routh-Hurwitz (small systems) ------------------------------------------------
def charpoly(A):
    """Characteristic polynomial coefficients (highest power first) by the
    Faddeev-LeVerrier recursion: independent of the eigenvalue solver."""
    A = np.asarray(A, float)
    n = A.shape[0]
    c = [1.0]
    Mk = np.zeros_like(A)
    for k in range(1, n + 1):
        Mk = A @ Mk + c[-1] * np.eye(n)
        c.append(-np.trace(A @ Mk) / k)
    return np.array(c)


def routh_hurwitz(coeffs, rtol=1e-9):
    """Number of roots with positive real part of the polynomial ``coeffs``
    (highest power first), from the sign changes in the first column of the
    Routh array.  Roots at 0 are factored out first; a zero row (roots
    symmetric about the origin, such as +-i*w) is replaced by the derivative
    of its auxiliary polynomial; a zero leading entry by a small epsilon.
    Meant for small systems (n <= ~10): the array is ill-conditioned beyond."""
    c = np.trim_zeros(np.asarray(coeffs, float), "f")
    scale = float(np.max(np.abs(c))) if c.size else 1.0
    while c.size > 1 and abs(c[-1]) <= rtol * scale:
        c = c[:-1]
    n = c.size - 1
    if n <= 0:
        return 0
    width = n // 2 + 1
    eps = rtol * scale
    r0, r1 = np.zeros(width), np.zeros(width)
    r0[:len(c[0::2])] = c[0::2]
    r1[:len(c[1::2])] = c[1::2]
    table = [r0, r1]
    for i in range(2, n + 1):
        prev2, prev = table[-2], table[-1]
        if np.all(np.abs(prev) <= 10 * eps):
            order = n - (i - 2)       # degree of the auxiliary polynomial held in prev2
            prev = np.array([prev2[k] * (order - 2 * k) if order - 2 * k > 0 else 0.0
                             for k in range(width)])
        if abs(prev[0]) <= eps:
            prev = prev.copy()
            prev[0] = eps
        table[-1] = prev
        new = np.zeros(width)
        for k in range(width - 1):
            new[k] = (prev[0] * prev2[k + 1] - prev2[0] * prev[k + 1]) / prev[0]
        table.append(new)
    first = np.array([r[0] for r in table[:n + 1]])
    return int(np.sum(np.sign(first[:-1]) * np.sign(first[1:]) < 0))
