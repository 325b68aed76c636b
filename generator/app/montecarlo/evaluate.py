"""One run of a campaign: from its sampled values to its results row.

A :class:`Context` holds, per distinct value of the structural parameters,
the built model, its function table and one :class:`Integrator` (built once:
a worker's context lives as long as the worker).  :meth:`Context.run` turns
the sampled values of one run into a row; every failure a sample can cause
is a status, never an exception:

================== ==================================================================
``ok``             integrated; metrics and requirements evaluated
``bad_param``      a parameter outside its domain or a model condition broken, a zero
                   quaternion, an initial state the constraints cannot be met from
``mass_not_pd``    an LDL^T pivot of the mass matrix (or of the constraint system)
                   fails, at the initial state or at any sample
``nonfinite``      a state, energy or metric came out NaN or infinite
``integration_failed``  CVODES failed, or an Euler-angle attitude reached gimbal lock
``timeout``        (the executor) the run exceeded the run timeout
``crashed``        (the executor) the run's process died, or an unexpected error
================== ==================================================================
"""
import hashlib
import math
import time
import warnings

import numpy as np

from ...analysis.integrator import Integrator
from ...analysis.simulate import consistent_state
from ...core.errors import (ConstraintError, DomainError, FlexgenError, NonFiniteError, SimulationError,
                            SingularMassMatrixError, ValueTypeError)
from ...core.linearize import check_mass_matrix, pivots_ok
from . import metrics as mx
from .spec import load_model

STATUSES = ("ok", "bad_param", "mass_not_pd", "nonfinite", "timeout", "integration_failed", "crashed")


def model_hash(model):
    """sha256 of the model's JSON description and its serialized right-hand side."""
    from ...core.metadata import describe, to_json
    h = hashlib.sha256(to_json(describe(model)).encode())
    h.update(model.functions()["rhs"].serialize().encode())
    return h.hexdigest()


def structural_key(spec, sample, k):
    """The structural values of run ``k`` of ``sample`` (a tuple of (name, value))."""
    return tuple((n, float(sample[n][k])) for n in spec.structural)


def status_of(exc):
    """The status of a run that raised ``exc`` (a FlexgenError)."""
    if isinstance(exc, ConstraintError):
        return "bad_param"         # no consistent initial state, or redundant constraints for these values
    if isinstance(exc, SingularMassMatrixError):
        return "mass_not_pd"
    if isinstance(exc, NonFiniteError):
        return "nonfinite"
    if isinstance(exc, SimulationError):
        return "integration_failed"
    if isinstance(exc, (DomainError, ValueTypeError)):
        return "bad_param"
    return "crashed"


def one_line(exc):
    """The first line of an exception's message (a row's reason)."""
    s = str(exc).strip().splitlines()
    return (s[0] if s else type(exc).__name__)[:500]


class Variant:
    """A model built for one set of structural values, with its integrator
    (constant inputs), or none when the inputs vary (an input file or a
    controller: each run is :func:`~generator.analysis.simulate.simulate`,
    which integrates piecewise between table rows and control samples)."""

    def __init__(self, spec, model, plant=None):
        self.model = model
        self.F = model.functions()
        self.grid = spec.grid()
        self.plant = plant
        self.integrator = None if spec.input_spec.varying else \
            Integrator(self.model, self.grid, spec.method, spec.rtol, spec.atol, spec.max_step, plant=plant)
        self.rhs_map = self.F["rhs"].map(len(self.grid)) if spec.input_spec.varying else None
        self.hash = model_hash(self.model)
        names = self.model.input_names
        self.u_index = [names.index(k) for k in spec.inputs]
        self.u_value = np.array(list(spec.inputs.values()), float)


