"""The DAE part of the C export (issue 6): NZ, dae_residual, multipliers,
constraints, and the pivot test of constrained models, on samin_flap in its
five reference frames (Samin 1975 sec. 3; rate form) and in the angle form
(mean frame), plus the Cartesian pendulum whose multiplier has a closed form.

Generation and the strict builds are shared with test_codegen.py
(codegen_support: each variant is built once per session, on first request).
"""
import json
import os
import re
import shutil
import subprocess

import casadi as ca
import numpy as np
import pytest

import codegen_support as cs
from generator import codegen
from generator.app import export
from generator.core.status import MASS_NOT_PD, NONFINITE, OK
from generator.core.errors import ConstraintError, SingularMassMatrixError, UnsupportedModelError
from generator.core.linearize import check_mass_matrix
from generator import Model
from generator.analysis.simulate import consistent_state

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None or shutil.which("make") is None,
                                reason="needs gcc and make")

#: every Samin model (flap, in-plane, slider) in every frame (models.VARIANTS)
FRAMES = {f"samin_{kind}{suffix}": frame for kind in ("flap", "inplane", "slider")
          for suffix, frame in (("", "attached"), ("_mean", "mean"), ("_principal", "principal"),
                                ("_principal3", "principal3"), ("_tisserand", "tisserand"))}
FRAMES["samin_flap_mean_angle"] = "mean (angle form)"
SAMIN = list(FRAMES)
ATTACHED = [v for v, frame in FRAMES.items() if frame == "attached"]
CONSTRAINED = [v for v in SAMIN if v not in ATTACHED] + ["cart_pendulum"]
ALL = SAMIN + ["cart_pendulum"]


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    return cs.setup(tmp_path_factory, ALL)


def _rel(a, b):
    a, b = np.ravel(np.asarray(a, float)), np.ravel(np.asarray(b, float))
    assert a.shape == b.shape
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)) if a.size else 0.0


def _num(f, *args):
    out = f(*args)
    out = out if isinstance(out, (list, tuple)) else [out]
    return [np.array(ca.densify(o), float) for o in out]


#: C and CasADi evaluate the same expression graph (see test_codegen.TOL_CASADI).
TOL_CASADI = 1e-12


# ----- compilation and the declared API ---------------------------------------------

@pytest.mark.parametrize("variant", ALL)
def test_compiles_strictly_and_declares_nz(root, variant):
    """Strict build (-std=c99 -Wall -Wextra -Werror -pedantic, no warning at
    all); the header defines NZ = nc (0 for the attached frame), and the
    three DAE functions are exported exactly when NZ > 0."""
    r = cs.build_result(variant)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stderr.strip() == "", r.stderr
    d = cs.variant_dir(variant)
    eq = cs.model_of(variant).equations()
    V = variant.upper()
    hdr = open(os.path.join(d, f"{variant}.h")).read()
    assert re.search(rf"^#define {V}_NZ {eq.nc} ", hdr, re.M)
    syms = subprocess.run(["nm", "-g", "--defined-only", os.path.join(d, "build", f"{variant}.o")],
                          capture_output=True, text=True, check=True).stdout
    for fn in ("dae_residual", "multipliers", "constraints"):
        for suffix in ("", "_w"):
            declared = f"int {variant}_{fn}{suffix}(" in hdr
            defined = re.search(rf" T {variant}_{fn}{suffix}$", syms, re.M) is not None
            assert declared == defined == bool(eq.nc), (fn, suffix)
    lib = cs.library(variant)
    assert lib.nz == eq.nc
    if not eq.nc:
        with pytest.raises(UnsupportedModelError, match="NZ = 0"):
            lib.multipliers(0.0, np.zeros(lib.nx))


