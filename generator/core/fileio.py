"""Atomic output: a file or a whole variant directory appears complete or not at all."""
import contextlib
import os
import shutil
import signal
import stat
import tempfile
import threading

from . import budget
from .errors import FlexgenError


class OutputError(FlexgenError, OSError):
    """The output location cannot be written."""


_INTERRUPT = {"seen": False, "signal": None}
#: Signals held back while a temporary file or folder is created, swapped in or removed.
_DEFERRED = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGALRM", "SIGHUP") if hasattr(signal, n))


class Terminated(KeyboardInterrupt):
    """SIGTERM (or SIGHUP) received: unwinds like Ctrl-C, so every temporary
    file and folder is removed on the way out; the CLI exits with 128 + signal."""


def note_interrupt(signum=None, frame=None):
    """SIGINT handler of the CLI: remember the interrupt, then raise
    KeyboardInterrupt.  CasADi polls signals inside long calls and may swallow
    the exception; the remembered flag still stops the run at the next
    :func:`check_interrupt` (before any output is swapped in)."""
    _INTERRUPT["seen"] = True
    _INTERRUPT["signal"] = signum if signum is not None else signal.SIGINT
    raise KeyboardInterrupt


def note_terminate(signum=None, frame=None):
    """SIGTERM / SIGHUP handler of the CLI: as :func:`note_interrupt`, raising
    :class:`Terminated`."""
    _INTERRUPT["seen"] = True
    _INTERRUPT["signal"] = signum if signum is not None else signal.SIGTERM
    raise Terminated


def check_interrupt():
    """Raise KeyboardInterrupt (or :class:`Terminated`) if a signal was seen (and maybe swallowed)."""
    if _INTERRUPT["seen"]:
        if _INTERRUPT["signal"] not in (None, signal.SIGINT):
            raise Terminated
        raise KeyboardInterrupt


def interrupted():
    return _INTERRUPT["seen"]


def interrupt_signal():
    """The signal number that stopped the run (SIGINT, SIGTERM, ...), or None."""
    return _INTERRUPT["signal"] if _INTERRUPT["seen"] else None


@contextlib.contextmanager
def signals_deferred():
    """Hold back SIGINT, SIGTERM, SIGALRM and SIGHUP for the block (the main
    thread's handlers run when it ends), so that a temporary name is never
    created without being registered for removal, and a swap or its cleanup
    never stops half-way."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _DEFERRED)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def umask():
    """The process umask (read from /proc where possible, without changing it)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    with signals_deferred():
        old = os.umask(0o022)
        os.umask(old)
    return old


def new_file_mode(path, default=0o666):
    """The mode a file written at ``path`` gets: the mode of the file it
    replaces, else what a plain ``open()`` would give (``default`` & ~umask)."""
    try:
        return stat.S_IMODE(os.stat(path).st_mode)
    except OSError:
        return default & ~umask()


def _writable_dir(path):
    path = os.path.abspath(path)
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create output directory {path!r}: {exc.strerror}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise OutputError(f"output directory {path!r} is not writable; choose another with -o")
    return path


def check_output(path, directory=False):
    """Raise :class:`OutputError` now if ``path`` (a file, or a folder with
    ``directory``) obviously cannot be written later: it is a folder (a
    file), or its nearest existing ancestor is not a writable folder.
    Nothing is created, so a run can check its outputs before it works."""
    path = os.path.abspath(path)
    if directory and os.path.lexists(path) and not os.path.isdir(path):
        raise OutputError(f"{path!r} exists and is not a directory; choose another with -o")
    if not directory and os.path.isdir(path):
        raise OutputError(f"output {path!r} is a directory; give a file name")
    probe = path if directory else os.path.dirname(path)
    while not os.path.exists(probe) and os.path.dirname(probe) != probe:
        probe = os.path.dirname(probe)
    if not os.path.isdir(probe):
        raise OutputError(f"cannot create {path!r}: {probe!r} is not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write {path!r}: {probe!r} is not writable; choose another with -o")


def write_text(path, text):
    """Write ``text`` to ``path`` through a temporary file and a rename, with
    the mode of the file it replaces (else the umask's, as ``open()``)."""
    _write(path, text, "w")


def write_bytes(path, data):
    """Write ``data`` (bytes) to ``path`` as :func:`write_text` does."""
    _write(path, data, "wb")


