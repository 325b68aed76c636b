"""The ``[inputs]`` table of a campaign spec: constants, an input file or a controller.

* ``NAME = number``: a constant input, the same for every run (the other
  inputs keep their nominal value);
* ``file = "path.csv"`` (relative to the spec file) with optional
  ``hold = "linear" | "zoh"``: a table u(t), the CSV format and errors of
  ``simulate --input-file`` (:func:`generator.analysis.input_file.read_input_file`);
  constants may be given beside it for inputs the file does not name;
* ``controller = "package.module:function"`` with optional
  ``control_period`` (s): feedback, resolved like a Python entry point
  (:func:`resolve`).  The object is

  - a ``casadi.Function`` (t, x, p) -> u: closed-loop feedback in the
    right-hand side (p the run's parameters in model order), or
  - a callable ``f(t, x) -> u`` (x in state order, every input's value), or
    ``f(t, x, params) -> u`` when it has a parameter named ``params``: it
    then gets the run's parameter values (a dict name -> value).

  Without ``control_period`` it is evaluated continuously (wherever CVODES
  evaluates the right-hand side); with it, sampled at 0, Ts, 2 Ts, ... and
  held (a digital controller).  A controller sets every input, so it takes
  no constants and no file beside it.

The input file's sha256 and the controller's reference (and the sha256 of
its module's source file) are part of the campaign's spec hash
(:meth:`CampaignInputs.fingerprint`), so ``--resume`` refuses parts written
with another file or controller, and are stored in the results' metadata
(:meth:`CampaignInputs.meta`).
"""
from dataclasses import dataclass, field
import hashlib
import importlib
import importlib.util
import inspect
import math
import os
import sys

RESERVED = ("file", "hold", "controller", "control_period")


@dataclass
class CampaignInputs:
    """The validated ``[inputs]`` of a campaign."""
    constants: dict = field(default_factory=dict)      # input name -> number
    file: str = None                                  # absolute path of the input file
    file_sha256: str = None
    hold: str = "linear"
    table: object = None                              # InputTable (with the constants), or None
    controller: str = None                            # "package.module:function"
    control_period: float = None
    controller_sha256: str = None                     # of the module's source file (None: no file)
    function: object = field(default=None, repr=False)
    wants_params: bool = False

    @property
    def varying(self):
        """Whether the inputs vary (a file or a controller), not constants only."""
        return self.table is not None or self.function is not None

    def fingerprint(self):
        """Text added to the spec hash: the file's sha256, the controller and its source's sha256."""
        parts = []
        if self.file is not None:
            parts.append(f"input_file_sha256={self.file_sha256}")
        if self.controller is not None:
            parts.append(f"controller={self.controller};source_sha256={self.controller_sha256}")
        return "\n".join(parts)

    def meta(self):
        """The results file's metadata entries of the inputs."""
        return {"input_file": None if self.file is None else
                {"path": self.file, "sha256": self.file_sha256, "hold": self.hold},
                "controller": None if self.controller is None else
                {"ref": self.controller, "control_period": self.control_period,
                 "source_sha256": self.controller_sha256}}

    def for_run(self, params):
        """The ``inputs`` argument of ``simulate`` for one run (``params``: name -> value)."""
        if self.table is not None:
            return self.table
        if self.wants_params:
            fn, pv = self.function, dict(params)
            return lambda t, x: fn(t, x, params=pv)
        return self.function


