"""The campaign spec (TOML) and its validation.

:func:`load` reads a spec file (or :func:`parse` its text), builds the model
once to check every name, and returns a :class:`Spec`; anything wrong
raises :class:`SpecError`, one line naming the file, the table and the key,
before any run starts.  README "Monte Carlo campaigns" documents the format.
"""
from dataclasses import dataclass, field
import difflib
import hashlib
import importlib.util
import math
import os
import sys
import tomllib

from ...core.errors import FlexgenError
from . import metrics as mx
from . import sampling
from .. import model_files

TOP_KEYS = ("model", "runs", "seed", "sampling", "t_end", "dt", "method", "rtol", "atol", "max_step",
            "options", "inputs", "parameters", "init", "init_delta", "correlated", "metrics",
            "requirements")
MAX_RUNS = 10 ** 7
#: Most samples of one run's trajectory.
MAX_SAMPLES = 1_000_000


class SpecError(FlexgenError, ValueError):
    """A campaign spec that cannot run: unknown names, bad distributions,
    metrics or requirements, wrong types."""


@dataclass
class Spec:
    """A validated campaign."""
    text: str
    path: str                 # the spec file (None: text given directly)
    base_dir: str             # model file paths are relative to this
    hash: str                 # sha256 of the text
    model: str                # as written: a catalogue name or a model file path
    model_file: str           # absolute path of a model file (None: catalogue)
    runs: int
    seed: int
    sampling: str
    t_end: float
    dt: float
    method: str               # None: the model's default (bdf if stiff)
    rtol: float
    atol: float
    max_step: float           # None: unbounded
    options: dict
    inputs: dict              # input name -> constant
    parameters: dict          # name -> Dist (runtime and structural)
    init: dict                # state -> Dist (absolute)
    init_delta: dict          # state -> Dist (added to the operating point)
    correlated: list          # [sampling.Correlated]
    metrics: dict             # name -> metrics.Metric
    requirements: dict        # name -> metrics.Requirement
    structural: tuple = ()    # names in parameters that are structural
    init_columns: tuple = ()  # state names recorded as init.<name>
    quaternions: tuple = ()   # index tuples of quaternion blocks in the state vector
    state_names: tuple = field(default=(), repr=False)

    @property
    def where(self):
        """The spec's file name for messages."""
        return self.path or "campaign spec"

    def grid(self):
        """The sample times 0, dt, 2 dt, ... below ``t_end``, then ``t_end``
        itself (the rule of ``simulate``)."""
        import numpy as np
        n = int(math.floor(self.t_end / self.dt * (1 + 1e-12)))
        t = np.arange(n + 1, dtype=float) * self.dt
        if self.t_end - t[-1] > 1e-9 * self.dt:
            t = np.append(t, self.t_end)
        else:
            t[-1] = self.t_end
        return t

    def dists(self):
        """Every sampled name -> Dist in spec order: parameters, init, init_delta."""
        out = dict(self.parameters)
        out.update(self.init)
        out.update(self.init_delta)
        return out

    def param_names(self):
        """Names recorded as ``param.<name>``: [parameters] and the correlated parameters."""
        return list(self.parameters) + [n for b in self.correlated for n in b.names
                                        if n not in self.state_names]

    def correlated_states(self):
        """States set by correlated blocks (absolute initial values)."""
        return [n for b in self.correlated for n in b.names if n in self.state_names]

    def structural_keys(self):
        """The distinct structural values of the campaign, sorted: tuples of
        (name, value) (``[()]`` when no structural parameter is given)."""
        if not self.structural:
            return [()]
        x = self.samples(range(self.runs))
        return sorted({tuple((n, float(x[n][r])) for n in self.structural) for r in range(self.runs)})

    def samples(self, runs):
        """``{name: array}`` of every sampled value for run indices ``runs``."""
        return sampling.draw(self.sampling, self.seed, self.runs, runs, self.dists(), self.correlated)


# ----- model references ---------------------------------------------------------------
def is_path(ref):
    """Whether a model reference is a file path (a separator or .py) rather than a catalogue name."""
    return model_files.is_path(ref)


