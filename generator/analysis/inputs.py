"""Inputs of a simulation that vary: what ``simulate(..., inputs=...)``
accepts, checked, and turned into what the integrator needs.

``inputs`` is one of

* a dict name -> number: constant inputs (the others at the operating point);
* a table, u(t) tabulated: an :class:`InputTable`, a 2-D array (t in
  column 0, then one column per input in input order) or a dict
  ``{"t": [...], name: [...], ...}`` (inputs not named keep their nominal
  value).  Between rows u is interpolated linearly (``input_hold="linear"``)
  or held (``"zoh"``); before the first row its values are held, after the
  last row the last; a repeated t is a step (the later row holds from that
  time);
* a Python callable ``inputs(t, x) -> nu values`` (x in state order):
  continuous feedback, evaluated wherever CVODES evaluates the right-hand
  side; the Newton matrix of the corrector treats u as constant over a step
  (du/dx is not in the iteration Jacobian, so convergence is slower, never
  the result less accurate).  With ``control_period=Ts`` it is sampled
  instead: evaluated at t = 0, Ts, 2 Ts, ... with the state there and held
  until the next sample (a digital controller, zero-order hold);
* a ``casadi.Function`` (t, x, p) -> u: closed-loop feedback compiled into
  the right-hand side, with its exact Jacobian (CasADi's AD), so BDF's
  Newton matrix includes du/dx.

Every schedule is a :class:`Schedule`: a symbolic u(t, x, w, p) with
per-segment parameters w, the times where the integration restarts
(``stops``: table rows, control samples) and the numeric w of the segment
starting at a time.  A table is integrated piecewise between its rows with
u = u_k + s_k (t - t_k) an exact expression of t inside each segment, so
kinks and steps are never smeared by the step-size control.
"""
import math

import casadi as ca
import numpy as np

from ..core.declarations import finite_number
from ..core.errors import DomainError, NonFiniteError, UnknownNameError, ValueTypeError

HOLDS = ("linear", "zoh")
#: Most rows of an input table, and most control samples of one simulation.
MAX_ROWS = 1_000_000


def _cell(v, where):
    """One table entry as a float: a real number (not bool, not text), finite."""
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise ValueTypeError(f"{where} needs a number, got {v!r}")
    v = float(v)
    if not math.isfinite(v):
        raise NonFiniteError(f"{where} is {v!r}: every entry must be a finite number")
    return v