@pytest.mark.parametrize("variant", CONSTRAINED)
def test_metadata_and_docs_carry_the_constraints(root, variant):
    """JSON sizes.nz and the constraint rows (names and kinds, in the order of
    A, z and c) agree with the model and with the C name array; the header
    documents each argument's layout and the README's tables name NZ."""
    d = cs.variant_dir(variant)
    m = cs.model_of(variant)
    eq = m.equations()
    meta = json.load(open(os.path.join(d, f"{variant}.json")))
    assert meta["sizes"]["nz"] == meta["sizes"]["nc"] == eq.nc
    rows = [r for c in meta["constraints"] for r in c["rows"]]
    assert len(rows) == eq.nc == sum(c.expr.numel() for c in m.constraints)
    assert [c["name"] for c in meta["constraints"]] == [c.name for c in m.constraints]
    assert [c["kind"] for c in meta["constraints"]] == [c.kind for c in m.constraints]
    assert meta["c_api"]["constraint_names"] == rows == cs.library(variant).constraint_names
    V = variant.upper()
    hdr = open(os.path.join(d, f"{variant}.h")).read()
    for text in (f"res      [{V}_NX + {V}_NZ]", f"z        [{V}_NZ]", f"c        [{V}_NZ]",
                 f"xdot     [{V}_NX]", "Mt = M + rho A^T A", "d_k > FLEXGEN_PIVOT_TOL * |B_kk|"):
        assert text in hdr, text
    readme = open(os.path.join(d, "README.md")).read()
    assert f"| `{V}_NZ` | {eq.nc} |" in readme
    assert f"`{variant}_dae_residual(t, x, xdot, z, u, p, res)`" in readme
    for r in rows:
        assert f"`{r}`" in readme


# ----- values against CasADi -------------------------------------------------------------

@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("variant", ALL)
def test_c_equals_casadi(root, variant, seed):
    """rhs (all), and dae_residual at arbitrary (x, xdot, z), multipliers and
    constraints (constrained variants), against model.functions() to 1e-12."""
    lib = cs.library(variant)
    F = cs.model_of(variant).functions()
    x, u, p = cs.random_point(lib, seed)
    t = 0.37
    assert _rel(lib.rhs(t, x, u, p), _num(F["rhs"], t, x, u, p)[0]) <= TOL_CASADI
    if not lib.nz:
        assert "dae_residual" not in F
        return
    rng = np.random.default_rng(50 + seed)
    xd, z = rng.standard_normal(lib.nx), rng.standard_normal(lib.nz)
    res = lib.dae_residual(t, x, xd, z, u, p)
    assert res.shape == (lib.nx + lib.nz,)
    assert _rel(res, _num(F["dae_residual"], t, x, xd, z, u, p)[0]) <= TOL_CASADI
    assert _rel(lib.multipliers(t, x, u, p), _num(F["rhs"], t, x, u, p)[3]) <= TOL_CASADI
    assert _rel(lib.constraints(t, x, p), _num(F["constraints"], t, x, p)[0]) <= TOL_CASADI


def _terms(variant, t, x, u, p, xdot, z):
    """Per block, the size of the terms that cancel in the residual:
    |qdot| for the kinematics, sum_j |M_ij vdot_j| + |f_i| + sum_k |A_ki z_k|
    for the dynamics, sum_j |A_kj vdot_j| + |r_k| for the constraints."""
    lib = cs.library(variant)
    eq = cs.model_of(variant).equations()
    nq = lib.nq
    M, f = lib.mass_matrix(t, x, p), lib.forcing(t, x, u, p)
    A, r = _num(ca.Function("Ar", [eq.t, eq.x, eq.u, eq.p], [eq.A, eq.r]), t, x, u, p)
    vd = xdot[nq:]
    dyn = np.abs(M) @ np.abs(vd) + np.abs(f) + np.abs(A.T) @ np.abs(z)
    # the solve's error in each component of vd is ~ eps max|vd| (a backward
    # error of the whole system), so a constrained acceleration that is
    # exactly zero (samin_slider_mean: the radial sliders do not enter the
    # Buckens rows, A v' = 0 with r = 0) still carries max|vd|-sized rounding
    con = np.abs(A) @ np.full(vd.shape, np.max(np.abs(vd))) + np.abs(r.ravel())
    return np.max(np.abs(xdot[:nq])), np.max(dyn), np.max(con) if lib.nz else 0.0


