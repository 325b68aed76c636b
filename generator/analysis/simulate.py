"""Nonlinear simulation with CasADi's CVODES.

Method: Adams-Moulton (non-stiff, the default) or BDF with Newton iterations
on the exact SX Jacobian (``method="bdf"``, the default for models flagged
``stiff``, e.g. continua with high modal frequencies or a deploying beam
whose stiffness grows like L^-3).  Tolerances: relative 1e-11, absolute 1e-12
and no largest step unless given (``rtol``, ``atol``, ``max_step``, or the
defaults of :func:`integration_options`).  Energy (or the Jacobi integral)
of conservative models is then conserved to ~1e-9 relative over tens of
periods.

Inputs may vary (:mod:`generator.analysis.inputs`: tables, callables,
casadi.Function feedback); the integration restarts at every table row and
control sample (and at the model's breakpoints), each segment with its own
input parameters, so steps and kinks of u are exact.  The result
(:class:`~generator.analysis.trajectory.Trajectory`) has the states,
energies, named outputs and inputs at every sample, with units.
"""
import collections
import contextlib
import contextvars
import io
import math
import re
import warnings

import casadi as ca
import numpy as np

from ..core import budget
from ..core.declarations import finite_number
from ..core.errors import (ConstraintError, DomainError, NonFiniteError, SimulationError, UnknownNameError,
                           ValueTypeError)
from ..core.fileio import check_interrupt
from ..core.linearize import operating_point_expr
from . import inputs as input_schedules
from .trajectory import Trajectory

RTOL, ATOL = 1e-11, 1e-12
METHODS = ("adams", "bdf")
#: Most output samples of one simulation (t_end / dt).
MAX_SAMPLES = 1_000_000
#: Most memory the samples of one simulation may take.
MAX_BYTES = 2 * 2**30
#: CVODES steps allowed within one output interval.
MAX_STEPS = 1_000_000
#: The integration is split into at most this many CVODES calls (progress and Ctrl-C between them;
#: the time budget also stops a call), each of at least MIN_CHUNK output samples.
CHUNKS = 50
MIN_CHUNK = 200
#: |det B(th)| below which an Euler-angle attitude is declared at gimbal lock.
GIMBAL_TOL = 1e-4
#: Integrators of distinct output patterns kept per simulation (then one CVODES call per sample).
MAX_PATTERNS = 32
#: Right-hand sides (input structure x plant x integrator options) whose integrators are kept per model.
MAX_RHS = 8
_SETTINGS = contextvars.ContextVar("flexgen_integration", default={})


@contextlib.contextmanager
def integration_options(rtol=None, atol=None, max_step=None):
    """Defaults of :func:`simulate` within the block (the CLI's ``--rtol``,
    ``--atol``, ``--max-step`` for ``report``'s response): a value given to
    :func:`simulate` still wins; None keeps the outer default."""
    new = dict(_SETTINGS.get())
    new.update({k: v for k, v in (("rtol", rtol), ("atol", atol), ("max_step", max_step)) if v is not None})
    token = _SETTINGS.set(new)
    try:
        yield
    finally:
        _SETTINGS.reset(token)


def _setting(name, value, default):
    return value if value is not None else _SETTINGS.get().get(name, default)


def integration_default(name, default):
    """The value of ``name`` (rtol, atol, max_step) set by the enclosing
    :func:`integration_options`, else ``default`` (e.g. the report's own
    response tolerances, which the CLI's ``--rtol`` then overrides)."""
    return _setting(name, None, default)


def initial_state(model, eq, p, init=None):
    """The operating point at t = 0 overridden by absolute ``init`` values."""
    xt, u0s, _ = operating_point_expr(model, eq)
    x0, u0 = (np.array(a, float).ravel() for a in ca.Function("op", [eq.t, eq.p], [xt, u0s])(0.0, p))
    names = model.state_names
    for k, v in (init or {}).items():
        if k not in names:
            raise UnknownNameError("state", k, names, model.name)
        x0[names.index(k)] = float(v)
    return x0, u0


