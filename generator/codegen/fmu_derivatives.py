"""What the FMU needs beyond the C API: its own small CasADi unit
``<v>_fmu_casadi.c`` and the dependency structure of ``<ModelStructure>``.

The unit holds the derivatives the public API does not have (the public
``<v>_jvp`` and ``<v>_vjp`` give those of xdot with respect to x, u and p):

* ``ydot(t, x, u, p, dt, dx, du, dp)`` and ``ybar(t, x, u, p, ybar)``: forward
  and reverse derivatives of the named outputs y (models with outputs);
* ``dfdt(t, x, u, p)``: the explicit time derivative of xdot (models whose
  equations depend on t, for the independent variable as a known);
* ``x0dot(p, dp)`` and ``x0bar(p, x0bar)``: derivatives of the operating point
  at t = 0, the start states of Initialization Mode.

:func:`structure` gives the structural non-zeros of every Jacobian block as
boolean arrays: the ``dependencies`` of Outputs, Derivatives and
InitialUnknowns.
"""
import casadi as ca
import numpy as np

from ..core.errors import ModelDefinitionError
from ..core.linearize import operating_point_expr
from .casadi_units import codegen


def _x0(eq):
    """The operating point at t = 0 as SX of p."""
    x0t, _, _ = operating_point_expr(eq.model, eq)
    return ca.substitute(x0t, eq.t, ca.SX(0))


def fmu_functions(eq, v, time_dependent, adjoints=True):
    """key -> casadi.Function ``<v>_fmu_casadi_<key>`` (module docstring);
    ``adjoints=False`` (FMI 2) leaves out ``x0bar`` and ``ybar``."""
    t, x, u, p = eq.t, eq.x, eq.u, eq.p
    nx, nu, np_, ny = eq.nx, eq.u.numel(), eq.p.numel(), eq.y.numel()
    name = f"{v}_fmu_casadi_"
    x0 = _x0(eq)
    dp, x0b = ca.SX.sym("dp", np_), ca.SX.sym("x0bar", nx)
    dx0 = ca.jtimes(x0, p, dp) if np_ else ca.SX.zeros(nx)
    pb = ca.jtimes(x0, p, x0b, True) if np_ else ca.SX(0, 1)
    F = {"x0dot": ca.Function(name + "x0dot", [p, dp], [dx0], ["p", "dp"], ["dx0"]),
         "x0bar": ca.Function(name + "x0bar", [p, x0b], [pb], ["p", "x0bar"], ["p_bar"])}
    if time_dependent:
        F["dfdt"] = ca.Function(name + "dfdt", [t, x, u, p], [ca.jtimes(eq.xdot, t, ca.SX(1))],
                                ["t", "x", "u", "p"], ["dxdot_dt"])
    if ny:
        z = ca.vertcat(t, x, u, p)
        seeds = [ca.SX.sym("dt"), ca.SX.sym("dx", nx), ca.SX.sym("du", nu), dp]
        dy = ca.jtimes(eq.y, z, ca.vertcat(*seeds))
        F["ydot"] = ca.Function(name + "ydot", [t, x, u, p] + seeds, [dy],
                                ["t", "x", "u", "p", "dt", "dx", "du", "dp"], ["dy"])
        yb = ca.SX.sym("ybar", ny)
        zb = ca.jtimes(eq.y, z, yb, True)
        parts = [zb[:1], zb[1:1 + nx], zb[1 + nx:1 + nx + nu], zb[1 + nx + nu:]]
        F["ybar"] = ca.Function(name + "ybar", [t, x, u, p, yb], parts,
                                ["t", "x", "u", "p", "ybar"], ["t_bar", "x_bar", "u_bar", "p_bar"])
    if not adjoints:
        F = {k: f for k, f in F.items() if k not in ("x0bar", "ybar")}
    for f in F.values():
        if f.sz_iw():
            raise ModelDefinitionError(f"CasADi function {f.name()} needs integer work; "
                                       "only SX functions are supported")
    return F


def fmu_unit(eq, v, time_dependent, adjoints=True):
    """``(files, funs)``: ``<v>_fmu_casadi.c/.h`` and the Functions in them."""
    funs = fmu_functions(eq, v, time_dependent, adjoints)
    c, h = codegen(f"{v}_fmu_casadi", [funs[k] for k in sorted(funs)])
    guard = f"{v.upper()}_FMU_CASADI_H"
    h = f"#ifndef {guard}\n#define {guard}\n{h}#endif /* {guard} */\n"
    return {f"{v}_fmu_casadi.c": c, f"{v}_fmu_casadi.h": h}, funs


def _pattern(expr, wrt):
    """Boolean array of the structural non-zeros of d expr / d wrt."""
    rows, cols = expr.numel(), wrt.numel()
    if not rows or not cols:
        return np.zeros((rows, cols), bool)
    sp = ca.jacobian_sparsity(expr, wrt)
    return np.array(ca.DM(sp, 1), float) != 0


def _implicit_pattern(eq, wrt):
    """Structural non-zeros of the implicit Jacobian d xdot / d wrt (the one
    ``<v>_jac`` computes); literal zeros dropped."""
    if not wrt.numel():
        return np.zeros((eq.nx, 0), bool)
    sp = ca.sparsify(eq.jacobian(wrt)).sparsity()
    return np.array(ca.DM(sp, 1), float) != 0


def structure(eq):
    """name -> boolean array: ``fx``, ``fu``, ``fp``, ``ft`` (d xdot / d x,
    u, p, t), ``yx``, ``yu``, ``yp``, ``yt`` (the outputs), ``x0p`` (the
    operating point), and the Initialization-Mode blocks ``fp_init``,
    ``yp_init`` (through x0(p)): ``J_x J_x0p + J_p`` as patterns."""
    t = eq.t
    S = {"fx": _implicit_pattern(eq, eq.x), "fu": _implicit_pattern(eq, eq.u),
         "fp": _implicit_pattern(eq, eq.p),
         "ft": np.array([bool(ca.depends_on(eq.xdot[k], t)) for k in range(eq.nx)], bool),
         "yx": _pattern(eq.y, eq.x), "yu": _pattern(eq.y, eq.u), "yp": _pattern(eq.y, eq.p),
         "yt": _pattern(eq.y, t).reshape(-1), "x0p": _pattern(_x0(eq), eq.p)}
    x0p = S["x0p"].astype(int)
    S["fp_init"] = (S["fx"].astype(int) @ x0p > 0) | S["fp"]
    S["yp_init"] = (S["yx"].astype(int) @ x0p > 0) | S["yp"]
    return S