#: The residual of the KKT solve (LDL^T of the SPD Mt and of S, no pivoting,
#: n <= 11) relative to the terms that cancel in it is a backward error,
#: ~ n eps for these well-scaled matrices: measured 1.2e-16 .. 6.3e-16 on
#: the samin variants at random states.  1e-11 (the issue's bound) leaves
#: four decades, and a 1e-6 relative error of xdot or z is far above it.
TOL_RESIDUAL = 1e-11


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("variant", ALL)
def test_dae_residual_vanishes_on_the_ode(root, variant, seed):
    """At any x, xdot = rhs(x) and z = multipliers(x) solve the DAE:
    each block of dae_residual is <= 1e-11 of the terms that cancel in it
    (for the attached frame, NZ = 0: M vdot - f from mass_matrix and
    forcing).  A perturbed xdot, or z, is detected (the test can fail)."""
    lib = cs.library(variant)
    x, u, p = cs.random_point(lib, 20 + seed)
    t = 0.81
    xd = lib.rhs(t, x, u, p)
    nq, nx = lib.nq, lib.nx
    if not lib.nz:
        dyn = lib.mass_matrix(t, x, p) @ xd[nq:] - lib.forcing(t, x, u, p)
        res = np.concatenate([np.zeros(nq), dyn])
        z = np.zeros(0)
    else:
        z = lib.multipliers(t, x, u, p)
        res = lib.dae_residual(t, x, xd, z, u, p)
    sk, sd, sc = _terms(variant, t, x, u, p, xd, z)
    assert np.max(np.abs(res[:nq])) <= TOL_RESIDUAL * sk
    assert np.max(np.abs(res[nq:nx])) <= TOL_RESIDUAL * sd
    if lib.nz:
        assert np.max(np.abs(res[nx:])) <= TOL_RESIDUAL * sc
        bad = lib.dae_residual(t, x, xd + 1e-6 * (1 + np.abs(xd)), z, u, p)
        assert np.max(np.abs(bad[nq:])) > 1e3 * TOL_RESIDUAL * max(sd, sc)
        bad = lib.dae_residual(t, x, xd, z + 1e-3 * (1 + np.abs(z)), u, p)
        assert np.max(np.abs(bad[nq:nx])) > 1e3 * TOL_RESIDUAL * sd
        # z = NULL means z = 0 (CasADi's convention for a missing input)
        assert np.array_equal(lib.dae_residual(t, x, xd, np.zeros(lib.nz), u, p),
                              _null_z(lib, t, x, xd, u, p))


def _null_z(lib, t, x, xd, u, p):
    import ctypes
    f = lib._f["dae_residual"]
    res, work = np.empty(lib.nx + lib.nz), np.empty(max(1, lib.work_size))
    u = np.zeros(max(1, lib.nu)) if u is None or not len(u) else np.asarray(u, float)
    st = f(ctypes.c_double(t), x.ctypes.data, xd.ctypes.data, None, u.ctypes.data,
           p.ctypes.data, res.ctypes.data, work.ctypes.data)
    assert st == OK
    return res


@pytest.mark.parametrize("variant", [v for v in CONSTRAINED if v != "cart_pendulum"])
def test_frame_multipliers_vanish(root, variant):
    """Samin 1975 sec. 3: the frame's own equation A(dH*/dt + w* x H*) +
    B^-T C0 lambda = 0 together with dH*/dt + w* x H* = 0 gives lambda = 0 --
    a reference-frame constraint only fixes redundant coordinates and does no
    work.  So |A^T z| is rounding, <= 1e-11 of the dynamic terms, at any x."""
    lib = cs.library(variant)
    for seed in (3, 4):
        x, u, p = cs.random_point(lib, seed)
        z = lib.multipliers(0.2, x, u, p)
        xd = lib.rhs(0.2, x, u, p)
        eq = cs.model_of(variant).equations()
        A = _num(ca.Function("A", [eq.t, eq.x, eq.p], [eq.A]), 0.2, x, p)[0]
        _, sd, _ = _terms(variant, 0.2, x, u, p, xd, z)
        assert np.max(np.abs(A.T @ z)) <= TOL_RESIDUAL * sd


def test_pendulum_multiplier_is_the_rod_tension(root):
    """Point mass on a rod, x^2 + y^2 = l^2 at acceleration level: from
    m x'' = F + 2 x lambda, m y'' = -m g + 2 y lambda and
    x x'' + y y'' = -(x'^2 + y'^2), lambda = (g y m - F x - m v^2) / (2 r^2)
    at any state (closed form; -2 r lambda is the tension on the rod)."""
    lib = cs.library("cart_pendulum")
    p = lib.default_params()
    mass, g = p[lib.param_index("m")], p[lib.param_index("g")]
    rng = np.random.default_rng(7)
    for _ in range(4):
        x = rng.standard_normal(4)
        F = rng.standard_normal(1)
        lam = lib.multipliers(0.0, x, F, p)
        r2, v2 = x[0] ** 2 + x[1] ** 2, x[2] ** 2 + x[3] ** 2
        ref = (g * x[1] * mass - F[0] * x[0] - mass * v2) / (2 * r2)
        assert abs(lam[0] - ref) <= 1e-13 * (abs(ref) + g * mass + abs(F[0]) + mass * v2)
        assert _rel(lib.constraints(0.0, x, p), [r2 - p[lib.param_index("l")] ** 2]) <= 1e-15


