"""Argument checks of the public components (``generator.add_*``).

Every public ``add_*`` is the component wrapped by :func:`checked`: before the
component registers anything, its arguments are bound to its signature (an
unknown or missing argument is a :class:`ValueTypeError` naming the
component) and each one is tested against a rule of :data:`RULES`:

* numbers (Python or numpy numbers, 1x1 DM, constant SX) must be finite and
  in the physical range (a length > 0, a mass >= 0, ...); a symbolic
  argument (a parameter or an expression of parameters) is checked at run
  time against the parameter domains instead, but may not contain a
  non-finite constant;
* vectors have 3 entries, axes are 3 x 3 with orthonormal columns, numeric
  inertias are symmetric positive semidefinite;
* mode counts are integers (never a bool, never a float) in a bounded range
  (:data:`MAX_MODES` per direction: 200-state vehicles fit);
* records (``Section``, ``Damping``, ``TipBody``) have their fields checked
  the same way; the model is a ``generator.Model`` and the frame a ``Frame``.

The components themselves (``generator.components.<module>.add_*``) stay
unwrapped for internal use with symbolic arguments.
"""
import functools
import inspect
import math

import casadi as ca
import numpy as np

from ..core.declarations import integer
from ..core.errors import DomainError, ValueTypeError
from ..core.kinematics import Frame
from ..core.model import Model

#: Most assumed modes (or functions) per direction of one component.
MAX_MODES = 50
#: Most product functions of one plate.
MAX_PLATE_FUNCTIONS = 200


def nonfinite_constants(expr):
    """The non-finite numbers (NaN, +-inf) written into an SX expression."""
    e = ca.SX(expr)
    if e.is_constant():
        vals = np.array(ca.DM(e), float).ravel()
        return [v for v in vals if not math.isfinite(v)]
    syms = ca.symvar(e)
    f = ca.Function("flexgen_constants", syms, [e])
    out = []
    for k in range(f.n_instructions()):
        if f.instruction_id(k) == ca.OP_CONST:
            v = f.instruction_constant(k)
            if not math.isfinite(v):
                out.append(v)
    return out


def _number(v):
    """The float of a numeric scalar, None for a symbolic one."""
    if isinstance(v, (bool, np.bool_)):
        raise TypeError
    if isinstance(v, (int, float, np.integer, np.floating)):
        return float(v)
    if isinstance(v, np.ndarray) and v.size == 1:
        return float(v.ravel()[0])
    if isinstance(v, ca.DM) and v.numel() == 1:
        return float(v)
    if isinstance(v, ca.SX) and v.numel() == 1:
        return float(ca.DM(v)) if v.is_constant() else None
    raise TypeError


def _scalar(v, what, op, bound):
    try:
        x = _number(v)
    except (TypeError, ValueError):
        raise ValueTypeError(f"{what} needs a number or a parameter expression, got {v!r}") from None
    if x is None:
        bad = nonfinite_constants(v)
        if bad:
            raise DomainError(f"{what} contains the non-finite number {bad[0]!r}")
        return
    if not math.isfinite(x):
        raise DomainError(f"{what} must be finite, got {x!r}")
    ok = {">": x > bound, ">=": x >= bound, "real": True}[op]
    if not ok:
        raise DomainError(f"{what} must be {op} {bound:g}, got {x!r}")


def _entries(v, what, shape):
    """The entries of a vector or matrix argument (list, tuple, array, DM, SX)."""
    if isinstance(v, (ca.SX, ca.DM, ca.MX)):
        if v.shape != shape and not (shape[1] == 1 and v.shape == (1, shape[0])):
            raise ValueTypeError(f"{what} must be {shape[0]}x{shape[1]}, got {v.shape[0]}x{v.shape[1]}")
        return [v[i, j] if v.shape == shape else v[j, i] for i in range(shape[0]) for j in range(shape[1])]
    try:
        a = np.asarray(v, dtype=object)
    except Exception:
        raise ValueTypeError(f"{what} must be a {shape[0]}x{shape[1]} array, got {v!r}") from None
    if a.size != shape[0] * shape[1] or (a.ndim > 1 and a.shape != shape):
        raise ValueTypeError(f"{what} needs {shape[0]}x{shape[1]} entries, got shape {a.shape}")
    return list(a.ravel())


