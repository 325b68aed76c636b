"""The calling contract of the generated C (issue 17): the status rule
without exceptions, FLEXGEN_BAD_ARG for NULL required pointers, the work
array rules, check_params = Python's parameter validation, the header's
conventions and version, and units that link under any CASADI_CODEGEN_PREFIX.

The C side is tests/codegen/c/contract.c, compiled against each variant's
header and sources with -fsanitize=address,undefined (any sanitizer report
aborts the run)."""
import ctypes
import hashlib
import os
import re
import shutil
import subprocess

import numpy as np
import pytest

import codegen_support as cs
import generator
from generator.codegen import fmu
from generator.codegen.build import variant_sources
from generator.core.errors import DomainError, NonFiniteError, SingularMassMatrixError
from generator.core.status import BAD_ARG, BAD_PARAM, MASS_NOT_PD, NONFINITE, OK

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
HERE = os.path.dirname(os.path.abspath(__file__))
#: constrained (cart_pendulum), sparse (dp_sparse), no inputs or parameters
#: (osc), parameter conditions (gyrostat, seltzer1973).
VARIANTS = ["rigid_body", "gyrostat", "seltzer1973", "cart_pendulum", "dp_sparse", "osc",
            "coupled_probe"]
#: -O0: gcc instruments CasADi's long straight-line units in seconds (minutes at -O1)
SANITIZE = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g", "-O0"]


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    return cs.setup(tmp_path_factory, VARIANTS)


def _sanitizers_available(tmp_path):
    src = tmp_path / "t.c"
    src.write_text("int main(void) { return 0; }\n")
    r = subprocess.run(["gcc"] + SANITIZE + [str(src), "-o", str(tmp_path / "t")],
                       capture_output=True, text=True)
    return r.returncode == 0