@pytest.mark.parametrize("variant", CONSTRAINED)
def test_constraint_rows_are_the_time_derivatives_of_c(root, variant):
    """The last NZ rows of dae_residual, A v' - r, against central differences
    of the C constraints along the path q(s) = q + s v + s^2/2 v',
    v(s) = v + s v' (the coordinates c depends on are all Lagrange ones,
    q' = v, which the test checks): d^2 g/ds^2 for holonomic rows, d a/ds for
    velocity rows, at s = 0.  Step study h = 1e-2 .. 1e-4: the error falls
    like h^2 (truncation) down to the rounding floor ~ eps |terms| / h^2;
    the best step agrees to 1e-7 of the terms of the row."""
    lib, m = cs.library(variant), cs.model_of(variant)
    eq = m.equations()
    names = lib.state_names
    used = {s_.name() for s_ in ca.symvar(eq.cpos)}
    lag = [k for k, c in enumerate(m.coords) if c.name + "_dot" in names]
    assert all(names.index(n) in lag for n in used if n in names[:lib.nq])
    holo = np.array([c.kind == "holonomic" for c in m.constraints for _ in range(c.expr.numel())])
    x, u, p = cs.random_point(lib, 13, scale=0.3)
    rng = np.random.default_rng(14)
    vd = rng.standard_normal(lib.nv)
    xd = np.concatenate([lib.rhs(0.0, x, u, p)[:lib.nq], vd])
    rows = lib.dae_residual(0.0, x, xd, np.zeros(lib.nz), u, p)[lib.nx:]

    def path(s):
        y = x.copy()
        for k in lag:
            kv = names.index(names[k] + "_dot")
            y[k] += s * x[kv] + 0.5 * s * s * vd[kv - lib.nq]
        y[lib.nq:] += s * vd
        return lib.constraints(0.0, y, p)
    errs = []
    for h in (1e-2, 1e-3, 1e-4):
        d2 = (path(h) - 2 * path(0.0) + path(-h)) / h ** 2
        d1 = (path(h) - path(-h)) / (2 * h)
        errs.append(np.max(np.abs(np.where(holo, d2, d1) - rows)))
    _, sd, sc = _terms(variant, 0.0, x, u, p, xd, np.zeros(lib.nz))
    assert min(errs) <= 1e-7 * max(sc, 1.0), errs
    assert errs[1] <= errs[0] / 30 or errs[0] <= 1e-7 * max(sc, 1.0), errs


# ----- status codes -----------------------------------------------------------------------

@pytest.mark.parametrize("variant", CONSTRAINED)
def test_nonfinite_inputs_give_nonfinite(root, variant):
    lib = cs.library(variant)
    x, u, p = cs.random_point(lib, 5)
    xd, z = lib.rhs(0.0, x, u, p), lib.multipliers(0.0, x, u, p)
    xb = x.copy()
    xb[-1] = np.nan
    assert lib.multipliers(0.0, xb, u, p, check=False)[0] == NONFINITE
    assert lib.constraints(0.0, xb, p, check=False)[0] == NONFINITE
    assert lib.dae_residual(0.0, xb, xd, z, u, p, check=False)[0] == NONFINITE
    xdb = xd.copy()
    xdb[0] = np.inf
    assert lib.dae_residual(0.0, x, xdb, z, u, p, check=False)[0] == NONFINITE
    assert lib.dae_residual(0.0, x, xd, np.full(lib.nz, np.nan), u, p, check=False)[0] == NONFINITE
    assert lib.constraints(np.nan, x, p, check=False)[0] == NONFINITE
    # finite inputs, overflowing result (M v' with v' = 1e308 and masses x 10,
    # M_ii >= 10): caught by the output check
    assert lib.dae_residual(0.0, x, np.full(lib.nx, 1e308), z, u, 10 * p, check=False)[0] == NONFINITE


