"""The records a model description is made of: parameters, signals (inputs,
outputs, coordinates, speeds), build options, attitudes, constraints and the
operating point, plus the structural-value override used when a model is
rebuilt for new structural parameters."""
import contextlib
import contextvars
from dataclasses import dataclass
import math
import re

import casadi as ca
import numpy as np

from .errors import DomainError, UnknownNameError, ValueTypeError

DOMAINS = ("real", ">0", ">=0")
_STRUCTURAL = contextvars.ContextVar("flexgen_structural_overrides", default=None)


@contextlib.contextmanager
def structural_values(values):
    """Within this block, :meth:`Model.structural` returns ``values[name]``
    instead of the default (used by :func:`generator.app.catalogue.load` to rebuild
    a model when a structural parameter is ``--set``)."""
    token = _STRUCTURAL.set(dict(values or {}))
    try:
        yield
    finally:
        _STRUCTURAL.reset(token)
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


def real_number(value, what):
    """``value`` as a float if it is a real number (int, float, numpy scalar,
    a 1x1 CasADi DM), else :class:`ValueTypeError` naming ``what``.  A bool is
    not a number here, nor is a string (the CLI parses its strings itself)."""
    if isinstance(value, (bool, np.bool_, str, bytes)) or value is None:
        raise ValueTypeError(f"{what} needs a number, got {value!r}")
    if isinstance(value, ca.DM) and value.numel() != 1:
        raise ValueTypeError(f"{what} needs a number, got a {value.size1()}x{value.size2()} matrix")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueTypeError(f"{what} needs a number, got {value!r}") from None
    if isinstance(value, complex) or (hasattr(value, "imag") and np.imag(value) != 0):
        raise ValueTypeError(f"{what} needs a real number, got {value!r}")
    return v


def finite_number(value, what, *, gt=None, ge=None, le=None):
    """``value`` as a finite float in the range given by ``gt`` (>), ``ge``
    (>=) and ``le`` (<=), else an error naming ``what`` and the allowed range."""
    v = real_number(value, what)
    if not math.isfinite(v):
        raise DomainError(f"{what} must be a finite number{_range_text(gt, ge, le)}, got {v!r}")
    if (gt is not None and not v > gt) or (ge is not None and not v >= ge) or (le is not None and not v <= le):
        raise DomainError(f"{what} must be{_range_text(gt, ge, le)}, got {v!r}")
    return v


def integer(value, what, *, ge=None, le=None):
    """``value`` as an int (an integral int or float, numpy integers; never a
    bool, never a non-integral float) within [ge, le], else an error naming
    ``what`` and the allowed range."""
    if isinstance(value, (bool, np.bool_)) or value is None or isinstance(value, (str, bytes)):
        raise ValueTypeError(f"{what} needs an integer, got {value!r}")
    try:
        v = int(value)
        if v != value:
            raise ValueError
    except (TypeError, ValueError, OverflowError):
        raise ValueTypeError(f"{what} needs an integer, got {value!r}") from None
    if (ge is not None and v < ge) or (le is not None and v > le):
        raise DomainError(f"{what} must be{_range_text(None, ge, le)}, got {v}")
    return v


def _range_text(gt=None, ge=None, le=None):
    """The allowed range as text: ' > 0', ' in [1, 50]', ' > 0 and <= 9', ' <= 9' or ''."""
    if ge is not None and le is not None:
        return f" in [{ge:g}, {le:g}]"
    lo = f"> {gt:g}" if gt is not None else (f">= {ge:g}" if ge is not None else "")
    hi = f"<= {le:g}" if le is not None else ""
    return " " + " and ".join(t for t in (lo, hi) if t) if (lo or hi) else ""


