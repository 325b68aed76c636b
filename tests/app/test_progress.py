"""Progress output (generator.app.progress): staged lines and a bar on a
terminal, silent when stderr is not a TTY or with --quiet, never on stdout.

Reference: the CLI is run with stderr on a real pseudo-terminal (pty), on a
pipe, and with --quiet; the expected lines are the documented format."""
import io
import json
import os
import pty
import subprocess
import sys

import pytest

from generator.app import progress

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run(args, tty=True):
    """(status, stdout, stderr) of the CLI; stderr on a pty when ``tty``."""
    cmd = [sys.executable, "-m", "generator", *args]
    if not tty:
        r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        return r.returncode, r.stdout, r.stderr
    master, slave = pty.openpty()
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=slave)
    os.close(slave)
    out = proc.stdout.read().decode()
    proc.wait()
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    return proc.returncode, out, b"".join(chunks).decode().replace("\r\n", "\n")


def test_staged_lines_on_a_terminal_and_clean_stdout():
    status, out, err = run(["linearize", "spinning_beam", "--option", "modes=3", "--json"])
    assert status == 0, err
    assert json.loads(out)["model"] == "spinning_beam"          # stdout is pure JSON
    assert "flexgen: deriving the equations of spinning_beam ... done (" in err


def test_generate_shows_each_variant_and_step(tmp_path):
    status, _, err = run(["generate", "rigid_body", "double_pendulum", "-o", str(tmp_path)])
    assert status == 0, err
    for k, v in ((1, "rigid_body"), (2, "double_pendulum")):
        assert f"flexgen: [{k}/2] {v}: deriving the equations ... done (" in err
        assert f"flexgen: [{k}/2] {v}: generating C ... done (" in err


@pytest.mark.parametrize("args,tty", [(["--quiet", "linearize", "rigid_body", "--json"], True),
                                      (["linearize", "rigid_body", "--json"], False)])
def test_silent_with_quiet_or_without_a_terminal(args, tty):
    status, out, err = run(args, tty=tty)
    assert status == 0 and json.loads(out)["model"] == "rigid_body"
    assert err == ""


class FakeTTY(io.StringIO):
    def isatty(self):
        return True


@pytest.fixture
def tty(monkeypatch):
    s = FakeTTY()
    monkeypatch.setattr(progress, "_stream", lambda: s)
    progress.configure(quiet=False)
    yield s
    progress.configure(quiet=False)


def test_bar_redraws_one_line(tty):
    assert list(progress.bar(range(3), "sweep", describe=lambda k: f"point {k}")) == [0, 1, 2]
    text = tty.getvalue()
    assert text.count("\r") == 4 and text.endswith("\n") and text.count("\n") == 1
    assert "flexgen: sweep [" + "." * progress.BAR_WIDTH + "] 0/3 point 0" in text
    assert "] 3/3 (" in text


def test_stage_reports_failure_and_reraises(tty):
    with pytest.raises(ZeroDivisionError):
        with progress.stage("dividing"):
            1 / 0
    assert tty.getvalue().startswith("flexgen: dividing ... failed (")
    with progress.stage("outer"):
        with progress.stage("inner"):
            pass
    lines = tty.getvalue().splitlines()
    assert lines[-3] == "flexgen: outer ..." and lines[-2].startswith("flexgen: inner ... done (")
    assert lines[-1].startswith("flexgen: outer done (")


def test_quiet_and_pipes_print_nothing(tty, monkeypatch):
    progress.configure(quiet=True)
    with progress.stage("quiet"):
        list(progress.bar([1, 2], "bar"))
    progress.note("note")
    assert tty.getvalue() == ""
    progress.configure(quiet=False)
    pipe = io.StringIO()
    monkeypatch.setattr(progress, "_stream", lambda: pipe)
    with progress.stage("piped"):
        pass
    assert pipe.getvalue() == ""


def test_meter_redraws_a_fraction(tty):
    with progress.meter("integrating") as update:
        for k in range(3):
            update(k / 2, f"t = {k}")
    text = tty.getvalue()
    assert "flexgen: integrating [" + "#" * (progress.BAR_WIDTH // 2) + "." * (progress.BAR_WIDTH // 2) + "] t = 1" \
        in text
    assert text.endswith("s)\n") and text.count("\n") == 1


def test_integration_progress_on_a_terminal():
    """simulate over many samples (integrated in chunks) redraws a bar on a terminal; stdout stays the CSV."""
    status, out, err = run(["simulate", "rigid_body", "--t-end", "2000", "--dt", "0.05", "--csv",
                            "--init", "body_w1=0.01"])
    assert status == 0 and out.startswith("t,body_th1")
    assert "flexgen: integrating rigid_body to t = 2000 [" in err and "] t = 2000" in err