def test_singular_mass_matrix_is_fine_and_negative_inertia_is_not(root):
    """The mean frame's M is singular (three redundant hub angles: rank
    nv - 3) yet rhs, multipliers and mass_matrix return FLEXGEN_OK: the
    factored matrix is Mt = M + rho A^T A.  A negative hub inertia makes Mt
    indefinite: FLEXGEN_MASS_NOT_PD from every function that factors."""
    lib = cs.library("samin_flap_mean")
    x, u, p = cs.random_point(lib, 6)
    ev = np.linalg.eigvalsh(lib.mass_matrix(0.0, x, p))
    assert np.sum(np.abs(ev) <= 1e-12 * np.max(np.abs(ev))) == 3
    assert lib.rhs(0.0, x, u, p, check=False)[0] == OK
    assert lib.multipliers(0.0, x, u, p, check=False)[0] == OK
    assert lib.mass_matrix(0.0, x, p, check=False)[0] == OK
    p[lib.param_index("IC")] = -150.0
    for st, _ in (lib.rhs(0.0, x, u, p, check=False), lib.multipliers(0.0, x, u, p, check=False),
                  lib.mass_matrix(0.0, x, p, check=False), lib.jac(0.0, x, u, p, check=False)):
        assert st == MASS_NOT_PD
    assert lib.dae_residual(0.0, x, np.zeros(lib.nx), np.zeros(lib.nz), u, p, check=False)[0] == OK


def test_principal_frame_of_an_axisymmetric_vehicle_is_singular(root):
    """Samin 1975 sec. 3 (and principal3 in generator.components.frames): the principal
    frame is undefined when two transverse inertias of the vehicle are equal
    (J*11 = J*22 at beta = 0; principal3 exists for that case): the row
    J*12 = 0 of the constraint Jacobian vanishes, the rotation about axis 3
    is left redundant -- a null direction of M that A no longer covers -- so
    Mt = M + rho A^T A is singular and every function that factors it
    (mass_matrix included) gives FLEXGEN_MASS_NOT_PD, and so does
    check_params (the same pivot test at the operating point, beta = 0 there
    too: such a parameter set is refused up front); 1 % away, OK."""
    lib = cs.library("samin_flap_principal")
    m = cs.model_of("samin_flap_principal")
    eq = m.equations()
    p = lib.default_params()
    x = np.zeros(lib.nx)
    x[lib.state_names.index("frame_w3")] = 2.0
    J = _num(ca.Function("J", [eq.x, eq.p], [ca.hessian(m.T, m.samin["w_frame"])[0]]), x, p)[0]
    p[lib.param_index("IA")] += J[1, 1] - J[0, 0]            # J*11 = J*22
    assert lib.check_params(p, check=False) == (MASS_NOT_PD, -1)
    for st, _ in (lib.rhs(0.0, x, None, p, check=False), lib.multipliers(0.0, x, None, p, check=False),
                  lib.linearize(0.0, x, None, p, check=False),
                  lib.mass_matrix(0.0, x, p, check=False)):
        assert st == MASS_NOT_PD
    p[lib.param_index("IA")] *= 1.01
    assert lib.check_params(p, check=False) == (0, -1)
    for st, _ in (lib.rhs(0.0, x, None, p, check=False), lib.mass_matrix(0.0, x, p, check=False)):
        assert st == OK


def _probe_model():
    """Three unit-free masses (1, 1, eps) with the constraints q1 = 0 and
    q1 + delta q2 = 0: Mt = M + rho A^T A has the lone pivot eps (the third
    coordinate is untouched by A), S the pivot ~ delta^2."""
    m = Model("pivot_probe", "three masses, two constraints: the pivot thresholds")
    eps = m.parameter("eps", 1.0, "kg", "mass of coordinate 3", ">0")
    delta = m.parameter("delta", 1.0, "1", "coefficient of q2 in constraint 2")
    q, qd = zip(*[m.coordinate("c", f"q{i}", "m", f"coordinate {i}") for i in (1, 2, 3)])
    m.add_kinetic_energy(0.5 * (qd[0] ** 2 + qd[1] ** 2 + eps * qd[2] ** 2))
    m.add_potential_energy(0.5 * (q[0] ** 2 + q[1] ** 2 + q[2] ** 2))
    m.add_holonomic_constraint("g1", q[0])
    m.add_holonomic_constraint("g2", q[0] + delta * q[1])
    return m


