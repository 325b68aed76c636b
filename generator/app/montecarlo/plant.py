"""The compiled plant: a variant's ``casadi.external`` library, built once and cached.

The generated C of a variant (:mod:`generator.codegen`, issue 17) includes
``<v>_external.c`` and the Makefile target ``casadi``, which compiles every
unit with ``casadi_int = long long int`` into ``build/lib<v>_casadi.so``;
``casadi.external("<v>_external_rhs", lib)`` and ``..._jac`` then have the
signatures of the function table's ``rhs`` and ``jac`` (plus a ``status``
output), which is what :class:`generator.analysis.integrator.Integrator`
takes as its plant.

:func:`library` returns the library of a model from the cache, or generates
and compiles it there first.  The cache is ``$FLEXGEN_CACHE_DIR``, else
``$XDG_CACHE_HOME/flexgen``, else ``~/.cache/flexgen``, folder ``plants/<key>``
with ``key`` the sha256 of the variant's JSON description, its serialized
right-hand side (so an edited model file is a new key), the generator and
CasADi versions, the compiler command and flags and the platform.  A
library is built in a temporary folder and renamed into place, so
concurrent builds never see half a library.

A campaign builds its libraries on the client (:func:`campaign_plant`) and
sends the bytes to the workers, which store them in their own cache; a
worker of another platform builds its own if it has a compiler.  With no
compiler (or no ``make``) the campaign integrates on CasADi's virtual
machine after a one-line warning.  Models with ``breakpoints`` (a
prescribed velocity that jumps, with a momentum jump at the breakpoint)
need more than rhs and Jacobian, so they always use the virtual machine.
"""
import hashlib
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import warnings

#: Flags passed to the variant's Makefile (``make casadi``).
CFLAGS = "-std=c99 -O2 -fPIC"
LARGE_CFLAGS = "-std=c99 -O1 -fPIC"


