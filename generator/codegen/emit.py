"""C emission: the function table (:mod:`generator.core.functions`) ->
``<variant>_casadi*.c`` and ``<variant>_casadi.h`` (CasADi's CodeGenerator,
:mod:`.casadi_units`) plus the public API ``<variant>.c/.h``, its CasADi
external-function wrappers ``<variant>_external.c`` (:mod:`.external`),
README, Makefile and demo rendered from the jinja2 templates in
``templates/``; the header's conventions text is :mod:`.conventions`.

The physics (:mod:`generator.core.lagrange`), the derivatives and the
function table are symbolic and live in :mod:`generator.core`; this module
only decides names, layouts and work sizes and prints.  Output is
deterministic: no timestamps, paths or set iteration, and CasADi is pinned.
"""
from dataclasses import dataclass, field
import hashlib
import math
import os

import casadi as ca
import jinja2

from ..core import functions, status
from ..core.errors import ModelDefinitionError
from ..core.linearize import PIVOT_TOL
from ..core import metadata
from ..core.metadata import constraint_row_names
from ..core.version import __version__
from .build import LARGE_UNIT_BYTES, c_headers, c_sources, is_large_unit
from ..core.schur import STAGE_OUTPUT, STAGES
from .casadi_units import STACK_TEMPORARIES, casadi_sources, stack_doubles
from . import conventions, external

TEMPLATES = os.path.join(os.path.dirname(__file__), "templates")
#: Licence of the generated code (the project's).
LICENSE = "MIT"
#: A plain (non ``_w``) function keeps its work array on the stack only up to
#: this many doubles (32 KiB); above it only the ``_w`` form exists.
STACK_LIMIT_DOUBLES = 4096


@dataclass
class Arg:
    """One argument of a public C function."""
    name: str
    ctype: str          # "double", "const double *", "double *"
    size: str = ""      # size expression for docs, e.g. "GYROSTAT_NX"
    doc: str = ""
    out: bool = False
    required: bool = False   # an input pointer that must not be NULL (FLEXGEN_BAD_ARG)


@dataclass
class Fn:
    """One public C function that calls one CasADi function."""
    name: str                      # public suffix: <v>_<name>
    brief: str
    args: list                     # [Arg] without the trailing work
    key: str = None                # CasADi function key
    call: list = field(default_factory=list)     # C expressions for arg[i]
    res: list = field(default_factory=list)      # C expressions for res[i]
    checks_in: list = field(default_factory=list)   # (expr, n) finite checks of inputs
    checks_out: list = field(default_factory=list)  # (expr, n) finite checks of outputs
    pivots: int = 0                # how many pivots to test (0: none)
    details: list = field(default_factory=list)
    returns: str = ""
    kind: str = "generic"
    work: int = 0                  # doubles of work
    slots: dict = field(default_factory=dict)       # name -> offset in work
    sz_arg: int = 0
    sz_res: int = 0
    plain: bool = True
    nullchecks: list = field(default_factory=list)  # required pointer arguments
    finite_first: bool = False     # test the outputs finite before the pivots (mass_matrix)
    pre: list = field(default_factory=list)   # [(CasADi key, call, result slot)]: the earlier stages, called first


@dataclass
class CodegenInfo:
    """Everything the templates need about one variant (made by :func:`build`)."""
    v: str              # the variant: prefix of every C name
    V: str              # its upper case: prefix of the macros
    model: object       # the Model
    mode: str           # layout of the Jacobians: "dense" or "sparse"
    funs: dict          # the function table, name -> casadi.Function <v>_casadi_<name>
    fns: list           # [Fn]: the public C functions, in the order of the header
    nx: int             # states
    nq: int             # coordinates
    nv: int             # speeds
    nu: int             # inputs
    np: int             # parameters
    ny: int             # named outputs
    nc: int             # constraint rows
    nz: int             # algebraic variables of the DAE form (the multipliers: nc)
    has_momentum: bool  # whether the model declares its angular momentum
    constraints: list   # [(row name, constraint name, kind)] (constraint_rows)
    baumgarte: float    # Baumgarte rate of the constraint rows [1/s] (0: none)
    work_size: int      # doubles of work of every _w function
    nnz: dict           # "x", "u", "p" -> stored entries of dfdx, dfdu, dfdp
    ccs: dict           # "x", "u", "p" -> compressed-column pattern {nnz, colind, row}
    cond_first: list    # per parameter condition: the index of the first parameter it uses
    cond_docs: list     # per parameter condition: its description
    ncond: int          # parameter conditions
    demo_step: float    # RK4 step of the demo and of Co-Simulation [s] (demo_step)
    demo_every: int     # the demo prints every demo_every steps (about every 0.1 s)
    stack_limit: int = STACK_LIMIT_DOUBLES
    pivot_tol: float = PIVOT_TOL
    version: str = __version__
    license: str = LICENSE
    attitudes: list = field(default_factory=list)   # conventions.attitude_docs
    momentum_doc: list = field(default_factory=list)  # conventions.momentum_doc
    cp_slots: dict = field(default_factory=dict)   # work layout of check_params
    time_dependent: bool = False   # xdot depends on t explicitly
    naux: int = 0       # auxiliary velocities the factorization adds (a mass-centre coupling)
    stack_doubles: int = 0   # the most temporaries a CasADi function keeps on the stack (casadi_units)
    stages: dict = field(default_factory=dict)   # the two-stage functions (casadi_functions), emitted instead
    stack_temporaries: int = STACK_TEMPORARIES