@dataclass
class Parameter:
    """A runtime parameter.  ``structural`` ones are fixed at build time (they
    change the shape or the precomputed constants of the equations); ``--set``
    on one rebuilds the model."""
    name: str
    default: float
    unit: str
    doc: str
    domain: str = "real"
    structural: bool = False
    sym: ca.SX = None
    value: float = None        # structural parameters: the value built in

    def check(self, value):
        """The value as a float, or :class:`ValueTypeError` (not a real number:
        a string, a bool, None) / :class:`DomainError` (not finite, or outside
        the declared domain)."""
        v = real_number(value, f"parameter {self.name!r}")
        if not math.isfinite(v):
            raise DomainError(f"parameter {self.name!r} must be finite, got {v!r}")
        if self.domain == ">0" and not v > 0:
            raise DomainError(f"parameter {self.name!r} ({self.doc}) must be > 0, got {v!r}")
        if self.domain == ">=0" and not v >= 0:
            raise DomainError(f"parameter {self.name!r} ({self.doc}) must be >= 0, got {v!r}")
        return v


@dataclass
class Signal:
    """An input, output, coordinate or speed: a named scalar with a unit."""
    name: str
    unit: str
    doc: str
    sym: ca.SX = None
    cyclic: bool = False
    rotating: bool = False   # quaternion components: move under steady spin, not linearly


@dataclass
class Option:
    """A build option declared by a model module: default, meaning, and either
    a set of ``choices`` or an integer range ``minimum`` .. ``maximum`` (the
    maximum bounds a cost that explodes, e.g. the number of modes; shown by
    ``describe``)."""
    default: object
    doc: str
    choices: tuple = None
    minimum: int = None
    maximum: int = None

    def coerce(self, name, value, model):
        """Convert a CLI string or a Python value to the option's type, or
        raise naming the option and the allowed values.  In Python a bool is
        never an int, a non-integral float never an int and a number never a
        string (the CLI's strings are parsed)."""
        what = f"option {name!r} of {model}"
        if isinstance(self.default, bool):
            return self._coerce_bool(what, value)
        if isinstance(self.default, int):
            return self._coerce_int(what, value)
        if isinstance(self.default, float):
            v = finite_number(float(value) if isinstance(value, str) and _is_float(value) else value, what)
            return v
        if not isinstance(value, str):
            raise ValueTypeError(f"{what} needs a string{self._allowed()}, got {value!r}")
        if self.choices is not None and value not in self.choices:
            raise UnknownNameError(f"value for option {name!r}", value, self.choices, model)
        return value

    def _coerce_bool(self, what, value):
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        if isinstance(value, str) and value.strip().lower() in ("on", "off", "true", "false", "1", "0"):
            return value.strip().lower() in ("on", "true", "1")
        raise ValueTypeError(f"{what} is on|off, got {value!r}")

    def _coerce_int(self, what, value):
        if isinstance(value, str):
            try:
                value = int(value.strip())
            except ValueError:
                raise ValueTypeError(f"{what} needs an integer{self._allowed()}, got {value!r}") from None
        try:
            v = integer(value, what)
        except ValueTypeError:
            raise ValueTypeError(f"{what} needs an integer{self._allowed()}, got {value!r}") from None
        if self.minimum is not None and v < self.minimum:
            raise DomainError(f"{what} must be >= {self.minimum}, got {v}{self._allowed(True)}")
        if self.maximum is not None and v > self.maximum:
            raise DomainError(f"{what} must be <= {self.maximum}, got {v}{self._allowed(True)}")
        if self.choices is not None and v not in self.choices:
            raise DomainError(f"{what} must be one of {self.choices}, got {v}")
        return v

    def _allowed(self, paren=False):
        """' (1..50)', ' (one of ...)' or '' for the messages."""
        if self.choices is not None:
            return f" (one of {', '.join(map(str, self.choices))})"
        if self.minimum is not None or self.maximum is not None:
            lo = "" if self.minimum is None else str(self.minimum)
            hi = "" if self.maximum is None else str(self.maximum)
            return f" (allowed {lo}..{hi})" if paren else f" in {lo}..{hi}"
        return ""

    def describe(self):
        """The allowed values as ``describe`` prints them."""
        if self.choices is not None:
            return f"choices {list(self.choices)}"
        if isinstance(self.default, bool):
            return "on|off"
        if isinstance(self.default, int):
            lo = "" if self.minimum is None else self.minimum
            hi = "" if self.maximum is None else self.maximum
            return f"integer {lo}..{hi}" if (lo != "" or hi != "") else "integer"
        return "number" if isinstance(self.default, float) else "string"


def _is_float(text):
    try:
        float(text)
        return True
    except ValueError:
        return False


