"""A worker's runs in a child process.

A Dask worker cannot stop a CVODES call that has run too long, and a run
that crashes its process would take the worker (and the rest of its batch)
with it.  So each worker process keeps one child process (``python -m
generator.app.montecarlo.executor``) that holds the campaign's
:class:`~generator.app.montecarlo.evaluate.Context` (models and
integrators, built once when the child starts a campaign), and sends it one
run at a time over a pipe:

* a run past its timeout: the child is killed and the run is a ``timeout``
  row; the next run starts a new child (which builds the integrator again);
* a child that dies during a run (a signal, an abort in native code): a
  ``crashed`` row;
* the child dies with its parent (``PR_SET_PDEATHSIG`` on Linux, set by the
  child for a long-lived spawning thread), ignores SIGINT (Ctrl-C is the
  client's to handle) and writes nothing to the terminal.

Messages are pickles framed by an 8-byte length, on two dedicated pipes
(native code printing to stdout cannot corrupt them).
"""
import atexit
import os
import pickle
import queue
import select
import signal
import struct
import subprocess
import sys
import threading
import time

from ...core.errors import FlexgenError
from ..background import die_with_parent

#: Seconds a child may take to build a campaign's models and integrators.
SETUP_TIMEOUT = 3600.0


class CampaignSetupError(FlexgenError):
    """A worker could not build the campaign's model or integrator."""


class _Died(Exception):
    """The child process went away (end of file on its pipe)."""
    pass


class _TimedOut(Exception):
    """No answer from the child before the deadline."""
    pass


def _read_exact(fd, n, deadline):
    """``n`` bytes from ``fd`` before ``deadline`` (monotonic; None: no limit)."""
    buf = bytearray()
    while len(buf) < n:
        wait = None if deadline is None else deadline - time.monotonic()
        if wait is not None and wait <= 0:
            raise _TimedOut()
        r, _, _ = select.select([fd], [], [], wait)
        if not r:
            raise _TimedOut()
        chunk = os.read(fd, n - len(buf))
        if not chunk:
            raise _Died()
        buf += chunk
    return bytes(buf)


def _recv(fd, deadline=None):
    """One framed message from ``fd``."""
    (n,) = struct.unpack("<Q", _read_exact(fd, 8, deadline))
    return pickle.loads(_read_exact(fd, n, deadline))


def _send(fd, obj):
    """One framed message to ``fd``."""
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    data = struct.pack("<Q", len(data)) + data
    while data:
        k = os.write(fd, data)
        data = data[k:]


# ----- spawning from one long-lived thread (the parent of PR_SET_PDEATHSIG) -------------------
_SPAWN = {"thread": None, "queue": None}
_SPAWN_LOCK = threading.Lock()


def _spawner():
    """The spawning thread: start the processes asked for, for as long as the process lives."""
    q = _SPAWN["queue"]
    while True:
        args, box = q.get()
        try:
            box.put(("ok", subprocess.Popen(**args)))
        except BaseException as exc:      # reported to the caller
            box.put(("error", exc))


def _popen(**args):
    """``subprocess.Popen(**args)`` run by the spawning thread (the child's parent thread)."""
    with _SPAWN_LOCK:
        if _SPAWN["thread"] is None:
            _SPAWN["queue"] = queue.Queue()
            _SPAWN["thread"] = threading.Thread(target=_spawner, name="flexgen-mc-spawner", daemon=True)
            _SPAWN["thread"].start()
    box = queue.Queue()
    _SPAWN["queue"].put((args, box))
    kind, val = box.get(timeout=60)
    if kind == "error":
        raise val
    return val


