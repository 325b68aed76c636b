"""Compile generated C and wrap it with ctypes (``generator.codegen.load``).

The shared library is built once per distinct source and compiler command
(the file name carries a hash of both) into ``<dir>/build/`` or a given
``build_dir``, through a temporary file and a rename, and loaded with ctypes.
Functions take and return numpy arrays; a nonzero C status raises the
exception :mod:`generator.core.status` gives it (with ``.status``), or is
returned with ``check=False``.
"""
import ctypes
import glob
import hashlib
import json
import os
import shlex
import shutil
import subprocess
import tempfile

import numpy as np

from ..core.errors import (CompileError, CompilerNotFoundError, FlexgenError, UnsupportedModelError,
    ValueTypeError)
from ..core.fileio import _writable_dir
from ..core.status import BY_VALUE

#: Flags of every unit compiled by :func:`compile_library` (plus an -O level).
SHARED_FLAGS = ("-std=c99", "-fPIC", "-Wall", "-Wextra", "-pedantic")
#: A unit larger than this (bytes) is compiled at -O1 by default instead of
#: -O2: gcc's -O2 is superlinear on CasADi's long straight-line functions.
#: With the temporaries in local variables (casadi_units.STACK_TEMPORARIES)
#: the catalogue's units up to this size compile at -O2 in at most 8.3 s and
#: 190 MB (dual_spin_damperplatform_fuelrotor_arrays2's 428 KB jac unit;
#: samin_inplane_tisserand's 504 KB one takes 10.5 s, 6 s at -O1).
LARGE_UNIT_BYTES = 448 * 1024
#: CasADi functions emitted into their own translation unit
#: ``<variant>_casadi_<key>.c`` (the derivatives: the longest straight-line
#: code), so that they compile in parallel and can take their own -O level;
#: every other function goes into ``<variant>_casadi.c``.
DERIVATIVE_UNITS = ("jac", "jvp", "vjp")


#: Units of a staged function's stage that is no public function's
#: (generator.core.schur.STAGES): the per-type local Jacobians of the
#: structured jac, present when the variant has them.
STAGE_UNITS = ("jac_local",)


def c_sources(v, stages=()):
    """The C files of variant ``v`` to compile, public API unit first
    (``stages``: the variant's staged functions, :data:`STAGE_UNITS`)."""
    return [f"{v}.c", f"{v}_casadi.c"] + [f"{v}_casadi_{k}.c" for k in DERIVATIVE_UNITS] \
        + [f"{v}_casadi_{k}.c" for k in STAGE_UNITS if k in stages]


def variant_sources(directory):
    """The C files to compile of the variant written in ``directory``, as its
    ``<variant>.json`` lists them."""
    return [n for n in _variant_meta(directory)["c_api"]["files"] if n.endswith(".c")]


def c_headers(v):
    return [f"{v}.h", f"{v}_casadi.h"]


def find_compiler(cc=None):
    """The C compiler command as a list: ``cc``, else ``$CC``, else the first
    of cc, gcc, clang on PATH.  Raises :class:`CompilerNotFoundError`."""
    tried = []
    for cand in ([cc] if cc else [os.environ.get("CC"), "cc", "gcc", "clang"]):
        if not cand:
            continue
        cmd = shlex.split(cand)
        tried.append(cmd[0])
        if shutil.which(cmd[0]):
            return cmd
    raise CompilerNotFoundError(
        f"no C compiler found (tried {', '.join(tried)}); install one (e.g. "
        "'apt-get install gcc') or set CC to its command; the C sources were written")


def is_large_unit(nbytes):
    """Whether a CasADi unit of ``nbytes`` is compiled at -O1 (the generated
    Makefile's LARGE_CFLAGS) rather than -O2."""
    return nbytes > LARGE_UNIT_BYTES


def default_opt(source):
    """-O2, or -O1 for a unit larger than :data:`LARGE_UNIT_BYTES`."""
    return "-O1" if is_large_unit(os.path.getsize(source)) else "-O2"


