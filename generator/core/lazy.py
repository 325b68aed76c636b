"""Modules imported on first use.

``sps = lazy.module("scipy.sparse")`` binds a stand-in whose first attribute
access imports the module: importing scipy (0.2 s) and scipy.sparse with its
linalg (0.2 s more) is then paid only by commands that build a finite-element
body, not by every ``describe`` or ``report`` (issue 16: a report in under
5 s).  ``importlib.util.LazyLoader`` does not serve here: finding a
submodule's spec already imports its parent package.
"""
import importlib


class _Module:
    __slots__ = ("_name",)

    def __init__(self, name):
        object.__setattr__(self, "_name", name)

    def __getattr__(self, attr):
        return getattr(importlib.import_module(self._name), attr)

    def __repr__(self):
        return f"<module {self._name!r}, imported on first use>"


def module(name):
    """A stand-in for module ``name`` that imports it on first attribute access."""
    return _Module(name)
