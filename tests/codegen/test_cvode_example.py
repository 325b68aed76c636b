"""examples/cvode: a generated model integrated by SUNDIALS CVODE with the
generated dense Jacobian and, matrix-free, with jvp in SPGMR, equals
``Model.simulate`` (CasADi's CVODES).  Runs where SUNDIALS 6 is installed
(``.ci/run`` installs libsundials-dev); skipped only when its headers or
libraries are absent."""
import os
import shutil
import subprocess

import numpy as np
import pytest

import codegen_support as cs

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None or shutil.which("make") is None,
                                reason="needs gcc and make")
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXAMPLE = os.path.join(ROOT, "examples", "cvode")
#: gyrostat (dense Jacobian) and dp_sparse (compressed-column: linearize
#: gives the dense matrix) with initial perturbations
CASES = {"gyrostat": {"platform_w1": 0.05, "platform_w2": -0.02},
         "dp_sparse": {"link1_angle": 0.3, "link2_angle": -0.2}}
#: CVODE BDF at rtol 1e-11, atol 1e-13 against simulate's CVODES Adams at
#: 1e-11 / 1e-12: both within ~1e-9 of the solution over 20 s.
TOL = 1e-7


def _sundials_present(tmp_path):
    src = tmp_path / "s.c"
    src.write_text("#include <cvode/cvode.h>\n#include <nvector/nvector_serial.h>\n"
                   "int main(void) { SUNContext c; return SUNContext_Create(0, &c); }\n")
    r = subprocess.run(["gcc", str(src), "-o", str(tmp_path / "s"), "-lsundials_cvode",
                        "-lsundials_nvecserial"], capture_output=True, text=True)
    return r.returncode == 0


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    if not _sundials_present(tmp_path_factory.mktemp("sundials")):
        pytest.skip("SUNDIALS 6 (libsundials-dev) is not installed")
    cs.setup(tmp_path_factory, list(CASES))
    out = {}
    build = tmp_path_factory.mktemp("cvode_build")
    for v in CASES:
        shutil.copy(os.path.join(EXAMPLE, "cvode_flexgen.c"), build)
        shutil.copy(os.path.join(EXAMPLE, "Makefile"), build)
        r = subprocess.run(["make", "-s", "-C", str(build), f"MODEL_DIR={cs.variant_dir(v)}",
                            f"CFLAGS={cs.STRICT} -O2", f"MODEL_CFLAGS={cs.STRICT} -O1"],
                           capture_output=True, text=True)
        assert r.returncode == 0 and r.stderr.strip() == "", r.stdout + r.stderr
        out[v] = str(build / "build" / f"cvode_{v}")
    return out


@pytest.mark.parametrize("solver", ["dense", "krylov"])
@pytest.mark.parametrize("variant", list(CASES))
def test_cvode_example_matches_simulate(built, variant, solver):
    m = cs.model_of(variant)
    init = CASES[variant]
    args = [built[variant], f"jac={solver}", "t_end=20", "dt=2", "rtol=1e-11", "atol=1e-13"]
    r = subprocess.run(args + [f"{k}={v!r}" for k, v in init.items()], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert lines[0].split(",") == ["t"] + m.state_names
    got = np.array([[float(c) for c in ln.split(",")] for ln in lines[1:]])
    tr = m.simulate(20.0, 2.0, init=init)
    assert np.allclose(got[:, 0], tr.t)
    err = np.max(np.abs(got[:, 1:] - tr.x) / (1 + np.abs(tr.x)))
    assert err <= TOL, err
    assert np.max(np.abs(tr.x - tr.x[0])) > 1e-3          # something moved


def test_cvode_example_rejects_bad_arguments(built):
    exe = built["gyrostat"]
    for bad in (["jac=lu"], ["no_such=1"], ["I1=-5"], ["dt=0"]):
        r = subprocess.run([exe] + bad, capture_output=True, text=True)
        assert r.returncode == 2 and r.stderr.startswith("cvode_flexgen:"), (bad, r.stderr)