def _run_all(cmds, jobs=None):
    """Run compiler commands, at most ``jobs`` (default: cores, <= 4) at once."""
    jobs = jobs or max(1, min(4, os.cpu_count() or 1))
    pending, running, failed = list(cmds), [], []
    while pending or running:
        while pending and len(running) < jobs:
            cmd = pending.pop(0)
            running.append((cmd, subprocess.Popen(cmd, stdout=subprocess.PIPE,
                                                  stderr=subprocess.STDOUT, text=True)))
        cmd, proc = running.pop(0)
        out, _ = proc.communicate()
        if proc.returncode != 0:
            failed.append((cmd, proc.returncode, out))
    return failed


def compile_library(sources, output, cc=None, flags=SHARED_FLAGS, include_dirs=(), libs=("-lm",),
                    opt=None, extra=()):
    """Compile ``sources`` (in parallel, one object each) and link them into
    the shared library ``output``, atomically; returns ``output``.

    Each unit gets ``flags`` + ``extra`` + ``opt`` (default :func:`default_opt`)."""
    cmd0 = find_compiler(cc)
    out_dir = _writable_dir(os.path.dirname(os.path.abspath(output)) or ".")
    inc = [f"-I{d}" for d in include_dirs]
    with tempfile.TemporaryDirectory(prefix=".tmp-build-", dir=out_dir) as tmpd:
        objs, cmds = [], []
        for k, src in enumerate(sources):
            obj = os.path.join(tmpd, f"{k}-{os.path.splitext(os.path.basename(src))[0]}.o")
            objs.append(obj)
            cmds.append(cmd0 + list(flags) + list(extra) + [opt or default_opt(src)] + inc
                        + ["-c", "-o", obj, src])
        failed = _run_all(cmds)
        if not failed:
            tmp = os.path.join(tmpd, "lib" + os.path.splitext(output)[1])
            failed = _run_all([cmd0 + ["-shared", "-o", tmp] + objs + list(libs)])
        if failed:
            cmd, rc, out = failed[0]
            tail = "\n".join(out.strip().splitlines()[-15:])
            raise CompileError(f"{shlex.join(cmd0)} failed (exit {rc}) on "
                               f"{os.path.basename(cmd[-1])}:\n{tail}")
        os.replace(tmp, output)
    return output


def _arr(a, n, what):
    if a is None:
        return None
    a = np.ascontiguousarray(np.asarray(a, dtype=float).ravel())
    if a.size != n:
        raise ValueTypeError(f"{what} needs {n} values, got {a.size}")
    return a


def _p(a):
    return None if a is None else a.ctypes.data


class StatusError(FlexgenError):
    """Fallback for an unknown status."""


def _raise(status, fn):
    """Raise the exception of the nonzero C status ``status`` returned by
    ``fn`` (:data:`generator.core.status.STATUSES`), with ``.status``."""
    s = BY_VALUE.get(status)
    err = (s.error if s and s.error else StatusError)(
        f"{fn} returned {s.name if s else status}: {s.message if s else ''}")
    err.status = status
    raise err


