"""The application: what a user runs.

Owns the command line (:mod:`.cli`, its parser and argument checks
:mod:`.arguments`), discovery and loading of the model
catalogue (:mod:`.catalogue`), export of generated code (:mod:`.export`),
the HTML report (:mod:`.report`, :mod:`.typeset`, :mod:`.sx_to_sympy`) and
progress output (:mod:`.progress`).

May import every layer.  Where generation needs a number from an analysis
(e.g. the demo's step from the spectral radius of A), this layer computes it
and passes it to :mod:`generator.codegen`.
"""
