"""Wall-clock budgets: nothing flexgen does runs for ever.

Derivation (building a model and forming its equations), generation of C
code and numerical integration each run as a *phase* with a wall-clock
budget, :data:`DEFAULT_SECONDS` unless changed (CLI ``--budget SECONDS``,
Python ``with generator.time_budget(SECONDS): ...``).  A phase that runs out
ends with :class:`~generator.core.errors.BudgetExceededError`, whose message
says which phase stopped, how far it got and how to raise the budget.

Mechanism: in the main thread an interval timer (``SIGALRM``) raises the
error at the deadline.  CasADi polls signals inside long calls and may turn
the exception into its own error; the expiry is therefore also remembered,
and :func:`check` (called where CasADi errors are translated, and at
checkpoints of long loops) raises it again.  Outside the main thread only the
checkpoints apply.
"""
import contextlib
import math
import signal
import threading
import time

from .errors import BudgetExceededError, DomainError, ValueTypeError

#: Wall-clock budget of one phase (derivation, generation, integration), seconds.
DEFAULT_SECONDS = 600.0
#: Largest budget accepted (one day).
MAX_SECONDS = 86400.0

_CONFIG = {"seconds": DEFAULT_SECONDS}
_LOCAL = threading.local()


def _st():
    """This thread's open phases, the expiry seen and the progress note (threads
    running their own integrations never see each other's deadlines)."""
    if not hasattr(_LOCAL, "state"):
        _LOCAL.state = {"phases": [], "expired": None, "detail": ""}
    return _LOCAL.state


def validate(seconds, what="the time budget"):
    """``seconds`` as a float in (0, MAX_SECONDS], or an error naming ``what``."""
    if isinstance(seconds, bool) or not isinstance(seconds, (int, float)):
        raise ValueTypeError(f"{what} needs a number of seconds, got {seconds!r}")
    s = float(seconds)
    if not (math.isfinite(s) and 0 < s <= MAX_SECONDS):
        raise DomainError(f"{what} must be in (0, {MAX_SECONDS:g}] seconds, got {seconds!r}")
    return s


def seconds():
    """The budget of the next phase, in seconds."""
    return _CONFIG["seconds"]


@contextlib.contextmanager
def time_budget(seconds_):
    """Within this block every phase (derivation, generation, integration)
    gets ``seconds_`` of wall-clock time instead of :data:`DEFAULT_SECONDS`."""
    s = validate(seconds_)
    old = _CONFIG["seconds"]
    _CONFIG["seconds"] = s
    try:
        yield s
    finally:
        _CONFIG["seconds"] = old


def configure(seconds_):
    """Set the budget of the phases that follow (the CLI's ``--budget``)."""
    _CONFIG["seconds"] = validate(seconds_)


def note(detail):
    """Record how far the current phase got (e.g. ``"reached t = 12.5 of 100"``),
    for the message if the budget runs out."""
    _st()["detail"] = str(detail)


def _message(where, secs):
    detail = f" ({_st()['detail']})" if _st()["detail"] else ""
    return (f"time budget of {secs:g} s exceeded while {where}{detail}; give it more time with "
            "--budget SECONDS (Python: generator.time_budget(SECONDS))")


def _main_thread():
    return threading.current_thread() is threading.main_thread()


def _alarm_free():
    """True when SIGALRM is ours to use (no foreign handler installed)."""
    h = signal.getsignal(signal.SIGALRM)
    return h in (signal.SIG_DFL, signal.SIG_IGN, None, _on_alarm)


def _on_alarm(signum=None, frame=None):
    """SIGALRM: the innermost phase ran out of time."""
    if not _st()["phases"]:
        return
    where, _, secs = _st()["phases"][-1]
    _st()["expired"] = (where, secs)
    raise BudgetExceededError(_message(where, secs))


def _arm():
    """Point the interval timer at the earliest deadline of the open phases."""
    if not (_main_thread() and _alarm_free()):
        return
    if not _st()["phases"]:
        signal.setitimer(signal.ITIMER_REAL, 0)
        return
    signal.signal(signal.SIGALRM, _on_alarm)
    remaining = min(d for _, d, _ in _st()["phases"]) - time.monotonic()
    signal.setitimer(signal.ITIMER_REAL, max(remaining, 1e-3))


@contextlib.contextmanager
def phase(where, seconds_=None):
    """Run the block as a phase (``where``: what it does, e.g. "deriving the
    equations of gyrostat") with ``seconds_`` (default: the configured budget)
    of wall-clock time.  A nested phase never outlives the enclosing one.  An
    error raised after the deadline (CasADi turns the timer's exception into
    its own) leaves the phase as :class:`BudgetExceededError`."""
    secs = validate(seconds_) if seconds_ is not None else _CONFIG["seconds"]
    deadline = time.monotonic() + secs
    if _st()["phases"]:
        _, outer, outer_secs = min(_st()["phases"], key=lambda e: e[1])
        if outer < deadline:            # the enclosing budget binds: name it in the message
            deadline, secs = outer, outer_secs
    else:
        _st()["expired"] = None
    entry = (where, deadline, secs)
    _st()["phases"].append(entry)
    detail, _st()["detail"] = _st()["detail"], ""
    _arm()
    try:
        yield
        if _st()["expired"]:          # the timer fired inside CasADi, which carried on
            raise BudgetExceededError(_message(*_st()["expired"]))
    except BudgetExceededError:
        raise
    except Exception:
        if _st()["expired"]:
            raise BudgetExceededError(_message(*_st()["expired"])) from None
        raise
    finally:
        _st()["phases"].remove(entry)
        _st()["detail"] = detail
        if time.monotonic() >= deadline or not _st()["phases"]:
            _st()["expired"] = None   # this phase's expiry is the error now in flight
        _arm()


def check():
    """Raise :class:`BudgetExceededError` if the budget of an open phase ran
    out (also when the timer's exception was swallowed inside CasADi)."""
    if _st()["expired"]:
        raise BudgetExceededError(_message(*_st()["expired"]))
    now = time.monotonic()
    for where, deadline, secs in reversed(_st()["phases"]):
        if now > deadline:
            _st()["expired"] = (where, secs)
            raise BudgetExceededError(_message(where, secs))


def expired():
    """The message of a budget that ran out in the open phases, or None."""
    return _message(*_st()["expired"]) if _st()["expired"] else None