class Library:
    """A compiled variant: ``lib.rhs(t, x, u, p)`` etc. with numpy arrays."""

    def __init__(self, path, meta):
        self.path = path
        self.meta = meta
        self.variant = v = meta["variant"]
        s = meta["sizes"]
        self.nx, self.nq, self.nv, self.nu = s["nx"], s["nq"], s["nv"], s["nu"]
        self.np, self.ny, self.nc = s["np"], s["ny"], s["nc"]
        self.nz = s.get("nz", 0)      # no "nz": generated before the DAE functions existed
        api = meta["c_api"]
        self.work_size = api["work_size"]
        self.sparse = api["jacobian"] == "sparse"
        self.nnz = api["jacobian_nnz"]
        self.lib = lib = ctypes.CDLL(os.path.abspath(path))
        D, P = ctypes.c_double, ctypes.c_void_p
        sigs = {"rhs": [D] + [P] * 4, "jac": [D] + [P] * 6, "jvp": [D] + [P] * 8,
                "vjp": [D] + [P] * 7, "mass_matrix": [D] + [P] * 3, "forcing": [D] + [P] * 4,
                "energy": [D] + [P] * 3, "momentum": [D] + [P] * 3, "outputs": [D] + [P] * 4,
                "linearize": [D] + [P] * 5, "operating_point": [P] * 3, "check_params": [P] * 2}
        if self.nz:
            sigs.update({"dae_residual": [D] + [P] * 6, "multipliers": [D] + [P] * 4,
                         "constraints": [D] + [P] * 3})
        self._f = {}
        for name, args in sigs.items():
            f = getattr(lib, f"{v}_{name}_w")
            f.argtypes, f.restype = args + [P], ctypes.c_int
            self._f[name] = f
        self._param_index = getattr(lib, f"{v}_param_index")
        self._param_index.argtypes, self._param_index.restype = [ctypes.c_char_p], ctypes.c_int
        self._default_params = getattr(lib, f"{v}_default_params")
        self._default_params.argtypes, self._default_params.restype = [P], ctypes.c_int
        self.state_names, self.state_units = self._names("state", self.nx)
        self.input_names, self.input_units = self._names("input", self.nu)
        self.param_names, self.param_units = self._names("param", self.np)
        self.output_names, self.output_units = self._names("output", self.ny)
        try:
            arr = (ctypes.c_char_p * max(1, self.nz)).in_dll(lib, f"{v}_constraint_names")
            self.constraint_names = [arr[k].decode() for k in range(self.nz)]
        except ValueError:          # generated before the DAE export
            self.constraint_names = list(api.get("constraint_names", []))
        self.pattern = {}
        if self.sparse:
            for w, n in (("x", self.nx), ("u", self.nu), ("p", self.np)):
                colind = np.array((ctypes.c_int * (n + 1)).in_dll(lib, f"{v}_jac_{w}_colind"))
                row = np.array((ctypes.c_int * max(1, self.nnz[w])).in_dll(lib, f"{v}_jac_{w}_row"))
                self.pattern[w] = (colind, row[:self.nnz[w]])

    def _names(self, kind, n):
        out = []
        for what in ("names", "units"):
            arr = (ctypes.c_char_p * max(1, n)).in_dll(self.lib, f"{self.variant}_{kind}_{what}")
            out.append([arr[k].decode() for k in range(n)])
        return out

    # ----- helpers ----------------------------------------------------------
    def _work(self):
        return np.empty(max(1, self.work_size))

    def _in(self, x=None, u=None, p=None):
        x = _arr(x, self.nx, "x")
        u = _arr(np.zeros(self.nu) if u is None else u, self.nu, "u")
        p = self.default_params() if p is None else _arr(p, self.np, "p")
        return x, u, p

    def _run(self, name, head, outs, check):
        work = self._work()
        st = self._f[name](*head, *[_p(o) for o in outs], work.ctypes.data)
        if st and check:
            _raise(st, f"{self.variant}_{name}")
        return st

    @staticmethod
    def _ret(st, check, *vals):
        vals = vals[0] if len(vals) == 1 else vals
        return vals if check else (st, vals)

    def dense(self, w, nz):
        """Dense nx x n matrix from compressed-column values ``nz`` of dfd<w>."""
        n = {"x": self.nx, "u": self.nu, "p": self.np}[w]
        if not self.sparse:
            return np.asarray(nz).reshape((self.nx, n), order="F")
        colind, row = self.pattern[w]
        out = np.zeros((self.nx, n))
        for j in range(n):
            out[row[colind[j]:colind[j + 1]], j] = nz[colind[j]:colind[j + 1]]
        return out

    # ----- the C API ------------------------------------------------------------
    def default_params(self):
        p = np.empty(max(1, self.np))
        st = self._default_params(p.ctypes.data)
        if st:
            _raise(st, f"{self.variant}_default_params")
        return p[:self.np].copy()

    def param_index(self, name):
        """The index of parameter ``name``, or -1 (a lookup, not a status)."""
        return self._param_index(name.encode())

    def check_params(self, p, check=True):
        """``<v>_check_params``: domains, conditions and the pivot test of M
        at the operating point at t = 0.  Returns the bad index (-1 when
        valid) and raises the status's exception naming the parameter; with
        ``check=False`` returns ``(status, bad_index)``."""
        p = _arr(p, self.np, "p")
        p = np.zeros(1) if p.size == 0 else p
        work = self._work()     # keep a reference while C uses it
        bad = ctypes.c_int(-1)
        st = self._f["check_params"](_p(p), ctypes.addressof(bad), work.ctypes.data)
        if st and check:
            what = (f" (parameter {self.param_names[bad.value]!r} = {float(p[bad.value])!r})"
                    if 0 <= bad.value < self.np else "")
            _raise(st, f"{self.variant}_check_params{what}")
        return bad.value if check else (st, bad.value)

    def rhs(self, t, x, u=None, p=None, check=True):
        x, u, p = self._in(x, u, p)
        xdot = np.empty(self.nx)
        st = self._run("rhs", (float(t), _p(x), _p(u), _p(p)), [xdot], check)
        return self._ret(st, check, xdot)

    def jac(self, t, x, u=None, p=None, check=True, dense=True):
        """``(dfdx, dfdu, dfdp)``: dense matrices, or the compressed-column
        values of a sparse variant with ``dense=False``."""
        x, u, p = self._in(x, u, p)
        outs = [np.empty(self.nnz[w]) for w in "xup"]
        st = self._run("jac", (float(t), _p(x), _p(u), _p(p)), outs, check)
        if dense:
            outs = [self.dense(w, o) for w, o in zip("xup", outs)]
        return self._ret(st, check, *outs)

    def jvp(self, t, x, u, p, dx=None, du=None, dp=None, check=True):
        """``(xdot, J [dx; du; dp])``."""
        x, u, p = self._in(x, u, p)
        seeds = [_arr(dx, self.nx, "dx"), _arr(du, self.nu, "du"), _arr(dp, self.np, "dp")]
        xdot, dxdot = np.empty(self.nx), np.empty(self.nx)
        st = self._run("jvp", (float(t), _p(x), _p(u), _p(p), *map(_p, seeds)), [xdot, dxdot], check)
        return self._ret(st, check, xdot, dxdot)

    def vjp(self, t, x, u, p, xdot_bar, check=True):
        """``(x_bar, u_bar, p_bar) = J^T xdot_bar``."""
        x, u, p = self._in(x, u, p)
        xb = _arr(xdot_bar, self.nx, "xdot_bar")
        outs = [np.empty(self.nx), np.empty(self.nu), np.empty(self.np)]
        st = self._run("vjp", (float(t), _p(x), _p(u), _p(p), _p(xb)), outs, check)
        return self._ret(st, check, *outs)

    def mass_matrix(self, t, x, p=None, check=True):
        x, _, p = self._in(x, None, p)
        M = np.empty(self.nv * self.nv)
        st = self._run("mass_matrix", (float(t), _p(x), _p(p)), [M], check)
        return self._ret(st, check, M.reshape((self.nv, self.nv), order="F"))

    def forcing(self, t, x, u=None, p=None, check=True):
        x, u, p = self._in(x, u, p)
        f = np.empty(self.nv)
        st = self._run("forcing", (float(t), _p(x), _p(u), _p(p)), [f], check)
        return self._ret(st, check, f)

    def energy(self, t, x, p=None, check=True):
        """``[T, V, T + V, Jacobi]``."""
        x, _, p = self._in(x, None, p)
        e = np.empty(4)
        st = self._run("energy", (float(t), _p(x), _p(p)), [e], check)
        return self._ret(st, check, e)

    def momentum(self, t, x, p=None, check=True):
        x, _, p = self._in(x, None, p)
        h = np.empty(3)
        st = self._run("momentum", (float(t), _p(x), _p(p)), [h], check)
        return self._ret(st, check, h)

    def outputs(self, t, x, u=None, p=None, check=True):
        x, u, p = self._in(x, u, p)
        y = np.empty(max(1, self.ny))
        st = self._run("outputs", (float(t), _p(x), _p(u), _p(p)), [y], check)
        return self._ret(st, check, y[:self.ny])

    def linearize(self, t, x, u=None, p=None, check=True):
        """``(A, B)`` dense."""
        x, u, p = self._in(x, u, p)
        A, B = np.empty(self.nx * self.nx), np.empty(max(1, self.nx * self.nu))
        st = self._run("linearize", (float(t), _p(x), _p(u), _p(p)), [A, B], check)
        return self._ret(st, check, A.reshape((self.nx, self.nx), order="F"),
                         B[:self.nx * self.nu].reshape((self.nx, self.nu), order="F"))

    # ----- constrained models (nz > 0) ---------------------------------------------
    def _need_nz(self, name):
        if not self.nz:
            raise UnsupportedModelError(f"{self.variant} has no constraints (NZ = 0): there is "
                                        f"no {self.variant}_{name}")

    def dae_residual(self, t, x, xdot, z, u=None, p=None, check=True):
        """``res = [q' - K v; M v' - f - A^T z; A v' - r]`` (nx + nz values)."""
        self._need_nz("dae_residual")
        x, u, p = self._in(x, u, p)
        xd, zz = _arr(xdot, self.nx, "xdot"), _arr(z, self.nz, "z")
        res = np.empty(self.nx + self.nz)
        st = self._run("dae_residual", (float(t), _p(x), _p(xd), _p(zz), _p(u), _p(p)), [res], check)
        return self._ret(st, check, res)

    def multipliers(self, t, x, u=None, p=None, check=True):
        """``lambda`` of the explicit ODE (M v' = f + A^T lambda)."""
        self._need_nz("multipliers")
        x, u, p = self._in(x, u, p)
        z = np.empty(self.nz)
        st = self._run("multipliers", (float(t), _p(x), _p(u), _p(p)), [z], check)
        return self._ret(st, check, z)

    def constraints(self, t, x, p=None, check=True):
        """The constraint residuals c(t, x, p) (g of holonomic, a of velocity rows)."""
        self._need_nz("constraints")
        x, _, p = self._in(x, None, p)
        c = np.empty(self.nz)
        st = self._run("constraints", (float(t), _p(x), _p(p)), [c], check)
        return self._ret(st, check, c)

    def operating_point(self, p=None, check=True):
        """``(x0, u0)`` at t = 0."""
        p = self.default_params() if p is None else _arr(p, self.np, "p")
        x0, u0 = np.empty(self.nx), np.empty(max(1, self.nu))
        st = self._run("operating_point", (_p(p),), [x0, u0], check)
        return self._ret(st, check, x0, u0[:self.nu])


