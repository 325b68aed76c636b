"""Generated C: compiles strictly, links with another model, equals CasADi and
finite differences, its demo matches the Python integrator.

Set-up (generation + one strict build per variant) is in codegen_support.
"""
import os
import re
import shutil
import subprocess

import casadi as ca
import numpy as np
import pytest

import codegen_support as cs
from generator.core import derivatives
from generator.codegen.build import variant_sources

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None or shutil.which("make") is None,
                                reason="needs gcc and make")


@pytest.fixture(scope="session")
def root(tmp_path_factory):
    return cs.setup(tmp_path_factory)


@pytest.fixture(scope="session", params=cs.VARIANTS)
def variant(request, root):
    return request.param


# ----- compilation -----------------------------------------------------------------

def test_every_unit_compiles_with_strict_flags(variant):
    """v.c, the CasADi units v_casadi*.c and demo.c under -std=c99 -Wall
    -Wextra -Werror -pedantic (-O2; a CasADi unit above 256 KB at -O1),
    through the generated Makefile."""
    r = cs.build_result(variant)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stderr.strip() == "", r.stderr    # not even a warning
    objs = [s[:-2] + ".o" for s in variant_sources(cs.variant_dir(variant))]
    for f in ["demo", f"lib{variant}.so", "demo.o"] + objs:
        assert os.path.exists(os.path.join(cs.variant_dir(variant), "build", f))


