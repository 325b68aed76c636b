"""generator.app.background: the report's response simulation runs in a
forked child on the second core while the parent typesets (issue 16: a
report in under 5 s).  The child must give the same value as the function
run here, never run the parent's signal handlers, be killed (not left
running) when the parent stops waiting, and, if it fails in any way, leave
the caller to run the function itself, so an error surfaces as it would
without the child."""
import os
import signal
import time

import pytest

from generator.app import background
from generator.app.background import Background

needs_fork = pytest.mark.skipif(not background.available(),
                                reason="no fork start method or a single core: Background runs inline "
                                       "(covered by test_without_fork_the_function_runs_here)")


@needs_fork
def test_the_value_comes_from_a_child_process():
    parent = os.getpid()
    with Background(lambda: (os.getpid(), os.getppid(), b"x" * 300_000)) as job:
        pid, ppid, blob = job.result()
    assert pid != parent and ppid == parent          # computed in a child of this process
    assert blob == b"x" * 300_000                    # a value larger than a pipe buffer


@needs_fork
def test_a_failing_child_leaves_the_caller_to_raise_the_error():
    """The exception is raised by the caller's own run of the function (with
    its traceback), after the child reported failure."""
    calls = []

    def fn():
        calls.append(os.getpid())
        raise ValueError("bad parameter 'k'")
    with Background(fn) as job:
        with pytest.raises(ValueError, match="bad parameter 'k'"):
            job.result()
    assert calls == [os.getpid()]                    # the child's append is not seen here


@needs_fork
def test_an_unpicklable_value_is_computed_here():
    with Background(lambda: (lambda: 3)) as job:
        f = job.result()
    assert f() == 3


@needs_fork
def test_close_kills_a_child_that_still_runs():
    job = Background(lambda: time.sleep(60))
    proc = job._proc
    t0 = time.monotonic()
    job.close()
    assert time.monotonic() - t0 < 10 and not proc.is_alive()
    assert proc.exitcode == -signal.SIGKILL


@needs_fork
def test_the_child_ignores_sigint_and_has_the_default_sigterm():
    """The parent's handlers (the CLI's, which remove its temporary folders)
    must not run in the child."""
    seen = []
    old = signal.signal(signal.SIGTERM, lambda *a: seen.append("parent handler"))
    try:
        with Background(lambda: (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))) as job:
            sigint, sigterm = job.result()
    finally:
        signal.signal(signal.SIGTERM, old)
    assert sigint == signal.SIG_IGN and sigterm == signal.SIG_DFL and seen == []


def test_without_fork_the_function_runs_here(monkeypatch):
    monkeypatch.setattr(background, "available", lambda: False)
    with Background(os.getpid) as job:
        assert job._proc is None
        assert job.result() == os.getpid()


def _children(pid):
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            return [int(c) for c in f.read().split()]
    except OSError:
        return []


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


@needs_fork
@pytest.mark.skipif(not os.path.exists(f"/proc/self/task/{os.getpid()}/children"),
                    reason="needs Linux /proc/<pid>/task/<tid>/children (CONFIG_PROC_CHILDREN) to find the child")
def test_sigterm_during_a_report_leaves_no_child_and_no_report(tmp_path):
    """SIGTERM to ``report`` while its response child runs: exit 143, the
    child gone (killed by the parent or by PR_SET_PDEATHSIG), no index.html
    and no temporary file in the output folder."""
    import subprocess
    import sys
    from cli_support import ROOT
    out = tmp_path / "rep"
    proc = subprocess.Popen([sys.executable, "-m", "generator", "report", "hybrid_beam", "-o", str(out)],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline, kids = time.monotonic() + 60, []
    while time.monotonic() < deadline and proc.poll() is None and not kids:
        kids = _children(proc.pid)
        time.sleep(0.02)
    assert kids, "the report never started its response child"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert "Traceback" not in err
    t0 = time.monotonic()
    while any(_alive(k) for k in kids) and time.monotonic() - t0 < 10:
        time.sleep(0.05)
    assert not any(_alive(k) for k in kids)
    assert not out.exists() or not any(out.iterdir())
