"""FMI export: ``python -m generator fmu MODEL [--fmi 2|3] -o FILE.fmu``.

The FMU holds ``modelDescription.xml`` (:mod:`.fmi_model`), the C sources
(the public API of :mod:`.emit`, CasADi's units, the FMU's own derivative
unit ``<v>_fmu_casadi.c`` (:mod:`.fmu_derivatives`), the wrapper ``fmu.c``
(``fmi2.c.j2`` or ``fmi3.c.j2`` around ``fmu_core.c.j2``) and
``fmi2_flexgen.h`` / ``fmi3_flexgen.h``, written for flexgen from the FMI
standards) and a binary for this platform, built with
``-fvisibility=hidden`` so that it exports the FMI functions only.  FMI 2.0
(the default) and FMI 3.0 both give Model Exchange and Co-Simulation
(classical RK4 in substeps of at most ``cs_max_step``), directional
derivatives (FMI 3 also adjoint derivatives), tunable parameters re-checked
when they change, and states that start at the operating point of the
parameters in force when initialization ends unless the importer set them
(:data:`.fmi_model.START_RULE`).  The modelDescription's start values are
those of the model defaults overridden by ``--set``.
"""
import hashlib
import io
import os
import platform
import shlex
import sys
import tempfile
import uuid
import zipfile
from xml.sax.saxutils import quoteattr

import numpy as np

from ..core import metadata
from ..core.errors import CompilerNotFoundError, UnsupportedModelError
from ..core.fileio import write_bytes
from . import build as _build
from . import emit, fmi_model
from .fmu_derivatives import fmu_unit

#: Default largest internal RK4 step of Co-Simulation [s] (parameter
#: cs_max_step): the demo's step, at most 1e-3 and 0.05 / rho(A) (emit.demo_step).
CS_MAX_STEP = None
#: The FMI versions written (2 is the default).
FMI_VERSIONS = (2, 3)
_NS = uuid.UUID("6f1c1d2e-5b7a-4c1e-9d7e-2a4f0f6b9c11")   # flexgen's namespace for GUIDs


def fmi_platform(fmi_version=2):
    """The binaries/ folder name and shared-library suffix of this machine:
    FMI 2.0's ``linux64`` style or FMI 3.0's ``x86_64-linux`` platform tuple."""
    system = platform.system()
    ext = {"Linux": ".so", "Darwin": ".dylib", "Windows": ".dll"}.get(system)
    if ext is None:
        raise UnsupportedModelError(f"no FMI platform name for {system}; build from the "
                                    "sources/ folder of a source FMU instead")
    if fmi_version == 2:
        bits = "64" if sys.maxsize > 2 ** 32 else "32"
        return {"Linux": "linux", "Darwin": "darwin", "Windows": "win"}[system] + bits, ext
    arch = {"x86_64": "x86_64", "AMD64": "x86_64", "aarch64": "aarch64", "arm64": "aarch64",
            "i686": "x86", "i386": "x86"}.get(platform.machine(), platform.machine())
    osname = {"Linux": "linux", "Darwin": "darwin", "Windows": "windows"}[system]
    return f"{arch}-{osname}", ext


def _check_version(fmi_version):
    if fmi_version not in FMI_VERSIONS:
        raise UnsupportedModelError(f"FMI version must be one of {', '.join(map(str, FMI_VERSIONS))}, "
                                    f"got {fmi_version!r}")


def _fmu_sizes(info, funs):
    """``(fmu_work, fmu_sz)``: the doubles of work of an instance (the C
    API's or the FMU unit's, whichever is larger) and, per FMU function,
    ``(sz_arg, sz_res)``."""
    work = max([info.work_size] + [f.sz_w() for f in funs.values()])
    return work, {k: (max(1, f.sz_arg()), max(1, f.sz_res())) for k, f in sorted(funs.items())}


