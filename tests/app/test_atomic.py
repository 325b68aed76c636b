"""Generation is atomic per variant (issue 9): everything is written to a
temporary directory beside ``<out>/<variant>/`` and swapped in only when
complete, so an error or a Ctrl-C at any point leaves the previous output
byte for byte as it was, and nothing half-written or temporary behind.

Reference: a snapshot (file names and bytes) of the output before the
failed run; the failures are injected at each stage (derivation, the
middle of writing the files, between the two renames of the swap) and, for
Ctrl-C, sent as a real SIGINT to the CLI process.
"""
import builtins
import os
import signal
import subprocess
import sys
import time

import pytest

from generator.app import export
from generator.core import fileio
from generator.codegen import emit

from cli_support import snapshot

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
OLD = [("rigid_body", {}, "rigid_body")]
NEW = [("rigid_body", {"attitude": "quaternion"}, "rigid_body")]   # same folder, other content


@pytest.fixture
def previous(tmp_path):
    """An output folder holding a complete previous generation of rigid_body."""
    out = tmp_path / "generated"
    export.generate(OLD, str(out))
    snap = snapshot(out)
    assert "rigid_body/rigid_body.c" in snap and len(snap) >= 6
    return out, snap


def test_positive_control_a_complete_run_replaces_the_folder(previous):
    out, snap = previous
    export.generate(NEW, str(out))
    new = snapshot(out)
    assert new.keys() == snap.keys() and new != snap
    assert b"rigid_body_q0" in new["rigid_body/rigid_body.h"] or b"body_q0" in new["rigid_body/rigid_body.json"]
    assert sorted(os.listdir(out)) == ["rigid_body"]


class Injected(Exception):
    pass


@pytest.mark.parametrize("exc", [Injected, KeyboardInterrupt])
def test_failure_in_the_middle_of_writing(previous, monkeypatch, exc):
    """The third file is opened, half written, then the run fails."""
    out, snap = previous
    calls = {"n": 0}
    real_open = builtins.open

    def failing_open(path, mode="r", *a, **kw):
        fh = real_open(path, mode, *a, **kw)
        if "w" in mode:
            calls["n"] += 1
            if calls["n"] == 3:
                fh.write("/* half")
                fh.close()
                raise exc("injected in the middle of writing")
        return fh
    monkeypatch.setattr(export, "open", failing_open, raising=False)
    with pytest.raises(exc):
        export.generate(NEW, str(out))
    assert calls["n"] == 3
    assert snapshot(out) == snap
    assert sorted(os.listdir(out)) == ["rigid_body"]        # no .tmp-* / .old-* left


@pytest.mark.parametrize("exc", [Injected, KeyboardInterrupt])
def test_failure_during_derivation(previous, monkeypatch, exc):
    out, snap = previous

    def failing_build(*a, **kw):
        raise exc("injected during code generation")
    monkeypatch.setattr(emit, "build", failing_build)
    with pytest.raises(exc):
        export.generate(NEW, str(out))
    assert snapshot(out) == snap and sorted(os.listdir(out)) == ["rigid_body"]


def test_interrupt_between_the_two_renames(previous, monkeypatch):
    """Ctrl-C after the old folder was moved aside but before the new one
    took its place: the old one is moved back."""
    out, snap = previous
    real_rename = os.rename
    seen = []

    def rename(src, dst):
        seen.append((os.path.basename(src), os.path.basename(dst)))
        if os.path.basename(src).startswith(".tmp-"):
            raise KeyboardInterrupt
        return real_rename(src, dst)
    monkeypatch.setattr(fileio.os, "rename", rename)
    with pytest.raises(KeyboardInterrupt):
        export.generate(NEW, str(out))
    assert seen[0][0] == "rigid_body" and seen[0][1].startswith(".old-rigid_body-")
    assert snapshot(out) == snap and sorted(os.listdir(out)) == ["rigid_body"]


def test_atomic_per_variant(tmp_path, monkeypatch):
    """Two variants, the second fails: the first is complete and new, the
    second keeps its previous output."""
    out = tmp_path / "generated"
    export.generate([("rigid_body", {}, "a"), ("rigid_body", {}, "b")], str(out))
    before = snapshot(out)
    real_build = emit.build

    def build(model, variant, *a, **kw):
        if variant == "b":
            raise Injected("second variant fails")
        return real_build(model, variant, *a, **kw)
    monkeypatch.setattr(emit, "build", build)
    jobs = [("rigid_body", {"attitude": "quaternion"}, "a"), ("rigid_body", {"attitude": "quaternion"}, "b")]
    with pytest.raises(Injected):
        export.generate(jobs, str(out))
    after = snapshot(out)
    assert {k: v for k, v in after.items() if k.startswith("b/")} == \
        {k: v for k, v in before.items() if k.startswith("b/")}
    assert after["a/a.json"] != before["a/a.json"]
    assert sorted(os.listdir(out)) == ["a", "b"]