class InputTable:
    """u(t) tabulated: ``t`` (n,), ``values`` (n, k) for the inputs ``names``
    (a subset of the model's, any order), interpolated ``hold`` ("linear" or
    "zoh").  ``t`` is non-decreasing; a time may appear twice (a step: the
    later row holds from it), never three times.  ``source`` names the table
    in messages (a file name); ``rows`` the row numbers shown for each row
    (the file's line numbers; default 1, 2, ...)."""

    def __init__(self, t, values, names, hold="linear", source="the inputs table", rows=None):
        if hold not in HOLDS:
            raise UnknownNameError("input hold", hold, HOLDS)
        names = list(names)
        if len(set(names)) != len(names):
            dup = next(n for n in names if names.count(n) > 1)
            raise ValueTypeError(f"{source}: input {dup!r} appears in two columns")
        t = list(t)
        vals = [list(r) for r in (values.tolist() if isinstance(values, np.ndarray) else values)]
        rows = list(rows) if rows is not None else list(range(1, len(t) + 1))
        if not t:
            raise ValueTypeError(f"{source} has no rows")
        if len(t) > MAX_ROWS:
            raise DomainError(f"{source} has {len(t):,} rows, at most {MAX_ROWS:,} allowed")
        if len(vals) != len(t):
            raise ValueTypeError(f"{source}: {len(t)} times but {len(vals)} rows of values")
        self.t = np.empty(len(t))
        self.values = np.empty((len(t), len(names)))
        for i, (ti, row) in enumerate(zip(t, vals)):
            if len(row) != len(names):
                raise ValueTypeError(f"{source}, row {rows[i]}: {len(row)} values, {len(names)} columns "
                                     f"({', '.join(names)}) expected")
            self.t[i] = _cell(ti, f"{source}, row {rows[i]}, column 't'")
            for j, v in enumerate(row):
                self.values[i, j] = _cell(v, f"{source}, row {rows[i]}, column {names[j]!r}")
        for i in range(1, len(t)):
            if self.t[i] < self.t[i - 1]:
                raise DomainError(f"{source}, row {rows[i]}, column 't': t = {self.t[i]:g} is before the "
                                  f"previous row's {self.t[i - 1]:g} (t must increase; a repeated t is a step)")
            if i >= 2 and self.t[i] == self.t[i - 2]:
                raise DomainError(f"{source}, row {rows[i]}, column 't': t = {self.t[i]:g} appears three "
                                  "times (a step is one repeated time: the row before it and the row after)")
        self.names, self.hold, self.source = names, hold, source
        self._segments()

    def _segments(self):
        """Segment starts and, per segment, the value at the start and the slope."""
        t, v = self.t, self.values
        starts, ua, us = [-math.inf], [v[0]], [np.zeros(len(self.names))]
        for i in range(len(t) - 1):
            if t[i + 1] == t[i]:
                continue
            slope = (v[i + 1] - v[i]) / (t[i + 1] - t[i]) if self.hold == "linear" else np.zeros(len(self.names))
            starts.append(t[i])
            ua.append(v[i])
            us.append(slope)
        starts.append(t[-1])
        ua.append(v[-1])
        us.append(np.zeros(len(self.names)))
        self.starts, self.ua, self.us = np.array(starts), np.array(ua), np.array(us)

    def segment(self, t):
        """Index of the segment holding at ``t`` (right-continuous: at a row's time, the segment after)."""
        return int(np.searchsorted(self.starts, t, side="right")) - 1

    def __call__(self, t):
        """u(t) of the tabulated inputs (in ``names`` order)."""
        k = self.segment(t)
        t0 = self.starts[k] if k else 0.0
        return self.ua[k] + self.us[k] * (t - t0) if k else self.ua[0].copy()

    def with_constants(self, constants, flag="--input"):
        """This table with constant columns added for ``constants`` (name -> number)."""
        both = [n for n in constants if n in self.names]
        if both:
            raise ValueTypeError(f"input {both[0]!r} is given both by {flag} and by {self.source}; give it once")
        if not constants:
            return self
        extra = np.tile([float(v) for v in constants.values()], (len(self.t), 1))
        tab = InputTable.__new__(InputTable)
        tab.t, tab.values = self.t, np.hstack([self.values, extra])
        tab.names, tab.hold, tab.source = self.names + list(constants), self.hold, self.source
        tab._segments()
        return tab


# ----- the schedules ---------------------------------------------------------------------------

class Schedule:
    """u of a simulation: ``u_expr(t, x, w, p)`` symbolic with segment
    parameters ``w`` (``nw`` of them), ``stops(t_end)`` the restart times in
    (0, t_end), ``params(t, x)`` the w of the segment starting at ``t`` with
    state ``x``, ``values(t, X, p)`` u at the samples (rows).  ``mx``: the
    right-hand side needs CasADi's MX (a Python callback inside)."""
    nw = 0
    mx = False

    def __init__(self, u0):
        self.u0 = np.asarray(u0, float)

    def stops(self, t_end):
        return []

    def params(self, t, x, p):
        return np.zeros(0)

    def u_expr(self, t, x, w, p):
        raise NotImplementedError

    def values(self, t, X, p):
        return np.array([self.at(tk, xk, p) for tk, xk in zip(t, X)]).reshape(len(t), len(self.u0))

    def at(self, t, x, p):
        raise NotImplementedError

    def raise_pending(self):
        """Re-raise an error the callable raised inside the integrator (lost in CasADi's C++)."""

    def structure(self):
        """What the symbolic u_expr depends on, as ``(key, keep)``: two
        schedules with equal keys give the same right-hand side, so the
        integrators built for one serve the other (``keep``: objects the key
        names by identity, held by the cache so that the identity stays
        theirs); ``None`` when the right-hand side holds per-run state."""
        return ("w", self.nw), ()


