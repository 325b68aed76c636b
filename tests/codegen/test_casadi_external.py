"""``make casadi`` builds a library that ``casadi.external()`` loads: the
wrappers ``<v>_external_<name>`` (outputs + status), their derivatives for
rhs (fwd1_/adj1_), and the raw CasADi functions, all compiled with
casadi_int = long long int.  Values are compared with the Python function
table ``Model.functions()`` (CasADi's virtual machine on the same
expressions, no common-subexpression merging): 1e-13 relative."""
import os
import shutil
import subprocess

import casadi as ca
import numpy as np
import pytest

import codegen_support as cs
from generator.core import functions
from generator.core.status import MASS_NOT_PD, NONFINITE, OK, BAD_PARAM

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None or shutil.which("make") is None,
                                reason="needs gcc and make")
#: dense (gyrostat, with an input and conditions), compressed-column Jacobians
#: (dp_sparse), constrained (cart_pendulum: dae_residual, multipliers),
#: explicitly time-dependent (rigid_libration: a prescribed Kepler orbit)
VARIANTS = ["gyrostat", "dp_sparse", "cart_pendulum", "rigid_libration"]
TOL = 1e-13


@pytest.fixture(scope="module")
def libs(tmp_path_factory):
    cs.setup(tmp_path_factory, VARIANTS)
    out = {}
    for v in VARIANTS:
        d = cs.variant_dir(v)
        r = subprocess.run(["make", "-s", "-C", d, "casadi", f"CFLAGS={cs.STRICT} -O1",
                            f"CASADI_CFLAGS={cs.STRICT} -O1"], capture_output=True, text=True)
        assert r.returncode == 0 and r.stderr.strip() == "", r.stdout + r.stderr
        out[v] = os.path.join(d, "build", f"lib{v}_casadi.so")
    return out


def _rel(a, b):
    a, b = np.array(ca.DM(a), float), np.array(ca.DM(b), float)
    return float(np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))) if b.size else 0.0


def _call(f, *args):
    """All outputs of ``f`` as a list (also for a single-output Function)."""
    return f.call([ca.DM(a) for a in args])


def _point(variant, seed):
    m = cs.model_of(variant)
    eq = m.equations()
    rng = np.random.default_rng(seed)
    x = 0.3 * rng.standard_normal(eq.nx)
    if variant == "cart_pendulum":
        x[1] -= 1.0                      # away from the pivot (A = 0 there)
    u = 0.3 * rng.standard_normal(eq.u.numel())
    return m, x, u, np.array(m.param_vector(), float)


@pytest.mark.parametrize("variant", VARIANTS)
def test_external_wrappers_equal_the_python_functions(libs, variant):
    m, x, u, p = _point(variant, 3)
    F = m.functions()
    lib = libs[variant]
    ext = {k: ca.external(f"{variant}_external_{k}", lib)
           for k in ("rhs", "jac", "jvp", "vjp", "mass_matrix", "forcing", "energy", "outputs",
                     "operating_point")}
    assert ext["rhs"].name_out() == ["xdot", "status"]
    r = _call(ext["rhs"], 0.2, x, u, p)
    assert _rel(r[0], _call(F["rhs"], 0.2, x, u, p)[0]) <= TOL and float(r[1]) == OK
    J, Jr = _call(ext["jac"], 0.2, x, u, p), _call(F["jac"], 0.2, x, u, p)
    mode = "sparse" if variant == "dp_sparse" else "auto"
    layout = functions.build(m.equations(), mode)["jac"]      # the variant's Jacobian layout
    for k in range(3):
        assert ext["jac"].sparsity_out(k) == layout.sparsity_out(k)
        assert _rel(ca.densify(J[k]), ca.densify(Jr[k])) <= TOL
    assert float(J[3]) == OK
    seeds = [np.ones(len(x)), np.ones(len(u)), 0.1 * np.ones(len(p))]
    xb = np.linspace(-1, 1, len(x))
    cases = {"jvp": ((0.2, x, u, p, *seeds), [1]), "vjp": ((0.2, x, u, p, xb), [0, 1, 2]),
             "mass_matrix": ((0.2, x, p), [0]), "forcing": ((0.2, x, u, p), [0]),
             "energy": ((0.2, x, p), [0]), "operating_point": ((p,), [0, 1])}
    if m.outputs:
        cases["outputs"] = ((0.2, x, u, p), [0])
    for key, (args, idx) in cases.items():
        got, ref = _call(ext[key], *args), _call(F[key], *args)
        assert float(got[-1]) == OK, key
        for k in idx:
            assert _rel(got[k], ref[k]) <= TOL, (key, k)