def test_headers_compile_as_cplusplus(variant, tmp_path):
    d = cs.variant_dir(variant)
    src = tmp_path / "t.cpp"
    src.write_text(f'#include "{variant}.h"\n#include "{variant}_casadi.h"\n#include "{variant}.h"\n'
                   f"int main() {{ double p[{variant.upper()}_NP + 1]; {variant}_default_params(p);"
                   f" return FLEXGEN_OK; }}\n")
    r = subprocess.run(["g++", "-Wall", "-Wextra", "-Werror", "-pedantic", f"-I{d}", "-c", str(src),
                        "-o", str(tmp_path / "t.o")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_two_models_link_into_one_binary(root, tmp_path):
    """Every exported symbol carries its variant's prefix: all variants link
    together, and nm shows no global symbol without the prefix."""
    main = ["#include <stdio.h>"]
    body = []
    objs = []
    for v in cs.VARIANTS:
        d = cs.variant_dir(v)
        main.append(f'#include "{v}.h"')
        mine = [os.path.join(d, "build", s[:-2] + ".o") for s in variant_sources(d)]
        objs += mine
        V = v.upper()
        with open(os.path.join(d, f"{v}.h")) as fh:       # the contract: only _w above the stack bound
            plain = f"No plain {v}_operating_point:" not in fh.read()
        op = f"{v}_operating_point(p, x, u)" if plain else f"{v}_operating_point_w(p, x, u, w_{v})"
        if not plain:
            main.append(f"static double w_{v}[{V}_WORK_SIZE];")
        body.append(f"  {{ double p[{V}_NP + 1], x[{V}_NX], u[{V}_NU + 1], xd[{V}_NX];\n"
                    f"    {v}_default_params(p); {op};\n"
                    f"    if ({v}_rhs(0.0, x, u, p, xd) != FLEXGEN_OK) return 1;\n"
                    f'    printf("{v} %g\\n", xd[0]); }}')
        out = subprocess.run(["nm", "-g", "--defined-only"] + mine,
                             capture_output=True, text=True, check=True).stdout
        syms = [ln.split()[-1] for ln in out.splitlines() if re.match(r"^[0-9a-f]+ [A-Z] ", ln)]
        assert syms and all(s.startswith(v + "_") for s in syms), \
            [s for s in syms if not s.startswith(v + "_")]
    (tmp_path / "main.c").write_text("\n".join(main) + "\nint main(void)\n{\n" + "\n".join(body)
                                     + "\n  return 0;\n}\n")
    incs = [f"-I{cs.variant_dir(v)}" for v in cs.VARIANTS]
    exe = str(tmp_path / "both")
    subprocess.run(["gcc"] + cs.STRICT.split() + incs + ["-o", exe, str(tmp_path / "main.c")] + objs
                   + ["-lm"], check=True, capture_output=True, text=True)
    r = subprocess.run([exe], capture_output=True, text=True)
    assert r.returncode == 0 and len(r.stdout.splitlines()) == len(cs.VARIANTS)


def test_size_of_each_variant(root):
    """Each variant's C stays under 3 MB."""
    for v in cs.VARIANTS:
        d = cs.variant_dir(v)
        size = sum(os.path.getsize(os.path.join(d, f)) for f in os.listdir(d) if f.endswith((".c", ".h")))
        assert size < 3e6, (v, size)


# ----- values against CasADi ------------------------------------------------------------

def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.ndim <= 1 or b.ndim <= 1 or 1 in b.shape:   # vectors: CasADi's are columns
        a, b = a.ravel(), b.ravel()
    assert a.shape == b.shape
    if a.size == 0:
        return 0.0
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def _casadi(variant):
    m = cs.model_of(variant)
    return m, m.functions(), m.equations()


#: C and CasADi evaluate the same expression graph (CasADi's virtual machine
#: vs compiled C without FP contraction, -std=c99); they agree to a few ulps.
#: 1e-12 relative to the largest entry leaves a margin of ~1e4 ulps.
TOL_CASADI = 1e-12


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_c_equals_casadi(variant, seed):
    lib = cs.library(variant)
    m, F, eq = _casadi(variant)
    x, u, p = cs.random_point(lib, seed)
    t = 0.37
    assert _rel(lib.rhs(t, x, u, p), F["rhs"](t, x, u, p)[0]) <= TOL_CASADI
    Jr = [np.array(a, float).reshape(lib.nx, -1) for a in F["jac"](t, x, u, p)[:3]]
    J = lib.jac(t, x, u, p)
    for a, b in zip(J, Jr):
        assert _rel(a, b) <= TOL_CASADI
    Jall = np.hstack(Jr)
    rng = np.random.default_rng(100 + seed)
    s = rng.standard_normal(Jall.shape[1])
    xd, jv = lib.jvp(t, x, u, p, s[:lib.nx], s[lib.nx:lib.nx + lib.nu], s[lib.nx + lib.nu:])
    assert _rel(jv, Jall @ s) <= TOL_CASADI
    assert _rel(xd, F["rhs"](t, x, u, p)[0]) <= TOL_CASADI
    b = rng.standard_normal(lib.nx)
    assert _rel(np.concatenate(lib.vjp(t, x, u, p, b)), Jall.T @ b) <= TOL_CASADI
    A, B = lib.linearize(t, x, u, p)
    assert _rel(A, Jr[0]) <= TOL_CASADI and _rel(B, Jr[1]) <= TOL_CASADI
    assert _rel(lib.mass_matrix(t, x, p), F["mass_matrix"](t, x, p)[0]) <= TOL_CASADI
    assert _rel(lib.forcing(t, x, u, p), F["forcing"](t, x, u, p)) <= TOL_CASADI
    assert _rel(lib.energy(t, x, p), F["energy"](t, x, p)) <= TOL_CASADI
    assert _rel(lib.momentum(t, x, p), F["momentum"](t, x, p)) <= TOL_CASADI
    assert _rel(lib.outputs(t, x, u, p), F["outputs"](t, x, u, p)) <= TOL_CASADI


def test_structured_vehicle_with_sparse_jacobians(tmp_path):
    """hub_beams (43 states, the structured path) written with
    jacobian="sparse": the structured rhs, jvp and staged vjp (its forward
    pass in the base unit) beside the straight-line compressed-column jac,
    so no jac_local unit; the C (-Werror) equals the CasADi Functions of the
    same layout (TOL_CASADI), and the jac's blocks equal the dense table's."""
    from generator.app import export
    from generator.codegen import build
    from generator.core import functions
    import structured_models as sm
    m = sm.hub_beams()
    d = str(tmp_path)
    export.write_variant(m, d, "hbs", "sparse")
    assert not any("jac_local" in n for n in variant_sources(d))
    lib = build.load(d, extra=("-Werror",))
    F = functions.build(m.equations(), "sparse")
    x, u, p = cs.random_point(lib, 3)
    t = 0.37
    assert _rel(lib.rhs(t, x, u, p), F["rhs"](t, x, u, p)[0]) <= TOL_CASADI
    b = np.random.default_rng(5).standard_normal(lib.nx)
    for a, r in zip(lib.vjp(t, x, u, p, b), F["vjp"](t, x, u, p, b)[:3]):
        assert _rel(a, r) <= TOL_CASADI
    for a, r in zip(lib.jac(t, x, u, p), m.functions()["jac"](t, x, u, p)[:3]):
        assert _rel(a, np.array(r, float).reshape(lib.nx, -1)) <= TOL_CASADI


def test_operating_point_params_and_names(variant):
    lib = cs.library(variant)
    m, F, eq = _casadi(variant)
    p = np.array(m.param_vector(), float)
    assert np.array_equal(lib.default_params(), p)
    assert lib.check_params(p, check=False) == (0, -1)
    from generator.core.linearize import operating_point_expr
    x0t, u0, _ = operating_point_expr(m, eq)
    x0r, u0r = (np.array(a, float).ravel() for a in ca.Function("op", [eq.t, eq.p], [x0t, u0])(0, p))
    x0, u0c = lib.operating_point(p)
    assert _rel(x0, x0r) <= TOL_CASADI and _rel(u0c, u0r) <= TOL_CASADI
    assert lib.state_names == m.state_names and lib.state_units == m.state_units
    assert lib.input_names == m.input_names and lib.param_names == m.param_names
    assert lib.output_names == m.output_names
    assert lib.param_units == [q.unit for q in m.params]
    for k, n in enumerate(m.param_names):
        assert lib.param_index(n) == k
    assert lib.param_index("no_such_parameter") == -1


def test_sparse_layout_is_compressed_column():
    lib = cs.library("dp_sparse")
    dense = cs.library("double_pendulum")
    assert lib.sparse and not dense.sparse
    x, u, p = cs.random_point(lib, 5)
    nz = lib.jac(0.0, x, u, p, dense=False)
    assert [len(a) for a in nz] == [lib.nnz[w] for w in "xup"]
    assert lib.nnz["x"] < lib.nx * lib.nx         # kinematic rows are sparse
    for a, b in zip(lib.jac(0.0, x, u, p), dense.jac(0.0, x, u, p)):
        assert np.array_equal(a, b)


def test_jvp_costs_about_three_rhs(variant):
    """jvp reuses the factorization (forward mode on the implicit form + one
    KKT solve): its CasADi function, which also returns xdot, has at most
    3.5x the operations of rhs (dense J*v would be far more for large
    models).  Measured: 2.3-3.2x on the catalogue."""
    m, _, eq = _casadi(variant)
    nx, nu, np_ = eq.nx, eq.u.numel(), eq.p.numel()
    args = [eq.t, eq.x, eq.u, eq.p]
    rhs = ca.Function("r", args, [eq.xdot])
    dx, du, dp = ca.SX.sym("dx", nx), ca.SX.sym("du", nu), ca.SX.sym("dp", np_)
    jvp = ca.Function("j", args + [dx, du, dp], [eq.xdot, derivatives.jvp(eq, dx, du, dp)])
    xb = ca.SX.sym("xb", nx)
    vjp = ca.Function("v", args + [xb], list(derivatives.vjp(eq, xb)))
    assert jvp.n_instructions() <= 3.5 * rhs.n_instructions()
    assert vjp.n_instructions() <= 3.5 * rhs.n_instructions()


# ----- values against finite differences ------------------------------------------------

def _fd_study(f, z, dz, hs):
    """Central differences (f(z + h dz) - f(z - h dz)) / 2h for every h in hs."""
    return [(f(z + h * dz) - f(z - h * dz)) / (2 * h) for h in hs]


def _richardson(fd):
    """Richardson's extrapolation of consecutive decades of ``fd`` (steps h and
    h/10): (100 D(h/10) - D(h)) / 99 cancels the h^2 term of the error."""
    return [(100 * fd[k + 1] - fd[k]) / 99 for k in range(len(fd) - 1)]


#: Step-size study: the central-difference error is ~ h^2 |f'''|/6 (truncation)
#: + eps |f| / h (rounding), minimal near h ~ eps^(1/3) ~ 6e-6 with an error
#: ~ eps^(2/3) ~ 4e-11 relative.  The test evaluates h = 1e-2 ... 1e-8, checks
#: that the error falls like h^2 over a decade of h (the difference is
#: consistent with the derivative) and that the best step agrees with the C
#: derivative (or Richardson's extrapolation of two steps) to FD_TOL, a decade
#: above the rounding floor of ~1e-10 for
#: states of size ~1 and parameters up to ~1e3.
FD_STEPS = [1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8]
FD_TOL = 1e-8


def test_derivatives_equal_central_differences(variant):
    lib = cs.library(variant)
    x, u, p = cs.random_point(lib, 11, scale=0.3)
    t = 0.2
    nx, nu = lib.nx, lib.nu
    z = np.concatenate([x, u, p])
    zs = np.maximum(1.0, np.abs(z))          # steps relative to each variable's size

    def f(zz):
        return lib.rhs(t, zz[:nx], zz[nx:nx + nu], zz[nx + nu:])
    J = np.hstack(lib.jac(t, x, u, p))
    rng = np.random.default_rng(3)
    d = rng.standard_normal(z.size) * zs
    fd = _fd_study(f, z, d, FD_STEPS)
    exact = J @ d
    errs = [_rel(a, exact) for a in fd]
    # second order: some decade of h, starting a decade above the rounding
    # floor (~1e-10), cuts the error > 30x (first order would give 10x; h =
    # 1e-2 may be outside the asymptotic range on a strongly nonlinear
    # variant, so not only the first decade)
    assert errs[0] < FD_TOL or any(errs[k + 1] < errs[k] / 30 for k in range(len(errs) - 1)
                                   if errs[k] > 1e-9), errs
    # Richardson's extrapolation of consecutive decades, (100 D(h/10) - D(h)) / 99,
    # cancels the h^2 term: it reaches FD_TOL on a variant whose third
    # derivative is large at the random point (samin_slider_principal: the
    # principal-axis frame near an inertia degeneracy, errors 1.15e5 h^2,
    # so plain differences bottom out at ~1e-8 where rounding takes over)
    fd += _richardson(fd)
    errs += [_rel(a, exact) for a in fd[len(errs):]]
    assert min(errs) <= FD_TOL, errs
    # jvp along the same direction, vjp by the dot-product identity, linearize per column
    xd, jv = lib.jvp(t, x, u, p, d[:nx], d[nx:nx + nu], d[nx + nu:])
    best = fd[int(np.argmin(errs))]
    assert _rel(jv, best) <= FD_TOL
    b = rng.standard_normal(nx)
    zbar = np.concatenate(lib.vjp(t, x, u, p, b))
    assert abs(zbar @ d - b @ best) <= FD_TOL * max(1.0, np.abs(b) @ np.abs(best))
    # Columns of A, B: the rounding error eps |f| / h does not shrink with a
    # small column, so each is compared relative to the largest scaled
    # Jacobian entry (a column 1e-4 of the others is checked to ~1e-4 of itself).
    A, B = lib.linearize(t, x, u, p)
    AB = np.hstack([A, B]) * zs[:nx + nu]
    scale = max(float(np.max(np.abs(AB))), 1e-300)
    for j in range(nx + nu):
        e = np.zeros(z.size)
        e[j] = zs[j]
        fd_j = _fd_study(f, z, e, FD_STEPS[2:5])
        errs_j = [float(np.max(np.abs(a - AB[:, j]))) / scale for a in fd_j + _richardson(fd_j)]
        assert min(errs_j) <= FD_TOL, (j, errs_j)


# ----- the demo ----------------------------------------------------------------------

def _run_demo(variant, args):
    d = cs.variant_dir(variant)
    r = subprocess.run(["make", "-s", "-C", d] + cs.make_flags(d, variant)
                       + ["demo", f"DEMO_ARGS={args}"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    lines = r.stdout.splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith("t,"))
    header = lines[k].split(",")
    data = np.array([[float(v) for v in ln.split(",")] for ln in lines[k + 1:]])
    return header, data


#: The demo's default step h (metadata c_api.demo_step) is at most 1e-3 and
#: 0.05 / rho(A).  A priori, RK4's global error over T is ~ T rho (h rho)^4 / 120
#: times the amplitude of the fastest mode (here ~ the 0.1 kick of the speeds):
#: ~1e-10 for the catalogue's slow models (rho <= 25 /s, h = 1e-3) and ~5e-6 for
#: the stiff cantilever plate (rho = 3250 /s, h = 1e-5).  The tolerance is
#: 1e-7 * (1 + |x|) plus 10x that estimate; CVODES (the reference) runs at rtol
#: 1e-11.  A run at 2h confirms that the difference is RK4's truncation error
#: (about 16x larger, at least 4x), unless both are within 1e-9 of the
#: reference, whose own error at rtol 1e-11 over angles of ~20 rad is ~1e-10.
DEMO_TOL = 1e-7


def test_demo_matches_python_integrator(variant):
    """(Constrained variants: ``simulate`` first makes the kicked start
    consistent with the constraints; the demo gets that state explicitly.)"""
    lib = cs.library(variant)
    m = cs.model_of(variant)
    T, dt = 2.0, 0.5
    h = lib.meta["c_api"]["demo_step"]
    p = lib.default_params()
    x0, u0 = cs.kick_state(lib, p)
    start = ""
    if lib.nz:
        from generator.analysis.simulate import consistent_state
        x0 = consistent_state(m, x0, p)
        start = " kick=0 " + " ".join(f"{n}={float(val)!r}" for n, val in zip(lib.state_names, x0))
    header, data = _run_demo(variant, f"t_end={T} h={h!r} every={round(dt / h)}" + start)
    assert header == ["t"] + lib.state_names + ["E"]
    tr = m.simulate(T, dt, x0=x0)
    assert np.allclose(data[:, 0], tr.t)
    A, _ = lib.linearize(0.0, x0, u0, p)
    rho = float(np.max(np.abs(np.linalg.eigvals(A))))
    tol = DEMO_TOL + 10 * T * rho * (h * rho) ** 4 / 120 * 0.1
    err = np.max(np.abs(data[:, 1:-1] - tr.x) / (1 + np.abs(tr.x)))
    assert err <= tol, (err, tol)
    assert np.max(np.abs(data[:, -1] - tr.energy["T"] - tr.energy["V"])
                  / (1 + np.abs(tr.energy["E"]))) <= tol
    _, coarse = _run_demo(variant, f"t_end={T} h={2 * h!r} every={round(dt / h / 2)}" + start)
    err2 = np.max(np.abs(coarse[:, 1:-1] - tr.x) / (1 + np.abs(tr.x)))
    assert err2 >= 4 * err or err2 <= 1e-9, (err, err2)


def test_demo_rejects_bad_arguments(root):
    d = cs.variant_dir("rigid_body")
    exe = os.path.join(d, "build", "demo")
    for args, code in ((["I1=-1"], 2), (["I1=1", "I2=1", "I3=10"], 2), (["nope=1"], 2), (["h"], 2)):
        r = subprocess.run([exe] + args, capture_output=True, text=True)
        assert r.returncode == code and r.stderr.startswith("demo:"), (args, r)
    r = subprocess.run([exe, "t_end=0.01", "body_w1=nan"], capture_output=True, text=True)
    assert r.returncode == 1 and "status 2" in r.stderr
