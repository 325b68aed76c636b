"""Generated C on bad input (documented status, no crash, no NaN as success),
determinism of the generator, codegen.load, and CLI / error paths."""
import ctypes
import filecmp
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import codegen_support as cs
import generator
from generator import codegen
from generator.app import export
from generator.codegen.build import c_headers, c_sources
from generator.core.status import BAD_PARAM, MASS_NOT_PD, NONFINITE, OK
from generator.core.errors import (CompilerNotFoundError, DomainError, NonFiniteError,
    SingularMassMatrixError, UnsupportedModelError)

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None or shutil.which("make") is None,
                                reason="needs gcc and make")
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


#: The variants these tests load (each generated and built once per session).
USED = ["rigid_body", "gyrostat", "double_pendulum", "cart_pendulum", "dp_sparse"]


@pytest.fixture(scope="session")
def root(tmp_path_factory):
    return cs.setup(tmp_path_factory, USED)


def _all_statuses(lib, t, x, u, p):
    """Status of every evaluation function at one point (check=False)."""
    z = np.zeros
    return {
        "rhs": lib.rhs(t, x, u, p, check=False),
        "jac": lib.jac(t, x, u, p, check=False),
        "jvp": lib.jvp(t, x, u, p, z(lib.nx), z(lib.nu), z(lib.np), check=False),
        "vjp": lib.vjp(t, x, u, p, np.ones(lib.nx), check=False),
        "linearize": lib.linearize(t, x, u, p, check=False),
        "mass_matrix": lib.mass_matrix(t, x, p, check=False),
    }


def _no_nan_as_success(results):
    for name, (st, vals) in results.items():
        arrs = vals if isinstance(vals, tuple) else (vals,)
        if st == OK:
            assert all(np.all(np.isfinite(a)) for a in arrs), name


@pytest.mark.parametrize("variant,param", [("rigid_body", "I1"), ("gyrostat", "Is"),
                                           ("double_pendulum", "m1"), ("cart_pendulum", "m")])
def test_negative_inertia_gives_mass_not_pd(root, variant, param):
    lib = cs.library(variant)
    x, u, p = cs.random_point(lib, 0)
    p[lib.param_index(param)] *= -1.0
    res = _all_statuses(lib, 0.0, x, u, p)
    assert {k: st for k, (st, _) in res.items()} == {k: MASS_NOT_PD for k in res}
    _no_nan_as_success(res)
    with pytest.raises(SingularMassMatrixError) as e:
        lib.rhs(0.0, x, u, p)
    assert e.value.status == MASS_NOT_PD
    assert lib.check_params(p, check=False) == (BAD_PARAM, lib.param_index(param))
    st, _ = lib.operating_point(p, check=False)
    assert st == BAD_PARAM


def test_singular_constraint_gives_mass_not_pd(root):
    """At the pivot the rod direction is undefined: A = 0, S = A M^-1 A^T = 0."""
    lib = cs.library("cart_pendulum")
    st, xdot = lib.rhs(0.0, np.zeros(4), [0.0], lib.default_params(), check=False)
    assert st == MASS_NOT_PD


@pytest.mark.parametrize("variant", ["rigid_body", "gyrostat", "double_pendulum", "dp_sparse"])
def test_nan_state_gives_nonfinite(root, variant):
    lib = cs.library(variant)
    x, u, p = cs.random_point(lib, 1)
    for k in (0, lib.nx - 1):     # also a cyclic coordinate that xdot does not depend on
        xb = x.copy()
        xb[k] = np.nan
        res = _all_statuses(lib, 0.0, xb, u, p)
        assert all(st == NONFINITE for st, _ in res.values()), res
        for st, _ in (lib.energy(0.0, xb, p, check=False), lib.momentum(0.0, xb, p, check=False),
                      lib.forcing(0.0, xb, u, p, check=False),
                      lib.outputs(0.0, xb, u, p, check=False)):
            assert st == NONFINITE
    with pytest.raises(NonFiniteError):
        lib.rhs(np.inf, x, u, p)
    if lib.nu:
        assert lib.rhs(0.0, x, np.full(lib.nu, np.inf), p, check=False)[0] == NONFINITE
    pb = p.copy()
    pb[-1] = np.nan
    assert lib.rhs(0.0, x, u, pb, check=False)[0] == NONFINITE


