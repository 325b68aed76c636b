"""The function table: CasADi Functions built from
:class:`~generator.core.lagrange.Equations`, named as in the generated C.

This is the layer between the physics and the code emission, and the
contract embedders see: ``Model.functions()`` returns this table, and the
generated C is emitted from the same table (:mod:`generator.codegen.emit`
builds it with ``cse=True`` and names each function ``<variant>_casadi_<name>``;
the public C function ``<variant>_<name>`` calls it and tests its pivots).
Inputs and outputs, in order:

=================  ==========================  =====================================
name               inputs                      outputs
=================  ==========================  =====================================
rhs                t, x, u, p                  xdot, pivots, pivot_scale (, z)
jac                t, x, u, p                  dfdx, dfdu, dfdp, pivots, pivot_scale
jvp                t, x, u, p, dx, du, dp      xdot, dxdot, pivots, pivot_scale
vjp                t, x, u, p, xdot_bar        x_bar, u_bar, p_bar, pivots, pivot_scale
mass_matrix        t, x, p                     M, pivots, pivot_scale
forcing            t, x, u, p                  f
energy             t, x, p                     e = [T, V, T + V, Jacobi]
momentum           t, x, p                     h_inertial
outputs            t, x, u, p                  y
operating_point    p                           x0, u0 (at t = 0)
conditions         p                           g (only with parameter conditions)
dae_residual       t, x, xdot, z, u, p         res (only with constraints)
constraints        t, x, p                     c (only with constraints)
=================  ==========================  =====================================

``z`` is the multipliers lambda of ``M v' = f + A^T lambda``: the C function
``<variant>_multipliers`` returns the ``z`` of ``rhs`` (one factorization),
``<variant>_linearize`` the ``dfdx``, ``dfdu`` of ``jac`` as dense matrices
and ``<variant>_check_params`` tests the domains and ``conditions``.
``pivots`` are the LDL^T pivots of the factored matrices and ``pivot_scale``
the scales they are tested against, one per pivot (:func:`derivatives.pivot_scales`;
for ``mass_matrix`` the nv pivots of M, or of M + rho A^T A, and their scales).
The Jacobians of ``jac`` are dense or hold only their structural non-zeros
(compressed column), as chosen by :func:`jacobian_layout`.
"""
import casadi as ca

from . import derivatives, schur, structured
from .errors import ModelDefinitionError
from .linearize import operating_point_expr

#: The Jacobian layouts: ``auto`` chooses between ``dense`` and ``sparse``.
JACOBIAN_MODES = ("auto", "dense", "sparse")
#: ``jacobian="auto"`` gives compressed-column Jacobians from this many states
#: on (when at most half the entries of dfdx are structural non-zeros).
AUTO_SPARSE_NX = 32


def jacobian_layout(eq, mode="auto"):
    """``"dense"`` or ``"sparse"``: the layout of the Jacobians of ``jac`` for
    ``mode`` (one of :data:`JACOBIAN_MODES`)."""
    if mode not in JACOBIAN_MODES:
        raise ModelDefinitionError(f"jacobian mode must be one of {JACOBIAN_MODES}, got {mode!r}")
    if mode != "auto":
        return mode
    if eq.nx < AUTO_SPARSE_NX or not isinstance(structured.plan(eq), str):   # the structured jac is dense
        return "dense"
    nnz = ca.sparsify(eq.jacobian(eq.x)).nnz()
    return "sparse" if nnz <= 0.5 * eq.nx * eq.nx else "dense"


def build(eq, jacobian="auto", prefix="flexgen_", cse=False, split=None):
    """The function table of ``eq``: a dict name -> ``casadi.Function`` with
    named inputs and outputs (see the module docstring), each Function named
    ``prefix + name`` (CasADi reserves the bare name ``jac``).  ``jacobian``:
    the layout of ``jac`` (:func:`jacobian_layout`).  ``cse``: merge common
    subexpressions (repeated nodes of the implicit Jacobians and of the
    constraint terms) first, as the code emission does: the operations and
    their order are unchanged, so are the values; it roughly halves the
    instructions and takes seconds on a large model.  ``split`` (a dict):
    filled, on the structured path, with the code generator's two-stage
    jac and vjp and their shared forward pass (:func:`schur.functions`)."""
    F = {}
    layout = jacobian_layout(eq, jacobian)
    pl = structured.plan(eq)
    fast = {} if isinstance(pl, str) else schur.functions(eq, pl, prefix, jac=layout == "dense", split=split)
    for key, spec in _specs(eq, layout, skip=set(fast)).items():
        if key in fast:
            F[key] = fast[key]
            continue
        ins, names_in, outs, names_out = spec
        if cse:
            outs = ca.cse([ca.SX(o) for o in outs])
        F[key] = ca.Function(prefix + key, ins, outs, names_in, names_out)
    return F


