"""``generate``: write each catalogue variant into ``generated/<variant>/``.

Every variant directory is produced in a temporary directory beside the
target and swapped in only when complete (:mod:`generator.core.fileio`).  A
variant folder holds the public C API ``<variant>.c/.h``, CasADi's
``<variant>_casadi.c/.h``, ``<variant>.json``, ``README.md``, ``Makefile``
and ``demo.c`` (see :mod:`generator.codegen.emit`).

Generation owns exactly the files it writes: the JSON lists them
(``files``).  Anything else in an old folder (a user's notes, build
products of ``make``) is carried into the new folder before the swap and
named to the caller; for an old folder without a list, any name generation
would not write counts as the user's.  Derivation and generation each run
under the wall-clock budget of :mod:`generator.core.budget`.
"""
import json
import os
import re

import models as _models

from . import catalogue, model_files, progress
from ..core import budget, fileio, metadata
from ..core.errors import UnknownNameError, ValueTypeError
from ..analysis.eigen import spectral_radius
from ..codegen import emit
from ..core.fileio import atomic_directory

#: Layouts of the C Jacobians (``--jacobian``).
JACOBIANS = ("auto", "dense", "sparse")


def variant_name(model, options):
    """The model name for default options, else the name plus the options
    that differ from their defaults, e.g. ``spinning_beam_modes4``; a model
    file's name is its stem as a C identifier (``my-vehicle 2.py`` ->
    ``my_vehicle_2``, :func:`generator.app.model_files.variant_stem`)."""
    defaults = catalogue.resolve_options(model)
    full = catalogue.resolve_options(model, options)
    extra = [f"{k}{v}" for k, v in full.items() if v != defaults[k]]
    base = model_files.variant_stem(model) if model_files.is_path(model) else model
    return re.sub(r"[^A-Za-z0-9_]", "_", "_".join([base] + extra))


def variant_files(model, variant, jacobian="auto"):
    """A dict file name -> text of every file of one variant (nothing
    written).  The JSON lists them all under ``files``: the names generation
    owns in the folder (anything else there is the user's and is kept)."""
    info = emit.build(model, variant, jacobian, lambda jac: spectral_radius(model, jac=jac))
    meta = metadata.describe(model, variant)
    meta["license"] = emit.LICENSE
    meta["c_api"] = emit.c_api_metadata(info)
    files = emit.render(info, meta)
    meta["files"] = sorted(list(files) + [f"{variant}.json"])
    files[f"{variant}.json"] = metadata.to_json(meta)
    return files


def recorded_files(folder, variant):
    """The ``files`` list of an existing variant folder's JSON, or None (no
    JSON, unreadable, or written before generation recorded its files)."""
    try:
        with open(os.path.join(folder, f"{variant}.json"), encoding="utf-8") as fh:
            listed = json.load(fh).get("files")
    except (OSError, ValueError, AttributeError):
        return None
    if isinstance(listed, list) and all(isinstance(n, str) for n in listed):
        return set(listed)
    return None


def foreign_names(folder, variant, new_names):
    """Entries of the old folder that generation did not write: not in its
    recorded list, or (a folder without a list) not a name generation writes."""
    owned = recorded_files(folder, variant)
    owned = set(new_names) if owned is None else owned
    return sorted(n for n in os.listdir(folder) if n not in owned)


def write_variant(model, directory, variant, jacobian="auto"):
    """Write all files of one variant into ``directory`` (already created)."""
    files = variant_files(model, variant, jacobian)
    for name in sorted(files):
        with open(os.path.join(directory, name), "w", newline="\n", encoding="utf-8") as fh:
            fh.write(files[name])
    return sorted(files)


def generate(jobs=None, outdir="generated", quiet=False, jacobian="auto", kept=None):
    """Generate ``jobs`` [(model, options, variant or None)], or the whole
    catalogue (``models.VARIANTS``).  Returns the directories written.
    ``jacobian``: "auto", "dense" or "sparse" layout of the C Jacobians.
    Files of an old variant folder that generation did not write are kept
    (carried into the new folder); ``kept``, a dict, receives
    directory -> their names.  Every argument is checked before any work."""
    jobs = _checked_jobs(jobs if jobs is not None else _models.VARIANTS, outdir, jacobian)
    written = []
    for k, (name, opts, variant) in enumerate(jobs, start=1):
        step = f"[{k}/{len(jobs)}] {variant}: " if len(jobs) > 1 else f"{variant}: "
        with progress.stage(step + "deriving the equations"), budget.phase(f"deriving the equations of {variant}"):
            model = catalogue.load(name, **opts)
            model.equations()
        target = os.path.join(outdir, variant)
        carried = []
        with budget.phase(f"generating the C code of {variant}"):
            with atomic_directory(target, _foreign(variant), carried) as tmp, \
                    progress.stage(step + "generating C"):
                write_variant(model, tmp, variant, jacobian)
        if carried and kept is not None:
            kept[target] = carried
        written.append(target)
    return written