def sha256_file(path):
    """The sha256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def parse(table, model, base_dir, t_end, err):
    """The :class:`CampaignInputs` of the ``[inputs]`` table ``table`` for
    ``model``; ``err(key, message)`` returns the SpecError to raise."""
    from ...analysis import inputs as ai
    from ...analysis.input_file import read_input_file
    from ...core.errors import FlexgenError
    out = CampaignInputs()
    for k, v in table.items():
        if k in RESERVED:
            continue
        if k not in model.input_names:
            raise err(k, _unknown(k, model))
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise err(k, f"must be a finite number, got {v!r}")
        out.constants[k] = float(v)
    if "file" in table and "controller" in table:
        raise err("controller", "give either file (open-loop inputs) or controller (feedback), not both")
    if "hold" in table and "file" not in table:
        raise err("hold", "applies to an input file: give file = \"path.csv\" too")
    if "control_period" in table and "controller" not in table:
        raise err("control_period", "samples a controller: give controller = \"package.module:function\" too")
    if "file" in table:
        f, hold = table["file"], table.get("hold", "linear")
        if not isinstance(f, str) or not f:
            raise err("file", f"must be a path (a string), got {f!r}")
        if hold not in ai.HOLDS:
            raise err("hold", f"must be one of {', '.join(ai.HOLDS)}, got {hold!r}")
        path = os.path.normpath(os.path.join(base_dir, f))
        if not os.path.isfile(path):
            raise err("file", f"input file {path} does not exist")
        try:
            tab = read_input_file(path, model.input_names, model.name, hold)
            out.table = tab.with_constants(out.constants, flag="[inputs]")
            out.file_sha256 = sha256_file(path)
        except FlexgenError as exc:
            raise err("file", str(exc)) from None
        except OSError as exc:
            raise err("file", f"cannot read the input file {path}: {exc.strerror or exc}") from None
        out.file, out.hold = path, hold
    if "controller" in table:
        if out.constants:
            raise err(next(iter(out.constants)), "a controller sets every input: give no constants beside it")
        out.controller = table["controller"]
        if "control_period" in table:
            ts = table["control_period"]
            if isinstance(ts, bool) or not isinstance(ts, (int, float)) or not (math.isfinite(ts) and ts > 0):
                raise err("control_period", f"must be a finite number of seconds > 0, got {ts!r}")
            if t_end / ts > ai.MAX_ROWS:
                raise err("control_period", f"t_end / control_period = {t_end / ts:.3g} control samples, "
                          f"at most {ai.MAX_ROWS:,}: raise control_period")
            out.control_period = float(ts)
        out.function, out.controller_sha256 = resolve(out.controller, base_dir, lambda m: err("controller", m))
        out.wants_params = wants_params(out.function)
        import casadi as ca
        probe = out.function if isinstance(out.function, ca.Function) else (lambda t, x: None)
        try:
            ai.describe(model, probe, out.control_period, "linear", t_end)
        except FlexgenError as exc:
            raise err("controller", str(exc)) from None
    return out


def _unknown(name, model):
    """The message of an unknown [inputs] key, with a did-you-mean hint."""
    import difflib
    close = difflib.get_close_matches(str(name), list(model.input_names), n=2, cutoff=0.5)
    hint = f"; did you mean {' or '.join(map(repr, close))}?" if close else ""
    return (f"unknown input of {model.name}{hint} (inputs: {', '.join(model.input_names)}; "
            f"or one of {', '.join(RESERVED)})")


def resolve(ref, base_dir, err):
    """The object named by ``ref`` = ``"package.module:attr"`` (attr may be
    dotted), imported with ``base_dir`` (the spec's folder) first on
    ``sys.path`` while it is imported, and the sha256 of its module's source
    file (None without one).  ``err(message)`` returns the error to raise:
    a malformed reference, a module not found (or failing to import), a
    missing attribute, an object that is neither callable nor a
    casadi.Function."""
    import casadi as ca
    if not isinstance(ref, str) or ref.count(":") != 1:
        raise err(f"must be \"package.module:function\", got {ref!r}")
    mod_name, attr = ref.split(":")
    if not all(p.isidentifier() for p in mod_name.split(".")) or \
            not all(p.isidentifier() for p in attr.split(".")):
        raise err(f"must be \"package.module:function\" (dotted Python names), got {ref!r}")
    folder = os.path.abspath(base_dir)
    _forget_stale(mod_name.split(".")[0], folder)
    sys.path.insert(0, folder)
    try:
        importlib.invalidate_caches()
        mod = importlib.import_module(mod_name)
        _SOURCES.setdefault(mod_name, _source_sha(mod))
    except ModuleNotFoundError as exc:
        if exc.name and (mod_name == exc.name or mod_name.startswith(exc.name + ".")):
            raise err(f"module {mod_name!r} not found (looked in the spec's folder {folder} and on the "
                      "Python path)") from None
        raise err(f"importing module {mod_name!r} failed: {exc}") from None
    except Exception as exc:
        line = (str(exc).strip().splitlines() or [""])[0]
        raise err(f"importing module {mod_name!r} failed: {type(exc).__name__}: {line}") from None
    finally:
        if folder in sys.path:
            sys.path.remove(folder)
    obj = mod
    for a in attr.split("."):
        if not hasattr(obj, a):
            raise err(f"module {mod_name!r} has no attribute {attr!r}")
        obj = getattr(obj, a)
    if not isinstance(obj, ca.Function) and not callable(obj):
        raise err(f"{ref} is of type {type(obj).__name__}, not a callable f(t, x) or a casadi.Function")
    return obj, _source_sha(mod)


#: sha256 of each controller module's source when this process imported it.
_SOURCES = {}


def _source_sha(mod):
    """The sha256 of a module's source file (None without one)."""
    src = getattr(mod, "__file__", None)
    return sha256_file(src) if src and os.path.isfile(src) else None


def _forget_stale(top, folder):
    """Drop an imported package ``top`` (and its submodules) from
    ``sys.modules`` when it would hide the spec folder's own ``top`` (imported
    from elsewhere) or its source changed since this process imported it, so
    that the import that follows reads the file the spec means."""
    mod = sys.modules.get(top)
    if mod is None:
        return
    src = os.path.abspath(getattr(mod, "__file__", None) or "")
    local = os.path.isfile(os.path.join(folder, top + ".py")) or os.path.isdir(os.path.join(folder, top))
    elsewhere = local and not src.startswith(folder + os.sep)
    changed = [n for n, sha in _SOURCES.items() if (n == top or n.startswith(top + "."))
               and n in sys.modules and _source_sha(sys.modules[n]) != sha]
    if elsewhere or changed:
        for n in [n for n in sys.modules if n == top or n.startswith(top + ".")]:
            _drop_bytecode(sys.modules.pop(n))
            _SOURCES.pop(n, None)


def _drop_bytecode(mod):
    """Remove a module's cached bytecode (its .pyc records the source's mtime in
    whole seconds and its size, so an edit within a second could be missed)."""
    src = getattr(mod, "__file__", None)
    if src and src.endswith(".py"):
        try:
            os.unlink(importlib.util.cache_from_source(src))
        except (OSError, NotImplementedError, ValueError):
            pass


def wants_params(fn):
    """Whether callable ``fn`` takes a parameter named ``params`` (by keyword)."""
    import casadi as ca
    if isinstance(fn, ca.Function):
        return False
    try:
        p = inspect.signature(fn).parameters.get("params")
    except (TypeError, ValueError):
        return False
    return p is not None and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