def test_overflow_is_not_returned_as_success(root):
    lib = cs.library("double_pendulum")
    x = np.array([0.3, -0.2, 1e200, 1e200])
    res = _all_statuses(lib, 0.0, x, [0.0], lib.default_params())
    _no_nan_as_success(res)
    assert res["rhs"][0] == NONFINITE


def test_invalid_parameters(root):
    lib = cs.library("rigid_body")
    p = lib.default_params()
    assert lib.check_params(p, check=False) == (OK, -1) and lib.check_params(p) == -1
    for name, val in (("I2", 0.0), ("I3", -1.0), ("Omega", np.nan), ("I1", np.inf)):
        q = p.copy()
        q[lib.param_index(name)] = val
        assert lib.check_params(q, check=False) == (BAD_PARAM, lib.param_index(name))
        assert lib.operating_point(q, check=False)[0] == BAD_PARAM
    q = p.copy()
    q[lib.param_index("I3")] = 500.0          # I1 + I2 >= I3 violated: first parameter used is I1
    assert lib.check_params(q, check=False) == (BAD_PARAM, lib.param_index("I1"))
    with pytest.raises(DomainError, match="'I1'"):
        lib.check_params(q)
    with pytest.raises(DomainError):
        lib.operating_point(q)
    dp = cs.library("double_pendulum")
    q = dp.default_params()
    q[dp.param_index("c")] = -0.1             # domain >= 0
    assert dp.check_params(q, check=False) == (BAD_PARAM, dp.param_index("c"))
    q[dp.param_index("c")] = 0.0              # the boundary is valid
    assert dp.check_params(q, check=False) == (OK, -1)


def test_plain_forms_and_null_outputs(root):
    """The stack-buffer forms give the _w results; NULL outputs are skipped."""
    lib = cs.library("gyrostat")
    v = lib.variant
    D, P = ctypes.c_double, ctypes.c_void_p
    rhs = getattr(lib.lib, f"{v}_rhs")
    rhs.argtypes, rhs.restype = [D, P, P, P, P], ctypes.c_int
    x, u, p = cs.random_point(lib, 4)
    out = np.empty(lib.nx)
    assert rhs(0.1, x.ctypes.data, u.ctypes.data, p.ctypes.data, out.ctypes.data) == OK
    assert np.array_equal(out, lib.rhs(0.1, x, u, p))
    assert rhs(0.1, x.ctypes.data, u.ctypes.data, p.ctypes.data, None) == OK
    jac = getattr(lib.lib, f"{v}_jac")
    jac.argtypes, jac.restype = [D] + [P] * 6, ctypes.c_int
    J = np.empty(lib.nx * lib.nx)
    assert jac(0.1, x.ctypes.data, u.ctypes.data, p.ctypes.data, J.ctypes.data, None, None) == OK
    assert np.array_equal(J.reshape(lib.nx, lib.nx, order="F"), lib.jac(0.1, x, u, p)[0])


# ----- determinism ------------------------------------------------------------------

def test_generation_is_byte_identical(tmp_path):
    """Two generations in fresh interpreters with different hash seeds give
    the same bytes (no timestamps, paths or set order)."""
    outs = []
    for seed in ("1", "12345"):
        out = tmp_path / f"gen{seed}"
        env = dict(os.environ, PYTHONHASHSEED=seed)
        subprocess.run([sys.executable, "-m", "generator", "--quiet", "generate", "gyrostat",
                        "double_pendulum", "rigid_body", "-o", str(out)], cwd=ROOT, env=env,
                       check=True)
        outs.append(out)
    for v in ("gyrostat", "double_pendulum", "rigid_body"):
        a, b = outs[0] / v, outs[1] / v
        names = sorted(os.listdir(a))
        assert names == sorted(os.listdir(b))
        assert {"Makefile", "README.md", "demo.c", f"{v}.json", *c_sources(v),
                *c_headers(v)} <= set(names)
        match, mismatch, errors = filecmp.cmpfiles(a, b, names, shallow=False)
        assert not mismatch and not errors
        text = "".join((a / n).read_text() for n in names)
        assert str(tmp_path) not in text and ROOT not in text