def cache_root():
    """The folder of the cached plant libraries (see the module docstring)."""
    base = os.environ.get("FLEXGEN_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "flexgen")
    return os.path.join(base, "plants")


def platform_tag():
    """Where a compiled library can be loaded: OS, machine, C library."""
    libc = "-".join(platform.libc_ver()) if sys.platform.startswith("linux") else ""
    return f"{sys.platform}-{platform.machine()}-{libc}"


def _make_args(cc):
    """The make variables of the build (part of the cache key)."""
    return [f"CC={' '.join(cc)}", f"CFLAGS={CFLAGS}", f"CASADI_CFLAGS={CFLAGS}", f"LARGE_CFLAGS={LARGE_CFLAGS}"]


def cache_key(model, cc):
    """The sha256 naming ``model``'s library for compiler command ``cc``."""
    import casadi
    from ... import __version__
    from ...core.metadata import describe, to_json
    h = hashlib.sha256()
    for part in (to_json(describe(model, model.name)), model.functions()["rhs"].serialize(),
                 model.functions()["jac"].serialize(), __version__, casadi.__version__,
                 json.dumps(_make_args(cc)), platform_tag()):
        h.update(part.encode())
        h.update(b"\0")
    return h.hexdigest()


def library_name(model):
    """The file name of ``model``'s library."""
    return f"lib{model.name}_casadi.so"


def library(model, quiet=True):
    """``(path, key)`` of ``model``'s compiled library, built into the cache
    if missing.  Raises CompilerNotFoundError (no compiler or no make) or
    CompileError."""
    from ...codegen.build import find_compiler
    from ...core.errors import CompileError, CompilerNotFoundError
    cc = find_compiler()
    if shutil.which("make") is None:
        raise CompilerNotFoundError("no make found to build the compiled plant")
    key = cache_key(model, cc)
    final = os.path.join(cache_root(), key)
    path = os.path.join(final, library_name(model))
    if os.path.isfile(path):
        return path, key
    from .. import export, progress
    os.makedirs(cache_root(), exist_ok=True)
    tmp = tempfile.mkdtemp(prefix=".build-", dir=cache_root())
    try:
        with progress.stage(f"compiling the plant of {model.name} (once; cached in {cache_root()})"):
            export.write_variant(model, tmp, model.name)
            jobs = str(max(1, min(4, os.cpu_count() or 1)))
            r = subprocess.run(["make", "-s", "-j", jobs, "-C", tmp, "casadi"] + _make_args(cc),
                               capture_output=True, text=True, timeout=3600)
        if r.returncode != 0:
            msg = (r.stderr.strip().splitlines() or ["make failed"])[-1]
            raise CompileError(f"building the compiled plant of {model.name} failed: {msg}")
        built = os.path.join(tmp, "build", library_name(model))
        keep = tempfile.mkdtemp(prefix=".lib-", dir=cache_root())
        shutil.copy2(built, os.path.join(keep, library_name(model)))
        try:
            os.rename(keep, final)            # atomic; another process may have won
        except OSError:
            shutil.rmtree(keep, ignore_errors=True)
    except subprocess.TimeoutExpired:
        raise CompileError(f"building the compiled plant of {model.name} took over an hour") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return path, key


def functions(path, model):
    """The plant ``{"rhs", "jac"}`` of a library: casadi.external Functions."""
    import casadi as ca
    return {"rhs": ca.external(f"{model.name}_external_rhs", path),
            "jac": ca.external(f"{model.name}_external_jac", path)}


def compiled_plant(model):
    """``{"rhs", "jac"}`` of ``model``'s compiled library (built or cached),
    or None after a one-line warning when it cannot be built, or when the
    model has breakpoints (virtual machine)."""
    built = _library_or_warn(model, "integrating on CasADi's virtual machine")
    return None if built is None else functions(built[0], model)


def _library_or_warn(model, then):
    """``library(model)``, or None after a one-line warning ending in
    ``then``: the model has breakpoints, or there is no compiler or build."""
    from ...core.errors import CompileError, CompilerNotFoundError
    if model.breakpoints:
        warnings.warn(f"{model.name} has breakpoints (a momentum jump at them needs more than rhs and "
                      f"Jacobian): {then}", RuntimeWarning)
        return None
    try:
        return library(model)
    except (CompilerNotFoundError, CompileError) as exc:
        warnings.warn(f"no compiled plant ({exc}); {then}", RuntimeWarning)
        return None


def campaign_plant(spec):
    """The plant description the workers get (None: the virtual machine):
    ``{"kind": "compiled", "platform", "libraries": {structural key text: {"key", "name", "data"}}}``,
    one library per distinct structural value of the campaign."""
    from .spec import load_model
    libs = {}
    for key in spec.structural_keys():
        model = load_model(spec, structural=dict(key) or None)
        built = _library_or_warn(model, "the campaign integrates on CasADi's virtual machine")
        if built is None:
            return None
        path, k = built
        with open(path, "rb") as fh:
            libs[key_text(key)] = {"key": k, "name": library_name(model), "data": fh.read()}
    return {"kind": "compiled", "platform": platform_tag(), "libraries": libs}


def key_text(key):
    """Structural values as text (``nominal`` for none): the key of a campaign's libraries."""
    return ",".join(f"{n}={v!r}" for n, v in key) or "nominal"


def plant_factory(info):
    """``(model, structural key) -> {"rhs", "jac"}`` (or None: virtual machine) for plant
    description ``info``, on a worker: the library from the local cache, else
    written there from ``info``'s bytes (same platform) or built (another
    platform, with a compiler)."""
    if not info:
        return None

    def factory(model, key):
        lib = info["libraries"].get(key_text(key))
        if lib is None:
            return None
        path = os.path.join(cache_root(), lib["key"], lib["name"])
        if not os.path.isfile(path):
            if "data" in lib and info["platform"] == platform_tag():
                _store(lib)
            else:                           # another platform, or a rerun without the bytes: build here
                return compiled_plant(model)
        return functions(path, model)
    return factory


def _store(lib):
    """Write a library sent by the client into this machine's cache (atomically)."""
    os.makedirs(cache_root(), exist_ok=True)
    keep = tempfile.mkdtemp(prefix=".lib-", dir=cache_root())
    with open(os.path.join(keep, lib["name"]), "wb") as fh:
        fh.write(lib["data"])
    try:
        os.rename(keep, os.path.join(cache_root(), lib["key"]))
    except OSError:
        shutil.rmtree(keep, ignore_errors=True)