def _vec3(v, what):
    for k, e in enumerate(_entries(v, what, (3, 1))):
        _scalar(e, f"{what}[{k}]", "real", 0)


def _numeric_matrix(entries):
    try:
        vals = [_number(e) for e in entries]
    except (TypeError, ValueError):
        return None
    return None if any(x is None for x in vals) else np.array(vals, float).reshape(3, 3)


def _axes(v, what):
    if v is None:
        return
    entries = _entries(v, what, (3, 3))
    for k, e in enumerate(entries):
        _scalar(e, f"{what}[{k // 3},{k % 3}]", "real", 0)
    A = _numeric_matrix(entries)
    if A is not None and not np.allclose(A.T @ A, np.eye(3), atol=1e-9):
        raise DomainError(f"{what} must have orthonormal columns (the component's axes), got {A.tolist()}")


def _inertia(v, what):
    entries = _entries(v, what, (3, 3))
    for k, e in enumerate(entries):
        _scalar(e, f"{what}[{k // 3},{k % 3}]", "real", 0)
    J = _numeric_matrix(entries)
    if J is not None:
        if not np.allclose(J, J.T, atol=1e-12 * max(1.0, np.max(np.abs(J)))):
            raise DomainError(f"{what} must be symmetric, got {J.tolist()}")
        if np.min(np.linalg.eigvalsh(J)) < -1e-12 * max(1.0, np.max(np.abs(J))):
            raise DomainError(f"{what} must be positive semidefinite, got {J.tolist()}")


def _modes(lo, hi=MAX_MODES):
    return lambda v, what: integer(v, what, ge=lo, le=hi)


def _optional(rule):
    return lambda v, what: None if v is None else rule(v, what)


def _positive(v, what):
    _scalar(v, what, ">", 0)


def _nonneg(v, what):
    _scalar(v, what, ">=", 0)


def _real(v, what):
    _scalar(v, what, "real", 0)


def _flag(v, what):
    if not isinstance(v, (bool, np.bool_)):
        raise ValueTypeError(f"{what} must be True or False, got {v!r}")


def _choice(*allowed):
    def rule(v, what):
        if v not in allowed:
            raise DomainError(f"{what} must be one of {', '.join(map(repr, allowed))}, got {v!r}")
    return rule


def _record(fields, kind):
    """A record argument (Section, Damping, TipBody): its fields by rule."""
    def rule(v, what):
        if v is None:
            return
        if type(v).__name__ != kind:
            raise ValueTypeError(f"{what} must be a generator.{kind}, got {v!r}")
        for f, r in fields.items():
            val = getattr(v, f)
            if val is not None:
                r(val, f"{what[:-1]}.{f}'" if what.endswith("'") else f"{what}.{f}")
    return rule


def _tip_inertia(v, what):
    entries = _entries(v, what, (3, 1))
    for k, e in enumerate(entries):
        _nonneg(e, f"{what}[{k}]")


SECTION = _record({"rhoA": _positive, "EI_v": _positive, "EI_w": _positive, "GJ": _positive,
                   "rhoJ": _positive, "rotary_inertia": _nonneg}, "Section")
DAMPING = _record({"zeta": _nonneg, "alpha_m": _nonneg, "beta_k": _nonneg}, "Damping")
TIP = _record({"mass": _nonneg, "inertia": _tip_inertia}, "TipBody")
GRAVITY = _record({"mu_R3": _nonneg, "l": _vec3}, "GravityGradient")