def test_metadata_describes_the_c_api(root):
    d = cs.variant_dir("rigid_body")
    meta = json.load(open(os.path.join(d, "rigid_body.json")))
    assert meta["generator_version"] == generator.__version__
    assert meta["license"] == "MIT"
    api = meta["c_api"]
    assert api["prefix"] == "rigid_body" and api["jacobian"] == "dense"
    assert {p["name"]: p["domain"] for p in meta["params"]}["I1"] == ">0"
    assert meta["operating_point"]["x"] == {"body_w3": "Omega"}
    readme = open(os.path.join(d, "README.md")).read()
    assert "MIT" in readme and "| `I1` | 80.0 |" in readme and "## States" in readme


# ----- codegen.load and errors ----------------------------------------------------------

def test_load_compiles_once_and_caches(root, tmp_path):
    d = cs.variant_dir("gyrostat")
    lib = codegen.load(d, build_dir=str(tmp_path), extra=("-Werror",))
    files = os.listdir(tmp_path)
    assert len(files) == 1 and files[0].startswith("libgyrostat-") and files[0].endswith(".so")
    assert codegen.load(d, build_dir=str(tmp_path), extra=("-Werror",)) is lib
    ref = cs.library("gyrostat")
    x, u, p = cs.random_point(lib, 9)
    assert np.array_equal(lib.rhs(0.0, x, u, p), ref.rhs(0.0, x, u, p))


def test_missing_compiler_is_a_flexgen_error(root, tmp_path):
    with pytest.raises(CompilerNotFoundError, match="no C compiler"):
        codegen.load(cs.variant_dir("gyrostat"), build_dir=str(tmp_path), cc="no-such-cc-here")
    from generator.codegen import fmu
    path = tmp_path / "g.fmu"
    with pytest.raises(CompilerNotFoundError, match="source-only FMU"):
        fmu.build_fmu(generator.load("gyrostat"), str(path), cc="no-such-cc-here")
    import zipfile
    names = zipfile.ZipFile(path).namelist()
    assert "sources/gyrostat.c" in names and not any(n.startswith("binaries/") for n in names)


def test_fmu_refuses_a_model_not_in_time(tmp_path):
    from generator.codegen import fmu
    m = cs.cartesian_pendulum()
    m.independent = "s"
    with pytest.raises(UnsupportedModelError, match="independent variable 's'"):
        fmu.build_fmu(m, str(tmp_path / "x.fmu"))
    assert not (tmp_path / "x.fmu").exists()


def test_cli_generate_and_errors(tmp_path):
    r = subprocess.run([sys.executable, "-m", "generator", "generate", "rigid_body", "--option",
                        "attitude=quaternion", "--jacobian", "sparse", "-o", str(tmp_path)],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    d = tmp_path / "rigid_body_attitudequaternion"
    assert (d / "rigid_body_attitudequaternion_casadi.c").exists()
    assert "#define RIGID_BODY_ATTITUDEQUATERNION_JAC_SPARSE 1" in (
        d / "rigid_body_attitudequaternion.h").read_text()
    r = subprocess.run([sys.executable, "-m", "generator", "fmu", "rigid_body", "--set", "I1=-3",
                        "-o", str(tmp_path / "x.fmu")], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.startswith("error:") and "I1" in r.stderr
    r = subprocess.run([sys.executable, "-m", "generator", "generate", "--option", "a=1"],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 2
