"""Exception types raised by flexgen.

Every error a user can provoke is one of these, with a message that names the
offending model, option, parameter, body or mode and says how to fix it.  The
CLI turns them into one line on stderr and exit status 2.
"""
import difflib
import re


class FlexgenError(Exception):
    """Base class of every error flexgen raises on bad input."""


class UnknownNameError(FlexgenError, KeyError):
    """An unknown model, option, parameter, input or state name."""

    def __init__(self, kind, name, known, where=""):
        self.kind, self.name, self.known = kind, name, list(known)
        close = difflib.get_close_matches(str(name), self.known, n=3, cutoff=0.5)
        hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
        loc = f" of {where}" if where else ""
        choices = ", ".join(self.known) if len(self.known) <= 12 else ", ".join(self.known[:12]) + ", ..."
        msg = f"unknown {kind} {name!r}{loc}{hint} (known: {choices})"
        super().__init__(msg)

    def __str__(self):  # KeyError would add quotes
        return self.args[0]


class ValueTypeError(FlexgenError, TypeError):
    """A value of the wrong type (e.g. a string where a number is needed)."""


class DomainError(FlexgenError, ValueError):
    """A value outside its declared domain (a negative mass, zero modes...)."""


class ModelDefinitionError(FlexgenError):
    """The model description itself is inconsistent (duplicate names, an
    energy that depends on an undeclared symbol, a non-linear velocity
    constraint, ...)."""


class OperatingPointError(FlexgenError):
    """The declared operating point is not an equilibrium or steady motion."""


class SingularMassMatrixError(FlexgenError):
    """The mass matrix is singular or not positive definite."""


class ConstraintError(SingularMassMatrixError):
    """The constraints are redundant (dependent rows: ``A M^-1 A^T`` singular)
    or inconsistent (no state satisfies them all); the message names them."""


class SimulationError(FlexgenError):
    """The integrator failed, or a kinematic singularity (gimbal lock) was reached."""


class NonFiniteError(FlexgenError, ArithmeticError):
    """A generated C function met a NaN or infinite input or result
    (status FLEXGEN_NONFINITE)."""


class UnsupportedModelError(FlexgenError):
    """The model cannot be exported in the requested form (e.g. an FMU of a
    model whose independent variable is not time)."""


class BudgetExceededError(FlexgenError):
    """A run took longer than its wall-clock budget (derivation, generation or
    integration); the message says where it stopped and how to raise the
    budget (CLI ``--budget SECONDS``, Python ``generator.time_budget``)."""


class CompilerNotFoundError(FlexgenError):
    """No C compiler was found to build generated code (the C files are still
    written); install gcc or clang, or set CC."""


class CompileError(FlexgenError):
    """The C compiler failed on generated code."""


_CASADI_LOCATION = re.compile(r"(?:\.\.\.)?/?[\w./-]*casadi[\w./-]*\.(?:cpp|hpp|h|py):\d+:?\s*")
_CASADI_CALL = re.compile(r"Error in Function::call for '[^']*' \[[^\]]*\](?: at)?:?")


def plain(text):
    """``text`` (an exception message, possibly CasADi's) as one plain line:
    CasADi's source locations, call-stack lines and type names removed."""
    parts = []
    for line in str(text).splitlines():
        line = _CASADI_CALL.sub("", _CASADI_LOCATION.sub("", line))
        line = line.replace("Consult CVODES documentation.", "")
        line = re.sub(r"\b(?:SX|MX|DM)\b", "expression", line)
        line = re.sub(r"\bcasadi\b|\bCasADi\b", "", line, flags=re.IGNORECASE)
        line = line.strip(" :;.")
        if line and line not in parts:
            parts.append(line)
    return "; ".join(parts) or "no message"