#: The demo's (and the Co-Simulation FMU's) default RK4 step: at most
#: DEMO_STEP_MAX, and at most DEMO_STEP_FACTOR / rho(A) at the operating point
#: (|h lambda| = 0.05: far inside RK4's stability bound 2.78, local error
#: ~ (h lambda)^5 / 120 ~ 3e-9 per step of the fastest mode), rounded down to
#: 1, 2 or 5 x 10^k so that rounding noise cannot change the printed value.
DEMO_STEP_MAX = 1e-3
DEMO_STEP_FACTOR = 0.05


def _round125(h):
    e = math.floor(math.log10(h))
    for m in (5, 2, 1):
        if m * 10.0 ** e <= h * (1 + 1e-9):
            return float(f"{m}e{e}")
    return float(f"1e{e}")


def demo_step(spectral_radius):
    """Default RK4 step of the demo for a model whose state Jacobian at the
    operating point has spectral radius ``spectral_radius`` (see
    DEMO_STEP_FACTOR; 0 or non-finite: no estimate, DEMO_STEP_MAX)."""
    rho = float(spectral_radius or 0.0)
    if not math.isfinite(rho) or rho <= DEMO_STEP_FACTOR / DEMO_STEP_MAX:
        return DEMO_STEP_MAX
    return _round125(DEMO_STEP_FACTOR / rho)


def constraint_rows(model):
    """``[(row name, constraint name, kind)]`` for every constraint row, in
    the order of A, z and c (names from :func:`metadata.constraint_row_names`)."""
    return [(r, c.name, c.kind) for c in model.constraints for r in constraint_row_names(c)]


def _ccs(sp):
    return {"nnz": sp.nnz(), "colind": list(sp.colind()), "row": list(sp.row())}


def _condition_first_params(model):
    """Per parameter condition g(p) >= 0, the index of the first parameter
    it uses (0 if none): what ``<v>_check_params`` reports when it fails."""
    pidx = {s.name: k for k, s in enumerate(model.params)}
    first = []
    for g, _ in model.conditions:
        used = [pidx[s.name()] for s in ca.symvar(ca.SX(g)) if s.name() in pidx]
        first.append(min(used) if used else 0)
    return first


def build(model, variant, jacobian="auto", spectral_radius=0.0):
    """The function table and the public API description of ``variant``, as
    a :class:`CodegenInfo`.  ``jacobian``: the Jacobian layout
    (:func:`generator.core.functions.jacobian_layout`); ``spectral_radius``:
    rho(A) at the operating point, which sets the demo's step
    (:func:`demo_step`), or a callable that computes it from this table's
    ``jac`` Function (the application's
    :func:`generator.analysis.eigen.spectral_radius`: the table is then built
    once per export)."""
    eq = model.equations()
    mode = functions.jacobian_layout(eq, jacobian)
    stages = {}
    funs = casadi_functions(eq, variant, mode, stages)
    api = _Api(model, eq, variant, funs, stages)
    _add_ode_functions(api, mode)
    _add_evaluations(api)
    if eq.nc:
        _add_dae_functions(api)
    _add_linearize(api, mode)
    _add_parameter_functions(api)
    for fn in api.fns:
        fn.plain = fn.work <= STACK_LIMIT_DOUBLES
    jac = funs["jac"]
    step = demo_step(spectral_radius(jac) if callable(spectral_radius) else spectral_radius)
    return CodegenInfo(
        v=variant, V=api.V, model=model, mode=mode, funs=funs, fns=api.fns,
        nx=api.nx, nq=api.nq, nv=api.nv, nu=api.nu, np=api.np, ny=api.ny, nc=api.nc, nz=api.nc,
        has_momentum=bool(eq.has_momentum), constraints=constraint_rows(model),
        baumgarte=model.baumgarte, work_size=max(f.work for f in api.fns),
        nnz={w: jac.nnz_out(k) for k, w in enumerate("xup")},
        ccs={w: _ccs(jac.sparsity_out(k)) for k, w in enumerate("xup")},
        cond_first=_condition_first_params(model), cond_docs=[d for _, d in model.conditions],
        ncond=len(model.conditions), demo_step=step, demo_every=max(1, int(round(0.1 / step))),
        attitudes=conventions.attitude_docs(model), momentum_doc=conventions.momentum_doc(model, eq),
        cp_slots=next(f.slots for f in api.fns if f.name == "check_params"),
        time_dependent=bool(ca.depends_on(eq.xdot, eq.t)), naux=api.npiv - api.nv - api.nc,
        stack_doubles=stack_doubles(variant, funs, stages), stages=stages)