def _ldl_pivots(B):
    """Pivots of an unpivoted LDL^T (numpy, independent of generator.core.linalg)."""
    B = np.array(B, float)
    n = len(B)
    d = np.zeros(n)
    L = np.eye(n)
    for j in range(n):
        d[j] = B[j, j] - np.sum(L[j, :j] ** 2 * d[:j])
        for i in range(j + 1, n):
            L[i, j] = (B[i, j] - np.sum(L[i, :j] * L[j, :j] * d[:j])) / d[j]
    return d


def _compiled(m, tmp_path):
    d = tmp_path / m.name
    d.mkdir()
    export.write_variant(m, str(d), m.name)
    return codegen.load(str(d), build_dir=str(tmp_path / "b"), extra=tuple(cs.STRICT.split()[1:]))


def test_pivot_threshold_is_per_pivot_and_unit_free(tmp_path):
    """The documented test (FLEXGEN_PIVOT_TOL in the header): pivot k against
    its own diagonal entry, d_k > tol * |M_kk|.  On the coupled probe with
    scales a = 1e6, b = 1e-6 (diag M spans 1e24) the C status and the Python
    check flip between eps = 0.9 tol and 1.1 tol, exactly where the pivot
    fraction d_2 / M_22 = eps crosses tol (k^2 = 1 - eps is exact to 2e-16,
    far inside the 10% margin).  One scale max|diag M| for all pivots would
    reject every eps <= 1 here."""
    m = cs.coupled_probe()
    lib = _compiled(m, tmp_path)
    tol = lib.meta["c_api"]["pivot_tol"]
    x = np.array([0.1, -0.2, 0.0, 0.0])
    F = m.functions()
    for a, b in ((1e6, 1e-6), (1.0, 1.0), (1e-3, 1e4)):
        for f, want in ((0.9, MASS_NOT_PD), (1.1, OK)):
            p = [f * tol, a, b]
            assert lib.rhs(0.0, x, None, p, check=False)[0] == want, (a, b, f)
            assert lib.mass_matrix(0.0, x, p, check=False)[0] == want, (a, b, f)
            if want == OK:
                check_mass_matrix(m, F, 0.0, x, p)
            else:
                with pytest.raises(SingularMassMatrixError, match="q2_dot"):
                    check_mass_matrix(m, F, 0.0, x, p)


def test_pivot_thresholds_of_constrained_models(tmp_path):
    """Constrained models: pivot k of the first NV against |Mt_kk|, Mt = M +
    rho A^T A, rho = tr M / tr A^T A, pivot j of the last NZ against |S_jj|,
    S = A Mt^-1 A^T.  On the three-mass probe the S threshold is computed in
    numpy from M and A; the C status flips between 0.9x and 1.1x of it
    (S_11 = 1/4 here, diag Mt ~ 3: a test against the wrong matrix fails).  The lone mass eps of the third coordinate is not coupled to
    anything: its pivot is its diagonal, a tiny mass is a valid (stiff) model
    and only eps <= 0 is rejected."""
    m = _probe_model()
    lib = _compiled(m, tmp_path)
    eq = m.equations()
    FA = ca.Function("A", [eq.x, eq.p], [eq.A])
    x = np.array([0.1, -0.2, 0.3, 0.0, 0.0, 0.0])
    tol = lib.meta["c_api"]["pivot_tol"]

    def s_block(delta):
        pv = np.array([1.0, delta])
        M = lib.mass_matrix(0.0, x, pv, check=False)[1]
        A = _num(FA, x, pv)[0]
        Mt = M + np.trace(M) / np.trace(A.T @ A) * A.T @ A
        S = A @ np.linalg.solve(Mt, A.T)
        return _ldl_pivots(S), np.diag(S)

    for eps, want in ((1e-30, OK), (0.0, MASS_NOT_PD), (-1e-3, MASS_NOT_PD)):
        assert lib.rhs(0.0, x, None, [eps, 1.0], check=False)[0] == want, eps
        assert lib.mass_matrix(0.0, x, [eps, 1.0], check=False)[0] == want, eps
    # the S pivot: d1 / S_11 ~ c delta^2; delta* from two numpy evaluations
    dS, sS = s_block(1e-4)
    c = dS[1] / sS[1] / 1e-8
    delta_star = np.sqrt(tol / c)
    dS2, sS2 = s_block(delta_star)
    assert abs(dS2[1] / (tol * sS2[1]) - 1) < 1e-3
    for f, want in ((0.9, MASS_NOT_PD), (1.1, OK)):
        assert lib.rhs(0.0, x, None, [1.0, f * delta_star], check=False)[0] == want
        assert lib.multipliers(0.0, x, None, [1.0, f * delta_star], check=False)[0] == want
        # mass_matrix tests only the NV pivots of Mt
        assert lib.mass_matrix(0.0, x, [1.0, f * delta_star], check=False)[0] == OK
    # the Python-side check (linearize, simulate) applies the same per-pivot test
    F = m.functions()
    with pytest.raises(ConstraintError):
        check_mass_matrix(m, F, 0.0, x, [1.0, 0.9 * delta_star])
    check_mass_matrix(m, F, 0.0, x, [1.0, 1.1 * delta_star])
    with pytest.raises(SingularMassMatrixError, match="q3_dot"):
        check_mass_matrix(m, F, 0.0, x, [0.0, 1.0])
    check_mass_matrix(m, F, 0.0, x, [1e-30, 1.0])


