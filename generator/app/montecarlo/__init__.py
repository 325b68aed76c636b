"""Dispersion campaigns (Monte Carlo) on Dask: README "Monte Carlo campaigns".

``spec`` reads and validates the TOML campaign (``inputs`` its
``[inputs]``: constants, an input file or a controller), ``sampling`` draws the
dispersed values, ``metrics`` evaluates metrics and requirements, ``evaluate``
runs one sample (worker side), ``executor`` keeps a worker's integrator in a
child process (so a run can be timed out or crash without taking the worker
down), ``runner`` schedules batches on Dask and writes ``results``, ``plant``
provides the compiled right-hand side, and ``summary`` turns a results file
into statistics and plots.  Importing this package is cheap: scipy's
statistics, dask and pandas are imported when a campaign runs.
"""
from .api import montecarlo, rerun

__all__ = ["montecarlo", "rerun", "SpecError"]


def __getattr__(name):
    if name == "SpecError":
        from .spec import SpecError
        return SpecError
    raise AttributeError(name)