def fmu_files(model, variant=None, params=None, cs_max_step=CS_MAX_STEP, jacobian="auto",
              spectral_radius=0.0, fmi_version=2):
    """``(files, variant)``: every file of the FMU but the binary, as
    archive path -> bytes, deterministic.  ``cs_max_step=None``: the demo's
    step for ``spectral_radius`` (:func:`generator.codegen.emit.demo_step`; a
    number, or a callable of the ``jac`` Function as for
    :func:`generator.codegen.emit.build`);
    ``fmi_version``: 2 or 3."""
    _check_version(fmi_version)
    if model.independent != "t":
        raise UnsupportedModelError(
            f"model {model.name} has independent variable {model.independent!r}, not time t; "
            "an FMU integrates in time, so it cannot be exported as an FMU "
            "(use the generated C API instead)")
    variant = variant or model.name
    pv = model.resolve_params(params)
    p = np.array([pv[n] for n in model.param_names], float)
    info = emit.build(model, variant, jacobian, spectral_radius)
    if cs_max_step is None:
        cs_max_step = info.demo_step
    x0, u0 = (np.array(a, float).ravel() for a in info.funs["operating_point"](p))
    meta = metadata.describe(model, variant)
    meta["license"] = emit.LICENSE
    meta["c_api"] = emit.c_api_metadata(info)
    api = emit.render(info, meta)
    unit, funs = fmu_unit(model.equations(), variant, info.time_dependent, fmi_version >= 3)
    env = emit.environment()
    env.filters["xattr"] = lambda s: quoteattr(str(s))
    ctx = fmi_model.describe(model, info, p, x0, u0, cs_max_step, fmi_version)
    ctx["fmu_work"], ctx["fmu_sz"] = _fmu_sizes(info, funs)
    sources = fmu_sources(variant, info.stages)
    src = {f"sources/{n}": api[n] for n in emit.c_sources(variant, info.stages) + emit.c_headers(variant)}
    src.update({f"sources/{n}": t for n, t in unit.items()})
    header = f"fmi{fmi_version}_flexgen.h"
    with open(os.path.join(emit.TEMPLATES, header), encoding="utf-8") as fh:
        src[f"sources/{header}"] = fh.read()
    md = "modelDescription.xml.j2" if fmi_version == 2 else "modelDescription3.xml.j2"

    def render_all(guid):
        out = dict(src)
        out["sources/fmu.c"] = env.get_template(f"fmi{fmi_version}.c.j2").render(
            i=info, guid=guid, **ctx)
        out["modelDescription.xml"] = env.get_template(md).render(
            i=info, guid=guid, sources=sources, stop_time="10", step_size="0.01", **ctx)
        if fmi_version >= 3:
            out["sources/buildDescription.xml"] = env.get_template(
                "buildDescription.xml.j2").render(i=info, sources=sources)
        out["documentation/README.md"] = api["README.md"]
        return out
    h = hashlib.sha256()
    for name, text in sorted(render_all("").items()):
        h.update(name.encode() + b"\0" + text.encode() + b"\0")
    guid = "{" + str(uuid.uuid5(_NS, h.hexdigest())) + "}"
    files = {k: v_.encode("utf-8") for k, v_ in render_all(guid).items()}
    return files, variant


def fmu_sources(variant, stages=()):
    """The C files compiled into the FMU's binary (and listed in its
    modelDescription.xml or buildDescription.xml): the variant's units
    (``stages``: its staged functions), the FMU's derivative unit and the
    FMI wrapper."""
    return emit.c_sources(variant, stages) + [f"{variant}_fmu_casadi.c", "fmu.c"]


#: Flags the FMU's binary is built with besides :data:`build.SHARED_FLAGS`:
#: only the FMI functions (marked with default visibility) are exported.
FMU_FLAGS = ("-fvisibility=hidden",)


def _zip(files):
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for name in sorted(files):
            zi = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            zi.compress_type = zipfile.ZIP_DEFLATED
            zi.external_attr = (0o755 if name.startswith("binaries/") else 0o644) << 16
            zf.writestr(zi, files[name])
    return buf.getvalue()


def _write_bytes(path, data):
    """Atomically, with the umask's mode (or the replaced file's): :func:`generator.core.fileio.write_bytes`."""
    write_bytes(path, data)


def build_fmu(model, path, params=None, variant=None, cc=None, cs_max_step=CS_MAX_STEP,
              jacobian="auto", extra=(), spectral_radius=0.0, fmi_version=2):
    """Write the FMU (FMI ``fmi_version``, 2 or 3) of ``model`` to ``path``;
    returns ``path``.

    Without a C compiler a source-only FMU is written and
    :class:`CompilerNotFoundError` raised (saying where it is).  ``extra``:
    additional compiler flags (e.g. ``("-Werror",)``); ``spectral_radius``:
    as for :func:`fmu_files`."""
    files, variant = fmu_files(model, variant, params, cs_max_step, jacobian, spectral_radius,
                               fmi_version)
    try:
        cmd = _build.find_compiler(cc)
    except CompilerNotFoundError as exc:
        _write_bytes(path, _zip(files))
        raise CompilerNotFoundError(f"{exc}; wrote a source-only FMU (no binaries/) to {path}") \
            from None
    plat, ext = fmi_platform(fmi_version)
    with tempfile.TemporaryDirectory(prefix="flexgen-fmu-") as d:
        for name, data in files.items():
            if name.startswith("sources/"):
                with open(os.path.join(d, os.path.basename(name)), "wb") as fh:
                    fh.write(data)
        so = os.path.join(d, variant + ext)
        # the C files it ships: fmu_sources, as modelDescription.xml lists them
        _build.compile_library([os.path.join(d, os.path.basename(n)) for n in files
                                if n.startswith("sources/") and n.endswith(".c")],
                               so, cc=shlex.join(cmd), include_dirs=[d],
                               extra=FMU_FLAGS + tuple(extra))
        with open(so, "rb") as fh:
            files[f"binaries/{plat}/{variant}{ext}"] = fh.read()
    _write_bytes(path, _zip(files))
    return path