@pytest.mark.parametrize("variant", VARIANTS)
def test_status_output_replaces_the_pivots(libs, variant):
    """A negative mass gives status MASS_NOT_PD (the raw function returns
    pivots instead); a NaN input NONFINITE; check_params reports the index."""
    m, x, u, p = _point(variant, 4)
    rhs = ca.external(f"{variant}_external_rhs", libs[variant])
    raw = ca.external(f"{variant}_casadi_rhs", libs[variant])
    assert raw.name_out()[:3] == ["xdot", "pivots", "pivot_scale"]
    q = p.copy()
    q[0] *= -1.0                         # I1, m1 or m: a mass or inertia
    assert float(rhs(0.0, x, u, q)[1]) == MASS_NOT_PD
    assert np.min(np.array(raw(0.0, x, u, q)[1])) <= 0.0
    xn = x.copy()
    xn[0] = np.nan
    assert float(rhs(0.0, xn, u, p)[1]) == NONFINITE
    cp = ca.external(f"{variant}_external_check_params", libs[variant])
    bad, st = cp(q)
    assert (float(st), int(bad)) == (BAD_PARAM, 0)
    bad, st = cp(p)
    assert (float(st), int(bad)) == (OK, -1)


@pytest.mark.parametrize("variant", VARIANTS)
def test_casadi_differentiates_through_the_external(libs, variant):
    """fwd1_/adj1_ of the rhs wrapper: CasADi's forward and reverse modes on
    an MX expression that calls it equal the implicit Jacobian of jac."""
    m, x, u, p = _point(variant, 5)
    rhs = ca.external(f"{variant}_external_rhs", libs[variant])
    X, U, P = (ca.MX.sym(n, k) for n, k in (("x", len(x)), ("u", len(u)), ("p", len(p))))
    xd = rhs(0.0, X, U, P)[0]
    fwd = ca.Function("f", [X, U, P], [ca.jacobian(xd, X), ca.jacobian(xd, U), ca.jacobian(xd, P)])
    w = ca.DM(np.linspace(0.5, 1.5, len(x)))
    rev = ca.Function("r", [X, U, P], [ca.gradient(ca.dot(w, xd), X)])
    Jr = m.functions()["jac"](0.0, x, u, p)
    for a, b in zip(fwd(x, u, p), Jr[:3]):
        assert _rel(a, b) <= TOL
    assert _rel(rev(x, u, p), ca.mtimes(ca.DM(Jr[0]).T, w)) <= TOL


def test_constrained_wrappers(libs):
    """dae_residual vanishes at (xdot, z) = (rhs, multipliers) through the
    wrappers (1e-12 of the largest term)."""
    m, x, u, p = _point("cart_pendulum", 6)
    lib = libs["cart_pendulum"]
    rhs = ca.external("cart_pendulum_external_rhs", lib)
    mult = ca.external("cart_pendulum_external_multipliers", lib)
    dae = ca.external("cart_pendulum_external_dae_residual", lib)
    xd, z = rhs(0.0, x, u, p)[0], mult(0.0, x, u, p)[0]
    res = np.array(dae(0.0, x, xd, z, u, p)[0], float)
    assert np.max(np.abs(res)) <= 1e-12 * (1.0 + float(np.max(np.abs(np.array(xd)))))


def test_time_seed_of_a_time_dependent_model_is_nan(libs):
    """The C API has no d(xdot)/dt: for rigid_libration a nonzero time seed
    gives NaN (not a silently wrong 0) while the state derivatives stay
    exact; a time-invariant model's time derivative is an exact 0."""
    m, x, u, p = _point("rigid_libration", 7)
    rhs = ca.external("rigid_libration_external_rhs", libs["rigid_libration"])
    T, X = ca.MX.sym("t"), ca.MX.sym("x", len(x))
    xd = rhs(T, X, u, p)[0]
    f = ca.Function("f", [T, X], [ca.jacobian(xd, T), ca.jacobian(xd, X)])
    dt, dx = f(0.3, x)
    assert np.all(np.isnan(np.array(dt)))
    assert _rel(dx, m.functions()["jac"](0.3, x, u, p)[0]) <= TOL
    m, x, u, p = _point("gyrostat", 7)
    g = ca.external("gyrostat_external_rhs", libs["gyrostat"])
    dt = ca.Function("g", [T], [ca.jacobian(g(T, x, u, p)[0], T)])(0.3)
    assert np.all(np.array(dt) == 0.0)