@pytest.mark.parametrize("variant", VARIANTS)
def test_contract_under_address_and_undefined_sanitizers(root, variant, tmp_path):
    """contract.c from the header alone: statuses, NULL arguments (BAD_ARG,
    nothing written), NULL outputs, NaN-filled and 8-byte-aligned work,
    check_params(NaN p[0]) = BAD_PARAM with bad_index 0, NaN state ->
    NONFINITE; no sanitizer report."""
    if not _sanitizers_available(tmp_path):
        pytest.skip("the C compiler has no AddressSanitizer/UBSan runtime")
    d = cs.variant_dir(variant)
    exe = str(tmp_path / "contract")
    cmd = (["gcc"] + cs.STRICT.split() + SANITIZE
           + [f"-DVARIANT={variant}", f"-DVARIANT_UPPER={variant.upper()}",
              f'-DVARIANT_HEADER="{variant}.h"', f"-I{d}", os.path.join(HERE, "c", "contract.c")]
           + [os.path.join(d, s) for s in variant_sources(d)] + ["-lm", "-o", exe])
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([exe], capture_output=True, text=True,
                       env=dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0"))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "contract ok" in r.stdout and "runtime error" not in r.stderr, r.stdout + r.stderr


def test_bad_arg_from_python_and_bad_index_zero(root):
    """ctypes view of the same rule: NULL x or p is FLEXGEN_BAD_ARG (not a
    crash, not OK); an invalid first parameter is (BAD_PARAM, 0)."""
    lib = cs.library("rigid_body")
    D, P = ctypes.c_double, ctypes.c_void_p
    x, u, p = cs.random_point(lib, 0)
    out, work = np.empty(lib.nx), np.empty(lib.work_size)
    f = lib.lib.rigid_body_rhs_w
    f.argtypes, f.restype = [D, P, P, P, P, P], ctypes.c_int
    assert f(0.0, None, u.ctypes.data, p.ctypes.data, out.ctypes.data, work.ctypes.data) == BAD_ARG
    assert f(0.0, x.ctypes.data, u.ctypes.data, None, out.ctypes.data, work.ctypes.data) == BAD_ARG
    assert f(0.0, x.ctypes.data, u.ctypes.data, p.ctypes.data, out.ctypes.data, None) == BAD_ARG
    q = p.copy()
    q[0] = -1.0
    assert lib.check_params(q, check=False) == (BAD_PARAM, 0)
    with pytest.raises(DomainError, match="parameter 'I1' = -1.0"):
        lib.check_params(q)
    g = lib.lib.rigid_body_check_params
    g.argtypes, g.restype = [P, P], ctypes.c_int
    assert g(None, None) == BAD_ARG
    h = lib.lib.rigid_body_default_params
    h.argtypes, h.restype = [P], ctypes.c_int
    assert h(None) == BAD_ARG


def _python_accepts(m, params):
    try:
        m.resolve_params(params)
        return True
    except (DomainError, SingularMassMatrixError, NonFiniteError):
        return False


#: coupled_probe (tests/codegen_support.py): pivot 2 over M_22 is eps, so the
#: pivot test d_k > 1e-12 |M_kk| fails exactly for eps <= 1e-12 (closed form),
#: whatever the scales a = 1e6 and b = 1e-6 of the two coordinates; rigid_body:
#: the triangle inequality and a domain give BAD_PARAM at the culprit.
PROBE_CASES = [({"eps": 5e-13}, MASS_NOT_PD, None),
               ({"eps": 0.9e-12}, MASS_NOT_PD, None),
               ({"eps": 1.1e-12}, OK, None),
               ({"eps": 2e-12, "a": 1.0, "b": 1.0}, OK, None),
               ({"eps": 0.9e-12, "a": 1e-4, "b": 1e8}, MASS_NOT_PD, None)]
RIGID_CASES = [({"I1": 80.0, "I2": 90.0, "I3": 500.0}, BAD_PARAM, "I1"),   # triangle inequality
               ({"I2": -1.0}, BAD_PARAM, "I2"),
               ({"I1": 1e-30, "I2": 1e-30, "I3": 1e-30}, OK, None)]        # tiny but regular


@pytest.mark.parametrize("variant,params,expected,culprit",
                         [("coupled_probe",) + c for c in PROBE_CASES]
                         + [("rigid_body",) + c for c in RIGID_CASES])
def test_check_params_is_the_python_rule(root, variant, params, expected, culprit):
    """C check_params, Model.resolve_params, linearize and simulate accept
    or reject the same sets; the mass rule's threshold is the closed form;
    bad_index names the culprit (-1 when no single parameter is)."""
    lib = cs.library(variant)
    m = cs.model_of(variant)
    p = lib.default_params()
    for k, val in params.items():
        p[lib.param_index(k)] = val
    assert lib.check_params(p, check=False) == (
        expected, lib.param_index(culprit) if culprit else -1)
    assert _python_accepts(m, params) == (expected == OK)
    if expected == OK:
        m.linearize(params=params)
        m.simulate(0.1, 0.1, params=params)
    else:
        err = SingularMassMatrixError if expected == MASS_NOT_PD else DomainError
        with pytest.raises(err):
            m.linearize(params=params)
        with pytest.raises(err):
            m.simulate(0.1, 0.1, params=params)


def test_seltzer_tiny_tip_mass_is_treated_alike_everywhere(root, tmp_path):
    """The issue's case: m0 = 1e-9 passes the domains and conditions, and its
    tip pivot is a fraction ~1 of its own diagonal entry (M is regular; the
    old scale max diag M = 3.6e6 rejected it in rhs only): C check_params,
    operating_point, Python and the FMU exporter all accept it, and rhs at
    the operating point is OK.  Gamma2 = 0 (outside its domain) gives
    BAD_PARAM at its index, and mass_matrix returns NONFINITE for the NaN it
    writes."""
    lib = cs.library("seltzer1973")
    m = cs.model_of("seltzer1973")
    p = lib.default_params()
    q = p.copy()
    q[lib.param_index("m0")] = 1e-9
    assert lib.check_params(q, check=False) == (OK, -1)
    st, (x0, u0) = lib.operating_point(q, check=False)
    assert st == OK
    assert lib.rhs(0.0, x0, u0, q, check=False)[0] == OK
    m.resolve_params({"m0": 1e-9})
    fmu.fmu_files(m, params={"m0": 1e-9})
    q = p.copy()
    q[lib.param_index("Gamma2")] = 0.0
    assert lib.check_params(q, check=False) == (BAD_PARAM, lib.param_index("Gamma2"))
    x0, _ = lib.operating_point(p)
    st, M = lib.mass_matrix(0.0, x0, q, check=False)
    assert st == NONFINITE and np.isnan(M).any()


def test_fmu_runtime_applies_the_same_rule(tmp_path):
    """The FMU's initialization (check_params in C) refuses the parameter set
    that Python refuses (coupled_probe, eps = 0.9e-12), and accepts the one
    just above the threshold (1.1e-12)."""
    fmpy = pytest.importorskip("fmpy")
    path = str(tmp_path / "probe.fmu")
    fmu.build_fmu(cs.coupled_probe(), path, extra=("-Werror",))
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        fmpy.simulate_fmu(path, stop_time=0.1, start_values={"eps": 0.9e-12})
    res = fmpy.simulate_fmu(path, stop_time=0.1, start_values={"eps": 1.1e-12},
                            output=["c_q1"])
    assert np.all(np.isfinite(res["c_q1"]))


def test_header_states_conventions_and_version(root):
    """The header names the Euler sequence (or quaternion convention) of each
    attitude, the momentum's reference point and frame, the aliasing and
    work rules, and carries the version and the sha256 of the JSON."""
    for v in ("gyrostat", "rigid_body", "osc"):
        d = cs.variant_dir(v)
        h = open(os.path.join(d, f"{v}.h")).read()
        with open(os.path.join(d, f"{v}.json"), "rb") as fh:
            digest = hashlib.sha256(fh.read()).hexdigest()
        assert f'#define {v.upper()}_MODEL_HASH "{digest}"' in h
        assert f'#define {v.upper()}_GENERATOR_VERSION "{generator.__version__}"' in h
        assert "must not overlap" in h and "need not be initialised" in h
        assert "alignment of double" in h and "not a status function" in h
        assert "FLEXGEN_BAD_ARG = 4" in h
    h = open(os.path.join(cs.variant_dir("gyrostat"), "gyrostat.h")).read()
    text = " ".join(line.strip(" *") for line in h.splitlines())
    assert "3-2-1 Euler angles platform_th1, platform_th2, platform_th3" in text
    assert "rotation platform_th1 about axis 3, then platform_th2 about the new axis 2" in text
    assert "C_BN = R1(platform_th3) R2(platform_th2) R3(platform_th1)" in text
    assert "centre of mass" in text and "inertial (N) components" in text
    osc = open(os.path.join(cs.variant_dir("osc"), "osc.h")).read()
    assert "no inertial attitude" in osc and "HAS_MOMENTUM = 0" in osc


def test_quaternion_header_and_symmetric_sequence():
    """A quaternion attitude is documented scalar-first with its DCM; a
    symmetric sequence (3-1-3) is singular at sin(th2) = 0."""
    from generator.codegen import conventions
    m = generator.load("rigid_body", attitude="quaternion")
    doc = " ".join(conventions.attitude_docs(m))
    assert "scalar-first quaternion body_q0, body_q1, body_q2, body_q3" in doc
    assert "C_BN = C(q) / |q|^2" in doc
    from generator import Model
    mm = Model("sym", "symmetric sequence")
    mm.attitude("b", "313")
    doc = " ".join(conventions.attitude_docs(mm))
    assert "3-1-3 Euler angles" in doc and "sin(b_th2) = 0" in doc


def test_units_link_under_any_casadi_codegen_prefix(root, tmp_path):
    """With -DCASADI_CODEGEN_PREFIX -DCODEGEN_PREFIX=acados_ every CasADi
    helper gets the same name in every unit; they are static, so two
    variants still link into one program (before: duplicate acados_sq)."""
    main = tmp_path / "main.c"
    main.write_text('#include "gyrostat.h"\n#include "seltzer1973.h"\n'
                    "int main(void) {\n"
                    "  double p[GYROSTAT_NP], x[GYROSTAT_NX], u[GYROSTAT_NU], xd[GYROSTAT_NX];\n"
                    "  double q[SELTZER1973_NP], y[SELTZER1973_NX], v[SELTZER1973_NU], "
                    "yd[SELTZER1973_NX];\n"
                    "  gyrostat_default_params(p); gyrostat_operating_point(p, x, u);\n"
                    "  seltzer1973_default_params(q); seltzer1973_operating_point(q, y, v);\n"
                    "  return gyrostat_rhs(0.0, x, u, p, xd) != FLEXGEN_OK\n"
                    "      || seltzer1973_rhs(0.0, y, v, q, yd) != FLEXGEN_OK;\n}\n")
    srcs, incs = [], []
    for v in ("gyrostat", "seltzer1973"):
        d = cs.variant_dir(v)
        srcs += [os.path.join(d, s) for s in variant_sources(d)]
        incs.append(f"-I{d}")
    exe = str(tmp_path / "both")
    r = subprocess.run(["gcc"] + cs.STRICT.split() + ["-O1", "-DCASADI_CODEGEN_PREFIX",
                       "-DCODEGEN_PREFIX=acados_"] + incs + [str(main)] + srcs + ["-lm", "-o", exe],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert subprocess.run([exe]).returncode == 0
    text = open(os.path.join(cs.variant_dir("gyrostat"), "gyrostat_casadi.c")).read()
    assert re.search(r"^static casadi_real casadi_sq\(", text, re.M)
    assert not re.search(r"^casadi_real casadi_\w+\(", text, re.M)
