"""Shared set-up of the C export tests (test_codegen*.py, test_fmu.py).

Everything expensive happens once per session and is cached here (the test
modules import the same cache): the catalogue plus five extra variants (the
double pendulum with compressed-column Jacobians, a constrained Cartesian
pendulum that exercises the KKT path, an oscillator without inputs or
parameters, the angle form of samin_flap in the mean frame: a constrained
all-Lagrange model, and hub_beams: a hub with beams and a plate on the
structured path) are generated into one temporary folder, and each is
built once with ``make`` under the strictest flags (``-std=c99 -Wall -Wextra
-Werror -pedantic``, -O2, or -O1 for a CasADi unit above 256 KB), which
yields the demo and the shared library loaded by ctypes.  A test module may
ask for a subset (:func:`setup`): each variant is generated and built once,
on first request.
"""
import os
import subprocess
from concurrent.futures import ThreadPoolExecutor

import casadi as ca
import numpy as np

import generator
import models
import structured_models
from generator import codegen
from generator.app import export
from generator import Model

STRICT = "-std=c99 -Wall -Wextra -Werror -pedantic"
_CACHE = {}


def cartesian_pendulum():
    """A point mass on a rod, in Cartesian coordinates with the holonomic
    constraint x^2 + y^2 = l^2: the constrained (KKT) path of the C code."""
    m = Model("cart_pendulum", "point mass on a rod in Cartesian coordinates (holonomic constraint)")
    mass = m.parameter("m", 1.0, "kg", "mass of the bob", ">0")
    length = m.parameter("l", 1.0, "m", "rod length", ">0")
    g = m.parameter("g", 9.81, "m/s^2", "gravitational acceleration", ">=0")
    F = m.input("F", "N", "horizontal force on the bob")
    x, xd = m.coordinate("bob", "x", "m", "horizontal position")
    y, yd = m.coordinate("bob", "y", "m", "vertical position (up positive)")
    m.add_kinetic_energy(0.5 * mass * (xd ** 2 + yd ** 2))
    m.add_potential_energy(mass * g * y)
    m.add_power(F * xd)
    m.add_holonomic_constraint("rod", x ** 2 + y ** 2 - length ** 2)
    m.add_output("r", ca.sqrt(x ** 2 + y ** 2), "m", "distance of the bob from the pivot")
    m.set_operating_point({"bob_y": -length}, kind="equilibrium", doc="hanging at rest")
    return m


def oscillator():
    """No inputs, no parameters, no operating point: the empty-array paths."""
    m = Model("osc", "unit oscillator with no inputs and no parameters")
    q, qd = m.coordinate("mass", "x", "m", "position")
    m.add_kinetic_energy(0.5 * qd ** 2)
    m.add_potential_energy(0.5 * q ** 2)
    return m


def coupled_probe():
    """Two coordinates with T = (a^2 q1'^2 + 2 a b k q1' q2' + b^2 q2'^2) / 2,
    k = sqrt(1 - eps): M = [[a^2, a b k], [a b k, b^2]], pivots a^2 and
    b^2 eps in the elimination order (q1, q2), so pivot 2 over M_22 is eps
    whatever the scales a and b (the units of q1 and q2): the pivot test
    d_k > FLEXGEN_PIVOT_TOL |M_kk| fails exactly for eps <= FLEXGEN_PIVOT_TOL
    (closed form), inside every parameter domain."""
    m = Model("coupled_probe", "two coupled coordinates of very different scales")
    eps = m.parameter("eps", 0.5, "1", "independent fraction of coordinate 2", ">0")
    a = m.parameter("a", 1e6, "1", "scale of coordinate 1", ">0")
    b = m.parameter("b", 1e-6, "1", "scale of coordinate 2", ">0")
    q, qd = zip(*[m.coordinate("c", f"q{i}", "m", f"coordinate {i}") for i in (1, 2)])
    k = ca.sqrt(1 - eps)
    m.add_kinetic_energy(0.5 * (a ** 2 * qd[0] ** 2 + 2 * a * b * k * qd[0] * qd[1]
                                + b ** 2 * qd[1] ** 2))
    m.add_potential_energy(0.5 * (q[0] ** 2 + q[1] ** 2))
    return m


def _jobs():
    """(variant, model factory, jacobian mode)."""
    out = [(v, (lambda n=n, o=o: generator.load(n, **o)), "auto") for n, o, v in models.VARIANTS]
    out.append(("dp_sparse", lambda: generator.load("double_pendulum"), "sparse"))
    out.append(("cart_pendulum", cartesian_pendulum, "auto"))
    out.append(("osc", oscillator, "auto"))
    out.append(("coupled_probe", coupled_probe, "auto"))
    out.append(("hub_beams", structured_models.hub_beams, "auto"))      # the structured path (issue 14)
    out.append(("samin_flap_mean_angle",
                lambda: generator.load("samin_flap", frame="mean", form="angle"), "auto"))
    return out


#: Built only when a test asks for them: the coupled probe's scales (1e6 and
#: 1e-6) are chosen for the pivot test, not for generic finite differences.
ON_DEMAND = ("coupled_probe",)
VARIANTS = [v for v, _, _ in _jobs() if v not in ON_DEMAND]


def model_of(variant):
    return _CACHE["models"][variant]


def variant_dir(variant):
    return os.path.join(_CACHE["root"], variant)


def make_flags(directory, variant):
    """Strict flags; the Makefile's LARGE_CFLAGS adds -O1 to the units over
    LARGE_UNIT_BYTES (as generator.codegen.build.default_opt does)."""
    return [f"CFLAGS={STRICT} -O2", f"CASADI_CFLAGS={STRICT} -O2"]


def _build(variant):
    d = variant_dir(variant)
    r = subprocess.run(["make", "-s", "-j2", "-C", d] + make_flags(d, variant)
                       + ["build/demo", "shared"], capture_output=True, text=True)
    return variant, r


def setup(tmp_path_factory, variants=None):
    """Generate and build ``variants`` (default: all of VARIANTS) once per
    session, each at most once whoever asks first; returns the root folder."""
    if "root" not in _CACHE:
        _CACHE.update(root=str(tmp_path_factory.mktemp("codegen")), models={}, builds={})
    root = _CACHE["root"]
    wanted = VARIANTS if variants is None else list(variants)
    jobs = {v: (f, mode) for v, f, mode in _jobs()}
    todo = [v for v in wanted if v not in _CACHE["models"]]
    for variant in todo:
        factory, mode = jobs[variant]
        m = factory()
        os.makedirs(os.path.join(root, variant))
        export.write_variant(m, os.path.join(root, variant), variant, mode)
        _CACHE["models"][variant] = m
    with ThreadPoolExecutor(max_workers=2) as ex:
        _CACHE["builds"].update(ex.map(_build, todo))
    return root


def build_result(variant):
    return _CACHE["builds"][variant]


def library(variant):
    """The ctypes wrapper of the variant's ``make shared`` library."""
    d = variant_dir(variant)
    r = build_result(variant)
    assert r.returncode == 0, r.stdout + r.stderr
    return codegen.load(d, library=os.path.join(d, "build", f"lib{variant}.so"))


def random_point(lib, seed, scale=0.4):
    rng = np.random.default_rng(seed)
    x = scale * rng.standard_normal(lib.nx)
    u = scale * rng.standard_normal(lib.nu)
    return x, u, lib.default_params()


def kick_state(lib, p, kick=0.1):
    """The demo's initial state: the operating point with every speed + kick."""
    x0, u0 = lib.operating_point(p)
    x0 = x0.copy()
    x0[lib.nq:] += kick
    return x0, u0
