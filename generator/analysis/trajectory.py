"""The result of a simulation: :class:`Trajectory` (samples of the states,
inputs, named outputs and energies, with units), as a dict for JSON and as a
plot (:mod:`generator.analysis.plot`)."""
from dataclasses import dataclass

import numpy as np


@dataclass
class Trajectory:
    """Samples at times ``t`` (nt,): states ``x`` (nt, nx) named ``names``,
    energies (``T``, ``V``, ``E``, ``jacobi``), the model's named outputs
    ``y`` (nt, ny) named ``output_names`` (None without outputs), the inputs
    ``u`` (nt, nu) named ``input_names`` (right-continuous at a step) and
    ``units``: name -> unit of every state, input and output."""
    t: np.ndarray
    x: np.ndarray          # (nt, nx)
    names: list
    energy: dict           # T, V, E, jacobi -> arrays
    y: np.ndarray = None
    output_names: list = None
    u: np.ndarray = None
    input_names: list = None
    units: dict = None

    def state(self, name):
        return self.x[:, self.names.index(name)]

    def output(self, name):
        return self.y[:, list(self.output_names or []).index(name)]

    def input(self, name):
        return self.u[:, list(self.input_names or []).index(name)]

    def series(self, name):
        """The samples of a state, output or input by name (KeyError-free: None if unknown)."""
        for names, values in ((self.names, self.x), (self.output_names, self.y), (self.input_names, self.u)):
            if names and values is not None and name in names:
                return values[:, list(names).index(name)]
        return None

    def to_dict(self):
        """``t``, ``states``, ``energy`` (as always), and ``outputs`` (name ->
        values), ``inputs`` (name -> values) and ``units`` (name -> unit)
        when known."""
        d = {"t": self.t.tolist(),
             "states": {n: self.x[:, k].tolist() for k, n in enumerate(self.names)},
             "energy": {k: v.tolist() for k, v in self.energy.items()}}
        if self.output_names is not None:
            d["outputs"] = {n: self.y[:, k].tolist() for k, n in enumerate(self.output_names)} \
                if self.y is not None else {}
        if self.input_names is not None and self.u is not None:
            d["inputs"] = {n: self.u[:, k].tolist() for k, n in enumerate(self.input_names)}
        if self.units is not None:
            d["units"] = dict(self.units)
        return d

    def plot(self, vars=None, path=None):
        """The matplotlib Figure of ``vars`` (default: every state and output)
        against time, one axis per unit (see :func:`generator.analysis.plot.plot_trajectory`);
        written as PNG to ``path`` if given."""
        from .plot import plot_trajectory
        return plot_trajectory(self, vars, path)