def casadi_functions(eq, v, mode, stages=None):
    """The function table of ``eq`` (:func:`generator.core.functions.build`,
    Jacobians in layout ``mode``, common subexpressions merged), each
    Function named ``<v>_casadi_<name>``; ``stages`` (a dict) gets the
    two-stage functions of the structured path (``split``).
    Raises :class:`ModelDefinitionError` for a function that needs integer
    work (only SX functions are supported)."""
    funs = functions.build(eq, mode, prefix=f"{v}_casadi_", cse=True, split=stages)
    for key, f in list(funs.items()) + list((stages or {}).items()):
        if f.sz_iw():
            raise ModelDefinitionError(f"CasADi function {key} of {v} needs integer work; "
                                       "only SX functions are supported")
    return funs


_OK, _NOT_PD, _NONFINITE, _BAD_PARAM, _BAD_ARG = (status.BY_VALUE[k].name for k in (
    status.OK, status.MASS_NOT_PD, status.NONFINITE, status.BAD_PARAM, status.BAD_ARG))
#: "Returns" of a function that factors nothing ...
_RETURNS = (f"{_OK}, {_BAD_ARG} (a required pointer is NULL), {_NONFINITE} (an input is NaN "
            "or infinite, or a result is)")
#: ... and of one that factors M (or the KKT matrix) and tests its pivots.
_RETURNS_PIV = (_RETURNS + f", {_NOT_PD} (an LDL^T pivot failed the test documented at "
                "FLEXGEN_PIVOT_TOL)")


