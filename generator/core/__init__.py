"""The core: what every other layer builds on, importing none of them.

Owns the model description and its public mutation API (:mod:`.model`), the
Lagrange / Euler-Poincare engine (:mod:`.lagrange`), the exact symbolic
linearization (:mod:`.linearize`) and the function table (:mod:`.functions`,
:mod:`.derivatives`), kinematics (:mod:`.kinematics`), linear algebra
(:mod:`.linalg`), continuum integrals and shape families
(:mod:`.continuum`, :mod:`.shapes`), the deterministic Ritz solver
(:mod:`.ritz`), atomic file writing (:mod:`.fileio`), wall-clock budgets
(:mod:`.budget`), the JSON metadata
(:mod:`.metadata`), the errors (:mod:`.errors`) and the version.

May import: numpy, scipy, sympy, mpmath, casadi and the standard library;
nothing else of ``generator``.
"""