# ----- integration: RK4 of the C rhs against CVODES, constraint drift ----------------------

T_END, DT, H = 4.0, 0.5, 0.01
#: Initial deformation, deformation rates and frame rates (absolute values);
#: the hub angles (rates) relative to the frame are then solved for by
#: generator.analysis.simulate.consistent_state, so that c(x0) = 0 (Newton, |g| < 1e-13)
#: and the velocity-level rows vanish too (a linear solve).
START = {"arm1_beta": 0.2, "arm2_beta": -0.1, "arm1_beta_dot": 0.3, "arm2_beta_dot": -0.2,
         "frame_w1": 0.05, "frame_w2": -0.03, "frame_th1_dot": 0.05, "frame_th2_dot": -0.03,
         "hub_rel_th1": 0.02, "hub_rel_th2": -0.01, "hub_rel_th3": 0.03,
         "slider1_beta": 0.05, "slider2_beta": -0.02, "slider1_beta_dot": 0.03,
         "slider2_beta_dot": -0.02}


def _start(variant):
    lib, m = cs.library(variant), cs.model_of(variant)
    p = lib.default_params()
    x = lib.operating_point(p)[0].copy()
    for k, val in START.items():
        if k in lib.state_names:
            x[lib.state_names.index(k)] = val
    return consistent_state(m, x, p), p


#: Rows that RK4 keeps to rounding: the mean frame's are linear first
#: integrals; the sliders move along the hub's principal axis 1, so the
#: products of inertia and the internal momentum r x v stay zero in hub axes
#: (the principal and Tisserand frames are the hub's); in-plane arms keep
#: axis 3 principal (principal3).  Every other frame drifts at RK4's rate.
NO_DRIFT = {v for v, frame in FRAMES.items() if frame.startswith("mean")} | {
    v for v in FRAMES if v.startswith("samin_slider_")} | {"samin_inplane_principal3"}


def _demo(variant, x0, h, every):
    """The generated demo (fixed-step RK4 of the C rhs) from x0, no kick."""
    lib = cs.library(variant)
    exe = os.path.join(cs.variant_dir(variant), "build", "demo")
    args = [f"t_end={T_END}", f"h={h!r}", f"every={every}", "kick=0"]
    args += [f"{n}={float(v)!r}" for n, v in zip(lib.state_names, x0)]
    r = subprocess.run([exe] + args, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].split(",") == ["t"] + lib.state_names + ["E"]
    data = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    return data[:, 0], data[:, 1:-1], r.stderr


