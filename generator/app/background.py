"""One piece of work in a forked child process, on another core, while the
caller goes on (the report's response simulation beside its typesetting:
issue 16, a report in under 5 s).

:class:`Background` forks only where that is cheap and safe: a ``fork``
start method (Linux) and two cores or more; otherwise :meth:`result` simply
calls the function.  The child ignores SIGINT and restores the default
SIGTERM (the parent's handlers, which clean up the parent's temporary
files, must never run there), dies with its parent (:func:`die_with_parent`)
and is killed, never asked, when the parent stops waiting.  A child that
fails in any way (an exception, a crash, a value that does not pickle)
makes :meth:`result` run the function in the caller, so that an error is
raised where it would have been without the child, with its own traceback.
"""
import multiprocessing
import os
import signal
import sys


def die_with_parent(parent):
    """Ask Linux to kill this process when its parent dies; exit if it already has."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)   # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:
        os._exit(1)


def available():
    """Whether :class:`Background` forks here."""
    return "fork" in multiprocessing.get_all_start_methods() and (os.cpu_count() or 1) >= 2


def _child(fn, conn, parent):
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    die_with_parent(parent)
    try:
        out = (True, fn())
    except BaseException:                 # noqa: BLE001 - the parent reruns fn and raises it there
        out = (False, None)
    try:
        conn.send(out)
    except Exception:                     # noqa: BLE001 - e.g. a value that does not pickle
        conn.send((False, None))
    conn.close()


class Background:
    """``fn()`` started in a forked child (when :func:`available`); :meth:`result`
    waits for its value.  Use as a context manager, or call :meth:`close`,
    so that the child is killed when the caller fails or is interrupted."""

    def __init__(self, fn):
        self._fn, self._proc, self._conn = fn, None, None
        if available():
            ctx = multiprocessing.get_context("fork")
            self._conn, w = ctx.Pipe(duplex=False)
            self._proc = ctx.Process(target=_child, args=(fn, w, os.getpid()), daemon=True)
            self._proc.start()
            w.close()

    def result(self):
        """The value of ``fn()``: the child's, or computed here if there is
        no child or it failed."""
        if self._proc is None:
            return self._fn()
        try:
            ok, value = self._conn.recv()
        except (EOFError, OSError):
            ok, value = False, None
        finally:
            self.close()
        return value if ok else self._fn()

    def close(self):
        """Kill the child if it still runs, and reap it."""
        if self._proc is not None:
            if self._proc.is_alive():
                self._proc.kill()
            self._proc.join()
            self._conn.close()
            self._proc = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
