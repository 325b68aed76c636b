"""The command line's parser: every subcommand, every option with a help
text, and the checks that need no model (numbers finite and in range,
NAME=VALUE pairs, sample and grid counts), made while parsing, before any
work starts.

Global options (``--debug``, ``--quiet``, ``--budget``, ``--version``) are
accepted before or after the subcommand.  A usage error is a
:class:`UsageError`: one line on stderr and exit status 2 like every other
bad input.
"""
import argparse
import math

from ..core import budget
from ..core.errors import FlexgenError
from ..core.version import __version__

PROG = "python -m generator"


class UsageError(FlexgenError):
    """The command line itself is malformed (unknown option, missing or
    malformed value)."""


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are :class:`UsageError` (one line)."""

    def error(self, message):
        cmd = self.prog[len(PROG):].strip()
        hint = f"see {PROG} {cmd + ' ' if cmd else ''}--help"
        raise UsageError(f"{message} ({hint})")


# ----- value types: each raises argparse.ArgumentTypeError with the allowed range --------------

def positive(what):
    """A finite number > 0."""
    def parse(text):
        v = _float(text, what)
        if not (math.isfinite(v) and v > 0):
            raise argparse.ArgumentTypeError(f"{what} must be a finite number > 0, got {text!r}")
        return v
    parse.__name__ = what
    return parse


def finite(what):
    """A finite number."""
    def parse(text):
        v = _float(text, what)
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{what} must be a finite number, got {text!r}")
        return v
    parse.__name__ = what
    return parse


def int_range(what, lo, hi):
    """An integer in [lo, hi]."""
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} needs an integer in [{lo}, {hi}], got {text!r}") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{what} must be in [{lo}, {hi}], got {v}")
        return v
    parse.__name__ = what
    return parse


def bounded(what, lo, hi, lo_open=False):
    """A finite number in [lo, hi] (or (lo, hi] with ``lo_open``)."""
    def parse(text):
        v = _float(text, what)
        if not (math.isfinite(v) and (v > lo if lo_open else v >= lo) and v <= hi):
            raise argparse.ArgumentTypeError(f"{what} must be a finite number in {'(' if lo_open else '['}{lo:g}, "
                                             f"{hi:g}], got {text!r}")
        return v
    parse.__name__ = what
    return parse


def seconds(text):
    """A wall-clock budget in seconds, (0, one day]."""
    v = _float(text, "--budget")
    if not (math.isfinite(v) and 0 < v <= budget.MAX_SECONDS):
        raise argparse.ArgumentTypeError(f"--budget must be in (0, {budget.MAX_SECONDS:g}] seconds, got {text!r}")
    return v


def pair(flag):
    """``NAME=VALUE`` -> (name, value string)."""
    def parse(text):
        if "=" not in text or not text.split("=", 1)[0].strip():
            raise argparse.ArgumentTypeError(f"{flag} {text!r} must be NAME=VALUE")
        k, v = text.split("=", 1)
        return k.strip(), v.strip()
    parse.__name__ = flag
    return parse


def number_pair(flag):
    """``NAME=VALUE`` with a finite number VALUE -> (name, float)."""
    split = pair(flag)

    def parse(text):
        k, v = split(text)
        try:
            x = float(v)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} {k}={v!r}: {k!r} needs a number") from None
        if not math.isfinite(x):
            raise argparse.ArgumentTypeError(f"{flag} {k}={v!r}: {k!r} must be a finite number")
        return k, x
    parse.__name__ = flag
    return parse


def critical(text):
    """``NAME=LO:HI`` with finite LO < HI -> (name, lo, hi)."""
    name, rng = text.split("=", 1) if "=" in text else (text, "")
    try:
        lo, hi = (float(v) for v in rng.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--critical {text!r} must be NAME=LO:HI") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise argparse.ArgumentTypeError(f"--critical {text!r}: LO and HI must be finite with LO < HI")
    return name.strip(), lo, hi


def vary(text):
    """``NAME=start:stop:n[:log]`` -> (name, values) (checked by the sweep's parser)."""
    from ..analysis.sweep import parse_vary
    try:
        return parse_vary(text)
    except FlexgenError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _float(text, what):
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{what} needs a number, got {text!r}") from None


# ----- the parser ------------------------------------------------------------------------------

def _globals(p, suppress):
    """The global options, on the main parser (with defaults) and on every
    subcommand (defaults suppressed, so that either place works)."""
    d = (lambda v: argparse.SUPPRESS) if suppress else (lambda v: v)
    p.add_argument("--debug", action="store_true", default=d(False),
                   help="show the traceback of an error instead of one line")
    p.add_argument("--quiet", action="store_true", default=d(False),
                   help="no progress output and no 'wrote ...' lines")
    p.add_argument("--budget", type=seconds, default=d(budget.DEFAULT_SECONDS), metavar="SECONDS",
                   help=f"wall-clock budget of each phase: derivation, generation, integration "
                   f"(default {budget.DEFAULT_SECONDS:g} s)")
    p.add_argument("--version", action="version", version=f"flexgen {__version__}",
                   help="print the version and exit")


def _model_cmd(sub, name, help_, common):
    s = sub.add_parser(name, help=help_, description=help_, parents=[common])
    s.add_argument("model", help="catalogue model name (see the list command) or the path of a model file "
                   "(*.py with build(**options))")
    s.add_argument("--option", action="append", type=pair("--option"), metavar="NAME=VALUE",
                   help="build option (structure), repeatable; describe lists them")
    s.add_argument("--set", action="append", type=number_pair("--set"), metavar="NAME=VALUE",
                   help="parameter value (finite number), repeatable")
    return s


def _tolerances(s):
    """CVODES' tolerances and largest step (``simulate`` and ``report``)."""
    s.add_argument("--rtol", type=bounded("--rtol", 1e-15, 0.1), default=None, metavar="R",
                   help="relative tolerance of CVODES, in [1e-15, 0.1] (default 1e-11)")
    s.add_argument("--atol", type=bounded("--atol", 0.0, 1.0, lo_open=True), default=None, metavar="A",
                   help="absolute tolerance of CVODES, in (0, 1] (default 1e-12)")
    s.add_argument("--max-step", type=positive("--max-step"), default=None, metavar="H",
                   help="largest CVODES step [s] (> 0; default unbounded)")


def _simulate(sub, common):
    s = _model_cmd(sub, "simulate", "integrate the nonlinear equations (CVODES)", common)
    s.add_argument("--init", action="append", type=number_pair("--init"), metavar="NAME=VALUE",
                   help="absolute initial value of a state, repeatable (others: the operating point)")
    s.add_argument("--input", action="append", type=number_pair("--input"), metavar="NAME=VALUE",
                   help="constant input value, repeatable")
    s.add_argument("--input-file", metavar="FILE.csv",
                   help="inputs varying in time: CSV with header t,<input names...>; inputs not in it "
                   "keep their --input or nominal value (README 'Inputs that vary')")
    s.add_argument("--input-hold", choices=("linear", "zoh"), default=None,
                   help="between the rows of --input-file: linear interpolation (default) or zero-order hold")
    s.add_argument("--t-end", type=positive("--t-end"), required=True, metavar="T",
                   help="end time (> 0); the last sample is exactly T")
    s.add_argument("--dt", type=positive("--dt"), required=True, metavar="DT",
                   help="output interval (> 0): samples at 0, DT, 2 DT, ... and T")
    s.add_argument("--method", choices=("adams", "bdf"),
                   help="CVODES method (default adams; bdf for stiff models)")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--json", action="store_true", help="JSON output (the default)")
    g.add_argument("--csv", action="store_true", help="CSV output: t, states, outputs, E")
    s.add_argument("-o", "--output", metavar="FILE", help="write to FILE instead of stdout")
    s.add_argument("--compiled", action="store_true",
                   help="integrate the compiled casadi.external plant (built once, cached; the virtual "
                   "machine with a warning when no compiler is found)")
    _tolerances(s)
    s.add_argument("--plot", metavar="FILE.png", help="also plot states and outputs against time (PNG)")
    s.add_argument("--plot-vars", metavar="A,B,...",
                   help="what --plot shows: names of states, outputs or inputs (default: states and outputs)")


def _analysis_cmds(sub, common):
    s = _model_cmd(sub, "linearize", "linearize about the operating point: A, B, eigenvalues, verdict",
                   common)
    s.add_argument("--json", action="store_true", help="one JSON object (README 'CLI')")
    s.add_argument("--compact", action="store_true", help="JSON on one line")
    s.add_argument("--at", action="append", type=number_pair("--at"), metavar="t=VALUE",
                   help="time of the linearization (default t=0)")
    s = _model_cmd(sub, "stability", "Samin energy-momentum stability about steady spin", common)
    s.add_argument("--json", action="store_true", help="one JSON object")
    s.add_argument("--critical", type=critical, metavar="NAME=LO:HI",
                   help="also solve for the parameter value in [LO, HI] where det S = 0")
    s = _model_cmd(sub, "sweep", "eigenvalues, verdict and nutation decay time on a parameter grid",
                   common)
    s.add_argument("--vary", action="append", type=vary, required=True, metavar="NAME=start:stop:n[:log]",
                   help="grid axis (repeatable; first axis slowest)")
    s.add_argument("--output", "-o", required=True, metavar="FILE.csv", help="the CSV table")
    s.add_argument("--plot", metavar="FILE.png", help="stability map (default: FILE.png beside the CSV)")
    s.add_argument("--x", help="column on the map's x axis (default: first --vary; e.g. R_ratio)")
    s.add_argument("--y", help="column on the map's y axis (default: second --vary)")
    s.add_argument("--steps", type=int_range("--steps", 1, 1000), default=16,
                   help="homotopy steps of the nutation tracking (1..1000, default 16)")
    s = _model_cmd(sub, "report", "self-contained HTML report: parts, energies, linearization, stability, "
                   "response", common)
    s.add_argument("-o", "--output", required=True, metavar="DIR", help="directory of index.html")
    s.add_argument("--t-end", type=positive("--t-end"), default=None, metavar="T",
                   help="length of the simulated response [s] (default: six periods of the slowest mode "
                        "or three time constants of the slowest decay, whichever is longer)")
    s.add_argument("--kick", type=finite("--kick"), default=None, metavar="V",
                   help="added to every speed at t = 0 (default 1e-3 (1 + |speed|))")
    _tolerances(s)


def _export_cmds(sub, common):
    s = sub.add_parser("generate", help="write <DIR>/<variant>/ for models or the whole catalogue",
                       description="write <DIR>/<variant>/ for models or the whole catalogue",
                       parents=[common])
    s.add_argument("model", nargs="*", help="catalogue model names or model file paths (*.py; the variant is "
                   "named after the file) (default: every catalogue variant)")
    s.add_argument("--option", action="append", type=pair("--option"), metavar="NAME=VALUE",
                   help="build option of the named models, repeatable")
    s.add_argument("-o", "--output", default="generated", metavar="DIR",
                   help="output directory (default generated)")
    s.add_argument("--jacobian", choices=("auto", "dense", "sparse"), default="auto",
                   help="layout of the C Jacobians (auto: sparse from 32 states when sparse enough)")
    s = _model_cmd(sub, "fmu", "write an FMI 2.0 or 3.0 FMU (Model Exchange and Co-Simulation)",
                   common)
    s.add_argument("-o", "--output", required=True, metavar="FILE.fmu", help="the FMU file to write")
    s.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                   help="FMI version of the FMU (default 2)")
    s.add_argument("--cs-max-step", type=positive("--cs-max-step"), default=None, metavar="H",
                   help="largest internal RK4 step of Co-Simulation [s] (default: at most "
                   "1e-3 and 0.05 / spectral radius of A at the operating point)")
    return s


def build_parser():
    """The parser of ``python -m generator`` (README "CLI")."""
    ap = Parser(prog=PROG, description="flexgen: equations of motion and C code for flexible, spinning "
                "spacecraft (README 'CLI')")
    _globals(ap, suppress=False)
    common = argparse.ArgumentParser(add_help=False)
    _globals(common, suppress=True)
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="COMMAND", parser_class=Parser,
                            help="the command to run (COMMAND --help for its options)")
    sub.add_parser("list", help="model names with a one-line description",
                   description="model names with a one-line description", parents=[common])
    _model_cmd(sub, "describe", "states, inputs, parameters and options of a model", common)
    _analysis_cmds(sub, common)
    _simulate(sub, common)
    _export_cmds(sub, common)
    from .montecarlo.cli import add_parser as _montecarlo
    _montecarlo(sub, common)
    return ap
