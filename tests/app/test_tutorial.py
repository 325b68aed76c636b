"""docs/tutorial.md runs as written.

The tutorial's first ```python block is the model file: it must be
docs/tutorial/my_vehicle.py verbatim, and is saved as ``my_vehicle.py`` in a
temporary working folder, as the reader is told to.  Every later ```python
block is then executed in order in one namespace with that folder as the
working directory, and every ```console / ```sh line starting with
``python -m generator`` is run there as a command (exit status 0 required),
interleaved in document order.  The blocks carry their own asserts on real
numbers (the cantilever frequencies against the closed form, the stability
verdicts, the controller's settling, angular-momentum conservation, the C
right-hand side against Python's, the FMU's wheel momentum against T t), so
this test fails when any of them does.  45 s to 2 min (the C and FMU builds).
"""
import os
import re
import shlex
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TUTORIAL = os.path.join(ROOT, "docs", "tutorial.md")
MODEL_FILE = os.path.join(ROOT, "docs", "tutorial", "my_vehicle.py")
FENCE = re.compile(r"^```(\w+)[ \t]*\n(.*?)^```[ \t]*$", re.S | re.M)
COMMAND = "python -m generator"


def blocks():
    """``[(kind, text)]``: the tutorial's python blocks and generator command lines, in order."""
    with open(TUTORIAL, encoding="utf-8") as fh:
        text = fh.read()
    out = []
    for lang, body in FENCE.findall(text):
        if lang == "python":
            out.append(("python", body))
        elif lang in ("console", "sh") and body.lstrip().startswith(COMMAND):
            out.extend(("command", line.strip()) for line in body.splitlines() if line.strip().startswith(COMMAND))
    return out


def test_blocks_are_found():
    kinds = [k for k, _ in blocks()]
    assert kinds[0] == "python" and kinds.count("python") >= 6 and kinds.count("command") >= 4


def test_model_listing_is_the_file():
    with open(MODEL_FILE, encoding="utf-8") as fh:
        assert blocks()[0][1] == fh.read()


def _run_command(line, cwd):
    argv = [sys.executable] + shlex.split(line)[1:]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([ROOT] + [p for p in [os.environ.get("PYTHONPATH")] if p]),
               MPLBACKEND="Agg")
    r = subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, f"{line!r} exited with {r.returncode}:\n{r.stderr}"
    assert r.stdout.strip(), f"{line!r} printed nothing"


@pytest.mark.slow
def test_tutorial_runs(tmp_path, monkeypatch):
    todo = blocks()
    kind, listing = todo[0]
    (tmp_path / "my_vehicle.py").write_text(listing, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": "__tutorial__"}
    for k, (kind, text) in enumerate(todo[1:], start=1):
        if kind == "command":
            _run_command(text, tmp_path)
        else:
            code = compile(text, f"{TUTORIAL} (block {k})", "exec")
            exec(code, namespace)
    assert (tmp_path / "tutorial_deployment.png").stat().st_size > 10000
    assert (tmp_path / "build" / "my_vehicle" / "my_vehicle.h").exists()
    assert (tmp_path / "my_vehicle.fmu").exists()
