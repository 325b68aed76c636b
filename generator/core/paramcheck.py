"""The last step of parameter validation, shared by Python and the C.

``Model.resolve_params`` checks the domains and the model's conditions g(p)
>= 0 and then calls :func:`check_mass_at_operating_point`: the mass matrix at
the operating point at t = 0 must pass the LDL^T pivot test of
``FLEXGEN_PIVOT_TOL`` (the nv pivots of M, or of M + rho A^T A for a
constrained model, each against its own diagonal entry of the matrix it
factors).  The
generated ``<v>_check_params`` applies the same three steps in the same
order (domains, conditions, this test), so ``linearize``, ``simulate``, the
C API and the FMU reject exactly the same parameter sets.
"""
import casadi as ca
import numpy as np

from . import derivatives
from .errors import NonFiniteError, SingularMassMatrixError
from .linearize import PIVOT_TOL, operating_point_expr, pivots_ok   # PIVOT_TOL is FLEXGEN_PIVOT_TOL


def mass_test_function(eq):
    """The CasADi Function ``p -> (x0, pivots, scale)``: the operating point
    at t = 0 and the pivots of the matrix ``mass_matrix`` factors there,
    with their scales (cached on ``eq``)."""
    if "_mass_test" not in eq.__dict__:
        x0t, _, _ = operating_point_expr(eq.model, eq)
        x0 = ca.substitute(x0t, eq.t, ca.SX(0))
        piv = derivatives.mass_pivots(eq)
        scale = derivatives.pivot_scales(eq)[:eq.v.numel()]
        outs = ca.substitute([piv, scale], [eq.x, eq.t], [x0, ca.SX(0)])
        eq._mass_test = ca.Function("mass_test", [eq.p], [x0] + outs, ["p"],
                                    ["x0", "pivots", "pivot_scale"])
    return eq._mass_test


def check_mass_at_operating_point(model, p, eq=None):
    """Raise :class:`SingularMassMatrixError` naming the speed whose pivot of
    M at the operating point at t = 0 fails the test (the parameters are
    listed), or :class:`NonFiniteError` if that operating point is not finite."""
    eq = eq or model.equations()
    if not eq.v.numel():
        return
    x0, piv, scale = (np.array(a, float).ravel() for a in mass_test_function(eq)(p))
    if not np.all(np.isfinite(x0)):
        raise NonFiniteError(f"the operating point of {model.name} is not finite for these "
                             f"parameters ({_listing(model, p)})")
    ok = pivots_ok(piv, scale)
    for k, d in enumerate(piv):
        tol = PIVOT_TOL * float(scale[k])
        if not ok[k]:
            raise SingularMassMatrixError(
                f"parameters of {model.name} give a singular or not positive definite mass "
                f"matrix at the operating point (t = 0): LDL^T pivot {d:.3g} at speed "
                f"{model.speeds[k].name!r} fails the test d > {PIVOT_TOL:g} * |M_kk| = "
                f"{tol:.3g} ({_listing(model, p)}); check the masses and inertias of that part")


def _listing(model, p):
    """``name=value, ...`` of the parameters (at most 12)."""
    pairs = [f"{s.name}={float(v):g}" for s, v in zip(model.params, np.ravel(p))]
    return ", ".join(pairs[:12]) + (", ..." if len(pairs) > 12 else "")