class _Api:
    """The public C functions of one variant while :func:`build` describes
    them: the sizes, the standard arguments t, x, u, p, the work of each
    CasADi function and the list :meth:`add` appends to."""

    def __init__(self, model, eq, v, funs, stages=None):
        self.model, self.v, self.V, self.funs, self.fns = model, v, v.upper(), funs, []
        self.stages = stages or {}
        self.cw = {k: f.sz_w() for k, f in funs.items()}
        self.nx, self.nq, self.nv = eq.nx, eq.q.numel(), eq.v.numel()
        self.nu, self.np, self.ny, self.nc = eq.u.numel(), eq.p.numel(), eq.y.numel(), eq.nc
        rhs = funs["rhs"]
        self.npiv = rhs.numel_out(rhs.index_out("pivots"))
        self.npsc = rhs.numel_out(rhs.index_out("pivot_scale"))
        self.has_momentum = eq.has_momentum
        S, t = self.S, model.independent
        self.a_t = Arg("t", "double", "", f"{'time' if t == 't' else t} [{'s' if t == 't' else ''}]")
        self.a_x = Arg("x", "const double *", S("NX"), "state, in the order of " + v
                       + "_state_names", required=True)
        self.a_u = Arg("u", "const double *", S("NU"), "inputs, in the order of " + v + "_input_names"
                       + (" (may be NULL: " + S("NU") + " is 0)" if self.nu == 0 else ""),
                       required=self.nu > 0)
        self.a_p = Arg("p", "const double *", S("NP"), "parameters, in the order of " + v
                       + "_param_names" + (" (may be NULL: " + S("NP") + " is 0)"
                                           if self.np == 0 else ""), required=self.np > 0)
        self.std_in = [("x", self.nx), ("u", self.nu), ("p", self.np)]

    def S(self, n):
        """The macro ``<V>_<n>``."""
        return f"{self.V}_{n}"

    def piv_slots(self):
        """Work slots of the pivots and their scales, after CasADi's work."""
        return [("piv", self.npiv), ("psc", self.npsc)]

    def add(self, name, key, brief, args, outs, pivots=0, details=(), returns="", extra_in=(),
            slots=()):
        """Append and return the :class:`Fn` ``<v>_<name>`` that calls the
        CasADi function ``key`` with the input arguments of ``args`` and
        writes its results to ``outs`` ``[(C expression, size)]`` (those
        that are output arguments are checked finite; ``x``, ``u``, ``p``
        and ``extra_in`` ``[(name, size)]`` are checked as inputs);
        ``slots`` ``[(name, size)]``: work after CasADi's, e.g. the pivots."""
        call = ["&t" if a.name == "t" else a.name for a in args if not a.out]
        names = [a.name for a in args]
        sl, off = {}, self.cw[key]
        parts, pre = [self.funs[key]], []
        if key in self.stages:     # staged: each earlier stage into its slot, the last stage from them
            parts = [self.stages[s] for s in STAGES[key]] + [self.stages[key]]
            off = max(f.sz_w() for f in parts)
            for s in STAGES[key]:
                slot = f"cs_{STAGE_OUTPUT[s]}"
                pre.append((s, ["&t", "x", "u", "p"] + [f"cs_{STAGE_OUTPUT[e]}" for e in STAGES.get(s, ())], slot))
                sl[slot], off = off, off + self.stages[s].nnz_out(0)
            call = call + [f"cs_{STAGE_OUTPUT[s]}" for s in STAGES[key]]
        for nm, n in slots:
            sl[nm] = off
            off += n
        fn = Fn(name, brief, args, key, call, [o for o, _ in outs],
                checks_in=[(n_, k) for n_, k in self.std_in if n_ in names] + list(extra_in),
                checks_out=[(o, n) for o, n in outs if o in names], pivots=pivots,
                details=list(details), returns=returns, work=max(off, 1), slots=sl,
                sz_arg=max(f.sz_arg() for f in parts), sz_res=max(f.sz_res() for f in parts),
                nullchecks=[a.name for a in args if a.required], pre=pre)
        self.fns.append(fn)
        return fn


def _jacobian_docs(api, mode):
    """"x", "u", "p" -> how dfdx, dfdu, dfdp are laid out, for the header."""
    S, v = api.S, api.v
    if mode == "dense":
        return {w: f"{S('NX')} x {S('N' + w.upper())} column-major (dense)" for w in "xup"}
    return {w: f"{S('JAC_' + w.upper() + '_NNZ')} values in compressed-column order "
               f"({v}_jac_{w}_colind, {v}_jac_{w}_row)" for w in "xup"}


