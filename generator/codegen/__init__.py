"""C code generation (:mod:`.emit`, with CasADi's units in
:mod:`.casadi_units`, the header's conventions text in :mod:`.conventions`
and the ``casadi.external`` wrappers in :mod:`.external`), building and
loading the generated C back into Python (:mod:`.build`, :func:`load`), and
FMI 2.0 / 3.0 export (:mod:`.fmu`, :mod:`.fmi_model`,
:mod:`.fmu_derivatives`, :mod:`.units`).

May import: :mod:`generator.components` and :mod:`generator.core`; never
:mod:`generator.analysis` or :mod:`generator.app` (numbers an analysis gives,
such as a spectral radius, are passed in by the application).
"""
from .build import Library, compile_library, find_compiler, load