class Context:
    """A campaign on one process: its variants, built on first use."""

    def __init__(self, spec, plant_factory=None):
        self.spec = spec
        self.plant_factory = plant_factory    # (model, key) -> {"rhs", "jac"} or None (VM)
        self.variants = {}

    def variant(self, key):
        """The :class:`Variant` of structural values ``key``; a value the model
        refuses raises its error again on every use (built once either way)."""
        if key not in self.variants:
            try:
                model = load_model(self.spec, structural=dict(key) or None)
                plant = self.plant_factory(model, key) if self.plant_factory is not None else None
                self.variants[key] = Variant(self.spec, model, plant)
            except FlexgenError as exc:
                self.variants[key] = exc
        v = self.variants[key]
        if isinstance(v, Exception):
            raise v
        return v

    def prepare(self, keys):
        """Build the variants of ``keys``; returns {key: model hash} (None for
        a structural value the model refuses: its runs are bad_param rows)."""
        out = {}
        for k in keys:
            try:
                out[k] = self.variant(k).hash
            except FlexgenError:
                out[k] = None
        return out

    def run(self, run, values, trajectory=False):
        """``(row, trajectory_or_None)`` of run index ``run`` with sampled
        ``values`` (``{name: value}``)."""
        spec = self.spec
        t0 = time.perf_counter()
        row = base_row(spec, run, values)
        traj = None
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                traj = self._run(row, values)
        except _Failed as f:
            row["status"], row["reason"] = f.status, f.reason
            traj = f.traj
        except FlexgenError as exc:
            row["status"], row["reason"] = status_of(exc), one_line(exc)
        except Exception as exc:  # an unexpected error is a row, not a dead campaign
            row["status"], row["reason"] = "crashed", f"{type(exc).__name__}: {one_line(exc)}"
        row["wall_s"] = time.perf_counter() - t0
        return row, (traj if trajectory else None)

    def _run(self, row, values):
        """The run itself; raises _Failed or a FlexgenError for a failed run."""
        spec = self.spec
        key = tuple((n, float(values[n])) for n in spec.structural)
        v = self.variant(key)       # a structural value the model refuses: status_of(exc)
        m = v.model
        params = {n: float(values[n]) for n in spec.param_names() if n not in spec.structural}
        pv = m.resolve_params(params)   # DomainError (domain, condition): bad_param
        p = np.array([pv[n] for n in m.param_names], float)
        x_op, u0 = (np.array(a, float).ravel() for a in v.F["operating_point"](p))
        x = initial_values(spec, m, x_op, values)
        for q in spec.quaternions:
            nq = math.sqrt(float(np.dot(x[list(q)], x[list(q)])))
            if not (nq > 0 and math.isfinite(nq)):
                raise _Failed("bad_param", f"quaternion {', '.join(m.state_names[k] for k in q)} is zero "
                              "or not finite")
            x[list(q)] /= nq
        if not np.all(np.isfinite(x)):
            raise _Failed("nonfinite", "the initial state is not finite")
        try:
            x = consistent_state(m, x, p)
        except ConstraintError as exc:
            raise _Failed("bad_param", one_line(exc)) from None
        _record_init(row, spec, m, x)
        try:
            check_mass_matrix(m, v.F, 0.0, x, p, where="at the initial state")
        except SingularMassMatrixError as exc:      # also a redundant constraint row (a pivot of A M^-1 A^T)
            raise _Failed("mass_not_pd", one_line(exc)) from None
        if v.integrator is None:
            return self._run_varying(row, v, x, p, pv)
        u = u0.copy()
        u[v.u_index] = v.u_value
        try:
            X = v.integrator.run(x, u, p)
        except SimulationError as exc:
            raise _Failed("integration_failed", one_line(exc)) from None
        if not np.all(np.isfinite(X)):
            k = int(np.argmax(~np.all(np.isfinite(X), axis=1)))
            raise _Failed("nonfinite", f"the state is not finite at t = {v.grid[k]:g}")
        _check_pivots(v, X, u, p)
        try:
            traj = v.integrator.trajectory(X, u, p)
        except SimulationError as exc:
            raise _Failed("integration_failed", one_line(exc)) from None
        except NonFiniteError as exc:
            raise _Failed("nonfinite", one_line(exc)) from None
        return self._metrics(row, traj)

    def _run_varying(self, row, v, x, p, pv):
        """A run whose inputs vary: ``simulate`` from state ``x`` with the
        campaign's input table or controller (the run's parameters ``pv``)."""
        from ...analysis.simulate import simulate
        spec, m = self.spec, v.model
        ins = spec.input_spec
        try:
            traj = simulate(m, spec.t_end, spec.dt, params={n: pv[n] for n in m.param_names}, x0=x,
                            inputs=ins.for_run(pv), rtol=spec.rtol, atol=spec.atol, method=spec.method,
                            plant=v.plant, max_step=spec.max_step, control_period=ins.control_period,
                            input_hold=ins.hold)
        except SimulationError as exc:
            raise _Failed("integration_failed", one_line(exc)) from None
        except NonFiniteError as exc:
            raise _Failed("nonfinite", one_line(exc)) from None
        n = len(v.grid)
        out = v.rhs_map(v.grid, traj.x.T, np.asarray(traj.u, float).T, np.tile(p, (n, 1)).T)
        _check_pivots(v, traj.x, None, p, (np.array(out[1], float).T, np.array(out[2], float).T))
        return self._metrics(row, traj)

    def _metrics(self, row, traj):
        """Metrics and requirements of ``traj`` into ``row``; nonfinite when a metric is."""
        spec = self.spec
        vals = mx.evaluate(spec.metrics, traj, traj.output_names)
        for k, val in vals.items():
            row[f"metric.{k}"] = val
        bad = [k for k, val in vals.items() if not math.isfinite(val)]
        if bad:
            raise _Failed("nonfinite", f"metric {bad[0]!r} is not finite", traj)
        for k, r in spec.requirements.items():
            row[f"req.{k}"] = r.holds(vals[r.metric])
        return traj