_LOADED = {}


def _variant_meta(directory):
    metas = []
    for path in sorted(glob.glob(os.path.join(directory, "*.json"))):
        try:
            with open(path, encoding="utf-8") as fh:
                d = json.load(fh)
        except (OSError, ValueError):
            continue
        if isinstance(d, dict) and "c_api" in d and "variant" in d:
            metas.append(d)
    if len(metas) != 1:
        raise ValueTypeError(f"{directory!r} is not a generated variant folder (expected one "
                             f"<variant>.json with a c_api section, found {len(metas)}); "
                             "write one with 'python -m generator generate MODEL'")
    return metas[0]


def load(directory, build_dir=None, cc=None, flags=SHARED_FLAGS, opt=None, extra=(), library=None):
    """Compile (or reuse an already compiled) shared library of the variant in
    ``directory`` and wrap it: returns a :class:`Library`.

    The library goes to ``build_dir`` (default ``<directory>/build``) as
    ``lib<variant>-<hash>.so``, the hash covering the sources, the headers and
    the compiler command, so a stale library is never loaded.  ``flags``,
    ``extra`` (e.g. ``("-Werror",)``) and ``opt`` go to
    :func:`compile_library`.  ``library``: an already built shared library of
    this variant (e.g. ``make shared``) to load instead of compiling."""
    directory = os.path.abspath(directory)
    meta = _variant_meta(directory)
    v = meta["variant"]
    if library is not None:
        library = os.path.abspath(library)
        if library not in _LOADED:
            _LOADED[library] = Library(library, meta)
        return _LOADED[library]
    sources = variant_sources(directory)
    names = sources + c_headers(v)
    h = hashlib.sha256()
    cmd = find_compiler(cc)
    h.update(json.dumps([cmd, list(flags), list(extra), opt]).encode())
    for n in names:
        path = os.path.join(directory, n)
        if not os.path.exists(path):
            raise ValueTypeError(f"{path!r} is missing; regenerate the variant")
        with open(path, "rb") as fh:
            h.update(n.encode() + b"\0" + fh.read())
    build_dir = os.path.abspath(build_dir or os.path.join(directory, "build"))
    so = os.path.join(build_dir, f"lib{v}-{h.hexdigest()[:16]}.so")
    if so in _LOADED:
        return _LOADED[so]
    if not os.path.exists(so):
        compile_library([os.path.join(directory, n) for n in sources], so, cc=shlex.join(cmd),
                        flags=flags, include_dirs=[directory], opt=opt, extra=extra)
    lib = Library(so, meta)
    _LOADED[so] = lib
    return lib