def consistent_state(model, x0, p, t=0.0, tol=1e-13):
    """Project ``x0`` onto the constraints: Newton on the holonomic residuals
    over the model's ``dependent`` coordinates (all coordinates, minimal-norm,
    if none are declared), then the velocity-level residuals solved for the
    dependent speeds.  Unconstrained models are returned unchanged."""
    eq = model.equations()
    if not eq.nc:
        return np.asarray(x0, float)
    x = np.array(x0, float)
    nq = eq.q.numel()
    dep = [model.state_names.index(n) for n in model.dependent] if model.dependent else list(range(nq))
    dep_v = [nq + k for k in dep] if model.dependent else list(range(nq, eq.nx))
    if model.dependent:
        names = [model.state_names[k] + "_dot" for k in dep]
        dep_v = [model.state_names.index(n) for n in names]
    Fg = ca.Function("g", [eq.t, eq.x, eq.p], [eq.holonomic, ca.jacobian(eq.holonomic, eq.x)])
    for _ in range(50):
        g, G = (np.array(a, float) for a in Fg(t, x, p))
        g = g.ravel()
        if not g.size or np.max(np.abs(g)) < tol:
            break
        x[dep] -= np.linalg.lstsq(G[:, dep], g, rcond=None)[0]
    else:
        rows = [c.name for c in model.constraints if c.kind == "holonomic" for _ in range(c.expr.numel())]
        bad = sorted({rows[k] for k in np.argsort(-np.abs(g))[:3] if abs(g[k]) >= tol})
        raise ConstraintError(f"{model.name}: could not make the initial state satisfy the constraints: "
                              f"residual {np.max(np.abs(g)):.2e} of {', '.join(map(repr, bad))} remains; "
                              "the constraints "
                              "are inconsistent (no state satisfies them all) or the initial state is "
                              "too far from them")
    Fa = ca.Function("a", [eq.t, eq.x, eq.p], [eq.cvel, ca.jacobian(eq.cvel, eq.x)])
    a, Ja = (np.array(v, float) for v in Fa(t, x, p))
    a = a.ravel()
    if a.size:
        x[dep_v] -= np.linalg.lstsq(Ja[:, dep_v], a, rcond=None)[0]   # a is affine in the speeds
    return x


def sample_times(t_end, dt):
    """The output times 0, dt, 2 dt, ... below ``t_end``, then ``t_end``
    itself: never a sample beyond it.  ``t_end`` and ``dt`` must be finite
    and > 0 and give at most :data:`MAX_SAMPLES` samples."""
    t_end = finite_number(t_end, "t_end", gt=0)
    dt = finite_number(dt, "dt (the output interval)", gt=0)
    ratio = t_end / dt
    if not ratio <= MAX_SAMPLES:
        raise DomainError(f"t_end / dt = {ratio:.3g} output samples, at most {MAX_SAMPLES:,} allowed: "
                          "raise dt or lower t_end")
    n = int(math.floor(ratio * (1 + 1e-12)))
    t = np.arange(n + 1, dtype=float) * dt
    if t_end - t[-1] > 1e-9 * dt:
        t = np.append(t, t_end)
    else:
        t[-1] = t_end
    return t