def _module_from_file(path):
    """Import a model file (its folder importable while it loads; its sibling
    modules private to it, :func:`generator.app.model_files.importable`)."""
    key = hashlib.sha256(os.path.abspath(path).encode()).hexdigest()[:12]
    name = f"flexgen_campaign_model_{key}"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    with model_files.importable(model_files.folder(path)):
        spec.loader.exec_module(mod)
    if not callable(getattr(mod, "build", None)):
        raise SpecError(f"model file {path} has no build(**options) function")
    sys.modules[name] = mod
    return mod


def load_model(spec_or_ref, options=None, structural=None, base_dir="."):
    """Build the campaign's model: a catalogue name, or a model file
    (``build(**options)``, optional ``OPTIONS``) relative to ``base_dir``.
    ``structural``: values of structural parameters."""
    if isinstance(spec_or_ref, Spec):
        ref, options, base_dir = spec_or_ref.model, spec_or_ref.options, spec_or_ref.base_dir
    else:
        ref = spec_or_ref
    from .. import catalogue
    if not is_path(ref):
        return catalogue.load(ref, structural=structural, **(options or {}))
    from ...core.declarations import structural_values
    from ...core.errors import UnknownNameError
    path = os.path.normpath(os.path.join(base_dir, ref))
    if not os.path.isfile(path):
        raise SpecError(f"model file {path} does not exist")
    mod = _module_from_file(path)
    declared = getattr(mod, "OPTIONS", {}) or {}
    opts = {k: o.default for k, o in declared.items()}
    for k, v in (options or {}).items():
        if k not in declared:
            raise UnknownNameError("option", k, list(declared), f"model file {path}")
        opts[k] = declared[k].coerce(k, v, path)
    with structural_values(structural), model_files.importable(model_files.folder(path)):
        m = mod.build(**opts)
    m.options = opts
    m.set_rebuilder(lambda values: load_model(ref, options, values, base_dir))
    return m


# ----- parsing --------------------------------------------------------------------------
def _err(spec_where, section, key, msg):
    """A SpecError naming the spec, the table and the key."""
    loc = f"[{section}] {key}" if section and key else (section or key or "")
    return SpecError(f"{spec_where}: {loc}: {msg}" if loc else f"{spec_where}: {msg}")


def _number(d, key, where, positive=False, default=None, integer=False):
    """``d[key]`` checked to be a finite (positive, integer) number."""
    v = d.get(key, default)
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or (integer and not isinstance(v, int)):
        raise _err(where, None, key, f"must be {'an integer' if integer else 'a number'}, got {v!r}")
    if not math.isfinite(v) or (positive and not v > 0):
        raise _err(where, None, key, f"must be {'> 0' if positive else 'finite'}, got {v!r}")
    return v


def _table(d, key, where):
    """``d[key]`` checked to be a table (default empty)."""
    v = d.get(key, {})
    if not isinstance(v, dict):
        raise _err(where, None, key, f"must be a table [{key}], got {v!r}")
    return v