@pytest.mark.parametrize("variant", SAMIN)
def test_rk4_of_the_c_rhs_keeps_the_constraints_and_matches_cvodes(root, variant):
    """RK4 (the generated demo, h = 0.01 and 0.02, 4 s) of the C rhs against
    CVODES on the same ODE (model.simulate, rtol 1e-11), from a consistent
    state with flapping arms and a nutating frame.

    States: the RK4 error e_h ~ C h^4, so the difference from CVODES must be
    the step-doubling estimate |x_2h - x_h| / 15 (within a factor 2, plus the
    ~1e-9 floor of the reference) -- a wrong rhs would shift both runs alike
    and fail this.

    Constraints: the index reduction has no Baumgarte terms, A v' = r with r =
    -(d/dt A) v exactly, so along the exact flow the velocity-level residual
    a(x) is a first integral and g stays at g(x0) = 0: c(x(t)) = 0.  RK4
    leaves c(x_h) = c(x_h) - c(x) ~ C_x e_h, so |c_i| <= 2 sum_j |dc_i/dx_j|
    |e_j| + 1e-12 of the terms of c (rounding).  The mean frame's constraint
    I theta' + Z^T beta = 0 is linear in q, its rate linear in v: linear
    first integrals, which every Runge-Kutta method keeps exactly, so there
    |c| stays at rounding (1e-12 of its terms) even at 2h; for the nonlinear
    principal / tisserand rows the drift is RK4's and falls ~16x from 2h to h
    (except the NO_DRIFT frames, whose rows stay satisfied identically).
    Measured: state error 4.2e-8 .. 4.8e-8 at h for the flap and in-plane
    arms, 1.3e-6 for the sliders' stiffer spring (est. within 1 %, 15.8x at 2h);
    |c| 9e-15 .. 3e-14 for the mean frame (linear bound 1.1e-6), 1.5e-8
    (principal, principal3) and 3.7e-9 (tisserand), 16x more at 2h, each
    <= 0.16 of its bound.
    """
    lib, m = cs.library(variant), cs.model_of(variant)
    eq = m.equations()
    x0, p = _start(variant)
    if lib.nz:
        assert np.max(np.abs(lib.constraints(0.0, x0, p))) < 1e-12
    tr = m.simulate(T_END, DT, x0=x0)
    assert np.allclose(tr.x[0], x0, rtol=0, atol=1e-14)        # already consistent
    runs = {h: _demo(variant, x0, h, round(DT / h)) for h in (H, 2 * H)}
    for h, (t, X, _) in runs.items():
        assert np.allclose(t, tr.t)
    e = {h: np.abs(X - tr.x) for h, (_, X, _) in runs.items()}
    rel = {h: float(np.max(e[h] / (1 + np.abs(tr.x)))) for h in e}
    est = np.max(np.abs(runs[2 * H][1] - runs[H][1]) / (1 + np.abs(tr.x))) / 15
    assert rel[H] <= 2 * est + 1e-9, (rel, est)
    assert rel[H] >= 0.5 * est or rel[H] <= 1e-9, (rel, est)
    assert rel[2 * H] >= 8 * rel[H] or rel[H] <= 1e-9, rel
    # in RK4's asymptotic range: a priori T w (h w)^4 / 120 of the amplitude,
    # ~1e-6 for the sliders' spring mode (w ~ 9 rad/s, measured 1.3e-6)
    assert rel[H] <= 5e-6, rel
    if not lib.nz:
        return
    Cx = _num(ca.Function("cx", [eq.t, eq.x, eq.p], [ca.jacobian(eq.cpos, eq.x)]), 0.0, x0, p)[0]
    cmax, floor = {}, 0.0
    for h, (t, X, err) in runs.items():
        C = np.array([lib.constraints(tk, xk, p) for tk, xk in zip(t, X)])
        # rounding of the terms of c (each ~ |dc/dx| max|x|: a term may
        # multiply a state that is zero here), plus the residual c(x0) that
        # consistent_state left
        floor = max(floor, 1e-12 * np.max([np.abs(Cx) @ np.full(lib.nx, np.max(np.abs(xk))) for xk in X])
                    + float(np.max(np.abs(lib.constraints(0.0, x0, p)))))
        bound = 2 * e[h] @ np.abs(Cx).T + floor
        assert np.all(np.abs(C) <= bound), (h, np.max(np.abs(C) / bound))
        cmax[h] = float(np.max(np.abs(C)))
        shown = float(re.search(r"= (\S+)$", err.strip()).group(1))      # the demo's monitor
        assert abs(shown - cmax[h]) <= 1e-2 * cmax[h] + 1e-300
    if variant in NO_DRIFT:
        assert cmax[2 * H] <= floor and cmax[H] <= floor, cmax
    else:
        # the nonlinear rows do drift, at RK4's rate (rounding would not
        # fall 8x when h is halved)
        assert cmax[2 * H] >= 8 * cmax[H] > 0, cmax