def _model(v, what):
    if not isinstance(v, Model):
        raise ValueTypeError(f"{what} must be a generator.Model, got {type(v).__name__}")


def _frame(v, what):
    if not isinstance(v, Frame):
        raise ValueTypeError(f"{what} must be a generator.Frame (e.g. Frame.fixed(), body.frame), "
                             f"got {type(v).__name__}")


def _name(v, what):
    if not isinstance(v, str) or not v.isidentifier():
        raise ValueTypeError(f"{what} must be an identifier string, got {v!r}")


_BASE = {"m": _model, "frame": _frame, "name": _name}

#: component name -> {argument: rule}; every public add_* has an entry.
RULES = {
    "add_rigid_body": {"inertia": _inertia, "mass": _nonneg, "position": _vec3},
    "add_point_mass": {"mass": _nonneg, "position": _vec3, "velocity": _optional(_vec3)},
    "add_beam": {"L": _positive, "section": SECTION, "root": _vec3, "axes": _axes, "modes": _modes(0),
                 "shape": _choice("clamped_free", "polynomial"), "stiffening": _flag,
                 "torsion_modes": _modes(0), "damping": DAMPING, "tip": TIP, "gravity": GRAVITY,
                 "outputs": _flag},
    "add_plate": {"a": _positive, "b": _positive, "rho_h": _positive, "D": _positive, "nu": _real,
                  "root": _vec3, "axes": _axes, "modes_length": _modes(1), "modes_width": _modes(1),
                  "stiffening": _flag, "gravity": GRAVITY, "outputs": _flag},
    "add_rotor": {"Is": _positive, "It": _optional(_nonneg), "axis": _vec3, "station": _vec3,
                  "spin": _choice("free", "prescribed"), "friction": _optional(_nonneg),
                  "mass": _optional(_nonneg)},
    "add_pendulum_damper": {"mass": _positive, "length": _positive, "pivot": _vec3, "k": _nonneg,
                            "c": _nonneg, "rest": _vec3},
    "add_fuel": {"If": _nonneg, "Ift": _nonneg, "cf": _nonneg, "Is1": _nonneg, "Is3": _nonneg,
                 "axis": _vec3, "cavity_rate": _vec3},
    "add_modal_appendage": {"root": _vec3, "axes": _axes, "zeta": _optional(_nonneg)},
    "add_beam_arrays": {"modes": _modes(1), "platform_rate": _real},
    "add_dual_spin_arrays": {"platform_rate": _real},
    "add_axial_preload": {"N": _real},
    "add_membrane_tension": {"Te": _nonneg, "a": _positive, "b": _positive, "modes_length": _modes(1),
                             "modes_width": _modes(1)},
    "add_barycentric_correction": {"mass": _positive, "first_moment": _vec3},
    "add_libration": {"part": _name},
    "add_frame_constraint": {},
}


def checked(fn):
    """``fn`` (a component ``add_*``) with its arguments checked first (:data:`RULES`)."""
    sig = inspect.signature(fn)
    rules = dict(_BASE, **RULES[fn.__name__])

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            bound = sig.bind(*args, **kwargs)
        except TypeError as exc:
            raise ValueTypeError(f"{fn.__name__}: {exc}") from None
        bound.apply_defaults()
        label = bound.arguments.get("name")
        where = f"{fn.__name__}({label!r})" if isinstance(label, str) else fn.__name__
        for arg, rule in rules.items():
            if arg in bound.arguments:
                rule(bound.arguments[arg], f"{where}: argument {arg!r}")
        if fn.__name__ == "add_plate":
            n = bound.arguments["modes_length"] * bound.arguments["modes_width"]
            if n > MAX_PLATE_FUNCTIONS:
                raise DomainError(f"{where}: modes_length x modes_width must be <= {MAX_PLATE_FUNCTIONS}, "
                                  f"got {n}")
        return fn(*args, **kwargs)
    wrapper.__wrapped__ = fn
    return wrapper