def _add_ode_functions(api, mode):
    """rhs, jac, jvp and vjp: the functions that factor M and test its pivots."""
    a_t, a_x, a_u, a_p, S, v = api.a_t, api.a_x, api.a_u, api.a_p, api.S, api.v
    nx, nu, np_, npiv, npsc = api.nx, api.nu, api.np, api.npiv, api.npsc
    jdoc = _jacobian_docs(api, mode)
    nnz = {w: api.funs["jac"].nnz_out(k) for k, w in enumerate("xup")}
    api.add("rhs", "rhs", "State derivative xdot = f(t, x, u, p): kinematics q' = K(q) v and "
            "the accelerations from M v' = f (+ A^T lambda), solved by LDL^T.",
            [a_t, a_x, a_u, a_p,
             Arg("xdot", "double *", S("NX"), "d(x)/dt, in the order of x", True)],
            [("xdot", nx), ("piv", npiv), ("psc", npsc)], pivots=npiv,
            returns=_RETURNS_PIV, slots=api.piv_slots())
    api.add("jac", "jac", "Jacobians of xdot by implicit differentiation of M v' = f "
            "(the factorization is reused, never differentiated).",
            [a_t, a_x, a_u, a_p,
             Arg("dfdx", "double *", "", "d(xdot)/dx: " + jdoc["x"], True),
             Arg("dfdu", "double *", "", "d(xdot)/du: " + jdoc["u"], True),
             Arg("dfdp", "double *", "", "d(xdot)/dp: " + jdoc["p"], True)],
            [("dfdx", nnz["x"]), ("dfdu", nnz["u"]), ("dfdp", nnz["p"]), ("piv", npiv),
             ("psc", npsc)], pivots=npiv, returns=_RETURNS_PIV, slots=api.piv_slots())
    api.add("jvp", "jvp", "Jacobian-vector product dxdot = J [dx; du; dp], with "
            "J = d(xdot)/d(x, u, p), by forward mode on the implicit form and one solve "
            "with the factors of the ODE (about 3 rhs evaluations).",
            [a_t, a_x, a_u, a_p,
             Arg("dx", "const double *", S("NX"), "seed for x (NULL: zero)"),
             Arg("du", "const double *", S("NU"), "seed for u (NULL: zero)"),
             Arg("dp", "const double *", S("NP"), "seed for p (NULL: zero)"),
             Arg("xdot", "double *", S("NX"), "xdot, as " + v + "_rhs", True),
             Arg("dxdot", "double *", S("NX"), "J [dx; du; dp]", True)],
            [("xdot", nx), ("dxdot", nx), ("piv", npiv), ("psc", npsc)], pivots=npiv,
            returns=_RETURNS_PIV, extra_in=[("dx", nx), ("du", nu), ("dp", np_)],
            slots=api.piv_slots())
    api.add("vjp", "vjp", "Vector-Jacobian product [x_bar; u_bar; p_bar] = J^T xdot_bar, by "
            "one solve with the factors of the ODE and reverse mode on the implicit form.",
            [a_t, a_x, a_u, a_p,
             Arg("xdot_bar", "const double *", S("NX"), "adjoint seed (NULL: zero)"),
             Arg("x_bar", "double *", S("NX"), "J_x^T xdot_bar", True),
             Arg("u_bar", "double *", S("NU"), "J_u^T xdot_bar", True),
             Arg("p_bar", "double *", S("NP"), "J_p^T xdot_bar", True)],
            [("x_bar", nx), ("u_bar", nu), ("p_bar", np_), ("piv", npiv), ("psc", npsc)],
            pivots=npiv, returns=_RETURNS_PIV, extra_in=[("xdot_bar", nx)],
            slots=api.piv_slots())


def _add_evaluations(api):
    """mass_matrix, forcing, energy, momentum and outputs."""
    a_t, a_x, a_u, a_p, S, v = api.a_t, api.a_x, api.a_u, api.a_p, api.S, api.v
    nv = api.nv
    m_details = [f"M is written even when {_NOT_PD} is returned (to inspect it); an M with a "
                 f"NaN or infinite entry gives {_NONFINITE} instead (tested before the pivots)."]
    if api.nc:
        m_details.append("With constraints M itself may be singular (e.g. redundant frame angles, "
                         "Samin 1975 sec. 3); the status tests the pivots of Mt = M + rho A^T A, "
                         "the matrix " + v + "_rhs factors (see FLEXGEN_PIVOT_TOL).")
    mm = api.funs["mass_matrix"]
    npm = mm.numel_out(mm.index_out("pivots"))      # nv, and the auxiliary velocities' (structured path)
    api.add("mass_matrix", "mass_matrix", "Mass matrix M(t, q, p) = d2T/dv2 of the speeds.",
            [a_t, a_x, a_p, Arg("M", "double *", "", f"{S('NV')} x {S('NV')} column-major "
                                 "(symmetric)", True)],
            [("M", nv * nv), ("piv", npm), ("psc", npm)], pivots=npm, details=m_details,
            returns=_RETURNS_PIV, slots=[("piv", npm), ("psc", npm)]).finite_first = True
    api.add("forcing", "forcing", "Generalized forces f of M v' = f (+ A^T lambda): gyroscopic, "
            "potential, dissipative and applied terms.",
            [a_t, a_x, a_u, a_p, Arg("f", "double *", S("NV"), "in the order of the speeds", True)],
            [("f", nv)], returns=_RETURNS)
    api.add("energy", "energy", "Energies e = [T, V, T + V, Jacobi integral dT/dv . v - L].",
            [a_t, a_x, a_p, Arg("e", "double *", "4", "[T, V, T+V, Jacobi] [J]", True)],
            [("e", 4)], returns=_RETURNS)
    api.add("momentum", "momentum", "Total angular momentum, inertial components."
            + ("" if api.has_momentum else " This model declares none: h is written as 0."),
            [a_t, a_x, a_p, Arg("h_inertial", "double *", "3", "[h1, h2, h3] [kg*m^2/s]", True)],
            [("h_inertial", 3)], returns=_RETURNS)
    api.add("outputs", "outputs", "Named outputs y(t, x, u, p), in the order of "
            + v + "_output_names." + (" This model has none (NY = 0)." if api.ny == 0 else ""),
            [a_t, a_x, a_u, a_p, Arg("y", "double *", S("NY"), "outputs", True)],
            [("y", api.ny)], returns=_RETURNS)


