"""Running the command line for tests: in this process (fast, for many
calls) or as a subprocess (the real ``python -m generator``), and the checks
every bad input must pass: exit status 2, one line on stderr starting with
``error:``, nothing on stdout, no traceback and no CasADi text."""
import contextlib
import io
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
#: Text that must never reach the user (tracebacks, CasADi internals).
FORBIDDEN = ("Traceback", "casadi", "CasADi", "Error in Function", "SX", "MX")


def snapshot(d):
    """File name (relative to ``d``) -> bytes of every file below ``d``."""
    out = {}
    for base, _, files in os.walk(d):
        for f in files:
            p = os.path.join(base, f)
            with open(p, "rb") as fh:
                out[os.path.relpath(p, d)] = fh.read()
    return out


def run(*argv):
    """``generator.app.cli.main(argv)`` in this process, with stdout and
    stderr captured at the Python and at the file-descriptor level (C code
    writes there).  Returns ``(status, stdout, stderr, seconds)``."""
    from generator.app import cli
    out, err = io.StringIO(), io.StringIO()
    with tempfile.TemporaryFile("w+") as f1, tempfile.TemporaryFile("w+") as f2:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = os.dup(1), os.dup(2)
        os.dup2(f1.fileno(), 1)
        os.dup2(f2.fileno(), 2)
        t0 = time.monotonic()
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                status = cli.main([str(a) for a in argv])
        finally:
            elapsed = time.monotonic() - t0
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
        f1.seek(0)
        f2.seek(0)
        return status, out.getvalue() + f1.read(), err.getvalue() + f2.read(), elapsed


def run_subprocess(*argv, env=None, umask=None, timeout=300):
    """The real ``python -m generator``; returns ``(status, stdout, stderr)``."""
    pre = (lambda: os.umask(umask)) if umask is not None else None
    r = subprocess.run([sys.executable, "-m", "generator", *map(str, argv)], cwd=ROOT, capture_output=True,
                       text=True, env=env, preexec_fn=pre, timeout=timeout)
    return r.returncode, r.stdout, r.stderr


def assert_clean(status, out, err):
    """Exit 0 or 2, and no traceback or CasADi text anywhere."""
    assert status in (0, 2), (status, err[-2000:])
    for word in FORBIDDEN:
        assert word not in out and word not in err, (word, err[-2000:], out[:2000])


def assert_bad_input(status, out, err, *needles):
    """A clean rejection: exit 2, one line ``error: ...`` naming the needles, empty stdout."""
    assert_clean(status, out, err)
    assert status == 2, (status, out[:500], err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert out == "", out[:500]
    for n in needles:
        assert n in err, (n, err)


def strict_json(text):
    """Parse ``text`` as strict JSON (NaN and Infinity are refused)."""
    def refuse(token):
        raise ValueError(f"non-standard JSON token {token}")
    return json.loads(text, parse_constant=refuse)