def _write(path, data, mode):
    path = os.path.abspath(path)
    d = _writable_dir(os.path.dirname(path))
    if os.path.isdir(path):
        raise OutputError(f"output {path!r} is a directory; give a file name")
    perm = new_file_mode(path)
    with signals_deferred():
        fd, tmp = tempfile.mkstemp(prefix=f".tmp-{os.path.basename(path)}-", dir=d)
    try:
        with os.fdopen(fd, mode, **({"newline": "\n", "encoding": "utf-8"} if mode == "w" else {})) as fh:
            fh.write(data)
        os.chmod(tmp, perm)
        with signals_deferred():
            os.replace(tmp, path)
            tmp = None
    except OSError as exc:
        raise OutputError(f"cannot write {path!r}: {exc.strerror or exc}") from None
    finally:
        if tmp is not None:
            with signals_deferred(), contextlib.suppress(OSError):
                os.unlink(tmp)


def _link_or_copy(src, dst):
    """A hard link (cheap, same file system), else a copy with metadata."""
    try:
        os.link(src, dst, follow_symlinks=False)
    except OSError:
        shutil.copy2(src, dst, follow_symlinks=False)


def _carry(target, tmp, names):
    """Put the entries ``names`` of the old folder ``target`` into the new
    folder ``tmp`` (links or copies; the old folder is left as it is)."""
    for name in names:
        src, dst = os.path.join(target, name), os.path.join(tmp, name)
        if os.path.lexists(dst):
            raise OutputError(f"{src!r} was not written by flexgen and generation would overwrite it; "
                              "move it out of the folder and run again")
        if os.path.islink(src):
            os.symlink(os.readlink(src), dst)
        elif os.path.isdir(src):
            shutil.copytree(src, dst, symlinks=True, copy_function=_link_or_copy)
        else:
            _link_or_copy(src, dst)


@contextlib.contextmanager
def atomic_directory(target, foreign=None, kept=None):
    """Yield a temporary directory beside ``target``; on success it replaces
    ``target`` whole, on any error (or Ctrl-C, SIGTERM) it is removed and
    ``target`` is left as it was.

    ``foreign(old_folder, new_folder)`` names the entries of the previous
    ``target`` that its writer did not write (user files, build products): they are
    carried into the new folder before the swap, and their names appended to
    the list ``kept``.  The new folder keeps the old folder's mode (a new
    one gets the umask's)."""
    target = os.path.abspath(target)
    parent = _writable_dir(os.path.dirname(target))
    if os.path.lexists(target) and not os.path.isdir(target):
        raise OutputError(f"{target!r} exists and is not a directory; remove it or choose another -o")
    mode = new_file_mode(target, 0o777)
    tmp = old = None
    try:
        # inside the try: a signal held back while the folder was created is
        # delivered when the block ends, and must find it registered for removal
        with signals_deferred():
            tmp = tempfile.mkdtemp(prefix=f".tmp-{os.path.basename(target)}-", dir=parent)
        yield tmp
        check_interrupt()
        budget.check()
        carried = sorted(foreign(target, tmp)) if foreign is not None and os.path.isdir(target) else []
        _carry(target, tmp, carried)
        os.chmod(tmp, mode)
        with signals_deferred():
            if os.path.exists(target):
                old = tempfile.mkdtemp(prefix=f".old-{os.path.basename(target)}-", dir=parent)
                os.rmdir(old)
                os.rename(target, old)
            os.rename(tmp, target)
            tmp = None
            if old:
                shutil.rmtree(old, ignore_errors=True)
                old = None
        if kept is not None:
            kept.extend(carried)
    except OSError as exc:
        _restore(target, old, tmp)
        if isinstance(exc, OutputError):
            raise
        raise OutputError(f"cannot write {target!r}: {exc.strerror or exc}") from None
    except BaseException:
        # an error or a signal, even between the two renames: put the previous output back
        _restore(target, old, tmp)
        raise


def _restore(target, old, tmp):
    """After a failed swap: the previous folder back in place, the temporary one removed."""
    with signals_deferred():
        if old and os.path.isdir(old) and not os.path.exists(target):
            os.rename(old, target)
        elif old:
            shutil.rmtree(old, ignore_errors=True)
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)