def generate_c(model, outdir, variant=None, jacobian="auto", kept=None):
    """Generate the C of a :class:`~generator.Model` object (not a catalogue
    name) into ``outdir/<variant>``, exactly as ``python -m generator
    generate`` does for a model file: the same files, the folder swapped in
    atomically, files generation did not write carried over (``kept``, a
    dict, receives directory -> their names).  ``variant`` defaults to the
    model's name.  Returns the folder written."""
    model, variant = _checked_model(model, variant)
    if jacobian not in JACOBIANS:
        raise UnknownNameError("Jacobian layout", jacobian, JACOBIANS)
    if not isinstance(outdir, (str, os.PathLike)) or not str(outdir):
        raise ValueTypeError(f"output directory must be a path, got {outdir!r}")
    fileio.check_output(outdir, directory=True)
    with budget.phase(f"deriving the equations of {variant}"):
        model.equations()
    target = os.path.join(outdir, variant)
    carried = []
    with budget.phase(f"generating the C code of {variant}"):
        with atomic_directory(target, _foreign(variant), carried) as tmp:
            write_variant(model, tmp, variant, jacobian)
    if carried and kept is not None:
        kept[target] = carried
    return target


def write_fmu(model, path, params=None, fmi=2, variant=None):
    """Build the FMU (FMI ``fmi`` 2 or 3, Model Exchange and Co-Simulation)
    of a :class:`~generator.Model` object at ``path``, as ``python -m
    generator fmu`` does; ``params`` overrides parameter defaults (the start
    values, checked).  Returns ``path``."""
    from ..codegen import fmu
    model, variant = _checked_model(model, variant)
    if isinstance(fmi, bool) or fmi not in (2, 3):
        raise ValueTypeError(f"fmi must be 2 or 3, got {fmi!r}")
    if not isinstance(path, (str, os.PathLike)) or not str(path):
        raise ValueTypeError(f"FMU path must be a path, got {path!r}")
    fileio.check_output(path)
    with budget.phase(f"building the FMU of {variant}"):
        return fmu.build_fmu(model, os.fspath(path), params=params, variant=variant,
                             spectral_radius=lambda jac: spectral_radius(model, jac=jac), fmi_version=fmi)


def _checked_model(model, variant):
    """``(model, variant)``: a core Model and a C identifier (by default the
    model's name, an identifier already)."""
    from ..core.model import Model
    if not isinstance(model, Model):
        raise ValueTypeError(f"model must be a generator.Model (use generator.load for a catalogue "
                             f"name or a model file), got {type(model).__name__}")
    if variant is None:
        variant = model.name
    elif not (isinstance(variant, str) and re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", variant)):
        raise ValueTypeError(f"variant must be a C identifier (a letter, then letters, digits or _), "
                             f"got {variant!r}")
    return model, variant


def _foreign(variant):
    """The ``foreign`` callback of :func:`atomic_directory` for a variant folder."""
    return lambda old, new: foreign_names(old, variant, os.listdir(new))


def _checked_jobs(jobs, outdir, jacobian):
    """``jobs`` as [(model, resolved options, variant)], every name, option
    and variant checked, or the first error (before anything is derived)."""
    if jacobian not in JACOBIANS:
        raise UnknownNameError("Jacobian layout", jacobian, JACOBIANS)
    if not isinstance(outdir, (str, os.PathLike)) or not str(outdir):
        raise ValueTypeError(f"output directory must be a path, got {outdir!r}")
    if isinstance(jobs, (str, bytes)) or not hasattr(jobs, "__iter__"):
        raise ValueTypeError(f"jobs must be a list of (model, options, variant), got {jobs!r}")
    out = []
    for job in jobs:
        if not (isinstance(job, (tuple, list)) and len(job) == 3 and isinstance(job[0], str)
                and isinstance(job[1], dict) and (job[2] is None or isinstance(job[2], str))):
            raise ValueTypeError(f"a job must be (model name, options dict, variant name or None), got {job!r}")
        name, opts, variant = job
        catalogue.resolve_options(name, opts)
        variant = variant or variant_name(name, opts)
        if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", variant):
            raise ValueTypeError(f"variant name {variant!r} must be an identifier (it prefixes every C symbol)")
        out.append((name, dict(opts), variant))
    return out