@dataclass
class Attitude:
    """An attitude block: coordinates ``q`` (Euler angles or a quaternion),
    body rates ``w`` as quasi-velocities, ``q_dot = W w`` and ``C_BN``."""
    part: str
    parametrization: str
    q: ca.SX
    w: ca.SX
    W: ca.SX
    C_BN: ca.SX
    singularity: ca.SX = None


@dataclass
class InstanceTerm:
    """One component instance's energies, recorded by
    :meth:`Model.add_instance` for the structured path
    (:mod:`generator.core.structured`, docs/structured.md): ``T``, ``V``,
    ``R`` in the model's symbols, its own Lagrange coordinates ``eta`` and
    speeds ``eta_dot``, the angular velocity ``w`` of the frame it hangs on,
    and ``local``: ``None``, or a callable returning a :class:`LocalForm`
    of the same energies in local symbols, so that identical instances share
    one function.  ``z`` and ``y``: the instance's shares of the aggregates
    of a :class:`Coupling` (``None`` when it has none)."""
    name: str
    T: ca.SX
    V: ca.SX
    R: ca.SX
    eta: ca.SX
    eta_dot: ca.SX
    w: ca.SX
    local: object = None
    z: object = None
    y: object = None


@dataclass
class Coupling:
    """Energies that couple every instance through two aggregates, sums of
    the instances' shares in the hub's axes (:meth:`Model.add_coupling`):
    the velocity aggregate ``Z = sum z_k`` (linear in the speeds) and the
    position aggregate ``Y = sum y_k`` (of the coordinates),

        T_c = -|Z|^2 / (2 mass),    V_c = 1/2 Y^T W Y

    (``mass`` of the time and the parameters, ``W`` symmetric, of the hub's
    coordinates, the time and the parameters).  The mass centre of a
    vehicle whose appendages move it (Koenig's theorem, Modi et al. 1983
    eq. (5)) is of this form; the structured path carries it by an
    auxiliary velocity and a gathered argument (docs/structured.md)."""
    mass: ca.SX
    W: ca.SX
    Z: ca.SX
    Y: ca.SX


@dataclass
class LocalForm:
    """A component instance's energies in local symbols: frame rates ``w``
    (3), own coordinates ``eta`` and speeds ``eta_dot``, time ``t`` and the
    per-instance argument vector ``pi`` (parameters, root, axes), with
    ``pi_value``, the value of ``pi`` for this instance (SX of the model's
    ``p``, ``t`` and, for a field such as the local vertical, the hub's
    coordinates).  ``C``: the instance's axes in its frame (``C_BA``, an
    expression of ``p``) when the local form is written in its own axes
    (``w`` then stands for ``C^T w_B``), ``None`` when in the frame's.
    ``pi_dot``: the time derivative of ``pi`` as an expression of ``pi``
    (for an argument that varies in time or with the coordinates, the
    symbol of its rate, itself an entry of ``pi`` whose value is
    ``d pi_value/dt`` at zero accelerations), ``None`` when every argument is
    constant.  ``z``, ``y``: the instance's shares of a :class:`Coupling`'s
    aggregates in local symbols and axes (``C z`` is the hub's), or ``None``."""
    T: ca.SX
    V: ca.SX
    R: ca.SX
    w: ca.SX
    eta: ca.SX
    eta_dot: ca.SX
    t: ca.SX
    pi: ca.SX
    pi_value: ca.SX
    C: object = None
    pi_dot: object = None
    z: object = None
    y: object = None

    def rates(self):
        """``{k: r}``: entry ``r`` of ``pi`` is the rate of entry ``k``."""
        if self.pi_dot is None:
            return {}
        index = {self.pi[k].name(): k for k in range(self.pi.numel())}
        pd = ca.SX(self.pi_dot)
        return {k: index[pd[k].name()] for k in range(pd.numel()) if pd[k].is_symbolic()}


@dataclass
class Constraint:
    name: str
    expr: ca.SX
    kind: str  # "holonomic" | "velocity"


@dataclass
class OperatingPoint:
    x: dict
    u: dict
    kind: str = "steady"   # "equilibrium" | "steady" | "nominal" (not checked)
    doc: str = ""
