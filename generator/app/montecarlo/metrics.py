"""Metrics of a run and the requirements on them.

A metric is ``FUNCTION(NAME)``: a function of :data:`FUNCTIONS` applied to
one state, named output or energy entry (``T``, ``V``, ``E``, ``jacobi``)
sampled on the campaign's grid ``t = 0, dt, ..., t_end``:

=================  ================================================
``final``          the value at ``t_end``
``max``, ``min``   the largest, smallest sample
``max_abs``        the largest ``|value|``
``mean``           the time average, trapezoid rule: (1/t_end) int y dt
``rms``            sqrt((1/t_end) int y^2 dt), trapezoid rule
``time_of_max_abs``  the first sample time of ``max_abs``
=================  ================================================

A requirement is ``METRIC OP NUMBER`` with OP one of ``<``, ``<=``, ``>``,
``>=``: true when the run's metric satisfies it.
"""
from dataclasses import dataclass
import math
import re

import numpy as np

FUNCTIONS = ("final", "max", "min", "max_abs", "mean", "rms", "time_of_max_abs")
ENERGY = ("T", "V", "E", "jacobi")
OPS = ("<=", ">=", "<", ">")

_METRIC = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*\(\s*([A-Za-z][A-Za-z0-9_]*)\s*\)\s*$")
_REQ = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(<=|>=|<|>)\s*(\S+)\s*$")
NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


class MetricError(ValueError):
    """A metric or requirement that cannot be used (the spec turns it into a SpecError)."""


@dataclass(frozen=True)
class Metric:
    """One metric: ``function`` of variable ``var`` (the spec's ``text``)."""
    name: str
    function: str
    var: str
    text: str


@dataclass(frozen=True)
class Requirement:
    """``metric op value`` (the spec's ``text``)."""
    name: str
    metric: str
    op: str
    value: float
    text: str

    def holds(self, v):
        """Whether metric value ``v`` satisfies the requirement (False for nan)."""
        if self.op == "<":
            return bool(v < self.value)
        if self.op == "<=":
            return bool(v <= self.value)
        if self.op == ">":
            return bool(v > self.value)
        return bool(v >= self.value)


def _known(known):
    """A function giving a did-you-mean hint among ``known``."""
    import difflib

    def hint(name):
        close = difflib.get_close_matches(name, known, n=2, cutoff=0.6)
        return f" (did you mean {' or '.join(map(repr, close))}?)" if close else ""
    return hint


def parse_metric(name, text, variables):
    """A :class:`Metric` from ``"function(var)"``; ``variables``: the states,
    outputs and energy entries of the model."""
    if not NAME.match(name):
        raise MetricError("a metric name must be an identifier")
    if not isinstance(text, str):
        raise MetricError(f"must be a string 'function(name)', got {text!r}")
    m = _METRIC.match(text)
    if not m:
        raise MetricError(f"{text!r} is not 'function(name)', function one of {', '.join(FUNCTIONS)}")
    fn, var = m.groups()
    if fn not in FUNCTIONS:
        raise MetricError(f"unknown function {fn!r}{_known(FUNCTIONS)(fn)} (known: {', '.join(FUNCTIONS)})")
    if var not in variables:
        raise MetricError(f"{var!r} is not a state, output or energy entry of the model"
                          f"{_known(list(variables))(var)}")
    return Metric(name, fn, var, text)


def parse_requirement(name, text, metrics):
    """A :class:`Requirement` from ``"metric OP number"``."""
    if not NAME.match(name):
        raise MetricError("a requirement name must be an identifier")
    if not isinstance(text, str):
        raise MetricError(f"must be a string 'metric < number', got {text!r}")
    m = _REQ.match(text)
    if not m:
        raise MetricError(f"{text!r} is not 'metric OP number' with OP one of {', '.join(OPS)}")
    metric, op, num = m.groups()
    if metric not in metrics:
        raise MetricError(f"{metric!r} is not a metric of [metrics]{_known(list(metrics))(metric)}")
    try:
        v = float(num)
    except ValueError:
        raise MetricError(f"{num!r} is not a number") from None
    if math.isnan(v):
        raise MetricError("the bound must not be nan")
    return Requirement(name, metric, op, v, text)


def series(traj, var, output_names):
    """The samples of ``var`` in trajectory ``traj``."""
    if var in ENERGY:
        return np.asarray(traj.energy[var], float)
    if var in traj.names:
        return traj.x[:, traj.names.index(var)]
    return traj.y[:, list(output_names).index(var)]


def value(function, t, y):
    """Metric ``function`` of samples ``y`` at times ``t``."""
    if function == "final":
        return float(y[-1])
    if function == "max":
        return float(np.max(y))
    if function == "min":
        return float(np.min(y))
    if function == "max_abs":
        return float(np.max(np.abs(y)))
    if function == "time_of_max_abs":
        return float(t[int(np.argmax(np.abs(y)))])
    span = float(t[-1] - t[0])
    if function == "mean":
        return float(np.trapezoid(y, t) / span)
    if function == "rms":
        return float(math.sqrt(np.trapezoid(y * y, t) / span))
    raise AssertionError(function)


def evaluate(metrics, traj, output_names):
    """``{name: value}`` of every metric on ``traj``."""
    return {m.name: value(m.function, traj.t, series(traj, m.var, output_names)) for m in metrics.values()}
