"""The user-facing model: the description of :mod:`generator.core.model`
with the analyses as methods.

``generator.Model`` is this class.  Components and the engine see only the
description (:class:`generator.core.model.Model`); the methods here evaluate
it (linearization at numbers, simulation), which is this layer's job, so the
core never imports an analysis.  Every method checks its arguments before
any work, and derivation runs under the wall-clock budget
(:mod:`generator.core.budget`).
"""
import inspect

from ..components.checks import nonfinite_constants
from ..core import budget
from ..core.declarations import finite_number
from ..core.errors import DomainError, ValueTypeError
from ..core.model import Model as Description
from .eigen import linearize
from .simulate import check_arguments, simulate


def check_params_argument(params, where):
    """``params`` is None or a dict name -> value (the values are checked
    against the domains later, by name)."""
    if params is not None and not (isinstance(params, dict) and all(isinstance(k, str) for k in params)):
        raise ValueTypeError(f"params of {where} must be a dict name -> number, got {params!r}")


def _caller():
    """The component or model function that added the term (for messages)."""
    for fr in inspect.stack(context=0)[1:12]:
        if fr.filename == __file__:
            continue
        if fr.function.startswith("add_") or fr.function == "build":
            return f"{fr.function} in {fr.filename.rsplit('/', 1)[-1]}, line {fr.lineno}"
    return "the model file"


class Model(Description):
    """A vehicle description (see :class:`generator.core.model.Model` and the
    README "Write your own model") that can also be linearized and simulated."""

    def equations(self):
        """The symbolic equations (derived once, under the time budget)."""
        if "_eq" in self.__dict__:
            return self.__dict__["_eq"]
        with budget.phase(f"deriving the equations of {self.name}"):
            return super().equations()

    def functions(self):
        """The function table (built once, under the time budget)."""
        if "_fun" in self.__dict__:
            return self.__dict__["_fun"]
        with budget.phase(f"building the functions of {self.name}"):
            return super().functions()

    # ----- every term added is free of non-finite numbers (a NaN length, an inf mass, ...) -----
    def _finite(self, expr, what):
        bad = nonfinite_constants(expr)
        if bad:
            raise DomainError(f"{what} of model {self.name} contains the non-finite number {bad[0]!r} "
                              f"(added by {_caller()}); check the arguments")

    def add_kinetic_energy(self, T):
        self._finite(T, "a kinetic energy term")
        super().add_kinetic_energy(T)

    def add_potential_energy(self, V):
        self._finite(V, "a potential energy term")
        super().add_potential_energy(V)

    def add_dissipation(self, R):
        self._finite(R, "a dissipation term")
        super().add_dissipation(R)

    def add_force(self, force, velocity):
        self._finite(force, "a force")
        self._finite(velocity, "the velocity of a force")
        super().add_force(force, velocity)

    def add_power(self, P):
        self._finite(P, "an applied power")
        super().add_power(P)

    def add_output(self, name, expr, unit, doc):
        self._finite(expr, f"output {name!r}")
        super().add_output(name, expr, unit, doc)

    def add_holonomic_constraint(self, name, g):
        self._finite(g, f"constraint {name!r}")
        super().add_holonomic_constraint(name, g)

    def add_velocity_constraint(self, name, a):
        self._finite(a, f"constraint {name!r}")
        super().add_velocity_constraint(name, a)

    def add_parameter_condition(self, expr, doc):
        self._finite(expr, f"parameter condition {doc!r}")
        super().add_parameter_condition(expr, doc)

    def set_operating_point(self, x=None, u=None, kind="steady", doc=""):
        for k, v in dict(x or {}, **(u or {})).items():
            self._finite(v, f"the operating-point value of {k!r}")
        super().set_operating_point(x, u, kind, doc)

    def linearize(self, params=None, t=0.0, inputs=None, check=True):
        """:class:`~generator.analysis.eigen.Linearization` about the operating point."""
        check_params_argument(params, self.name)
        finite_number(t, "the time t of the linearization")
        if inputs is not None and not isinstance(inputs, dict):
            raise ValueTypeError(f"inputs of {self.name} must be a dict name -> number, got {inputs!r}")
        for k, v in (inputs or {}).items():
            finite_number(v, f"input {k!r}")
        model, params = self.rebuilt_for(params)
        return linearize(model, params, t, inputs, check)

    def simulate(self, t_end, dt, params=None, init=None, inputs=None, **kw):
        """:class:`~generator.analysis.trajectory.Trajectory` of the nonlinear ODE
        (:func:`generator.analysis.simulate.simulate`).  ``inputs``: a dict of
        constants, a table (:class:`~generator.analysis.inputs.InputTable`, a
        2-D array with t in column 0 then one column per input, or a dict with
        ``"t"``), a callable ``inputs(t, x)`` or a casadi.Function (t, x, p) -> u
        (:mod:`generator.analysis.inputs`); keywords ``rtol``, ``atol``,
        ``max_step``, ``method``, ``x0``, ``control_period``, ``input_hold``,
        ``progress``, ``plant``."""
        check_params_argument(params, self.name)
        _, (_, inputs) = check_arguments(self, t_end, dt, init, inputs, **{k: v for k, v in kw.items()
                                                                       if k not in ("progress", "plant")})
        model, params = self.rebuilt_for(params)          # inputs normalized: a table is not parsed again
        return simulate(model, t_end, dt, params, init, inputs, **kw)