class _Failed(Exception):
    """A run that ends with a status other than ok (and maybe a partial trajectory)."""
    def __init__(self, status, reason, traj=None):
        super().__init__(reason)
        self.status, self.reason, self.traj = status, reason, traj


def initial_values(spec, model, x_op, values):
    """The operating point with [init] (absolute), correlated states (absolute)
    and [init_delta] (added) applied."""
    x = np.array(x_op, float)
    names = model.state_names
    for n in list(spec.init) + spec.correlated_states():
        x[names.index(n)] = float(values[n])
    for n in spec.init_delta:
        x[names.index(n)] += float(values[n])
    return x


def _record_init(row, spec, model, x):
    """Record the initial state actually used (normalized, projected)."""
    names = model.state_names
    for n in spec.init_columns:
        row[f"init.{n}"] = float(x[names.index(n)])


def _check_pivots(v, X, u, p, pivots=None):
    """mass_not_pd when any LDL^T pivot fails its test at a sample (the rule of
    the generated C, :func:`~generator.core.linearize.pivots_ok`); ``pivots``:
    (pivots, scales) already evaluated."""
    piv, sc = pivots if pivots is not None else v.integrator.pivots(X, u, p)
    nv = len(v.model.speeds)
    ok = pivots_ok(piv, sc)
    if not np.all(ok):
        k, j = (int(a[0]) for a in np.nonzero(~ok))
        what = f"speed {v.model.speeds[j].name!r}" if j < nv else f"constraint row {j - nv}"
        raise _Failed("mass_not_pd", f"LDL^T pivot {piv[k, j]:.3g} at {what} at t = {v.grid[k]:g}")


def base_row(spec, run, values):
    """The row of run ``run`` before it runs: sampled parameters and initial
    values (absolute ones as sampled; perturbed ones unknown until the
    operating point is), metrics nan, requirements unknown (None)."""
    row = {"run": int(run), "status": "ok", "reason": "", "wall_s": 0.0}
    for n in spec.param_names():
        row[f"param.{n}"] = float(values[n])
    absolute = set(spec.init) | set(spec.correlated_states())
    for n in spec.init_columns:
        row[f"init.{n}"] = float(values[n]) if n in absolute else math.nan
    for n in spec.metrics:
        row[f"metric.{n}"] = math.nan
    for n in spec.requirements:
        row[f"req.{n}"] = None
    return row
