"""Command line: ``python -m generator COMMAND ...`` (see README "CLI").

Every argument is checked before work starts (:mod:`.arguments` while
parsing; names against the model once it is loaded).  Bad input prints one
line on stderr naming the culprit and the allowed values, and exits with
status 2; stdout stays empty (output is written only when the command
succeeds).  ``--debug`` shows the traceback instead.  Ctrl-C exits with 130,
SIGTERM with 143, leaving no temporary file or folder; every phase runs under
the wall-clock budget ``--budget``.
"""
import contextlib
import csv
import io
import json
import math
import os
import signal
import sys
import warnings

import numpy as np

from . import catalogue, progress
from .arguments import UsageError, build_parser
from ..core import budget, fileio
from ..core.errors import FlexgenError, UnknownNameError, ValueTypeError, plain

#: Exit status of a bad input, and of each signal that ends a run.
EXIT_BAD_INPUT = 2
EXIT_SIGNAL = {signal.SIGINT: (130, "interrupted"), signal.SIGTERM: (143, "terminated")}
if hasattr(signal, "SIGHUP"):
    EXIT_SIGNAL[signal.SIGHUP] = (129, "terminated (hang-up)")


def strict_json(obj, indent=None):
    """JSON text of ``obj`` with NaN and infinities as null (never the
    non-standard NaN/Infinity tokens) and numpy values as plain numbers."""
    return json.dumps(_plain(obj), indent=indent, allow_nan=False)


