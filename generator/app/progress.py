"""Progress output for long steps: derivation of big models, code generation,
compilation, sweeps, reports.

Staged lines (``flexgen: deriving the equations of seltzer1973 ... done
(0.4 s)``) and a redrawn bar for loops with a known length go to stderr, so
stdout (JSON, CSV) is never touched.  Nothing is printed unless stderr is a
terminal, and nothing with ``--quiet`` (:func:`configure`).
"""
import contextlib
import sys
import time

_STATE = {"quiet": False, "open": None, "bar": False}
PREFIX = "flexgen: "
BAR_WIDTH = 24


def configure(quiet=False):
    """Called by the CLI: ``quiet=True`` silences everything."""
    _STATE["quiet"] = bool(quiet)


def _stream():
    return sys.stderr


def enabled(stream=None):
    """True when progress is shown: stderr is a TTY and not quiet."""
    stream = stream or _stream()
    if _STATE["quiet"]:
        return False
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


def _write(text):
    s = _stream()
    s.write(text)
    s.flush()


def _close_bar():
    if _STATE["bar"]:
        _write("\n")
        _STATE["bar"] = False


@contextlib.contextmanager
def stage(label):
    """A staged line around a block: ``label ...`` when it starts, ``done (t s)``
    (or ``failed``/``interrupted``) when it ends.  Nested or interleaved
    output restarts the line with the label."""
    if not enabled():
        yield
        return
    _close_bar()
    if _STATE["open"] is not None:          # an enclosing stage: end its line first
        _write("\n")
    token = object()
    _STATE["open"] = token
    _write(f"{PREFIX}{label} ...")
    t0 = time.perf_counter()
    outcome = "done"
    try:
        yield
    except KeyboardInterrupt:
        outcome = "interrupted"
        raise
    except BaseException:
        outcome = "failed"
        raise
    finally:
        dt = time.perf_counter() - t0
        if _STATE["open"] is token:
            _write(f" {outcome} ({dt:.1f} s)\n")
        else:
            _close_bar()
            _write(f"{PREFIX}{label} {outcome} ({dt:.1f} s)\n")
        _STATE["open"] = None


def bar(items, label, total=None, describe=str):
    """Iterate over ``items`` drawing ``label [#####......] k/n item`` on one
    redrawn line (carriage return), ended by a newline."""
    items = list(items) if total is None else items
    n = total if total is not None else len(items)
    show = enabled()
    t0 = time.perf_counter()
    try:
        for k, it in enumerate(items):
            if show:
                filled = int(BAR_WIDTH * k / max(n, 1))
                _write(f"\r\x1b[2K{PREFIX}{label} [{'#' * filled}{'.' * (BAR_WIDTH - filled)}] "
                       f"{k}/{n} {describe(it)}")
                _STATE["bar"] = True
                _STATE["open"] = None
            yield it
    finally:
        if show:
            _write(f"\r\x1b[2K{PREFIX}{label} [{'#' * BAR_WIDTH}] {n}/{n} "
                   f"({time.perf_counter() - t0:.1f} s)\n")
            _STATE["bar"] = False


def note(text):
    """One progress line (e.g. ``wrote report/index.html``)."""
    if enabled():
        _close_bar()
        if _STATE["open"] is not None:
            _write("\n")
            _STATE["open"] = None
        _write(f"{PREFIX}{text}\n")


@contextlib.contextmanager
def meter(label):
    """A redrawn ``label [#####.....] text`` line for work whose progress is a
    fraction (e.g. integration time over t_end); yields ``update(fraction,
    text)``.  Nothing is drawn unless progress is enabled."""
    show = enabled()
    t0 = time.perf_counter()

    def update(fraction, text=""):
        if not show:
            return
        filled = int(BAR_WIDTH * min(max(float(fraction), 0.0), 1.0))
        _write(f"\r\x1b[2K{PREFIX}{label} [{'#' * filled}{'.' * (BAR_WIDTH - filled)}] {text}")
        _STATE["bar"] = True
        _STATE["open"] = None
    try:
        yield update
    finally:
        if show and _STATE["bar"]:
            _write(f"\r\x1b[2K{PREFIX}{label} ({time.perf_counter() - t0:.1f} s)\n")
            _STATE["bar"] = False
