"""The FE catalogue models: fe_spinning_beam against spinning_beam (same
parameters, structural rebuild on --set), machine-independent generated C,
mesh-independent operation counts (200 and 2,000 nodes), and fe_spacecraft
(60 states; describe, linearize, stability, simulate with energy and
momentum conserved, generate and fmu)."""
import functools
import json
import os
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest

import generator
from generator import Frame, Model, add_fe_body, fe_beam
from generator.app import export
from generator.components import fe_reduce


def run(*args):
    r = subprocess.run([sys.executable, "-m", "generator", *args], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    return r.stdout


@functools.lru_cache(maxsize=None)
def load(name, **opts):
    return generator.load(name, **opts)


def freqs(m, params=None):
    ev = m.linearize(params=params).eigenvalues
    half = ev[(ev.imag > 1e-9) | ((np.abs(ev.imag) <= 1e-9) & (ev.real > 1e-12))]
    w2 = np.sort(np.real(-half ** 2))
    return np.sign(w2) * np.sqrt(np.abs(w2))


@pytest.mark.parametrize("stiffening", ["on", "off"])
def test_fe_spinning_beam_reproduces_spinning_beam(stiffening):
    """Same parameter names and meanings: at the defaults, at rest and at
    Omega = 2.5, R = 2 the FE model (20 elements, 4 modes per direction)
    gives spinning_beam's frequencies (4 clamped-free functions per
    direction) to the FE error (measured 6e-5 at rest, 2.5e-4 spinning)."""
    fe = load("fe_spinning_beam", stiffening=stiffening)
    ab = load("spinning_beam", stiffening=stiffening)
    assert set(fe.param_names) == {"R", "Omega"}
    assert {p.name for p in fe.structurals} == {"L", "rhoA", "EI_flap", "EI_chord"}
    for p in ({}, {"Omega": 0.0}, {"Omega": 2.5, "R": 2.0}):
        a, b = freqs(fe, p), freqs(ab, p)
        assert np.allclose(a, b, rtol=3e-3 if stiffening == "off" else 1e-3), (p, a, b)


def test_structural_parameters_rebuild_on_set():
    """--set EI_flap rebuilds the FE model (the eigen-decomposition), and the
    result matches spinning_beam at the same (runtime) EI_flap; the CLI's
    linearize --set does the same."""
    fe = load("fe_spinning_beam")
    rebuilt, rest = fe.rebuilt_for({"EI_flap": 500.0, "Omega": 0.5})
    assert rebuilt is not fe and rest == {"Omega": 0.5}
    a = freqs(rebuilt, rest)
    b = freqs(load("spinning_beam"), {"EI_flap": 500.0, "Omega": 0.5})
    assert np.allclose(a, b, rtol=1e-3)
    d = json.loads(run("linearize", "fe_spinning_beam", "--set", "EI_flap=500", "--set", "Omega=0.5", "--json"))
    ev = np.array([complex(*e) for e in d["eigenvalues"]])
    assert np.min(np.abs(ev - 1j * a[0])) < 1e-9 * a[0]


def test_fe_spinning_beam_generated_c_is_machine_independent(monkeypatch):
    """The generated C of fe_spinning_beam is byte-identical when scipy's
    eigensolver returns eigenpairs perturbed by 1e-9 (far more than builds
    and CPUs differ): the double-double refinement and the 12-digit
    rounding decide every constant.  (Its C is 0.23 MB: in generated/.)"""
    m1 = generator.load("fe_spinning_beam")
    f1 = export.variant_files(m1, "fe_spinning_beam")
    orig = fe_reduce._eigsh

    def perturbed(*a, **k):
        lam, X = orig(*a, **k)
        rng = np.random.default_rng(3)
        return lam * (1 + 1e-9 * rng.standard_normal(lam.size)), X + 1e-9 * rng.standard_normal(X.shape)
    monkeypatch.setattr(fe_reduce, "_eigsh", perturbed)
    f2 = export.variant_files(generator.load("fe_spinning_beam"), "fe_spinning_beam")
    assert f1.keys() == f2.keys()
    for k in f1:
        assert f1[k] == f2[k], k
    assert sum(len(v) for k, v in f1.items() if k.endswith((".c", ".h"))) < 3e6


@pytest.mark.slow
def test_operation_count_does_not_depend_on_the_mesh():
    """One body (a cantilever with torsion, stiffening, on a hub with a
    general rotation) at 200 and at 2,000 nodes (1,200 and 12,000 DOFs):
    the generated functions have the same instruction counts, since only
    the modal invariants enter the equations."""
    counts = []
    for ne in (199, 1999):
        d = fe_beam(10.0, ne, rhoA=2.0, EI_2=800.0, EI_3=400.0, GJ=300.0, rhoJ=0.05)
        assert d.nodes.shape[0] in (200, 2000)
        m = Model("mesh")
        w = ca.vertcat(*[m.parameter(f"w{i}", 0.1, "rad/s", "rate") for i in range(3)])
        add_fe_body(m, Frame(w), "f", data=d, modes=6, root=(1.0, 0.2, 0.0))
        m.set_operating_point({}, kind="nominal")
        F = m.functions()
        counts.append({k: F[k].n_instructions() for k in ("rhs", "jac", "jvp", "vjp", "mass_matrix", "energy")})
    assert counts[0] == counts[1], counts


def test_fe_spacecraft_sizes_and_linearization():
    """60 states at the defaults (hub attitude and wheel: 8; two arrays x 10
    modes, boom x 6: 52); the steady spin about the major axis is marginally
    stable (undamped), and its residual is zero (the relative equilibrium of
    the symmetric vehicle)."""
    m = load("fe_spacecraft")
    assert m.x.numel() == 60
    lin = m.linearize()
    assert lin.analysis()["verdict"] == "marginal"
    out = run("describe", "fe_spacecraft")
    assert "array_a_eta10" in out and "boom_eta6" in out and "T_wheel" in out


def test_fe_spacecraft_stability_with_servo_wheel():
    """The energy-momentum test (CLI stability) needs every coordinate but
    the frame's to be a deformation: with the servo wheel it applies, finds
    axis 3 the major axis and agrees with the eigenvalues; with the free
    wheel it refuses with the reason."""
    d = json.loads(run("stability", "fe_spacecraft", "--option", "wheel=servo", "--json"))
    assert d["agree"] and d["Kprime_definite"] and all(c["margin"] > 0 for c in d["external"])
    r = subprocess.run([sys.executable, "-m", "generator", "stability", "fe_spacecraft"], capture_output=True,
                       text=True)
    assert r.returncode == 2 and "wheel_angle" in r.stderr and "cyclic" in r.stderr


@pytest.mark.slow
def test_fe_spacecraft_conserves_energy_and_momentum():
    """Free, undamped, nonlinear: 2 s from a tumbling, deformed state with
    the wheel spinning, CVODES BDF at rtol 1e-11: T + V holds to 1e-9 and the
    inertial angular momentum to 1e-9 of their size."""
    m = load("fe_spacecraft")
    tr = m.simulate(2.0, 0.25, init={"hub_w1": 0.01, "hub_w2": -0.004, "hub_w3": 0.05, "array_a_eta1": 0.05,
                                     "array_b_eta2": -0.02, "boom_eta2": -0.03, "wheel_angle_dot": 20.0})
    E = tr.energy["E"]
    assert np.max(np.abs(E - E[0])) < 1e-9 * np.max(np.abs(E))
    F = m.functions()["momentum"]
    p = m.param_vector()
    H = np.array([np.array(F(t, x, p)).ravel() for t, x in zip(tr.t, tr.x)])
    assert H.shape[1] == 3 and np.linalg.norm(H[0]) > 1
    assert np.max(np.abs(H - H[0])) < 1e-9 * np.linalg.norm(H[0])


@pytest.mark.slow
def test_fe_spacecraft_generate_and_fmu(tmp_path):
    """generate and fmu work on fe_spacecraft (a reduced configuration, 18
    states, so that the C compiles in seconds; the default's 16 MB of C is
    timed by make bench): the FMU validates and simulates."""
    opts = ["--option", "array_modes=2", "--option", "boom_modes=1", "--option", "elements=2"]
    run("generate", "fe_spacecraft", *opts, "-o", str(tmp_path))
    files = os.listdir(tmp_path / "fe_spacecraft_array_modes2_boom_modes1_elements2")
    assert any(f.endswith("_casadi_jac.c") for f in files)
    path = str(tmp_path / "fes.fmu")
    run("fmu", "fe_spacecraft", *opts, "-o", path)
    fmpy = pytest.importorskip("fmpy")
    from fmpy.validation import validate_fmu
    assert validate_fmu(path) == []
    res = fmpy.simulate_fmu(path, stop_time=0.5, output_interval=0.1, output=["boom_dish_u2", "array_a_tip_u3"])
    assert len(res) == 6 and all(np.all(np.isfinite(res[k])) for k in ("boom_dish_u2", "array_a_tip_u3"))