def _plain(o):
    if isinstance(o, dict):
        return {str(k): _plain(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_plain(v) for v in o]
    if isinstance(o, np.ndarray):
        return [_plain(v) for v in o.tolist()]
    if isinstance(o, (bool, np.bool_)):
        return bool(o)
    if isinstance(o, (int, np.integer)):
        return int(o)
    if isinstance(o, (float, np.floating)):
        v = float(o)
        return v + 0.0 if math.isfinite(v) else None
    if isinstance(o, complex):
        return [_plain(o.real), _plain(o.imag)]
    return o


def _dict(pairs):
    return dict(pairs or [])


def _model(args, functions=False):
    """Build the model of ``args`` and derive it (a progress stage: big models take a while)."""
    m = catalogue.load(args.model, **_dict(args.option))
    with progress.stage(f"deriving the equations of {args.model}"):
        m.equations()
        if functions:
            m.functions()
    return m


def _known(model, values, names, kind):
    """Every key of ``values`` names one of ``names`` (checked before any work)."""
    for k in values:
        if k not in names:
            raise UnknownNameError(kind, k, names, model.name)


def _params(model, args):
    """``--set`` values, each a known runtime or structural parameter."""
    values = _dict(args.set)
    _known(model, values, model.param_names + [p.name for p in model.structurals], "parameter")
    return values


def _emit(text, path=None):
    if path:
        fileio.write_text(path, text)
    else:
        sys.stdout.write(text)


def cmd_list(args):
    for n in catalogue.model_names():
        try:
            print(f"{n:24s} {catalogue.describe(n)}")
        except FlexgenError as exc:
            print(f"warning: skipped model {n}: {exc}", file=sys.stderr)


def cmd_describe(args):
    m = _model(args)
    eq = m.equations()
    mod = catalogue.module(args.model)
    print(f"{m.name}: {m.description}")
    print(f"  nx={eq.nx} (nq={eq.q.numel()}, nv={eq.v.numel()})  nu={eq.u.numel()}  "
          f"np={eq.p.numel()}  ny={eq.y.numel()}  constraints={eq.nc}")
    print("  build options:")
    for k, o in mod.OPTIONS.items():
        print(f"    {k} = {m.options.get(k, o.default)!r}  ({o.doc}) {o.describe()}")
    print("  states:")
    for n, u in zip(m.state_names, m.state_units):
        print(f"    {n:28s} [{u}]")
    print("  inputs:")
    for s in m.inputs:
        print(f"    {s.name:28s} [{s.unit}] {s.doc}")
    print("  parameters:")
    for p in m.params:
        print(f"    {p.name:12s} = {p.default:<12g} [{p.unit}] ({p.domain}) {p.doc}")
    if m.outputs:
        print("  outputs:")
        for s, _ in m.outputs:
            print(f"    {s.name:28s} [{s.unit}] {s.doc}")


def cmd_linearize(args):
    at = _dict(args.at)
    t = at.pop("t", 0.0)
    if at:
        raise ValueTypeError(f"--at takes only t=VALUE, got {', '.join(at)}")
    m = _model(args, functions=True)
    lin = m.linearize(params=_params(m, args), t=t)
    d = lin.to_dict()
    if args.json:
        _emit(strict_json(d, indent=None if args.compact else 1) + "\n")
        return
    print(f"{m.name}: linearized at t = {t:g}{' (time varying)' if d['time_varying'] else ''}")
    print("operating point: " + ", ".join(f"{k}={v:g}" for k, v in d["operating_point"]["x"].items()
                                          if v))
    print("eigenvalues:")
    for re_, im_ in d["eigenvalues"]:
        print(f"  {_g(re_, ' .10g')} {_g(im_, '+.10g')}i")
    for md in d["modes"]:
        print(f"  mode {md['frequency_rad_s']:.6g} rad/s ({md['frequency_hz']:.6g} Hz), "
              f"damping ratio {md['damping_ratio']:.4g}")
    print(f"verdict: {d['verdict']} ({len(d['structural'])} structural eigenvalues, of which "
          f"{len(d['kinematic'])} kinematic; tolerance {d['tolerance']:.1e})")


def _g(v, spec):
    return "nan" if v is None else format(v, spec)


def cmd_simulate(args):
    from ..analysis.plot import check_names
    from ..analysis.simulate import sample_times
    sample_times(args.t_end, args.dt)                 # the sample count, before any work
    if args.input_hold and not args.input_file:
        raise ValueTypeError("--input-hold needs --input-file (it interpolates the file's rows)")
    if args.plot_vars and not args.plot:
        raise ValueTypeError("--plot-vars needs --plot FILE.png")
    for path in (args.output, args.plot):
        if path:
            fileio.check_output(path)
    m = _model(args, functions=True)
    init, inputs = _dict(args.init), _dict(args.input)
    _known(m, init, m.state_names, "state")
    _known(m, inputs, m.input_names, "input")
    if args.input_file:                               # read and checked before any integration
        from ..analysis.input_file import read_input_file
        inputs = read_input_file(args.input_file, m.input_names, m.name,
                                 args.input_hold or "linear").with_constants(inputs)
    if args.plot_vars:
        units = dict(zip(m.state_names, m.state_units))
        units.update({s.name: s.unit for s in m.inputs})
        units.update({s.name: s.unit for s, _ in m.outputs})
        check_names(args.plot_vars, m.state_names + m.output_names + m.input_names, units,
                    f"{m.name} (--plot-vars)")
    params, plant = _params(m, args), None
    if args.compiled:                                 # the compiled plant of the model integrated
        from .montecarlo.plant import compiled_plant
        m, params = m.rebuilt_for(params)
        plant = compiled_plant(m)
    with progress.meter(f"integrating {args.model} to t = {args.t_end:g}") as update:
        tr = m.simulate(args.t_end, args.dt, params=params, init=init, inputs=inputs, plant=plant,
                        method=args.method, rtol=args.rtol, atol=args.atol, max_step=args.max_step,
                        progress=lambda t, te: update(t / te, f"t = {t:.6g}"))
    fig = tr.plot(args.plot_vars) if args.plot else None
    if args.csv:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        outs = tr.output_names or []
        w.writerow(["t"] + tr.names + outs + ["E"])
        for k in range(len(tr.t)):
            w.writerow([repr(float(tr.t[k]))] + [repr(float(v)) for v in tr.x[k]]
                       + [repr(float(v)) for v in (tr.y[k] if outs else ())]
                       + [repr(float(tr.energy["E"][k]))])
        _emit(buf.getvalue(), args.output)
    else:
        _emit(strict_json(tr.to_dict()) + "\n", args.output)
    if fig is not None:
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        fileio.write_bytes(args.plot, buf.getvalue())


def cmd_generate(args):
    from . import export
    opts = _dict(args.option)
    if args.model:
        jobs = [(name, opts, None) for name in args.model]
    else:
        if opts:
            raise ValueTypeError("--option needs a MODEL (the catalogue fixes its own options)")
        jobs = None
    fileio.check_output(args.output, directory=True)
    kept = {}
    for path in export.generate(jobs, args.output, quiet=args.quiet, jacobian=args.jacobian, kept=kept):
        names = kept.get(path)
        if names:
            print(f"note: kept in {path} what flexgen did not write: {', '.join(names)}", file=sys.stderr)
        if not args.quiet:
            print(f"wrote {path}")


def cmd_fmu(args):
    from ..analysis.eigen import spectral_radius
    from ..codegen import fmu
    from .export import variant_name
    opts = _dict(args.option)
    fileio.check_output(args.output)
    m = catalogue.load(args.model, **opts)
    params = _params(m, args)
    with progress.stage(f"building the FMU of {args.model} (code generation and compilation)"), \
            budget.phase(f"building the FMU of {args.model}"):
        rho = (lambda jac: spectral_radius(m, jac=jac)) if args.cs_max_step is None else 0.0
        path = fmu.build_fmu(m, args.output, params=params, variant=variant_name(args.model, opts),
                             cs_max_step=args.cs_max_step, spectral_radius=rho,
                             fmi_version=args.fmi)
    if not args.quiet:
        print(f"wrote {path}")


def cmd_stability(args):
    from ..analysis import energy_momentum as samin
    opts = _dict(args.option)
    m = catalogue.load(args.model, **opts)
    params = _params(m, args)
    if args.critical and args.critical[0] not in m.param_names:
        raise UnknownNameError("parameter", args.critical[0], m.param_names, m.name)
    attached = None
    if m.stability_reference:       # the model names the build options of its attached-frame variant
        attached = catalogue.load(args.model, **dict(opts, **m.stability_reference))
    with budget.phase(f"the stability analysis of {args.model}"):
        d = samin.stability(m, attached, params)
        if args.critical:
            name, lo, hi = args.critical
            with progress.stage(f"solving det S = 0 for {name} in [{lo:g}, {hi:g}]"):
                d["critical"] = {name: samin.critical_value(attached or m, name, lo, hi, params)}
    if args.json:
        _emit(strict_json(d, indent=1) + "\n")
        return
    for c in d["external"]:
        print(f"{c['condition']}: margin {c['margin']:.6g}")
    sev = d["S_eigenvalues"]
    print("S eigenvalues: " + ("undefined (an external margin is zero)" if sev is None else
                               ", ".join(f"{v:.6g}" for v in sev) or "none (a rigid vehicle)"))
    print(f"K' positive definite: {d['Kprime_definite']}; eigenvalue verdict: {d['eigen_verdict']}; "
          f"damping complete: {d['damping_complete']}; agree: {d['agree']}")
    for k, v in d.get("critical", {}).items():
        print(f"critical {k} = {v:.10g}")


def cmd_sweep(args):
    from ..analysis import sweep
    axes = args.vary
    npts = math.prod(len(v) for _, v in axes)
    if npts > sweep.MAX_POINTS:
        raise ValueTypeError(f"the sweep grid has {npts:,} points, at most {sweep.MAX_POINTS:,} allowed")
    png = args.plot or os.path.splitext(args.output)[0] + ".png"
    fileio.check_output(args.output)
    fileio.check_output(png)
    m = _model(args)
    with progress.stage(f"sweeping {args.model}: {npts} points over {', '.join(a for a, _ in axes)}"):
        res = sweep.run(m, axes, fixed=_params(m, args), steps=args.steps)
    for col in (args.x, args.y):
        if col is not None:
            res.column(col)                       # an unknown column: named before anything is written
    _emit(res.csv_text(), args.output)
    sweep.plot(res, png, x=args.x, y=args.y)
    if not args.quiet:
        print(f"wrote {args.output} ({len(res.column('verdict'))} points, "
              f"{int(np.sum(res.column('valid')))} valid) and {png}")


def cmd_report(args):
    from . import report
    from .export import variant_name
    opts = _dict(args.option)
    fileio.check_output(args.output, directory=True)
    m = _model(args)
    path = report.build(m, args.output, params=_params(m, args), t_end=args.t_end,
                        kick=args.kick, model_name=variant_name(args.model, opts))
    if not args.quiet:
        print(f"wrote {path}")


COMMANDS = {"list": cmd_list, "describe": cmd_describe, "linearize": cmd_linearize,
            "simulate": cmd_simulate, "generate": cmd_generate, "fmu": cmd_fmu,
            "stability": cmd_stability, "sweep": cmd_sweep, "report": cmd_report}


def cmd_montecarlo(args):
    from .montecarlo.cli import main as montecarlo_main
    montecarlo_main(args)


COMMANDS["montecarlo"] = cmd_montecarlo


def _integration(args):
    """The CVODES defaults of ``--rtol``, ``--atol``, ``--max-step`` for the command's simulations."""
    from ..analysis.simulate import integration_options
    return integration_options(getattr(args, "rtol", None), getattr(args, "atol", None),
                               getattr(args, "max_step", None))


def _one_line(text):
    return " ".join(str(text).split())


def _showwarning(message, category, filename, lineno, file=None, line=None):
    """Warnings as one line (no source lines)."""
    print(f"warning: {_one_line(message)}", file=sys.stderr)


def _install_signals():
    """The real command line: Ctrl-C, SIGTERM and SIGHUP unwind the run
    (every temporary file and folder is removed on the way out)."""
    signal.signal(signal.SIGINT, fileio.note_interrupt)
    signal.signal(signal.SIGTERM, fileio.note_terminate)
    if hasattr(signal, "SIGHUP"):
        signal.signal(signal.SIGHUP, fileio.note_terminate)


def _parse(argv):
    """``(args, None)`` or ``(None, exit status)`` for --help, --version and usage errors."""
    parser = build_parser()
    try:
        return parser.parse_args(argv), None
    except SystemExit as exc:                # --help, --version (printed by argparse)
        return None, int(exc.code or 0)
    except UsageError as exc:
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return None, EXIT_BAD_INPUT


def _signal_exit():
    code, word = EXIT_SIGNAL.get(fileio.interrupt_signal(), EXIT_SIGNAL[signal.SIGINT])
    print(word, file=sys.stderr)
    return code


def _run(args):
    """Run the command; returns its exit status, printing errors as one line."""
    try:
        with _integration(args):              # --rtol, --atol, --max-step (simulate, report)
            COMMANDS[args.cmd](args)
        fileio.check_interrupt()              # swallowed inside CasADi, after the last check
    except fileio.Terminated:
        return _signal_exit()
    except KeyboardInterrupt:
        return _signal_exit()
    except FlexgenError as exc:
        if args.debug:
            raise
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MemoryError:
        if args.debug:
            raise
        print(f"error: out of memory running {args.cmd}; use a smaller problem (fewer samples, points "
              "or modes)", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exc:                  # a bug: still one line, unless --debug
        if args.debug:
            raise
        if fileio.interrupted():
            return _signal_exit()
        if budget.expired():
            print(f"error: {_one_line(budget.expired())}", file=sys.stderr)
            return EXIT_BAD_INPUT
        print(f"error: internal error in {args.cmd} ({type(exc).__name__}: {_one_line(plain(exc))}); "
              "run with --debug for the traceback and report it", file=sys.stderr)
        return 1
    return 0


def _flush(text):
    """Write the command's stdout; a closed pipe (``| head``) is not an error."""
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
    except BrokenPipeError:
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


def main(argv=None):
    if argv is None:
        _install_signals()
    try:
        return _main(argv)
    except KeyboardInterrupt:                 # a signal outside the command (parsing, output)
        return _signal_exit()


def _main(argv):
    args, status = _parse(argv)
    if args is None:
        return status
    progress.configure(quiet=args.quiet)
    out = io.StringIO()
    with warnings.catch_warnings(), budget.time_budget(args.budget), np.errstate(all="ignore"):
        warnings.showwarning = _showwarning
        warnings.filterwarnings("ignore", message=".*encountered in")
        with contextlib.redirect_stdout(out):
            status = _run(args)
    if status == 0:
        _flush(out.getvalue())
    return status
