"""Issue 15: generation owns its files, output files get the modes a plain
``open()`` would give, and signals leave nothing temporary behind.

References: byte snapshots of a folder before and after; the modes
``0o666 & ~umask`` (``0o777 & ~umask`` for folders) that ``open()`` and
``mkdir()`` give under the umask of the run (set in the child process), and
the mode of the file a run replaces; a real SIGTERM / SIGINT sent to the
CLI process at several moments of a run.
"""
import json
import os
import signal
import stat
import subprocess
import sys
import time

import pytest

from generator.app import export
from generator.core import fileio

from cli_support import ROOT, assert_bad_input, run, run_subprocess, snapshot


def mode(path):
    return stat.S_IMODE(os.stat(path).st_mode)


# ----- generation owns its files -----------------------------------------------------------------

def test_generation_keeps_the_users_files_and_names_them(tmp_path):
    """The issue's data loss: generate into a folder holding
    DIR/rigid_body/my_notes.txt deleted it.  Now the file (and a user's
    build folder) are carried into the new generation byte for byte, the
    command names them, and the JSON lists exactly the files generation wrote."""
    out = tmp_path / "out"
    assert run("--quiet", "generate", "rigid_body", "-o", out)[0] == 0
    d = out / "rigid_body"
    listed = json.loads((d / "rigid_body.json").read_text())["files"]
    assert sorted(listed) == sorted(os.listdir(d)) and "rigid_body.json" in listed
    (d / "my_notes.txt").write_text("my notes\n")
    (d / "build").mkdir()
    (d / "build" / "demo.o").write_bytes(b"\x7fELF")
    status, stdout, err, _ = run("generate", "rigid_body", "-o", out)
    assert status == 0, err
    assert "note: kept in" in err and "build, my_notes.txt" in err and f"wrote {d}" in stdout
    assert (d / "my_notes.txt").read_text() == "my notes\n" and (d / "build" / "demo.o").read_bytes() == b"\x7fELF"
    assert sorted(json.loads((d / "rigid_body.json").read_text())["files"]) == sorted(listed)
    assert sorted(os.listdir(out)) == ["rigid_body"]                      # no .tmp-/.old- left


def test_a_folder_without_a_list_keeps_every_name_generation_does_not_write(tmp_path):
    out = tmp_path / "out"
    export.generate([("rigid_body", {}, None)], str(out))
    d = out / "rigid_body"
    meta = json.loads((d / "rigid_body.json").read_text())
    del meta["files"]                                                    # a folder of an older flexgen
    (d / "rigid_body.json").write_text(json.dumps(meta))
    (d / "rigid_body_casadi_old.c").write_text("/* an older unit */\n")
    (d / "notes.md").write_text("notes\n")
    kept = {}
    export.generate([("rigid_body", {}, None)], str(out), kept=kept)
    assert kept == {str(d): ["notes.md", "rigid_body_casadi_old.c"]}
    assert "files" in json.loads((d / "rigid_body.json").read_text())       # the list is back
    assert (d / "notes.md").read_text() == "notes\n"


def test_a_foreign_file_with_a_generated_name_stops_generation(tmp_path):
    """A file the old list does not claim but the new generation would
    write: exit 2 naming it, the old folder untouched."""
    out = tmp_path / "out"
    export.generate([("rigid_body", {}, None)], str(out))
    d = out / "rigid_body"
    meta = json.loads((d / "rigid_body.json").read_text())
    meta["files"].remove("demo.c")                                      # demo.c is now the user's
    (d / "rigid_body.json").write_text(json.dumps(meta))
    (d / "demo.c").write_text("/* my own demo */\n")
    before = snapshot(d)
    status, stdout, err, _ = run("generate", "rigid_body", "-o", out)
    assert_bad_input(status, stdout, err, "demo.c", "not written by flexgen")
    assert snapshot(d) == before and sorted(os.listdir(out)) == ["rigid_body"]


