"""Modules imported on first use (core/lazy.py): ``import generator`` (and the
CLI) no longer pays for scipy (0.4 s with scipy.sparse and its linalg, and
scipy.optimize another 0.4 s), which only finite-element bodies and a few
analyses use.  Checked in a fresh interpreter, since this test process has
long imported scipy."""
import subprocess
import sys

from generator.core import lazy


def test_importing_the_package_and_cli_imports_no_scipy():
    code = ("import sys, generator, generator.app.cli, generator.app.report\n"
            "bad = sorted(m for m in sys.modules if m == 'scipy' or m.startswith('scipy.'))\n"
            "print(bad[:5]); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr


def test_a_lazy_module_imports_on_first_attribute_access():
    m = lazy.module("json.decoder")
    assert "not yet" not in repr(m) and "json.decoder" in repr(m)
    assert m.JSONDecodeError.__name__ == "JSONDecodeError"
    assert m.JSONDecodeError is sys.modules["json.decoder"].JSONDecodeError


def test_fe_modules_reach_scipy_through_the_stand_in():
    """The FE data path works through the stand-ins: a csr_matrix built by
    fe_data's ``sps`` is scipy's."""
    import scipy.sparse
    from generator.components import fe_data
    assert isinstance(fe_data.sps.csr_matrix((2, 2)), scipy.sparse.csr_matrix)