class Constant(Schedule):
    """Constant inputs: w = u (exactly the constant-input integration of old)."""

    def __init__(self, u0):
        super().__init__(u0)
        self.nw = len(self.u0)

    def params(self, t, x, p):
        return self.u0

    def u_expr(self, t, x, w, p):
        return w

    def at(self, t, x, p):
        return self.u0


class Table(Schedule):
    """An :class:`InputTable` over the nominal ``u0``: w = [u_k; s_k; t_k],
    u = u_k + s_k (t - t_k) inside the segment starting at t_k."""

    def __init__(self, u0, table, input_names):
        super().__init__(u0)
        self.table = table
        self.cols = [input_names.index(n) for n in table.names]
        self.nw = 2 * len(self.u0) + 1

    def stops(self, t_end):
        return sorted({float(t) for t in self.table.t if 0.0 < t < t_end})

    def params(self, t, x, p):
        k = self.table.segment(t)
        ua, us = self.u0.copy(), np.zeros_like(self.u0)
        ua[self.cols] = self.table.ua[k]
        us[self.cols] = self.table.us[k]
        t0 = self.table.starts[k] if k else 0.0
        return np.concatenate([ua, us, [t0]])

    def u_expr(self, t, x, w, p):
        n = len(self.u0)
        return w[:n] + w[n:2 * n] * (t - w[2 * n])

    def structure(self):
        return ("table", len(self.u0)), ()

    def at(self, t, x, p):
        u = self.u0.copy()
        u[self.cols] = self.table(t)
        return u


def _checked(fn, t, x, names, what):
    """``fn(t, x)`` as nu finite floats, or an error naming the input and the time."""
    v = fn(t, np.array(x, float))
    if isinstance(v, ca.DM):
        v = np.array(v, float)
    a = np.asarray(v, dtype=object).ravel()
    if a.size != len(names):
        raise ValueTypeError(f"{what} returned {a.size} values at t = {t:.6g}; the model has "
                             f"{len(names)} inputs ({', '.join(names)})")
    out = np.empty(len(names))
    for k, (n, e) in enumerate(zip(names, a)):
        if isinstance(e, (bool, np.bool_)) or not isinstance(e, (int, float, np.integer, np.floating)):
            raise ValueTypeError(f"{what} returned {e!r} for input {n!r} at t = {t:.6g}; it needs a number")
        out[k] = float(e)
        if not math.isfinite(out[k]):
            raise NonFiniteError(f"{what} returned {out[k]!r} for input {n!r} at t = {t:.6g}; inputs must "
                                 "be finite")
    return out


class Sampled(Schedule):
    """A feedback ``call(t, x, p)`` sampled every ``period`` (0, Ts, 2 Ts, ...) and held: w = u."""

    def __init__(self, u0, call, period, names, what):
        super().__init__(u0)
        self.call, self.period, self.names, self.what = call, period, names, what
        self.nw = len(self.u0)
        self._held = {}

    def stops(self, t_end):
        n = int(math.floor(t_end / self.period * (1 + 1e-12)))
        return [k * self.period for k in range(1, n + 1) if k * self.period < t_end]

    def _sample_time(self, t):
        return math.floor(t / self.period * (1 + 1e-12)) * self.period

    def params(self, t, x, p):
        """The value held from ``t``: evaluated at a control instant (at t = 0
        the start check has evaluated it already), the held one at any other
        restart (a breakpoint of the model)."""
        ts = self._sample_time(t)
        instant = abs(t - ts) <= 1e-9 * self.period
        if ts in self._held and (t == 0.0 or not instant):
            return self._held[ts]
        self._held[ts] = _checked(lambda tt, xx: self.call(tt, xx, p), ts if instant else t, x, self.names,
                                  self.what)
        return self._held[ts]

    def u_expr(self, t, x, w, p):
        return w

    def at(self, t, x, p):
        """The value held at ``t`` (the sample at or before it; right-continuous)."""
        ts = self._sample_time(t)
        if ts not in self._held:
            self._held[ts] = _checked(lambda tt, xx: self.call(tt, xx, p), ts, x, self.names, self.what)
        return self._held[ts]