def _add_dae_functions(api):
    """dae_residual, multipliers and constraints of a constrained model."""
    a_t, a_x, a_u, a_p, S, v = api.a_t, api.a_x, api.a_u, api.a_p, api.S, api.v
    nx, nc, npiv, npsc, baumgarte = api.nx, api.nc, api.npiv, api.npsc, api.model.baumgarte
    cnames = ", in the order of " + v + "_constraint_names"
    a_z = Arg("z", "const double *", S("NZ"), "multipliers lambda of M v' = f + A^T lambda"
              + cnames)
    api.add("dae_residual", "dae_residual", "Residual of the index-1 DAE form F(t, x, xdot, z, "
            "u, p) = 0 of this constrained model, z = lambda the multipliers: res = [q' - K(q) v; "
            "M v' - f - A^T z; A v' - r].  It vanishes at x, xdot = " + v + "_rhs and z = "
            + v + "_multipliers; d res / d(v', z) is the KKT matrix [M A^T; A 0].",
            [a_t, a_x, Arg("xdot", "const double *", S("NX"), "[q'; v'], in the order of x"),
             a_z, a_u, a_p,
             Arg("res", "double *", f"{S('NX')} + {S('NZ')}",
                 f"res[0..{S('NQ')}-1] = q' - K(q) v (kinematics, in the order of the "
                 f"coordinates); res[{S('NQ')}..{S('NX')}-1] = M v' - f - A^T z (dynamics, in "
                 f"the order of the speeds); res[{S('NX')}..{S('NX')}+{S('NZ')}-1] = A v' - r "
                 "(the rows at acceleration level: g differentiated twice, a once"
                 + (f", with Baumgarte rate {baumgarte!r} 1/s" if baumgarte
                    else ", no Baumgarte terms") + ")" + cnames, True)],
            [("res", nx + nc)], returns=_RETURNS, extra_in=[("xdot", nx), ("z", nc)],
            details=["No factorization: xdot and z are arbitrary; NULL for xdot or z means "
                     "zero."])
    api.add("multipliers", "rhs", "Constraint multipliers lambda of the explicit ODE "
            "(M v' = f + A^T lambda, A v' = r), consistent with " + v + "_rhs: the same "
            "CasADi function, the KKT system solved by the same factorization.",
            [a_t, a_x, a_u, a_p, Arg("z", "double *", S("NZ"), "lambda" + cnames, True)],
            [("0", nx), ("piv", npiv), ("psc", npsc), ("z", nc)], pivots=npiv,
            returns=_RETURNS_PIV, slots=api.piv_slots())
    api.add("constraints", "constraints", "Constraint residuals c(t, x, p): g(q, t) of the "
            "holonomic rows, a(q, v, t) of the velocity rows.  Zero on a consistent state; "
            "the ODE enforces them only at acceleration level, so monitor their drift.",
            [a_t, a_x, a_p, Arg("c", "double *", S("NZ"), "residuals" + cnames, True)],
            [("c", nc)], returns=_RETURNS)


def _add_linearize(api, mode):
    """linearize: dense A, B from the CasADi function jac (a sparse variant
    scatters dfdx and dfdu from work slots after jac's)."""
    S, v = api.S, api.v
    jac = next(f for f in api.fns if f.name == "jac")
    slots, work = dict(jac.slots), jac.work
    if mode == "sparse":
        nnz_x, nnz_u = api.funs["jac"].nnz_out(0), api.funs["jac"].nnz_out(1)
        slots.update(jx=jac.work, ju=jac.work + nnz_x)
        work = jac.work + nnz_x + nnz_u
    api.fns.append(Fn(
        "linearize", "State-space matrices A = d(xdot)/dx and B = d(xdot)/du at "
        "(t, x, u, p), dense whatever the Jacobian layout of this variant.",
        [api.a_t, api.a_x, api.a_u, api.a_p,
         Arg("A", "double *", "", f"{S('NX')} x {S('NX')} column-major", True),
         Arg("B", "double *", "", f"{S('NX')} x {S('NU')} column-major", True)],
        key="jac", kind="linearize", pivots=api.npiv, work=max(work, 1), slots=slots,
        sz_arg=jac.sz_arg, sz_res=jac.sz_res, checks_in=list(api.std_in), pre=jac.pre,
        nullchecks=list(jac.nullchecks),
        details=["To linearize about the declared operating point, call "
                 f"{v}_operating_point first (x0 holds at t = 0)."],
        returns=_RETURNS_PIV))