def test_real_ctrl_c_of_the_cli(tmp_path):
    """SIGINT while ``python -m generator generate`` is working inside its
    temporary folder: exit status 130, 'interrupted' on stderr, the previous
    folder untouched, no temporary folder left."""
    out = tmp_path / "generated"
    target = out / "spinning_beam_modes6"
    target.mkdir(parents=True)
    (target / "previous.txt").write_text("the previous generation\n")
    proc = subprocess.Popen([sys.executable, "-m", "generator", "generate", "spinning_beam", "--option",
                             "modes=6", "-o", str(out)], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline and not any(n.startswith(".tmp-") for n in os.listdir(out)):
        assert proc.poll() is None, "generation ended before its temporary folder was seen"
        time.sleep(0.002)
    assert any(n.startswith(".tmp-spinning_beam_modes6-") for n in os.listdir(out))
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "interrupted" and "Traceback" not in err
    assert sorted(os.listdir(out)) == ["spinning_beam_modes6"]
    assert snapshot(target) == {"previous.txt": b"the previous generation\n"}


def test_write_text_is_atomic(tmp_path, monkeypatch):
    """A single output file (simulate -o, report pages): a failure while
    writing leaves the previous file and no temporary file."""
    path = tmp_path / "out.csv"
    fileio.write_text(str(path), "old\n")

    real_fdopen = os.fdopen

    def fdopen(fd, *a, **kw):
        fh = real_fdopen(fd, *a, **kw)
        real_write = fh.write

        def write(text):
            real_write(text[: len(text) // 2])
            raise KeyboardInterrupt
        fh.write = write
        return fh
    monkeypatch.setattr(fileio.os, "fdopen", fdopen)
    with pytest.raises(KeyboardInterrupt):
        fileio.write_text(str(path), "new contents\n")
    assert path.read_text() == "old\n" and os.listdir(tmp_path) == ["out.csv"]


def test_temporary_folders_are_git_ignored(tmp_path, monkeypatch):
    """The names atomic_directory actually uses beside generated/<variant>/
    (captured from a real run) are ignored by the repository's .gitignore."""
    names = []
    real_rename = os.rename

    def rename(src, dst):
        names.extend([os.path.basename(src), os.path.basename(dst)])
        return real_rename(src, dst)
    monkeypatch.setattr(fileio.os, "rename", rename)
    target = tmp_path / "generated" / "some_variant"
    for _ in range(2):                           # the second run also moves the old folder aside
        with fileio.atomic_directory(str(target)) as tmp:
            names.append(os.path.basename(tmp))
            (tmp_path / "x").write_text("")
    temp = sorted({n for n in names if n.startswith((".tmp-", ".old-"))})
    assert any(n.startswith(".tmp-") for n in temp) and any(n.startswith(".old-") for n in temp)
    for n in temp:
        r = subprocess.run(["git", "check-ignore", "-q", f"generated/{n}"], cwd=ROOT)
        assert r.returncode == 0, f"generated/{n} is not git-ignored"
    r = subprocess.run(["git", "check-ignore", "-q", "generated/some_variant"], cwd=ROOT)
    assert r.returncode == 1                      # the real output is not ignored


def test_swallowed_interrupt_still_stops_before_the_swap(previous, monkeypatch):
    """CasADi polls signals inside long calls and can swallow the
    KeyboardInterrupt of the CLI's SIGINT handler; the handler's flag still
    stops the run before the new folder replaces the old one."""
    out, snap = previous
    monkeypatch.setitem(fileio._INTERRUPT, "seen", False)
    real_build = emit.build

    def build(*a, **kw):
        try:
            fileio.note_interrupt()             # what the handler does on Ctrl-C ...
        except KeyboardInterrupt:
            pass                                # ... and what a C++ layer may do with it
        return real_build(*a, **kw)
    monkeypatch.setattr(emit, "build", build)
    with pytest.raises(KeyboardInterrupt):
        export.generate(NEW, str(out))
    assert snapshot(out) == snap and sorted(os.listdir(out)) == ["rigid_body"]