class _Feedback(ca.Callback):
    """The Python callable as a CasADi Function (t, x) -> u whose Jacobian is
    declared zero (the Newton matrix treats u as constant over a step)."""

    def __init__(self, fn, nx, names, what):
        ca.Callback.__init__(self)
        self.fn, self.nx, self.names, self.what = fn, nx, names, what
        self.error = None
        self._jac = None
        self.construct("flexgen_feedback", {"enable_fd": False})

    def get_n_in(self):
        return 2

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(1 if i == 0 else self.nx, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(len(self.names), 1)

    def eval(self, arg):
        try:
            return [ca.DM(_checked(self.fn, float(arg[0]), np.array(arg[1], float).ravel(), self.names,
                                   self.what))]
        except BaseException as exc:
            if self.error is None:
                self.error = exc
            raise

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        nu = len(self.names)
        t, x, out = ca.MX.sym("t"), ca.MX.sym("x", self.nx), ca.MX.sym("out", nu)
        self._jac = ca.Function(name, [t, x, out], [ca.MX(nu, 1), ca.MX(nu, self.nx)], inames, onames)
        return self._jac


class Continuous(Schedule):
    """A callable evaluated wherever the right-hand side is (a :class:`_Feedback` in the MX graph)."""
    mx = True

    def __init__(self, u0, fn, nx, names, what="the input callable"):
        super().__init__(u0)
        self.fn, self.names, self.what = fn, names, what
        self.cb = _Feedback(fn, nx, names, what)

    def u_expr(self, t, x, w, p):
        return self.cb(t, x)

    def at(self, t, x, p):
        return _checked(self.fn, t, x, self.names, self.what)

    def raise_pending(self):
        if self.cb.error is not None:
            exc, self.cb.error = self.cb.error, None
            raise exc

    def structure(self):
        return None              # the callback (and its pending error) is this run's


class Closed(Schedule):
    """A casadi.Function (t, x, p) -> u in the right-hand side (exact Jacobian)."""

    def __init__(self, u0, F, names):
        super().__init__(u0)
        self.F, self.names = F, names
        self.mx = False
        try:
            self.F(ca.SX.sym("t"), ca.SX.sym("x", F.size1_in(1)), ca.SX.sym("p", F.size1_in(2)))
        except Exception:            # not expandable (e.g. an external or a callback): keep the MX call
            self.mx = True

    def u_expr(self, t, x, w, p):
        return self.F(t, x, p)

    def structure(self):
        return ("closed", id(self.F)), (self.F,)

    def at(self, t, x, p):
        return _checked(lambda tt, xx: np.array(self.F(tt, xx, p), float), t, x, self.names,
                        f"the feedback Function {self.F.name()!r}")

    def values(self, t, X, p):
        U = np.array(self.F.map(len(t))(t, np.asarray(X, float).T, np.tile(p, (len(t), 1)).T), float).T
        bad = np.argwhere(~np.isfinite(U))
        if bad.size:
            k, j = bad[0]
            raise NonFiniteError(f"the feedback Function {self.F.name()!r} gave {U[k, j]!r} for input "
                                 f"{self.names[j]!r} at t = {t[k]:.6g}; inputs must be finite")
        return U.reshape(len(t), len(self.names))


# ----- what the user gave -> a schedule ------------------------------------------------------------

def describe(model, inputs, control_period=None, input_hold="linear", t_end=None):
    """Check ``inputs`` (and ``control_period``, ``input_hold``) against the
    model's names and sizes, before any work; returns the normalized form:
    ``("constant", dict)``, ``("table", InputTable)``, ``("callable", fn)``
    or ``("function", casadi.Function)``."""
    names, where = model.input_names, model.name
    if input_hold not in HOLDS:
        raise UnknownNameError("input hold", input_hold, HOLDS, where)
    if control_period is not None:
        control_period = finite_number(control_period, "control_period", gt=0)
        if t_end is not None and not t_end / control_period <= MAX_ROWS:
            raise DomainError(f"t_end / control_period = {t_end / control_period:.3g} control samples, at "
                              f"most {MAX_ROWS:,} allowed: raise control_period")
    kind, value = _kind(model, inputs, names, where, input_hold)
    if control_period is not None and kind not in ("callable", "function"):
        raise ValueTypeError(f"control_period of {where} samples a feedback: it needs inputs= a callable "
                             f"or a casadi.Function, got {kind} inputs")
    return kind, value


def _kind(model, inputs, names, where, hold):
    if inputs is None:
        return "constant", {}
    if isinstance(inputs, InputTable):
        for n in inputs.names:
            if n not in names:
                raise UnknownNameError("input", n, names, f"{where} ({inputs.source})")
        return "table", inputs
    if isinstance(inputs, ca.Function):
        _check_function(model, inputs)
        return "function", inputs
    if isinstance(inputs, dict):
        if "t" in inputs and "t" not in names:
            cols = [k for k in inputs if k != "t"]
            for n in cols:
                if n not in names:
                    raise UnknownNameError("input", n, names, f"{where} (the inputs table)")
            try:
                t = list(np.asarray(inputs["t"], dtype=object).ravel())
                vals = [list(np.asarray(inputs[n], dtype=object).ravel()) for n in cols]
            except Exception:
                raise ValueTypeError(f"inputs table of {where}: every column must be a sequence") from None
            for n, v in zip(cols, vals):
                if len(v) != len(t):
                    raise ValueTypeError(f"inputs table of {where}: column {n!r} has {len(v)} values, "
                                         f"'t' has {len(t)}")
            return "table", InputTable(t, [list(r) for r in zip(*vals)] if cols else [[] for _ in t], cols,
                                       hold)
        for k, v in inputs.items():
            if k not in names:
                raise UnknownNameError("input", k, names, where)
            finite_number(v, f"input value of {k!r}")
        return "constant", dict(inputs)
    if callable(inputs):
        return "callable", inputs
    if isinstance(inputs, (list, tuple, np.ndarray)):
        a = np.asarray(inputs, dtype=object)
        if a.ndim != 2 or a.shape[1] != 1 + len(names):
            raise ValueTypeError(f"an inputs table of {where} is 2-D with 1 + {len(names)} columns (t, "
                                 f"{', '.join(names)}), got shape {a.shape}")
        return "table", InputTable(a[:, 0].tolist(), a[:, 1:].tolist(), names, hold)
    raise ValueTypeError(f"inputs of {where} must be a dict name -> number, a table (InputTable, 2-D array "
                         f"or dict with 't'), a callable inputs(t, x) or a casadi.Function, got {inputs!r}")


def _check_function(model, F):
    nx, nu, np_ = len(model.state_names), len(model.input_names), len(model.param_names)
    sizes = [F.size1_in(k) * F.size2_in(k) for k in range(F.n_in())]
    if sizes != [1, nx, np_] or F.n_out() < 1 or F.size1_out(0) * F.size2_out(0) != nu:
        out = F.size1_out(0) * F.size2_out(0) if F.n_out() else 0
        raise ValueTypeError(f"the feedback Function {F.name()!r} takes inputs of sizes {sizes} and returns "
                             f"{out} values; {model.name} needs (t, x, p) of sizes [1, {nx}, {np_}] -> {nu} "
                             "inputs u")


def schedule(model, kind, value, u0, control_period=None):
    """The :class:`Schedule` of a normalized ``(kind, value)`` (see :func:`describe`) over nominal ``u0``."""
    names = model.input_names
    u0 = np.array(u0, float)
    if kind == "constant":
        for k, v in value.items():
            u0[names.index(k)] = float(v)
        return Constant(u0)
    if kind == "table":
        return Table(u0, value, names)
    if control_period is not None:
        if kind == "function":
            return Sampled(u0, lambda t, x, p, F=value: np.array(F(t, x, p), float), control_period, names,
                           f"the feedback Function {value.name()!r}")
        return Sampled(u0, lambda t, x, p, fn=value: fn(t, x), control_period, names, "the input callable")
    if kind == "function":
        return Closed(u0, value, names)
    return Continuous(u0, value, len(model.state_names), names)