def check_arguments(model, t_end, dt, init=None, inputs=None, rtol=None, atol=None, x0=None, method=None,
                    max_step=None, control_period=None, input_hold="linear"):
    """Everything :func:`simulate` is given, checked before any work: the
    sample grid (:func:`sample_times`), tolerances (rtol in [1e-15, 0.1],
    atol in (0, 1], max_step finite > 0), the method, known and finite
    ``init`` values, the ``inputs`` (:func:`generator.analysis.inputs.describe`:
    names, shapes, finiteness), ``x0`` of the right length and finite, and
    the memory of the result.  Returns the grid and the normalized inputs
    ``(kind, value)`` of ``describe`` (a table is then validated once)."""
    grid = sample_times(t_end, dt)
    finite_number(_setting("rtol", rtol, RTOL), "rtol (relative tolerance)", ge=1e-15, le=0.1)
    finite_number(_setting("atol", atol, ATOL), "atol (absolute tolerance)", gt=0, le=1.0)
    if _setting("max_step", max_step, None) is not None:
        finite_number(_setting("max_step", max_step, None), "max_step (largest integrator step)", gt=0)
    if method is not None and method not in METHODS:
        raise UnknownNameError("integration method", method, METHODS, model.name)
    _finite_values(init, model.state_names, "state", model.name, "initial value")
    described = input_schedules.describe(model, inputs, control_period, input_hold, grid[-1])
    nx = len(model.state_names)
    if x0 is not None:
        x = np.asarray(x0, dtype=object).ravel()
        if x.size != nx:
            raise ValueTypeError(f"x0 of {model.name} needs {nx} values (the states), got {x.size}")
        for k, v in enumerate(x):
            finite_number(v, f"x0[{k}] ({model.state_names[k]})")
    need = len(grid) * (nx + len(model.outputs) + len(model.input_names) + 4) * 8 * 3
    if need > MAX_BYTES:
        raise DomainError(f"simulating {model.name} ({nx} states) at {len(grid):,} samples needs about "
                          f"{need / 2**30:.1f} GiB, at most {MAX_BYTES / 2**30:.0f} GiB allowed: raise dt")
    return grid, described


def _finite_values(values, names, kind, where, what):
    if values is None:
        return
    if not isinstance(values, dict):
        raise ValueTypeError(f"{kind} values must be a dict name -> number, got {values!r}")
    for k, v in values.items():
        if k not in names:
            raise UnknownNameError(kind, k, names, where)
        finite_number(v, f"{what} of {k!r}")


def simulate(model, t_end, dt, params=None, init=None, inputs=None, rtol=None, atol=None, x0=None,
             method=None, progress=None, plant=None, max_step=None, control_period=None, input_hold="linear"):
    """Integrate the nonlinear ODE from the operating point (or ``x0``) and
    sample at 0, dt, 2 dt, ... and ``t_end`` (:func:`sample_times`).

    ``inputs``: constants, a table, a callable or a casadi.Function
    (:mod:`generator.analysis.inputs`; ``control_period`` samples a
    feedback, ``input_hold`` interpolates a table).  Tolerances: ``rtol``
    (default 1e-11), ``atol`` (1e-12), ``max_step`` (CVODES' largest step,
    default unbounded), or those of :func:`integration_options`.

    Before integrating: every argument is checked (:func:`check_arguments`),
    the parameters against their domains and conditions, the initial state,
    inputs and right-hand side for finiteness and the mass matrix (and the
    constraint matrix) for positive pivots; the integration runs under the
    time budget (:mod:`generator.core.budget`).  ``progress(t, t_end)`` is
    called as the integration advances.  ``plant``: None (the SX equations on
    CasADi's virtual machine) or ``{"rhs": F, "jac": G}``, any CasADi
    Functions with the function table's rhs and jac signatures, e.g.
    ``casadi.external`` ones of a compiled library
    (:func:`generator.analysis.integrator.plant_function`)."""
    grid, (kind, value) = check_arguments(model, t_end, dt, init, inputs, rtol, atol, x0, method, max_step,
                                          control_period, input_hold)
    rtol, atol = _setting("rtol", rtol, RTOL), _setting("atol", atol, ATOL)
    max_step = _setting("max_step", max_step, None)
    eq = model.equations()
    pv = model.resolve_params(params)
    p = np.array([pv[n] for n in model.param_names], float)
    xi, u0 = initial_state(model, eq, p, init)
    if x0 is not None:
        xi = np.array([float(v) for v in np.asarray(x0, dtype=object).ravel()])
    sched = input_schedules.schedule(model, kind, value, u0, control_period)
    _check_finite(model, "initial state", model.state_names, xi)
    _check_finite(model, "nominal input", model.input_names, sched.u0)
    xi = consistent_state(model, xi, p)
    _check_start(model, xi, sched.at(0.0, xi, p), p)
    method = method or ("bdf" if model.stiff else "adams")
    opts = {"abstol": float(atol), "reltol": float(rtol), "max_num_steps": MAX_STEPS,
            "linear_multistep_method": method}
    if max_step is not None:
        opts["max_step_size"] = float(max_step)
    where = f"integrating {model.name} to t = {grid[-1]:g}"
    with budget.phase(where):
        xf = _integrate(model, eq, plant, opts, xi, grid, p, sched, progress)
    X = np.vstack([xi, xf])
    _gimbal_check(model, eq, X)
    U = np.asarray(sched.values(grid, X, p), float).reshape(len(grid), len(model.input_names))
    Fs = model.functions()
    e = np.array(Fs["energy"].map(len(grid))(grid, X.T, np.tile(p, (len(grid), 1)).T), float)
    y = None
    if eq.y.numel():
        y = np.array(Fs["outputs"].map(len(grid))(grid, X.T, U.T, np.tile(p, (len(grid), 1)).T), float).T
    units = dict(zip(model.state_names, model.state_units))
    units.update({s.name: s.unit for s in model.inputs})
    units.update({s.name: s.unit for s, _ in model.outputs})
    return Trajectory(grid, X, model.state_names, {"T": e[0], "V": e[1], "E": e[2], "jacobi": e[3]}, y,
                      output_names=list(model.output_names), u=U, input_names=list(model.input_names),
                      units=units)


