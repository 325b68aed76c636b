"""Directional derivatives of the ODE that reuse its factorization.

:meth:`Equations.jacobian` gives the dense implicit Jacobian of ``xdot``.  The
generated C also needs Jacobian-vector (jvp) and vector-Jacobian (vjp)
products that cost about as much as the ODE itself, so they are built from
the implicit form instead of from the dense Jacobian:

* ``R1(t, q, v, u, p; a, y) = M a + A^T y - f = 0`` and
  ``R2 = A a - r = 0`` with the accelerations ``a`` and multipliers ``y``
  held fixed (:class:`generator.core.lagrange.ImplicitForm`, ``eq.implicit``);
* jvp:  ``KKT [da; dy] = -[R1_z dz; R2_z dz]`` with ``R_z dz`` from forward
  mode (``ca.jtimes``) and one solve with the factors of the ODE;
* vjp:  ``KKT [w1; w2] = [vbar; 0]`` (one solve, KKT is symmetric), then
  ``z_bar = qdot_z^T qbar - R1_z^T w1 - R2_z^T w2`` by reverse mode;
* the fixed ``a``, ``y`` are finally replaced by the ODE's ``vdot`` and
  ``-lambda`` (shared nodes, so nothing is recomputed).

Nothing here differentiates through the LDL^T.  Also here: the scale that
the LDL^T pivot test is relative to (see :func:`pivot_scales`).
"""
import casadi as ca


def jvp(eq, dx, du, dp):
    """``d(xdot) = J [dx; du; dp]`` as SX (J = d xdot / d(x, u, p))."""
    z = ca.vertcat(eq.x, eq.u, eq.p)
    seed = ca.vertcat(dx, du, dp)
    dq = ca.jtimes(eq.qdot, z, seed) if eq.q.numel() else ca.SX(0, 1)
    imp = eq.implicit
    dR1 = ca.jtimes(imp.R1, z, seed)
    dR2 = ca.jtimes(imp.R2, z, seed) if eq.nc else None
    da, _ = imp.kkt.solve(-dR1, None if dR2 is None else -dR2)
    return ca.vertcat(dq, imp.at_solution(da, eq))


def vjp(eq, xdot_bar):
    """``(x_bar, u_bar, p_bar) = J^T xdot_bar`` as three SX vectors."""
    z = ca.vertcat(eq.x, eq.u, eq.p)
    nq, nx, nu = eq.q.numel(), eq.nx, eq.u.numel()
    qbar, vbar = xdot_bar[:nq], xdot_bar[nq:]
    imp = eq.implicit
    w1, w2 = imp.kkt.solve(vbar, ca.SX.zeros(eq.nc, 1) if eq.nc else None)
    zbar = -ca.jtimes(imp.R1, z, w1, True)
    if nq:
        zbar = zbar + ca.jtimes(eq.qdot, z, qbar, True)
    if eq.nc:
        zbar = zbar - ca.jtimes(imp.R2, z, w2, True)
    zbar = imp.at_solution(zbar, eq)
    return zbar[:nx], zbar[nx:nx + nu], zbar[nx + nu:]


def augmented_mass_matrix(eq):
    """The matrix whose LDL^T gives the first nv of ``eq.pivots``: ``M`` for an
    unconstrained model, ``Mt = M + rho A^T A`` (``rho = tr M / tr A^T A``,
    :class:`generator.core.linalg.KKT`) for a constrained one.  ``M`` alone may be
    singular there (the redundant frame angles of Samin 1975 sec. 3); ``Mt``
    is positive definite iff M is positive definite on the null space of A."""
    if not eq.nc:
        return eq.M
    return eq.M + eq.implicit.kkt.rho * ca.mtimes(eq.A.T, eq.A)


def pivot_scales(eq):
    """The scales of the pivot test, one per pivot of ``eq.pivots``:
    ``|Mt_kk|`` for the pivot of speed k of the factored ``Mt`` (see
    :func:`augmented_mass_matrix`; ``Mt = M`` without constraints) and, with
    constraints, ``|S_jj|`` (``S = A Mt^-1 A^T``, the Schur complement that is
    factored) for the pivot of constraint row j.  A pivot ``d_k`` is accepted
    iff ``d_k > tol * |B_kk|``: each pivot is tested against its own diagonal
    entry of the matrix it factors.  For a positive definite B,
    ``0 < d_k <= B_kk`` and ``d_k / B_kk`` is the fraction of row k that is
    independent of the rows eliminated before it, a test that does not
    change when a coordinate's unit does (an orbit radius in metres beside a
    rotor angle: diag M spans 1e16 in modi_deploying, where one scale for
    all pivots rejects a well-conditioned M)."""
    nv = eq.v.numel()
    out = [ca.fabs(ca.diag(augmented_mass_matrix(eq)))] if nv else []
    if eq.nc:
        MiAT = eq.implicit.kkt.MiAT
        out += [ca.fabs(ca.dot(eq.A[j, :].T, MiAT[:, j])) for j in range(eq.nc)]
    return ca.vertcat(*out) if out else ca.SX(0, 1)


def mass_pivots(eq):
    """The first nv of ``eq.pivots``: the LDL^T pivots of M, or of
    ``Mt = M + rho A^T A`` for a constrained model."""
    nv = eq.v.numel()
    return eq.pivots[:nv] if nv else ca.SX(0, 1)