def load(path):
    """The :class:`Spec` of file ``path``."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read()
    except OSError as exc:
        raise SpecError(f"cannot read campaign spec {path}: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise SpecError(f"{path}: not UTF-8 text") from None
    return parse(text, path=path)


def parse(text, path=None, base_dir=None):
    """The :class:`Spec` of TOML ``text`` (model paths relative to ``base_dir``,
    default the spec file's folder or the working directory)."""
    where = path or "campaign spec"
    try:
        d = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{where}: not valid TOML: {exc}") from None
    for k in d:
        if k not in TOP_KEYS:
            close = difflib.get_close_matches(k, TOP_KEYS, n=1)
            raise _err(where, None, k, "unknown key" + (f" (did you mean {close[0]!r}?)" if close else "")
                       + f"; known: {', '.join(TOP_KEYS)}")
    if "model" not in d or not isinstance(d["model"], str) or not d["model"]:
        raise _err(where, None, "model", "needs a catalogue name or a model file path (a string)")
    for k in ("runs", "t_end", "dt"):
        if k not in d:
            raise _err(where, None, k, "is required")
    runs = _number(d, "runs", where, positive=True, integer=True)
    if runs > MAX_RUNS:
        raise _err(where, None, "runs", f"must be at most {MAX_RUNS}")
    seed = _number(d, "seed", where, default=0, integer=True)
    if seed < 0:
        raise _err(where, None, "seed", f"must be >= 0, got {seed}")
    scheme = d.get("sampling", "random")
    if scheme not in sampling.SCHEMES:
        raise _err(where, None, "sampling", f"must be one of {', '.join(sampling.SCHEMES)}, got {scheme!r}")
    t_end, dt = (float(_number(d, k, where, positive=True)) for k in ("t_end", "dt"))
    if dt > t_end * (1 + 1e-12):
        raise _err(where, None, "dt", f"must be <= t_end ({t_end:g}), got {dt:g}")
    if t_end / dt > MAX_SAMPLES:
        raise _err(where, None, "dt", f"t_end / dt = {t_end / dt:.3g} samples per run, at most "
                   f"{MAX_SAMPLES:,}: raise dt")
    method = d.get("method")
    if method is not None and method not in ("adams", "bdf"):
        raise _err(where, None, "method", f"must be adams or bdf, got {method!r}")
    from ...analysis.simulate import ATOL, RTOL
    rtol = float(_number(d, "rtol", where, positive=True, default=RTOL))
    atol = float(_number(d, "atol", where, positive=True, default=ATOL))
    max_step = _number(d, "max_step", where, positive=True)
    base = base_dir or (os.path.dirname(os.path.abspath(path)) if path else os.getcwd())
    model_ref = d["model"]
    options = _table(d, "options", where)
    for k, v in options.items():
        if not isinstance(v, (str, int, float, bool)):
            raise _err(where, "options", k, f"must be a string, number or boolean, got {v!r}")
    spec = Spec(text=text, path=path, base_dir=base, hash=hashlib.sha256(text.encode()).hexdigest(),
                model=model_ref, model_file=os.path.normpath(os.path.join(base, model_ref))
                if is_path(model_ref) else None,
                runs=runs, seed=seed, sampling=scheme, t_end=t_end, dt=dt, method=method, rtol=rtol,
                atol=atol, max_step=None if max_step is None else float(max_step), options=dict(options),
                inputs={}, parameters={}, init={}, init_delta={}, correlated=[], metrics={},
                requirements={})
    try:
        model = load_model(spec)
    except SpecError:
        raise
    except FlexgenError as exc:
        raise SpecError(f"{where}: model {model_ref!r}: {exc}") from None
    _resolve(spec, d, model, where)
    return spec


def _resolve(spec, d, model, where):
    """Check the names and distributions of ``d`` against ``model``, filling ``spec``."""
    states = list(model.state_names)
    spec.state_names = tuple(states)
    runtime = {p.name: p for p in model.params}
    structural = {p.name: p for p in model.structurals}
    # inputs: constants only (input files and controllers are simulate's, issue 16)
    for k, v in _table(d, "inputs", where).items():
        if k in ("file", "controller", "control_period"):
            raise _err(where, "inputs", k, "input files and controllers are not supported by campaigns "
                       "yet (simulate takes constant inputs); give NAME = number per input")
        if k not in model.input_names:
            raise _err(where, "inputs", k, _unknown("input", k, model.input_names, model.name))
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise _err(where, "inputs", k, f"must be a finite number, got {v!r}")
        spec.inputs[k] = float(v)
    # parameters
    for k, v in _table(d, "parameters", where).items():
        if k in runtime:
            prm = runtime[k]
        elif k in structural:
            prm = structural[k]
        else:
            raise _err(where, "parameters", k,
                       _unknown("parameter", k, list(runtime) + list(structural), model.name))
        try:
            dist = sampling.parse(v, nominal=prm.default)
        except sampling.DistributionError as exc:
            raise _err(where, "parameters", k, str(exc)) from None
        if k in structural and dist.kind not in ("fixed", "choice"):
            raise _err(where, "parameters", k, "is a structural parameter (the model is built for its "
                       "value): disperse it only with dist = \"choice\"")
        for val in (dist.values if dist.kind == "choice" else (dist.a,) if dist.fixed else ()):
            if dist.fixed or k in structural:
                try:
                    prm.check(val)
                except FlexgenError as exc:
                    raise _err(where, "parameters", k, str(exc)) from None
        spec.parameters[k] = dist
    spec.structural = tuple(k for k in spec.parameters if k in structural)
    # initial states
    for section, target in (("init", spec.init), ("init_delta", spec.init_delta)):
        for k, v in _table(d, section, where).items():
            if k not in states:
                raise _err(where, section, k, _unknown("state", k, states, model.name))
            if k in spec.init or k in spec.init_delta:
                raise _err(where, section, k, "is in both [init] and [init_delta]")
            try:
                target[k] = sampling.parse(v, nominal=0.0 if section == "init_delta" else None,
                                           rel_ok=False)
            except sampling.DistributionError as exc:
                raise _err(where, section, k, str(exc)) from None
    _correlated(spec, d, states, runtime, structural, where)
    _metrics(spec, d, model, states, where)
    _record_columns(spec, model, states)


def _unknown(kind, name, known, model):
    """The message of an unknown name, with a did-you-mean hint."""
    close = difflib.get_close_matches(str(name), list(known), n=2, cutoff=0.5)
    hint = f"; did you mean {' or '.join(map(repr, close))}?" if close else ""
    return f"unknown {kind} of {model}{hint}"


def _correlated(spec, d, states, runtime, structural, where):
    """Check and record the [[correlated]] blocks."""
    blocks = d.get("correlated", [])
    if not isinstance(blocks, list) or not all(isinstance(b, dict) for b in blocks):
        raise _err(where, None, "correlated", "must be [[correlated]] tables")
    seen = set()
    for i, b in enumerate(blocks):
        sec = f"correlated {i + 1}"
        extra = sorted(set(b) - {"names", "mean", "covariance"})
        if extra:
            raise _err(where, sec, extra[0], "unknown key; a [[correlated]] block has names, mean, covariance")
        try:
            blk = sampling.correlated(b.get("names"), b.get("mean"), b.get("covariance"))
        except sampling.DistributionError as exc:
            raise _err(where, sec, None, str(exc)) from None
        for n in blk.names:
            if n in structural:
                raise _err(where, sec, n, "is a structural parameter: disperse it only with choice")
            if n not in runtime and n not in states:
                raise _err(where, sec, n, _unknown("parameter or state", n, list(runtime) + states, "the model"))
            if n in spec.parameters or n in spec.init or n in spec.init_delta or n in seen:
                raise _err(where, sec, n, "is dispersed twice (already in another table or block)")
            seen.add(n)
        spec.correlated.append(blk)


def _metrics(spec, d, model, states, where):
    """Check and record [metrics] and [requirements]."""
    variables = states + list(model.output_names) + list(mx.ENERGY)
    for k, v in _table(d, "metrics", where).items():
        try:
            spec.metrics[k] = mx.parse_metric(k, v, variables)
        except mx.MetricError as exc:
            raise _err(where, "metrics", k, str(exc)) from None
    for k, v in _table(d, "requirements", where).items():
        try:
            spec.requirements[k] = mx.parse_requirement(k, v, spec.metrics)
        except mx.MetricError as exc:
            raise _err(where, "requirements", k, str(exc)) from None


def _record_columns(spec, model, states):
    """The states recorded as init.<name> (every one the spec sets, and the
    whole quaternion of any component set, since the quaternion is normalized)."""
    quats = []
    for att in model.attitudes:
        if att.parametrization == "quaternion":
            quats.append(tuple(states.index(att.q[k].name()) for k in range(att.q.numel())))
    spec.quaternions = tuple(quats)
    chosen = set(spec.init) | set(spec.init_delta) | set(spec.correlated_states())
    for q in quats:
        if chosen & {states[k] for k in q}:
            chosen |= {states[k] for k in q}
    spec.init_columns = tuple(n for n in states if n in chosen)