def _specs(eq, layout, skip=()):
    """name -> (inputs, input names, outputs, output names) of every function
    (those in ``skip`` are built elsewhere: their entry is None)."""
    t, x, u, p = eq.t, eq.x, eq.u, eq.p
    T4, N4 = [t, x, u, p], ["t", "x", "u", "p"]
    T3, N3 = [t, x, p], ["t", "x", "p"]
    piv, psc = eq.pivots, derivatives.pivot_scales(eq)
    PS = ["pivots", "pivot_scale"]
    shape = ca.densify if layout == "dense" else ca.sparsify
    J = [] if "jac" in skip else [shape(eq.jacobian(w)) for w in (x, u, p)]
    dx, du, dp = (ca.SX.sym(n, w.numel()) for n, w in (("dx", x), ("du", u), ("dp", p)))
    xb = ca.SX.sym("xdot_bar", eq.nx)
    x0, u0 = _operating_point(eq)
    E = ca.vertcat(eq.T, eq.V, eq.T + eq.V, eq.jacobi)
    specs = {
        # with constraints rhs also returns the multipliers z (one
        # factorization, one function: rhs and multipliers agree bit for bit)
        "rhs": (T4, N4, [eq.xdot, piv, psc] + ([eq.lam] if eq.nc else []),
                ["xdot"] + PS + (["z"] if eq.nc else [])),
        "jac": None if "jac" in skip else (T4, N4, J + [piv, psc], ["dfdx", "dfdu", "dfdp"] + PS),
        "jvp": None if "jvp" in skip else (T4 + [dx, du, dp], N4 + ["dx", "du", "dp"],
                                           [eq.xdot, derivatives.jvp(eq, dx, du, dp), piv, psc],
                                           ["xdot", "dxdot"] + PS),
        "vjp": None if "vjp" in skip else (T4 + [xb], N4 + ["xdot_bar"], [*derivatives.vjp(eq, xb), piv, psc],
                                           ["x_bar", "u_bar", "p_bar"] + PS),
        "mass_matrix": None if "mass_matrix" in skip else (
            T3, N3, [ca.densify(eq.M), derivatives.mass_pivots(eq), psc[:eq.v.numel()]], ["M"] + PS),
        "forcing": (T4, N4, [eq.f], ["f"]),
        "energy": (T3, N3, [E], ["e"]),
        "momentum": (T3, N3, [eq.h_inertial], ["h_inertial"]),
        "outputs": (T4, N4, [eq.y], ["y"]),
        "operating_point": ([p], ["p"], [x0, u0], ["x0", "u0"]),
    }
    conds = [g for g, _ in eq.model.conditions]
    if conds:
        specs["conditions"] = ([p], ["p"], [ca.vertcat(*conds)], ["g"])
    if eq.nc:
        xd, z = ca.SX.sym("xdot", eq.nx), ca.SX.sym("z", eq.nc)
        specs["dae_residual"] = ([t, x, xd, z, u, p], ["t", "x", "xdot", "z", "u", "p"],
                                 [dae_residual(eq, xd, z)], ["res"])
        specs["constraints"] = (T3, N3, [eq.cpos], ["c"])
    return specs


def _operating_point(eq):
    """``(x0, u0)`` of the model's operating point at t = 0 as SX of p."""
    x0t, u0, _ = operating_point_expr(eq.model, eq)
    return ca.substitute(x0t, eq.t, ca.SX(0)), u0


def dae_residual(eq, xdot, z):
    """The index-1 DAE residual of a constrained model as SX of
    ``(t, x, xdot, z, u, p)``, ``z`` the multipliers lambda
    (M v_dot = f + A^T lambda):

        res = [ q_dot - K(q) v ;  M v_dot - f - A^T z ;  A v_dot - r ]

    where ``A v_dot = r`` is the constraint differentiated to acceleration
    level (velocity level for velocity constraints), with the model's
    Baumgarte terms.  Consistent (x, xdot, z) make it zero; ``d res /
    d(xdot_v, z)`` is the KKT matrix, nonsingular for a well-posed model."""
    nq = eq.q.numel()
    vd = xdot[nq:]
    return ca.vertcat(xdot[:nq] - eq.qdot, ca.mtimes(eq.M, vd) - eq.f - ca.mtimes(eq.A.T, z),
                      ca.mtimes(eq.A, vd) - eq.r)
