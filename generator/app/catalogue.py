"""Discovery of the models in ``models/`` and building them from options.

A model file with an error (a syntax error, an exception while it is
imported or while ``build`` runs, a missing ``DESCRIPTION``, ``OPTIONS`` or
``build``) is reported as one :class:`ModelDefinitionError` naming the file
and the line; :func:`model_names` still lists every file, so ``list`` can
show the others.

Wherever a catalogue name is accepted, so is the path of a model file
(:mod:`.model_files`: a reference with a path separator or ending in ``.py``),
with the same contract and the same error reports.
"""
import contextlib
import importlib
import os
import pkgutil
import sys
import traceback

import models as _models_pkg

from . import model_files
from ..core import budget
from ..core.declarations import Option
from ..core.errors import FlexgenError, ModelDefinitionError, UnknownNameError, ValueTypeError, plain


def model_names():
    """Names of every model module in ``models/``, sorted."""
    return sorted(n for _, n, ispkg in pkgutil.iter_modules(_models_pkg.__path__)
                  if not ispkg and not n.startswith("_"))


def model_file(name):
    """The path of the model file ``models/<name>.py`` (shortened to the
    working directory when inside it); a path is itself."""
    if model_files.is_path(name):
        return os.fspath(name)
    for d in _models_pkg.__path__:
        path = os.path.join(d, f"{name}.py")
        if os.path.exists(path):
            return _short(path)
    return _short(os.path.join(_models_pkg.__path__[0], f"{name}.py"))


def _short(path):
    rel = os.path.relpath(path)
    return rel if not rel.startswith("..") else path


def file_error(exc, path):
    """One line naming ``path`` and the line of the error ``exc`` in it (the
    innermost traceback frame in that file), its type and its message."""
    line = None
    if isinstance(exc, SyntaxError) and exc.filename and os.path.abspath(exc.filename) == os.path.abspath(path):
        line = exc.lineno
        msg = exc.msg
    else:
        line = _line_in(exc, path)
        msg = plain(exc) if str(exc) else ""
    where = f"{path}, line {line}" if line else path
    return f"{where}: {type(exc).__name__}" + (f": {msg}" if msg else "")


def _line_in(exc, path):
    """The line of ``path`` in the traceback of ``exc`` (innermost), or None."""
    line = None
    for fr in traceback.extract_tb(exc.__traceback__):
        if os.path.abspath(fr.filename) == os.path.abspath(path):
            line = fr.lineno
    return line


def _file_exception(exc, path):
    """The :class:`ModelDefinitionError` of ``exc`` raised while model file ``path`` loads."""
    if isinstance(exc, FlexgenError):
        return ModelDefinitionError(file_error(exc, path))
    return ModelDefinitionError(f"error in model file {file_error(exc, path)}")


def module(name):
    """The model module ``models.<name>`` or of the model file at path
    ``name``, or :class:`UnknownNameError`, or :class:`ModelDefinitionError`
    naming the file and line of its error."""
    if isinstance(name, os.PathLike):
        name = os.fspath(name)
    if not isinstance(name, str):
        raise ValueTypeError(f"a model name must be a string, got {name!r}")
    if model_files.is_path(name):
        mod = model_files.module(name, _file_exception)
        _check_module(mod, name)
        return mod
    names = model_names()
    if name not in names:
        raise UnknownNameError("model", name, names)
    path = model_file(name)
    try:
        mod = importlib.import_module(f"models.{name}")
    except Exception as exc:          # any error in a model file: name the file and line
        sys.modules.pop(f"models.{name}", None)
        raise _file_exception(exc, path) from None
    _check_module(mod, path)
    return mod


def _check_module(mod, path):
    """A model module declares DESCRIPTION (str), OPTIONS (name -> Option) and build."""
    if not isinstance(getattr(mod, "DESCRIPTION", None), str):
        raise ModelDefinitionError(f"model file {path} has no DESCRIPTION string")
    opts = getattr(mod, "OPTIONS", None)
    if not isinstance(opts, dict) or not all(isinstance(o, Option) for o in opts.values()):
        raise ModelDefinitionError(f"model file {path}: OPTIONS must be a dict of generator.Option")
    if not callable(getattr(mod, "build", None)):
        raise ModelDefinitionError(f"model file {path} has no build(**options) function")


def describe(name):
    return module(name).DESCRIPTION


def resolve_options(name, options=None):
    """Defaults of the model's build options overridden by ``options``
    (strings from the CLI or Python values), type-checked."""
    mod = module(name)
    if options is not None and not isinstance(options, dict):
        raise ValueTypeError(f"options of model {name} must be a dict, got {options!r}")
    out = {k: o.default for k, o in mod.OPTIONS.items()}
    for k, v in (options or {}).items():
        if k not in mod.OPTIONS:
            raise UnknownNameError("option", k, list(mod.OPTIONS), f"model {name}")
        out[k] = mod.OPTIONS[k].coerce(k, v, name)
    return out


def load(name, structural=None, **options):
    """Build model ``name`` (a catalogue name or a model file's path) with
    build ``options``; returns a :class:`generator.Model`.
    ``structural`` overrides the values of structural parameters (build-time
    constants such as the inputs of a Ritz eigen-decomposition).  Options are
    checked before anything is built; building runs under the time budget
    (:mod:`generator.core.budget`)."""
    from ..core.declarations import structural_values
    mod = module(name)
    opts = resolve_options(name, options)
    if structural is not None and not isinstance(structural, dict):
        raise ValueTypeError(f"structural values of model {name} must be a dict, got {structural!r}")
    path = model_files.is_path(name)
    where = model_files.importable(model_files.folder(name)) if path else contextlib.nullcontext()
    with budget.phase(f"building the model {name}"), structural_values(structural), where:
        m = _build(mod, name, opts)
    m.options = opts
    ref = os.path.abspath(name) if path else name       # a rebuild finds the file from any directory
    m.set_rebuilder(lambda values: load(ref, structural=values, **options))
    return m


def _build(mod, name, opts):
    """``mod.build(**opts)``; an error that is not flexgen's names the model file and line."""
    try:
        m = mod.build(**opts)
    except KeyboardInterrupt:
        raise
    except FlexgenError as exc:           # e.g. a component's bad argument: say where in the model file
        line = _line_in(exc, model_file(name))
        if line and exc.args and isinstance(exc.args[0], str) and "line" not in exc.args[0]:
            exc.args = (f"{exc.args[0]} ({model_file(name)}, line {line})",) + exc.args[1:]
        raise
    except Exception as exc:
        budget.check()
        raise ModelDefinitionError(f"error in model file {file_error(exc, model_file(name))}") from None
    from ..analysis.vehicle import Model
    if not isinstance(m, Model):
        raise ModelDefinitionError(f"build() of model file {model_file(name)} returned {type(m).__name__}, "
                                   "not a generator.Model")
    return m