def _dae(model, eq, plant, sched):
    """The DAE dict ``{"x", "p", "t", "ode"}`` with ``p = [w; p]`` (the
    schedule's segment parameters, then the model's): the right-hand side
    f(t, x, u(t, x, w, p), p) of the SX equations (or the Function plant),
    in SX when everything is SX, else MX."""
    nw, np_ = sched.nw, eq.p.numel()
    if plant is not None:
        from .integrator import plant_dae
        f = plant_dae(model, eq, plant, function=True)           # f(t, x, [u; p])
        S = ca.MX
    else:
        f = None
        S = ca.MX if sched.mx else ca.SX
    if S is ca.SX:
        t, x, wp = eq.t, eq.x, ca.SX.sym("wp", nw + np_)
        u = sched.u_expr(t, x, wp[:nw], wp[nw:])
        ode = ca.substitute(eq.xdot, ca.vertcat(eq.u, eq.p), ca.vertcat(u, wp[nw:]))
        return {"x": x, "p": wp, "t": t, "ode": ode}
    t, x, wp = ca.MX.sym("t"), ca.MX.sym("x", eq.nx), ca.MX.sym("wp", nw + np_)
    u = sched.u_expr(t, x, wp[:nw], wp[nw:])
    if f is None:
        f = ca.Function("rhs_sx", [eq.t, eq.x, eq.u, eq.p], [eq.xdot])
        return {"x": x, "p": wp, "t": t, "ode": f(t, x, u, wp[nw:])}
    return {"x": x, "p": wp, "t": t, "ode": f(t, x, ca.vertcat(u, wp[nw:]))}


def _check_finite(model, what, names, values):
    bad = [(n, v) for n, v in zip(names, values) if not math.isfinite(v)]
    if bad:
        shown = ", ".join(f"{n} = {v!r}" for n, v in bad[:4])
        raise NonFiniteError(f"{what} of {model.name} is not finite: {shown} (check the parameters and "
                             "the --init/--input values)")