def _check_params_layout(api):
    """Work layout of check_params: slots ``x0`` (NX), ``piv`` (NV), ``psc``
    (NV) and ``g`` (the conditions) first, then ``cw``, the CasADi work of
    conditions, operating_point and mass_matrix (called one after another)."""
    ncond = len(api.model.conditions)
    slots, off = {}, 0
    for name, n in (("x0", api.nx), ("piv", api.nv), ("psc", api.nv), ("g", ncond)):
        slots[name] = off
        off += n
    slots["cw"] = off
    cw = max(api.cw.get(k, 0) for k in ("conditions", "operating_point", "mass_matrix"))
    return slots, off + cw


def _add_parameter_functions(api):
    """check_params (domains, conditions, the pivot test of M at the
    operating point) and operating_point."""
    S, v, funs = api.S, api.v, api.funs
    slots, work = _check_params_layout(api)
    keys = [k for k in ("conditions", "operating_point", "mass_matrix") if k in funs]
    sz_arg, sz_res = (max(getattr(funs[k], a)() for k in keys) for a in ("sz_arg", "sz_res"))
    a_p = Arg("p", "const double *", S("NP"), "parameters" + (" (may be NULL: " + S("NP")
                                                               + " is 0)" if not api.np else ""),
              required=api.np > 0)
    api.fns.append(Fn(
        "check_params", "Validate parameters, in this order: every one finite and inside "
        "its domain (>0, >=0); the model's conditions g(p) >= 0; the mass matrix at the "
        "operating point at t = 0 (x0 of " + v + "_operating_point) passes the pivot test of "
        "FLEXGEN_PIVOT_TOL.  Python's parameter validation (linearize, simulate, the FMU "
        "exporter) applies the same rule.",
        [a_p, Arg("bad_index", "int *", "", "the index of the first invalid parameter (for a "
                  "failed condition, the first parameter it uses); -1 when no single "
                  "parameter is to blame (OK, MASS_NOT_PD, NONFINITE)", True)],
        key=None, kind="check_params", work=max(work, 1), slots=slots, sz_arg=sz_arg,
        sz_res=sz_res, nullchecks=["p"] if api.np else [],
        details=["Call it once whenever p changes: the evaluation functions do not re-check "
                 "the parameters."],
        returns=f"{_OK}, {_BAD_PARAM} (*bad_index = the parameter), {_NOT_PD} (M(x0(p)) not "
        f"positive definite at t = 0), {_NONFINITE} (the operating point is not finite), "
        f"{_BAD_ARG} (p or work NULL)"))
    op = funs["operating_point"]
    api.fns.append(Fn(
        "operating_point", "The model's operating point at t = 0 (x0, u0) as a function "
        "of the parameters; cyclic coordinates then advance at their steady rates.",
        [a_p, Arg("x0", "double *", S("NX"), "state", True),
         Arg("u0", "double *", S("NU"), "inputs", True)],
        key="operating_point", kind="operating_point",
        work=max(work, api.cw["operating_point"], 1), sz_arg=op.sz_arg(), sz_res=op.sz_res(),
        nullchecks=["p"] if api.np else [],
        details=["It runs " + v + "_check_params first and returns its status if that fails."],
        returns=f"{_OK}, or the status of " + v + f"_check_params ({_BAD_PARAM}, {_NOT_PD}, "
        f"{_NONFINITE}, {_BAD_ARG})"))


# ----- templates ------------------------------------------------------------------

def _c_comment(s):
    s = str(s).replace("*/", "* /").replace("/*", "/ *")
    return s.encode("ascii", "replace").decode("ascii")


def _c_string(s):
    s = str(s).encode("ascii", "replace").decode("ascii")
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _c_double(v):
    r = repr(float(v))
    if r in ("inf", "-inf", "nan"):
        raise ModelDefinitionError(f"cannot print {r} as a C constant")
    return r


def _md(s):
    return str(s).replace("|", "\\|").replace("\n", " ")