# ----- modes ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_simulate_output_gets_the_umask_mode(tmp_path, umask):
    """The issue: -o FILE was 0600 under umask 022.  A new file now gets
    0o666 & ~umask, like open(); a replaced file keeps its own mode."""
    path = tmp_path / "x.csv"
    args = ("simulate", "rigid_body", "--t-end", "1", "--dt", "0.5", "--csv", "-o", path)
    status, _, err = run_subprocess(*args, umask=umask)
    assert status == 0, err
    assert mode(path) == 0o666 & ~umask
    os.chmod(path, 0o640)
    assert run_subprocess(*args, umask=umask)[0] == 0
    assert mode(path) == 0o640 and path.read_text().startswith("t,")


def test_fileio_modes_and_a_directory_target(tmp_path):
    old = os.umask(0o027)
    try:
        p = tmp_path / "a.txt"
        fileio.write_text(str(p), "x")
        assert mode(p) == 0o640
        os.chmod(p, 0o604)
        fileio.write_bytes(str(p), b"y")
        assert mode(p) == 0o604 and p.read_bytes() == b"y"
        with pytest.raises(fileio.OutputError, match="is a directory"):
            fileio.write_text(str(tmp_path), "x")
        assert sorted(os.listdir(tmp_path)) == ["a.txt"]
    finally:
        os.umask(old)


def test_generated_folder_and_files_get_the_umask_modes(tmp_path):
    out = tmp_path / "out"
    status, _, err = run_subprocess("--quiet", "generate", "rigid_body", "-o", out, umask=0o022)
    assert status == 0, err
    d = out / "rigid_body"
    assert mode(d) == 0o755 and {mode(d / f) for f in os.listdir(d)} == {0o644}
    os.chmod(d, 0o750)
    assert run_subprocess("--quiet", "generate", "rigid_body", "-o", out, umask=0o022)[0] == 0
    assert mode(d) == 0o750                                  # the replaced folder's mode is kept


# ----- signals: nothing temporary is left -------------------------------------------------------------

def _start(out):
    return subprocess.Popen([sys.executable, "-m", "generator", "generate", "spinning_beam", "--option",
                             "modes=6", "-o", str(out)], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _wait_for_tmp(proc, out, timeout=60):
    deadline = time.time() + timeout
    while time.time() < deadline and not any(n.startswith(".tmp-") for n in os.listdir(out)):
        assert proc.poll() is None, "generation ended before its temporary folder was seen"
        time.sleep(0.002)


@pytest.mark.parametrize("sig,code,word", [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")])
def test_signal_inside_the_temporary_folder(tmp_path, sig, code, word):
    """The issue: SIGTERM during generate left .tmp-<variant>-* folders."""
    out = tmp_path / "out"
    target = out / "spinning_beam_modes6"
    target.mkdir(parents=True)
    (target / "previous.txt").write_text("the previous generation\n")
    proc = _start(out)
    _wait_for_tmp(proc, out)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert err.strip().splitlines()[-1] == word and "Traceback" not in err
    assert sorted(os.listdir(out)) == ["spinning_beam_modes6"]
    assert snapshot(target) == {"previous.txt": b"the previous generation\n"}


@pytest.mark.slow
@pytest.mark.parametrize("delay", [0.3, 1.0, 2.0, 3.0, 4.5])
def test_sigterm_at_any_moment_leaves_old_or_new(tmp_path, delay):
    """SIGTERM at several moments of a run (during start-up, before, during
    and after the temporary folder): the folder is the previous one or a complete new
    generation (its JSON lists exactly its files), never half, and nothing
    temporary remains."""
    out = tmp_path / "out"
    export.generate([("rigid_body", {}, "rigid_body")], str(out))
    before = snapshot(out / "rigid_body")
    proc = subprocess.Popen([sys.executable, "-m", "generator", "--quiet", "generate", "rigid_body", "--jacobian",
                             "sparse", "-o", str(out)], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    # -15: killed by the default action while Python was still importing (nothing created yet)
    assert proc.returncode in (0, 143, -signal.SIGTERM), err
    assert sorted(os.listdir(out)) == ["rigid_body"]
    now = snapshot(out / "rigid_body")
    if now != before:                                        # the new generation, complete
        listed = json.loads(now["rigid_body.json"])["files"]
        assert sorted(listed) == sorted(now) and now["rigid_body.json"] != before["rigid_body.json"]