class Executor:
    """The parent side: one child process, restarted after a timeout or crash."""

    def __init__(self):
        self.proc = None
        self.job_key = None
        self.hashes = {}

    def _start(self):
        """Start a child process with its two pipes."""
        c_r, p_w = os.pipe()           # parent -> child
        p_r, c_w = os.pipe()           # child -> parent
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.proc = _popen(args=[sys.executable, "-m", "generator.app.montecarlo.executor", str(c_r),
                                 str(c_w), str(os.getpid())],
                           pass_fds=(c_r, c_w), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL, start_new_session=True, env=env)
        os.close(c_r)
        os.close(c_w)
        self.r, self.w = p_r, p_w
        self.job_key = None

    def _kill(self):
        """Kill the child (if any) and close its pipes."""
        if self.proc is not None:
            try:
                self.proc.kill()
                self.proc.wait(timeout=30)
            except (OSError, subprocess.TimeoutExpired):
                pass
            for fd in (self.r, self.w):
                try:
                    os.close(fd)
                except OSError:
                    pass
        self.proc = None
        self.job_key = None

    def close(self):
        """Ask the child to quit, then make sure it is gone."""
        if self.proc is not None and self.proc.poll() is None:
            try:
                _send(self.w, ("quit",))
                self.proc.wait(timeout=5)
            except (OSError, subprocess.TimeoutExpired):
                pass
        self._kill()

    def _died_reason(self):
        """How the child ended: the signal or the exit status."""
        try:
            rc = self.proc.wait(timeout=30) if self.proc is not None else None
        except subprocess.TimeoutExpired:
            return "the run's process stopped answering"
        if rc is not None and rc < 0:
            try:
                return f"the run's process died of signal {signal.Signals(-rc).name}"
            except ValueError:
                return f"the run's process died of signal {-rc}"
        return f"the run's process exited with status {rc}"

    def ensure(self, job):
        """Start the child if needed and set it up for ``job`` (a dict with
        ``key``, ``spec_text``, ``spec_path``, ``base_dir``, ``keys``, ``plant``);
        returns {structural key: model hash}."""
        if self.proc is None or self.proc.poll() is not None:
            self._kill()
            self._start()
        if self.job_key == job["key"]:
            return self.hashes
        for attempt in (1, 2):          # a child that died while building gets one more try
            try:
                _send(self.w, ("setup", job))
                reply = _recv(self.r, time.monotonic() + SETUP_TIMEOUT)
                break
            except _TimedOut:
                self._kill()
                raise CampaignSetupError(f"building the campaign's model took over {SETUP_TIMEOUT:g} s") from None
            except (_Died, OSError):
                reason = self._died_reason()
                self._kill()
                if attempt == 2:
                    raise CampaignSetupError(f"building the campaign's model failed: {reason}") from None
                self._start()
        if reply[0] != "ready":
            self._kill()
            raise CampaignSetupError(reply[1])
        self.job_key, self.hashes = job["key"], reply[1]
        return self.hashes

    def run(self, job, run, values, timeout, trajectory=False):
        """``(row, trajectory)`` of one run; a timeout or a dead child is a row."""
        self.ensure(job)
        try:
            _send(self.w, ("run", run, values, trajectory))
        except OSError:                   # the child died while idle: a new one, and send again
            self._kill()
            self.ensure(job)
            _send(self.w, ("run", run, values, trajectory))
        t0 = time.monotonic()
        try:
            reply = _recv(self.r, t0 + timeout)
            return reply[1], reply[2]
        except _TimedOut:
            self._kill()
            return _failed_row(job, run, values, "timeout", f"exceeded the run timeout of {timeout:g} s",
                               time.monotonic() - t0), None
        except (_Died, OSError):
            reason = self._died_reason()
            self._kill()
            return _failed_row(job, run, values, "crashed", reason, time.monotonic() - t0), None


def _failed_row(job, run, values, status, reason, wall):
    """The row of a run that timed out or whose process died."""
    from .evaluate import base_row
    row = base_row(job_spec(job), run, values)
    row.update(status=status, reason=reason, wall_s=wall)
    return row


_SPECS = {}


def job_spec(job):
    """The :class:`Spec` of ``job`` (parsed once per process)."""
    if job["key"] not in _SPECS:
        from .spec import parse
        _SPECS[job["key"]] = parse(job["spec_text"], path=job["spec_path"], base_dir=job["base_dir"])
    return _SPECS[job["key"]]


_WORKER = threading.local()


def worker_executor():
    """This worker thread's :class:`Executor` (one per Dask worker process of
    one thread; a worker started with more threads gets one child per thread)."""
    ex = getattr(_WORKER, "executor", None)
    if ex is None:
        ex = _WORKER.executor = Executor()
        atexit.register(ex.close)
    return ex


# ----- the child ---------------------------------------------------------------------------
def child_main(rfd, wfd, parent):
    """Serve setup and run requests until the parent goes away."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(parent)
    ctx = None
    while True:
        try:
            msg = _recv(rfd)
        except (_Died, OSError):
            os._exit(0)
        if msg[0] == "quit":
            os._exit(0)
        if msg[0] == "setup":
            job = msg[1]
            try:
                from .evaluate import Context
                from .plant import plant_factory
                spec = job_spec(job)
                if not job["key"].startswith(spec.hash + "|"):
                    raise CampaignSetupError("the campaign's input file or controller module changed on disk "
                                             "after the campaign started (its sha256 differs)")
                ctx = Context(spec, plant_factory(job.get("plant")))
                hashes = ctx.prepare([tuple(map(tuple, k)) for k in job["keys"]])
                _send(wfd, ("ready", hashes))
            except Exception as exc:
                from .evaluate import one_line
                _send(wfd, ("error", f"{type(exc).__name__}: {one_line(exc)}"))
        elif msg[0] == "run":
            _, run, values, want = msg
            row, traj = ctx.run(run, values, trajectory=want)
            _send(wfd, ("row", row, None if traj is None else _pack(traj, ctx, row)))


def _pack(traj, ctx, row):
    """A trajectory as plain arrays (pickled to the client)."""
    key = tuple((n, row[f"param.{n}"]) for n in ctx.spec.structural)
    m = ctx.variant(key).model
    return {"t": traj.t, "x": traj.x, "names": list(traj.names), "energy": dict(traj.energy),
            "y": traj.y, "output_names": list(m.output_names)}


if __name__ == "__main__":
    child_main(int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]))
