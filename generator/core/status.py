"""The status codes of the generated C functions: the one definition.

Every ``int`` function of a generated C API returns one of these (the one
exception, ``<v>_param_index``, is a lookup and documented as such).  The C
header's ``enum flexgen_status`` is rendered from :data:`STATUSES`
(``generator/codegen/templates/model.h.j2``), and so are the generated
README's table, the ``status`` section of ``<variant>.json``, the FMU's log
messages and the exceptions the Python loader (:mod:`generator.codegen.build`)
raises.
"""
from dataclasses import dataclass

from .errors import DomainError, NonFiniteError, SingularMassMatrixError, ValueTypeError


@dataclass(frozen=True)
class Status:
    """One status code of the C API."""
    name: str          # the C enumerator, e.g. "FLEXGEN_OK"
    value: int         # its value
    doc: str           # what it means (the comment of the C enumerator)
    message: str       # what went wrong, for a user (Python exception, FMU log)
    error: type = None  # the exception the Python loader raises for it (None: success)


#: Success.
OK = 0
#: A factored matrix is not positive definite: an LDL^T pivot of M (or of
#: Mt = M + rho A^T A, or of the Schur complement A Mt^-1 A^T of a
#: constrained model) failed the FLEXGEN_PIVOT_TOL test.
MASS_NOT_PD = 1
#: An input is NaN or infinite, or a result came out so.
NONFINITE = 2
#: A parameter is outside its domain, or violates a condition of the model
#: (``<v>_check_params``, and ``<v>_operating_point``, which runs it).
BAD_PARAM = 3
#: A required pointer argument is NULL (x, p, u when NU > 0, work, ...).
BAD_ARG = 4

#: Every status code, in the order of their values.
STATUSES = (
    Status("FLEXGEN_OK", OK, "success", "success"),
    Status("FLEXGEN_MASS_NOT_PD", MASS_NOT_PD,
           "a factored matrix (M, M + rho A^T A or A Mt^-1 A^T) not positive definite: "
           "see FLEXGEN_PIVOT_TOL",
           "the mass matrix is not positive definite (an LDL^T pivot failed the "
           "FLEXGEN_PIVOT_TOL test): check the inertia parameters",
           SingularMassMatrixError),
    Status("FLEXGEN_NONFINITE", NONFINITE, "an input is NaN or infinite, or a result came out so",
           "an input is NaN or infinite, or a result came out so", NonFiniteError),
    Status("FLEXGEN_BAD_PARAM", BAD_PARAM, "a parameter outside its domain (see *_check_params)",
           "a parameter is outside its domain or violates a condition of the model "
           "(see check_params)", DomainError),
    Status("FLEXGEN_BAD_ARG", BAD_ARG, "a required pointer argument is NULL",
           "a required pointer argument (x, p, u, work, ...) is NULL", ValueTypeError),
)

#: value -> :class:`Status`.
BY_VALUE = {s.value: s for s in STATUSES}
#: C name -> :class:`Status`.
BY_NAME = {s.name: s for s in STATUSES}