def environment():
    """The jinja2 environment of the templates: C and Markdown filters, and
    the status codes (:data:`generator.core.status.STATUSES`) as ``statuses``."""
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATES),
                             undefined=jinja2.StrictUndefined, keep_trailing_newline=True,
                             trim_blocks=True, lstrip_blocks=True, autoescape=False)
    env.filters.update(c_comment=_c_comment, c_string=_c_string, c_double=_c_double, md=_md,
                       format_null=lambda n: f"{n} == 0")
    env.globals["statuses"] = status.STATUSES
    return env


def _signature(fn, work=False):
    parts = [f"{a.ctype}{'' if a.ctype.endswith('*') else ' '}{a.name}" for a in fn.args]
    if work:
        parts.append("double *work")
    return ", ".join(parts) if parts else "void"


def model_hash(meta, names=None):
    """sha256 (hex) of ``<variant>.json``: the text :func:`metadata.to_json`
    gives for ``meta`` with, when ``names`` (the file names of the variant)
    are given, the ``files`` list the writer adds (every name and the JSON's
    own, sorted; :func:`generator.app.export.variant_files`).  The header's
    ``<V>_MODEL_HASH``; ``tests/codegen/test_contract.py`` checks it against
    the written file."""
    if names is not None:
        meta = dict(meta, files=sorted(names))
    return hashlib.sha256(metadata.to_json(meta).encode("utf-8")).hexdigest()


#: The files :func:`render` writes from the templates (``{v}``: the variant).
TEMPLATE_FILES = (("{v}.h", "model.h.j2"), ("{v}.c", "model.c.j2"),
                  ("{v}_external.c", "external.c.j2"), ("README.md", "README.md.j2"),
                  ("Makefile", "Makefile.j2"), ("demo.c", "demo.c.j2"))


def render(info, meta):
    """A dict file name -> text of every file of the variant (all but
    ``<variant>.json``, which is ``metadata.to_json(meta)`` plus the list of
    the files)."""
    env = environment()
    v = info.v
    cs = casadi_sources(info)
    names = list(cs) + [n.format(v=v) for n, _ in TEMPLATE_FILES] + [f"{v}.json"]
    ctx = dict(i=info, m=info.model, meta=meta, sig=_signature,
               model_hash=model_hash(meta, names), **external.context(info))
    ctx["units"] = [(n[:-2], _unit_flags(cs[n])) for n in c_sources(v, info.stages)[1:]]
    ctx["large_kib"] = LARGE_UNIT_BYTES // 1024
    files = dict(cs)
    for name, template in TEMPLATE_FILES:
        files[name.format(v=v)] = env.get_template(template).render(**ctx)
    return files


def _unit_flags(text):
    """The Makefile variable that compiles a CasADi unit of this size (the
    same rule as :func:`generator.codegen.build.default_opt`)."""
    return "LARGE_CFLAGS" if is_large_unit(len(text.encode())) else "CASADI_CFLAGS"


def c_api_metadata(info):
    """The ``c_api`` section of ``<variant>.json``."""
    return {
        "prefix": info.v,
        "language": "C99",
        "license": LICENSE,
        "files": c_headers(info.v) + c_sources(info.v, info.stages),
        "work_size": info.work_size,
        "stack_limit_doubles": STACK_LIMIT_DOUBLES,
        "stack_temporaries_doubles": info.stack_doubles,
        "plain_forms": [f.name for f in info.fns if f.plain],
        "jacobian": info.mode,
        "jacobian_nnz": info.nnz,
        "pivot_tol": PIVOT_TOL,
        "status": {s.name: s.value for s in status.STATUSES},
        "energy": ["T", "V", "T+V", "jacobi"],
        "nz": info.nz,
        "constraint_names": [r for r, _, _ in info.constraints],
        "pivot_scales": ["|Mt_kk|, Mt = M + rho A^T A, rho = tr M / tr A^T A, for the first nv "
                         "pivots", "|S_jj|, S = A Mt^-1 A^T, for the last nc pivots"]
        if info.nc else ["|M_kk| for the nv pivots"] + (
            [f"|K_kk| for the last {info.naux}: K is M augmented by the auxiliary velocity of the "
             "mass-centre coupling (docs/structured.md), positive definite exactly when M is"]
            if info.naux else []),
        "demo_step": info.demo_step,
        "casadi_external": {"source": f"{info.v}_external.c", "make_target": "casadi",
                            "library": f"build/lib{info.v}_casadi.so",
                            "casadi_int": "long long int",
                            "functions": [w.name for w in external.describe(info)]},
    }
