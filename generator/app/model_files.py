"""Model files given by path (README "Your own model file on the command
line"): ``python -m generator describe path/to/my_vehicle.py`` and
``generator.load("path/to/my_vehicle.py")``.

A model reference that contains a path separator or ends in ``.py`` is a
path (:func:`is_path`); anything else is a catalogue name.  The file follows
the catalogue's contract, ``build(**options)`` returning a
:class:`generator.Model`, with ``DESCRIPTION`` (default: the first line of
its docstring) and ``OPTIONS`` (default: none) optional.

While the file loads and while its ``build`` runs (:func:`importable`), its
folder is first on ``sys.path``, so that sibling helper modules import; on
the way out ``sys.path`` is restored and the sibling modules imported
meanwhile leave ``sys.modules``, so two files in different folders that
both ``import helpers`` each get their own ``helpers``.  A file is executed
once per version (path, modification time, size) and kept under a private
module name.
"""
import contextlib
import hashlib
import importlib.util
import os
import re
import sys

from ..core.errors import ModelDefinitionError

#: Modules a model file's folder never shadows: flexgen itself.
_OWN = ("generator", "models")
#: Loaded model modules: absolute path -> (version, module).
_LOADED = {}


def is_path(ref):
    """Whether a model reference is a file path (a path separator, or a name
    ending in ``.py``) rather than a catalogue name."""
    return isinstance(ref, (str, os.PathLike)) and (
        any(sep and sep in os.fspath(ref) for sep in (os.sep, os.altsep, "/")) or os.fspath(ref).endswith(".py"))


def variant_stem(path):
    """The file's stem as a C identifier, the variant name of ``generate``:
    every other character becomes ``_`` and a name that does not start with a
    letter gets the prefix ``model_`` (``my-vehicle 2.py`` -> ``my_vehicle_2``,
    ``2stage.py`` -> ``model_2stage``)."""
    stem = os.path.splitext(os.path.basename(os.fspath(path)))[0]
    name = re.sub(r"[^A-Za-z0-9_]", "_", stem)
    return name if re.match(r"[A-Za-z]", name) else "model_" + name


def _top_names(folder):
    """Top-level module names importable from ``folder`` (``x.py``, packages)."""
    try:
        entries = os.listdir(folder)
    except OSError:
        return set()
    out = set()
    for e in entries:
        stem, ext = os.path.splitext(e)
        if ext == ".py" and stem.isidentifier():
            out.add(stem)
        elif e.isidentifier() and os.path.isdir(os.path.join(folder, e)):
            out.add(e)
    return out - set(_OWN)


def _inside(mod, folder):
    """Whether module ``mod`` was loaded from a file under ``folder``."""
    f = getattr(mod, "__file__", None)
    if not f:
        paths = list(getattr(mod, "__path__", None) or ())     # a namespace package
        f = paths[0] if paths else None
    if not f:
        return False
    f = os.path.abspath(f)
    return f == folder or f.startswith(folder + os.sep)


@contextlib.contextmanager
def importable(folder):
    """``folder`` first on ``sys.path`` meanwhile; modules of that name cached
    from elsewhere are set aside and restored, the modules imported from
    ``folder`` meanwhile are dropped from ``sys.modules`` on the way out."""
    folder = os.path.abspath(folder)
    saved_path = list(sys.path)
    names = _top_names(folder)
    shadowed = {n: m for n, m in sys.modules.items()
                if n.split(".", 1)[0] in names and not _inside(m, folder)}
    for n in shadowed:
        del sys.modules[n]
    sys.path.insert(0, folder)
    try:
        yield
    finally:
        sys.path[:] = saved_path
        for n, m in list(sys.modules.items()):
            if n.split(".", 1)[0] in names and _inside(m, folder):
                del sys.modules[n]
        sys.modules.update(shadowed)


def _version(path):
    st = os.stat(path)
    return st.st_mtime_ns, st.st_size


def module(path, error):
    """The module of model file ``path`` (executed once per version), with
    ``DESCRIPTION`` and ``OPTIONS`` defaulted.  ``error(exc, path)`` makes the
    one-line :class:`ModelDefinitionError` of an exception raised by the file."""
    shown = os.fspath(path)
    full = os.path.abspath(shown)
    if not os.path.isfile(full):
        why = "is a directory, not a model file" if os.path.isdir(full) else "does not exist"
        raise ModelDefinitionError(f"model file {shown} {why}")
    version = _version(full)
    cached = _LOADED.get(full)
    if cached and cached[0] == version:
        return cached[1]
    name = "flexgen_model_file_" + hashlib.sha256(full.encode()).hexdigest()[:16]
    spec = importlib.util.spec_from_file_location(name, full)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod           # while it runs: dataclasses and pickling look the module up
    try:
        with importable(os.path.dirname(full)):
            spec.loader.exec_module(mod)
    except KeyboardInterrupt:
        sys.modules.pop(name, None)
        raise
    except (Exception, SystemExit) as exc:       # any error in the file: name the file and line
        sys.modules.pop(name, None)
        raise error(exc, shown) from None
    if not isinstance(getattr(mod, "DESCRIPTION", None), str):
        doc = (mod.__doc__ or "").strip()
        mod.DESCRIPTION = doc.splitlines()[0] if doc else f"model file {shown}"
    if getattr(mod, "OPTIONS", None) is None:
        mod.OPTIONS = {}
    _LOADED[full] = (version, mod)
    return mod


def folder(path):
    """The folder of model file ``path`` (importable while its build runs)."""
    return os.path.dirname(os.path.abspath(os.fspath(path)))