def _check_start(model, x0, u0, p):
    """Before integrating: the mass matrix (and A M^-1 A^T) has positive
    pivots and the right-hand side is finite at the initial state."""
    from ..core.linearize import check_mass_matrix
    F = model.functions()
    out = F["rhs"](t=0.0, x=x0, u=u0, p=p)
    piv = np.array(out["pivots"], float).ravel()
    if not np.all(np.isfinite(piv)):
        raise NonFiniteError(f"mass matrix of {model.name} is not finite at the initial state "
                             "(check the parameters and the initial state)")
    check_mass_matrix(model, F, 0.0, x0, p, where="at the initial state")
    xdot = np.array(out["xdot"], float).ravel()
    _check_finite(model, "the right-hand side (time derivative) at the initial state",
                  [f"d({n})/dt" for n in model.state_names], xdot)


def _integrate(model, eq, plant, opts, xi, grid, p, sched, progress=None):
    """CVODES over ``grid`` (the integrators of :func:`_segments`), restarting at every stop: the input schedule's
    (table rows, control samples: the segment parameters w of u change
    there, :mod:`generator.analysis.inputs`) and the model's
    ``breakpoints`` (times at which a prescribed motion's velocity jumps,
    e.g. the end of a constant-rate deployment, where L_ddot is impulsive).
    Across a breakpoint the generalized momenta p_v = dT/dv are continuous
    (the impulsive Lagrange equation: Delta p_v = 0 because dL/dq stays
    bounded), so v+ = v- + M(t+)^-1 (p_v(t-, x-) - p_v(t+, x-)); driven
    speeds keep their value.  Between stops the samples are integrated in
    chunks of equally many (at most :data:`CHUNKS` calls without stops) so
    that the time budget, Ctrl-C and the progress callback act between them."""
    tb = sorted({float(ca.Function("tb", [eq.p], [ca.SX(b)])(p)) for b in getattr(model, "breakpoints", ())})
    tb = {t for t in tb if grid[0] < t < grid[-1]}
    stops = sorted(tb | set(sched.stops(float(grid[-1]))))
    seg = _segments(model, eq, plant, sched, opts)
    J = ca.Function("jump", [eq.t, eq.x, eq.p], [ca.gradient(eq.T, eq.v), eq.M]) if tb else None
    nq = eq.q.numel()
    n = len(grid) - 1
    per = max(MIN_CHUNK, -(-n // CHUNKS))
    x, out, j = np.asarray(xi, float).copy(), [], 1
    edges = [float(grid[0])] + stops + [float(grid[-1])]
    shown = [edges[0], (edges[-1] - edges[0]) / (4 * CHUNKS)]
    for a, b in zip(edges[:-1], edges[1:]):
        P = np.concatenate([np.asarray(sched.params(a, x, p), float).ravel(), p])
        ts = []
        while j <= n and grid[j] <= b:
            ts.append(float(grid[j]))
            j += 1
        # a segment ending at a breakpoint stops 8 ulp short of it, so that no
        # right-hand side is evaluated on the far side of the jump
        end = b - 8 * np.spacing(b) if b in tb else b
        times = [t for t in ts if t < b] + [end]
        flags = [True] * (len(times) - 1) + [bool(ts and ts[-1] == b and b not in tb)]
        t0 = a
        for g in range(0, len(times), per):
            grp = times[g:g + per]
            xs = seg.run(x, t0, grp[-1], _taus(t0, grp), P, sched)
            out.extend(xx for xx, keep in zip(xs, flags[g:g + per]) if keep)
            x, t0 = np.array(xs[-1], float), grp[-1]
            if t0 - shown[0] >= shown[1] or t0 == edges[-1]:
                shown[0] = t0
                _advanced(model, t0, grid[-1], progress)
        if b in tb:
            eps = 1e-10 * max(1.0, abs(b))
            p_minus, _ = (np.array(v, float) for v in J(b - eps, x, p))
            p_plus, Mp = (np.array(v, float) for v in J(b + eps, x, p))
            x[nq:] += np.linalg.solve(Mp, (p_minus - p_plus).ravel())
            if ts and ts[-1] == b:
                out.append(x.copy())       # at a breakpoint: the state just after (right-continuous)
    return np.array(out)


def _taus(t0, times):
    """The output times ``times`` (after ``t0``) on the normalized interval [0, 1]."""
    if len(times) == 1:
        return [1.0]
    t1 = times[-1]
    steps = np.diff([t0] + list(times))
    if np.all(np.abs(steps - steps[0]) <= 1e-9 * abs(steps[0])):     # equal spacing: one integrator for all
        taus = [k / len(times) for k in range(1, len(times) + 1)]
    else:
        taus = [(t - t0) / (t1 - t0) for t in times]
    taus[-1] = 1.0
    return taus


def _advanced(model, t, t_end, progress):
    """Between two integrator calls: note how far it got, honour Ctrl-C and the budget."""
    budget.note(f"reached t = {t:.6g}")
    check_interrupt()
    budget.check()
    if progress is not None:
        progress(t, t_end)


def _segments(model, eq, plant, sched, opts):
    """The :class:`_Segments` of this right-hand side and these options:
    cached on the equations (at most :data:`MAX_RHS` of them, least recently
    used dropped), so that repeated simulations of one model with inputs of
    the same structure (a campaign's runs with an input file or a
    casadi.Function controller, sampled controllers) build the DAE and the
    CVODES integrators once, not per run.  A continuous Python callable
    holds per-run state and is never cached."""
    st = sched.structure()
    if st is None:
        return _Segments(model, _dae(model, eq, plant, sched), opts)
    key, keep = st
    plant_key = None if plant is None else tuple((k, id(v)) for k, v in sorted(plant.items()))
    k = (key, plant_key, tuple(sorted(opts.items())))
    cache = eq.__dict__.setdefault("_simulation_segments", collections.OrderedDict())
    if k in cache:
        cache.move_to_end(k)
        return cache[k][0]
    seg = _Segments(model, _dae(model, eq, plant, sched), opts)
    cache[k] = (seg, keep, plant)
    while len(cache) > MAX_RHS:
        cache.popitem(last=False)
    return seg


class _Segments:
    """CVODES on the normalized interval tau in [0, 1] of a segment [ta, tb]
    (x' = (tb - ta) f(ta + tau (tb - ta), x)): one integrator per output
    pattern (at most :data:`MAX_PATTERNS`, then one call per output time),
    reused for every segment (and, through :func:`_segments`, every run)."""

    def __init__(self, model, dae, opts):
        self.model, self.opts = model, opts
        S = type(dae["x"])                   # SX, or MX for a Function plant or a callback
        ta, tb, tau = S.sym("ta"), S.sym("tb"), S.sym("tau")
        span = tb - ta
        self.dae = {"x": dae["x"], "p": ca.vertcat(dae["p"], ta, tb), "t": tau,
                    "ode": span * ca.substitute(dae["ode"], dae["t"], ta + tau * span)}
        self._cache = {}

    def run(self, x, ta, tb, taus, P, sched):
        """The states at ``ta + tau (tb - ta)`` for each tau of ``taus`` (the
        last 1), with parameters ``P`` = [w; p] of the run's ``sched``."""
        key = tuple(taus)
        if key not in self._cache and len(self._cache) >= MAX_PATTERNS and len(key) > 1:
            xs, t0 = [], ta
            for tau in key:
                t1 = tb if tau == 1.0 else ta + tau * (tb - ta)
                xs.append(self.run(x if not xs else xs[-1], t0, t1, [1.0], P, sched)[-1])
                t0 = t1
            return xs
        if key not in self._cache:
            self._cache[key] = ca.integrator("flexgen_sim", "cvodes", self.dae, 0.0, list(taus), self.opts)
        buf = io.StringIO()
        try:
            with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
                r = self._cache[key](x0=x, p=np.concatenate([P, [ta, tb]]))["xf"]
        except RuntimeError as exc:
            sched.raise_pending()
            reached = re.search(r"At t = ([-+0-9.eE]+)", buf.getvalue())
            if reached:                 # CVODES's own time is tau in [0, 1]
                budget.note(f"reached t = {ta + float(reached.group(1)) * (tb - ta):.6g}")
            check_interrupt()
            budget.check()
            raise _failure(self.model, exc, buf.getvalue(), ta, tb) from None
        xs = np.array(r, float).T
        if not np.all(np.isfinite(xs)):
            raise SimulationError(f"integration of {self.model.name} gave a non-finite state between "
                                  f"t = {ta:.6g} and {tb:.6g} (the motion diverged)")
        return list(xs)


#: CVODES return flags and what they mean for the user.
_FLAGS = {
    "CV_TOO_MUCH_WORK": "more than {steps:,} steps within one output interval: the motion is too fast "
                        "(or too stiff) for the method at this tolerance; use a smaller dt or --method bdf",
    "CV_RHSFUNC_FAIL": "the right-hand side became non-finite (NaN or Inf): the motion diverged",
    "CV_FIRST_RHSFUNC_ERR": "the right-hand side is not finite at the start of the interval",
    "CV_REPTD_RHSFUNC_ERR": "the right-hand side became non-finite (NaN or Inf): the motion diverged",
    "CV_UNREC_RHSFUNC_ERR": "the right-hand side became non-finite (NaN or Inf): the motion diverged",
    "CV_CONV_FAILURE": "the corrector did not converge: a singularity, a finite-time blow-up or a "
                       "stiffness the method cannot resolve (try --method bdf)",
    "CV_ERR_FAILURE": "the error test failed repeatedly: a singularity or a finite-time blow-up "
                      "(try --method bdf)",
    "CV_TOO_CLOSE": "the output interval is too short for the integrator",
    "CV_LSETUP_FAIL": "the linear solver failed (a singular iteration matrix)",
    "CV_LSOLVE_FAIL": "the linear solver failed (a singular iteration matrix)",
}


def _failure(model, exc, captured, ta, tb):
    """A :class:`SimulationError` in plain words for a failed CVODES call."""
    text = f"{exc}\n{captured}"
    reason = next((msg for flag, msg in _FLAGS.items() if flag in text), None)
    if reason is None:
        reason = "NaN or Inf detected" if "NaN" in text or "Inf" in text else "the integrator stopped"
    reason = reason.format(steps=MAX_STEPS)
    msg = f"integration of {model.name} failed between t = {ta:.6g} and {tb:.6g}: {reason}"
    for att in model.attitudes:
        if att.singularity is not None:
            msg += (f"; if the attitude of {att.part!r} approached gimbal lock of sequence "
                    f"{att.parametrization}, use the quaternion attitude option")
            break
    return SimulationError(msg)


def _gimbal_check(model, eq, X):
    """Error at gimbal lock of an Euler-angle attitude along ``X``; a warning near it."""
    for att in model.attitudes:
        if att.singularity is None:
            continue
        f = ca.Function("sing", [eq.x], [att.singularity])
        d = np.abs(np.array(f.map(X.shape[0])(X.T), float).ravel())
        if np.min(d) < GIMBAL_TOL:
            k = int(np.argmin(d))
            raise SimulationError(
                f"attitude of {att.part!r} ({att.parametrization} Euler angles) reached gimbal lock "
                f"at sample {k} (|det| = {d[k]:.2e}); the result is not valid past it. "
                "Use a quaternion attitude or another rotation sequence")
        if np.min(d) < 1e-2:
            warnings.warn(f"attitude of {att.part!r} came within {np.degrees(np.arcsin(np.min(d))):.2f} deg "
                          f"of gimbal lock of sequence {att.parametrization}", RuntimeWarning)
