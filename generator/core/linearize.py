"""Exact first-order linearization about an operating point: the symbolic part.

The operating point is declared by the model (``Model.set_operating_point``)
as expressions of the parameters at t = 0: an equilibrium, or a steady motion
in which cyclic coordinates advance at constant rate, ``x0(t) = x0 + t*xdot0``
(cyclic rows only).  State-space matrices come from the implicit Jacobian of
the ODE (:meth:`Equations.jacobian`); for models whose speeds are all
Lagrange rates the second-order form ``M dq'' + C dq' + K dq = F du`` is
also returned, with ``C = D + G`` (symmetric damping, skew gyroscopic) and
``K = Ks + Kc`` (symmetric, circulatory).

This module forms the operating point, the symbolic linearization Function
and the checks an operating point must pass (mass matrix, steadiness,
constraints).  Evaluating it at numbers and classifying the eigenvalues is
``generator.analysis.eigen``.
"""
import casadi as ca
import numpy as np

from .errors import ConstraintError, OperatingPointError, SingularMassMatrixError, UnknownNameError

#: Pivot threshold of the LDL^T of M: pivot k relative to its diagonal entry M_kk.
PIVOT_TOL = 1e-12


def pivots_ok(pivots, scales):
    """The pivot test of the generated C, elementwise: pivot d_k passes iff
    ``d_k > PIVOT_TOL * scale_k`` (its own diagonal entry of the matrix it
    factors, :func:`generator.core.derivatives.pivot_scales`); NaN fails."""
    return np.asarray(pivots, float) > PIVOT_TOL * np.asarray(scales, float)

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


def tangent_basis(eq, t, x0, p):
    """Orthonormal basis of {dx : dg/dx dx = 0 (holonomic rows), da/dx dx = 0
    (velocity-level rows)} at x0: the directions the constrained ODE keeps."""
    rows = ca.vertcat(ca.jacobian(eq.holonomic, eq.x), ca.jacobian(eq.cvel, eq.x))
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
        R1 = ca.substitute(eq.implicit.R1, eq.implicit.y, ca.SX.zeros(eq.implicit.y.numel()))
        outs += [eq.M, ca.jacobian(R1, eq.v), ca.jacobian(R1, eq.q), -ca.jacobian(R1, eq.u)]
        names += ["M", "C", "K", "F"]
    a0 = eq.vdot
    outs = ca.substitute(outs, [eq.implicit.a], [a0])
    outs = ca.substitute(outs, [eq.x, eq.u], [xt, u0s])
    return ca.Function("linearization", [eq.t, eq.p], outs, ["t", "p"], names)


def check_mass_matrix(model, F, t, x0, p, where="at the operating point"):
    """Raise :class:`SingularMassMatrixError` naming the speed whose LDL^T
    pivot is not positive at x0 (:class:`ConstraintError` naming the
    constraint row of a failed pivot of A Mt^-1 A^T): :func:`pivots_ok`,
    exactly as the generated C."""
    out = F["rhs"](t=t, x=x0, u=np.zeros(len(model.input_names)), p=p)
    piv = np.array(out["pivots"], float).ravel()
    ok = pivots_ok(piv, np.array(out["pivot_scale"], float).ravel())
    nv = len(model.speeds)
    for k, d in enumerate(piv[:nv]):
        if not ok[k]:
            raise SingularMassMatrixError(
                f"mass matrix of {model.name} is singular or not positive definite {where}: "
                f"LDL^T pivot {d:.3g} at speed {model.speeds[k].name!r} "
                "(check the inertia parameters of that part)")
    rows = [(c.name, j, c.expr.numel()) for c in model.constraints for j in range(c.expr.numel())]
    for k, d in enumerate(piv[nv:]):
        if not ok[nv + k]:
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
    R1 = ca.substitute(eq.implicit.R1, eq.implicit.y, ca.SX.zeros(eq.implicit.y.numel()))
    Fn = _fun("so", [eq.t, eq.x, eq.u, eq.p, eq.implicit.a],
              [eq.M, ca.jacobian(R1, eq.v), ca.jacobian(R1, eq.q), -ca.jacobian(R1, eq.u)])
    M, C, K, F = (np.array(a, float) for a in Fn(t, x0, u0, p, a0))
    return M, C, K, F.reshape(nq, -1)


# ----- Routh-Hurwitz (small systems) ------------------------------------------------
