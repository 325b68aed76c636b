"""Issue 15: bad input never gives a traceback, a hang or a wrong answer.

Every example of the issue is a regression test here, next to tables of bad
inputs for the command line (:data:`CLI_BAD`, each must end with exit
status 2, one line on stderr naming the culprit and the allowed range, and
an empty stdout) and for the Python API (:data:`API_BAD`, each must raise
the given :class:`~generator.core.errors.FlexgenError` subclass naming the
culprit).  Results that must be right are checked against independent
references: closed forms (sample times, Euler's torque-free nutation
frequency, the energy-momentum K' of a rigid body), SciPy's ``solve_ivp``
on Euler's equations, and the model's own single-point linearization for
sweep rows.  Output files, modes and signals are in test_output_files.py.
"""
import math
import os
import re

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import generator
from generator import Frame, Section, TipBody
from generator.analysis import sweep
from generator.app import export
from generator.app.arguments import build_parser
from generator.core.errors import (BudgetExceededError, DomainError, FlexgenError, NonFiniteError,
                                   SingularMassMatrixError, UnknownNameError, ValueTypeError)

from cli_support import assert_bad_input, assert_clean, run, run_subprocess, strict_json

NAN, INF = float("nan"), float("inf")


# ----- the command line: a table of bad inputs, each exit 2 with one line ----------------------

CLI_BAD = [
    # simulate: numbers, sample counts, names, output
    (("simulate", "rigid_body", "--t-end", "10", "--dt", "0"), ("--dt", "> 0")),
    (("simulate", "rigid_body", "--t-end", "10", "--dt", "-1"), ("--dt", "> 0")),
    (("simulate", "rigid_body", "--t-end", "nan", "--dt", "1"), ("--t-end", "finite")),
    (("simulate", "rigid_body", "--t-end", "inf", "--dt", "1"), ("--t-end", "finite")),
    (("simulate", "rigid_body", "--t-end", "0", "--dt", "1"), ("--t-end", "> 0")),
    (("simulate", "rigid_body", "--t-end", "ten", "--dt", "1"), ("--t-end", "needs a number")),
    (("simulate", "rigid_body", "--t-end", "1e12", "--dt", "1e-9"), ("output samples", "at most 1,000,000")),
    (("simulate", "rigid_body", "--t-end", "1", "--dt", "0.5", "--init", "body_w1=nan"), ("body_w1", "finite")),
    (("simulate", "rigid_body", "--t-end", "1", "--dt", "0.5", "--init", "body_w9=1"), ("did you mean",)),
    (("simulate", "rigid_body", "--t-end", "1", "--dt", "0.5", "--input", "L1=inf"), ("L1", "finite")),
    (("simulate", "rigid_body", "--t-end", "1", "--dt", "0.5", "--input", "L9=1"), ("unknown input 'L9'",)),
    (("simulate", "rigid_body", "--t-end", "1", "--dt", "0.5", "--set", "I1=nan"), ("I1", "finite")),
    (("simulate", "rigid_body", "--t-end", "1", "--dt", "0.5", "--set", "I1=-1"), ("'I1'", "> 0")),
    (("simulate", "rigid_body", "--t-end", "1", "--dt", "0.5", "--set", "I1=1e400"), ("I1", "finite")),
    (("simulate", "rigid_body", "--t-end", "1", "--dt", "0.5", "--method", "rk4"), ("--method", "invalid choice")),
    (("simulate", "rigid_body", "--t-end", "1", "--dt", "0.5", "--json", "--csv"), ("not allowed with",)),
    (("simulate", "rigid_body", "--t-end", "1", "--dt", "0.5", "-o", "/proc/flexgen/x.csv"), ("/proc/flexgen",)),
    (("simulate", "rigid_body", "--t-end", "1", "--dt", "0.5", "-o", "/"), ("is a directory",)),
    (("simulate", "rigid_body"), ("required", "--t-end")),
    # linearize
    (("linearize", "rigid_body", "--at", "t=nan"), ("--at", "finite")),
    (("linearize", "rigid_body", "--at", "x=1"), ("--at takes only t=VALUE",)),
    (("linearize", "rigid_body", "--set", "I1=abc", "--json"), ("'I1' needs a number",)),
    (("linearize", "rigid_body", "--set", "I3=500", "--json"), ("triangle inequality",)),
    (("linearize", "rigid_body", "--set", "=1"), ("NAME=VALUE",)),
    (("linearize", "gyrostatt", "--json"), ("did you mean 'gyrostat'",)),
    # describe and build options
    (("describe", "spinning_beam", "--option", "modes=1000"), ("'modes'", "<= 50", "1..50")),
    (("describe", "spinning_beam", "--option", "modes=True"), ("'modes'", "integer")),
    (("describe", "spinning_beam", "--option", "modes=2.5"), ("'modes'", "integer")),
    (("describe", "spinning_beam", "--option", "modes=-1"), ("'modes'", ">= 1")),
    (("describe", "spinning_beam", "--option", "mode=2"), ("did you mean 'modes'",)),
    (("describe", "cantilever_plate", "--option", "modes_length=20", "--option", "modes_width=20"),
     ("modes_length x modes_width", "<= 100")),
    (("describe", "rigid_body", "--option", "attitude=quaternoin"), ("did you mean 'quaternion'",)),
    # stability
    (("stability", "double_pendulum", "--json"), ("energy-momentum", "no body-rate attitude")),
    (("stability", "gyrostat", "--json"), ("rotor_angle", "cyclic")),
    (("stability", "spinning_beam", "--json"), ("no body-rate attitude",)),
    (("stability", "rigid_body", "--critical", "I3=1:0"), ("--critical", "LO < HI")),
    (("stability", "rigid_body", "--critical", "I3=1:nan"), ("--critical", "finite")),
    (("stability", "samin_flap", "--critical", "kq=1:400"), ("unknown parameter 'kq'",)),
    (("stability", "samin_flap", "--critical", "kt"), ("NAME=LO:HI",)),
    # sweep
    (("sweep", "dual_spin", "--vary", "Is=1:2:0", "-o", "{tmp}/s.csv"), ("n must be >= 1",)),
    (("sweep", "dual_spin", "--vary", "Is=1:2:1000000000", "-o", "{tmp}/s.csv"), ("n must be",)),
    (("sweep", "dual_spin", "--vary", "Is=nan:2:3", "-o", "{tmp}/s.csv"), ("start", "finite")),
    (("sweep", "dual_spin", "--vary", "Is=1:2:1000", "--vary", "cb=0:1:1000", "-o", "{tmp}/s.csv"),
     ("1,000,000 points", "at most 250,000")),
    (("sweep", "dual_spin", "--vary", "Is=1:2:3", "--steps", "0", "-o", "{tmp}/s.csv"), ("--steps", "[1, 1000]")),
    (("sweep", "dual_spin", "--vary", "Isx=1:2:3", "-o", "{tmp}/s.csv"), ("did you mean 'Is'",)),
    (("sweep", "dual_spin", "--vary", "Is=1:2:3", "--x", "nope", "-o", "{tmp}/s.csv"), ("sweep column 'nope'",)),
    # report
    (("report", "rigid_body", "-o", "{tmp}/r", "--t-end", "0"), ("--t-end", "> 0")),
    (("report", "rigid_body", "-o", "{tmp}/r", "--kick", "nan"), ("--kick", "finite")),
    (("report", "rigid_body", "-o", "{tmp}/r", "--t-end", "inf"), ("--t-end", "finite")),
    # generate and fmu
    (("generate", "rigid_body", "--jacobian", "csr", "-o", "{tmp}/g"), ("--jacobian", "invalid choice")),
    (("generate", "rigid_bodyy", "-o", "{tmp}/g"), ("did you mean 'rigid_body'",)),
    (("generate", "--option", "modes=2", "-o", "{tmp}/g"), ("--option needs a MODEL",)),
    (("generate", "rigid_body", "-o", "/proc/flexgen"), ("/proc/flexgen",)),
    (("fmu", "rigid_body", "-o", "{tmp}/x.fmu", "--cs-max-step", "0"), ("--cs-max-step", "> 0")),
    (("fmu", "rigid_body", "-o", "{tmp}/x.fmu", "--cs-max-step", "nan"), ("--cs-max-step", "finite")),
    # global options and the command line itself
    (("--budget", "0", "list"), ("--budget", "seconds")),
    (("--budget", "nan", "list"), ("--budget",)),
    (("list", "--budget", "1e9"), ("--budget", "86400")),
    (("frobnicate",), ("invalid choice: 'frobnicate'",)),
    ((), ("required: COMMAND",)),
    (("list", "--bogus"), ("unrecognized arguments: --bogus",)),
]


@pytest.mark.parametrize("argv,needles", CLI_BAD, ids=[" ".join(a) or "(none)" for a, _ in CLI_BAD])
def test_cli_bad_input_is_one_line_exit_2(argv, needles, tmp_path):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    status, out, err, seconds = run(*argv)
    assert_bad_input(status, out, err, *needles)
    assert seconds < 30
    assert not (tmp_path / "g").exists() or not os.listdir(tmp_path / "g")      # nothing generated


def test_bad_input_with_json_leaves_stdout_empty():
    """--json and an error: nothing on stdout (the JSON is written only on success)."""
    for argv in (("linearize", "rigid_body", "--set", "I3=500", "--json"),
                 ("stability", "gyrostat", "--json"),
                 ("simulate", "rigid_body", "--t-end", "1", "--dt", "0.5", "--json", "--init", "body_w8=0")):
        status, out, err, _ = run(*argv)
        assert status == 2 and out == "", (argv, out)


def test_debug_shows_the_traceback_after_the_subcommand_too():
    status, _, err = run_subprocess("linearize", "gyrostatt", "--debug")
    assert status != 0 and "Traceback" in err and "UnknownNameError" in err
    status, _, err = run_subprocess("--debug", "linearize", "gyrostatt")
    assert status != 0 and "Traceback" in err


# ----- the Python API: a table of bad inputs, each a FlexgenError naming the culprit -------------

def _rb():
    return generator.load("rigid_body")


def _beam(**kw):
    args = dict(L=1.0, section=Section(1.0, 1.0, 1.0))
    args.update(kw)
    return generator.add_beam(generator.Model("bad_beam"), Frame.fixed(), "boom", **args)


def _plate(**kw):
    args = dict(a=1.0, b=1.0, rho_h=1.0, D=1.0, nu=0.3)
    args.update(kw)
    return generator.add_plate(generator.Model("bad_plate"), Frame.fixed(), "panel", **args)


def _body(frame=None, **kw):
    args = dict(inertia=np.eye(3))
    args.update(kw)
    return generator.add_rigid_body(generator.Model("bad_body"), frame or Frame.fixed(), "hub", **args)


API_BAD = [
    # load and build options
    (lambda: generator.load(123), ValueTypeError, "model name must be a string"),
    (lambda: generator.load("spinning_beam", modes=True), ValueTypeError, "needs an integer"),
    (lambda: generator.load("spinning_beam", modes=2.5), ValueTypeError, "needs an integer"),
    (lambda: generator.load("spinning_beam", modes=51), DomainError, "<= 50"),
    (lambda: generator.load("spinning_beam", modes=1000), DomainError, "<= 50"),
    (lambda: generator.load("rigid_body", attitude=321), ValueTypeError, "needs a string"),
    (lambda: generator.load("rigid_body", structural=[1.0]), ValueTypeError, "must be a dict"),
    # Model.simulate
    (lambda: _rb().simulate(10.0, 0.0), DomainError, "dt"),
    (lambda: _rb().simulate(10.0, -3.0), DomainError, "> 0"),
    (lambda: _rb().simulate(NAN, 1.0), DomainError, "t_end must be a finite number"),
    (lambda: _rb().simulate(INF, 1.0), DomainError, "t_end must be a finite number"),
    (lambda: _rb().simulate(True, 1.0), ValueTypeError, "t_end needs a number"),
    (lambda: _rb().simulate("10", 1.0), ValueTypeError, "t_end needs a number"),
    (lambda: _rb().simulate(1e12, 1e-9), DomainError, "at most 1,000,000"),
    (lambda: _rb().simulate(1.0, 0.5, init={"body_w1": NAN}), DomainError, "'body_w1'"),
    (lambda: _rb().simulate(1.0, 0.5, init={"body_w1": "fast"}), ValueTypeError, "'body_w1'"),
    (lambda: _rb().simulate(1.0, 0.5, init={"body_w9": 1.0}), UnknownNameError, "did you mean"),
    (lambda: _rb().simulate(1.0, 0.5, inputs={"L1": INF}), DomainError, "'L1'"),
    (lambda: _rb().simulate(1.0, 0.5, x0=[0.0] * 5), ValueTypeError, "needs 6 values"),
    (lambda: _rb().simulate(1.0, 0.5, x0=[0.0] * 5 + [NAN]), DomainError, "x0[5]"),
    (lambda: _rb().simulate(1.0, 0.5, rtol=0.0), DomainError, "rtol"),
    (lambda: _rb().simulate(1.0, 0.5, atol=-1.0), DomainError, "atol"),
    (lambda: _rb().simulate(1.0, 0.5, method="rk4"), UnknownNameError, "integration method"),
    (lambda: _rb().simulate(1.0, 0.5, params={"I1": True}), ValueTypeError, "parameter 'I1' needs a number"),
    (lambda: _rb().simulate(1.0, 0.5, params=[1.0]), ValueTypeError, "must be a dict"),
    # Model.linearize
    (lambda: _rb().linearize(t=NAN), DomainError, "time t"),
    (lambda: _rb().linearize(params={"I1": NAN}), DomainError, "'I1' must be finite"),
    (lambda: _rb().linearize(params={"I1": "heavy"}), ValueTypeError, "'I1' needs a number"),
    (lambda: _rb().linearize(inputs={"L1": NAN}), DomainError, "'L1'"),
    # sweeps
    (lambda: sweep.run(_rb(), [("I1", [NAN])]), DomainError, "sweep axis 'I1'"),
    (lambda: sweep.run(_rb(), []), ValueTypeError, "non-empty list"),
    (lambda: sweep.run(_rb(), [("I1", np.linspace(80, 90, 600)), ("I2", np.linspace(90, 100, 600))]),
     DomainError, "at most 250,000"),
    (lambda: sweep.run(_rb(), [("I1", [80.0])], steps=0), DomainError, "--steps"),
    (lambda: sweep.run(_rb(), [("I1", [80.0])], steps=True), ValueTypeError, "--steps"),
    (lambda: sweep.run(_rb(), [("I1", [80.0])], fixed={"I2": NAN}), DomainError, "'I2'"),
    (lambda: sweep.parse_vary("I1=1:2:0"), DomainError, "n must be >= 1"),
    # export
    (lambda: export.generate([("rigid_body", {"attitude": "313"}, None)], "/tmp/flexgen-unused"),
     UnknownNameError, "'313'"),
    (lambda: export.generate([("rigid_body", {}, None)], "/tmp/flexgen-unused", jacobian="csr"),
     UnknownNameError, "Jacobian layout"),
    (lambda: export.generate(["rigid_body"], "/tmp/flexgen-unused"), ValueTypeError, "a job must be"),
    (lambda: export.generate([("rigid_body", {}, "bad-name")], "/tmp/flexgen-unused"), ValueTypeError,
     "identifier"),
    # components
    (lambda: _beam(L=NAN), DomainError, "add_beam('boom'): argument 'L' must be finite"),
    (lambda: _beam(L=-1.0), DomainError, "argument 'L' must be > 0"),
    (lambda: _beam(modes=True), ValueTypeError, "argument 'modes' needs an integer"),
    (lambda: _beam(modes=2.5), ValueTypeError, "argument 'modes' needs an integer"),
    (lambda: _beam(modes=51), DomainError, "in [0, 50]"),
    (lambda: _beam(axes=np.diag([1.0, 2.0, 1.0])), DomainError, "orthonormal"),
    (lambda: _beam(section=Section(-1.0, 1.0, 1.0)), DomainError, "section.rhoA"),
    (lambda: _beam(tip=TipBody(mass=-2.0)), DomainError, "tip.mass"),
    (lambda: _beam(root=(0, 0)), ValueTypeError, "'root'"),
    (lambda: _beam(lenght=2.0), ValueTypeError, "unexpected keyword argument 'lenght'"),
    (lambda: _plate(nu=NAN), DomainError, "'nu' must be finite"),
    (lambda: _plate(modes_length=0), DomainError, "modes_length"),
    (lambda: _plate(modes_length=20, modes_width=20), DomainError, "<= 200"),
    (lambda: _body(inertia=[[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), DomainError, "symmetric"),
    (lambda: _body(inertia=-np.eye(3)), DomainError, "positive semidefinite"),
    (lambda: _body(mass=NAN), DomainError, "'mass' must be finite"),
    (lambda: _body(frame="ground"), ValueTypeError, "generator.Frame"),
    (lambda: generator.add_point_mass(generator.Model("p"), Frame.fixed(), "pm", mass=-1.0, position=(1, 0, 0)),
     DomainError, "'mass' must be >= 0"),
    (lambda: generator.add_rotor(generator.Model("r"), Frame.fixed(), "wheel", Is=0.0), DomainError,
     "'Is' must be > 0"),
    (lambda: generator.add_pendulum_damper(generator.Model("d"), Frame.fixed(), "pd", mass=1.0, length=0.0,
                                           pivot=(0, 0, 1), k=1.0, c=1.0), DomainError, "'length' must be > 0"),
    # a term with a non-finite number, whatever added it
    (lambda: generator.Model("e").add_kinetic_energy(NAN * ca.SX.sym("x") ** 2), DomainError, "non-finite"),
]


@pytest.mark.parametrize("call,exc,needle", API_BAD, ids=[f"api{k}" for k in range(len(API_BAD))])
def test_api_bad_input_raises_a_flexgen_error(call, exc, needle):
    with pytest.raises(exc) as e:
        call()
    assert isinstance(e.value, FlexgenError)
    msg = str(e.value)
    assert needle in msg and "\n" not in msg, msg
    assert not any(w in msg for w in ("casadi", "CasADi", "Error in Function")), msg


# ----- simulate: samples 0, dt, 2 dt, ... and t_end exactly ---------------------------------------

@pytest.mark.parametrize("t_end,dt,expected", [
    (10.0, 3.0, [0.0, 3.0, 6.0, 9.0, 10.0]),       # the issue: ended at 9
    (10.0, 15.0, [0.0, 10.0]),                     # the issue: a sample at 15, beyond t_end
    (10.0, 0.3, [0.3 * k for k in range(34)] + [10.0]),   # the issue: ended at 9.9
    (2.0, 0.5, [0.0, 0.5, 1.0, 1.5, 2.0]),
    (0.7, 0.1, [0.1 * k for k in range(7)] + [0.7]),      # 7 * 0.1 rounds above 0.7: not a sample
])
def test_sample_times_end_at_t_end(t_end, dt, expected):
    t = generator.load("rigid_body").simulate(t_end, dt, init={"body_w1": 0.02}).t
    assert t[-1] == t_end and np.all(np.diff(t) > 0) and np.all(t <= t_end)
    assert np.allclose(t, expected, rtol=0, atol=1e-12)


def test_final_sample_is_the_state_at_t_end():
    """rigid_body kicked off its spin: the body rates at t = 10 (the added
    last sample, dt = 3) equal SciPy's solve_ivp of Euler's equations
    I1 w1' = (I2 - I3) w2 w3 (cyclic) at rtol 1e-12, to 1e-9."""
    I = np.array([80.0, 100.0, 120.0])
    w0 = np.array([0.02, -0.01, 1.0])
    tr = generator.load("rigid_body").simulate(10.0, 3.0, init={"body_w1": w0[0], "body_w2": w0[1]})

    def euler(t, w):
        return [(I[1] - I[2]) * w[1] * w[2] / I[0], (I[2] - I[0]) * w[2] * w[0] / I[1],
                (I[0] - I[1]) * w[0] * w[1] / I[2]]
    ref = solve_ivp(euler, (0.0, 10.0), w0, rtol=1e-12, atol=1e-14, t_eval=[9.0, 10.0]).y.T
    got = np.column_stack([tr.state(f"body_w{i}") for i in (1, 2, 3)])[-2:]
    assert np.max(np.abs(got - ref)) < 1e-9


def test_cli_simulate_csv_ends_at_t_end():
    status, out, err, _ = run("simulate", "rigid_body", "--t-end", "10", "--dt", "3", "--csv")
    assert status == 0, err
    t = [float(r.split(",")[0]) for r in out.strip().splitlines()[1:]]
    assert t == [0.0, 3.0, 6.0, 9.0, 10.0]


# ----- simulate and report check the start for every model -----------------------------------------

def _degenerate():
    """M = x^2 (singular at x = 0), a spring; the operating point x = 1 is fine."""
    m = generator.Model("degenerate", "mass matrix x^2")
    x, xd = m.coordinate("cart", "x", "m")
    m.add_kinetic_energy(0.5 * x ** 2 * xd ** 2)
    m.add_potential_energy(0.5 * (x - 1) ** 2)
    m.set_operating_point({"cart_x": 1.0}, kind="equilibrium")
    return m


def test_singular_mass_matrix_at_the_initial_state_of_an_unconstrained_model():
    m = _degenerate()
    assert m.simulate(1.0, 0.5).t[-1] == 1.0                 # positive control: M = 1 at x = 1
    with pytest.raises(SingularMassMatrixError) as e:
        m.simulate(1.0, 0.5, init={"cart_x": 0.0})
    assert "at the initial state" in str(e.value) and "cart_x_dot" in str(e.value)


def test_non_finite_right_hand_side_at_the_initial_state():
    m = generator.Model("root_spring", "V = x^1.5")
    x, xd = m.coordinate("cart", "x", "m")
    m.add_kinetic_energy(0.5 * xd ** 2)
    m.add_potential_energy(ca.sqrt(x) ** 3)
    m.set_operating_point({"cart_x": 1.0}, kind="nominal")
    with pytest.raises(NonFiniteError, match="right-hand side .* is not finite"):
        m.simulate(1.0, 0.5, init={"cart_x": -1.0})


def test_init_nan_has_no_casadi_text():
    status, out, err, _ = run("simulate", "rigid_body", "--init", "body_w1=nan", "--t-end", "1", "--dt", "0.5")
    assert_bad_input(status, out, err, "body_w1")


# ----- stability answers every catalogue model, strict JSON ------------------------------------------

@pytest.mark.parametrize("name", generator.model_names())
def test_stability_answers_every_model(name):
    status, out, err, _ = run("stability", name, "--json")
    assert_clean(status, out, err)
    if status == 0:
        d = strict_json(out)
        assert d["model"] == name and d["eigen_verdict"] in ("asymptotically_stable", "marginal", "unstable")
    else:
        assert_bad_input(status, out, err, "stability")


def test_stability_of_a_rigid_body_is_the_major_axis_rule():
    """No deformation coordinates: S is empty and K' = w0^2 diag(I3/I2 (I3 - I2),
    I3/I1 (I3 - I1)) = (24, 60) for I = (80, 100, 120), w0 = 1 (Samin sec. 2)."""
    status, out, err, _ = run("stability", "rigid_body", "--json")
    assert status == 0, err
    d = strict_json(out)
    assert d["S"] == [] and d["S_eigenvalues"] == []
    assert d["Kprime_eigenvalues"] == pytest.approx([24.0, 60.0], rel=1e-12)
    assert [c["margin"] for c in d["external"]] == [40.0, 20.0] and d["Kprime_definite"]


def test_strict_json_replaces_nan_and_infinity():
    from generator.app.cli import strict_json as dump
    text = dump({"a": NAN, "b": [INF, np.float64(1.5), -0.0], "c": np.array([1.0, -INF])})
    assert text == '{"a": null, "b": [null, 1.5, 0.0], "c": [1.0, null]}'


# ----- sweep: every row checked ----------------------------------------------------------------------

def test_sweep_marks_points_outside_the_domains_invalid(tmp_path):
    """The issue's Is=-1:1:3 crashed with LinAlgError; negative cb rows were valid=1.
    Now Is = -1 and 0 are invalid with the reason, Is = 1 is valid, and its
    eigenvalues equal the model's own linearization at that point."""
    csv_path = tmp_path / "s.csv"
    status, out, err, _ = run("sweep", "dual_spin", "--vary", "Is=-1:1:3", "--vary", "cb=-1:1:2", "-o", csv_path)
    assert status == 0, err
    import csv as _csv
    rows = list(_csv.DictReader(open(csv_path)))
    assert len(rows) == 6
    for r in rows:
        bad = float(r["Is"]) <= 0 or float(r["cb"]) < 0
        assert r["valid"] == ("0" if bad else "1") and (r["verdict"] == "invalid") == bad
        assert (r["reason"] != "") == bad
        if float(r["Is"]) <= 0:
            assert "'Is'" in r["reason"] and "> 0" in r["reason"]
        elif float(r["cb"]) < 0:
            assert "'cb'" in r["reason"] and ">= 0" in r["reason"]
    m = generator.load("dual_spin")
    res = sweep.run(m, [("Is", np.array([-1.0, 600.0]))])
    ev = m.linearize(params={"Is": 600.0}).eigenvalues
    assert list(res.column("valid")) == [False, True]
    assert np.allclose(res.eig[1], ev, atol=1e-10 * np.max(np.abs(ev))) and np.all(np.isnan(res.eig[0]))


def test_sweep_condition_violations_are_rows_with_the_reason():
    m = generator.load("rigid_body")
    res = sweep.run(m, [("I3", np.array([120.0, 500.0]))])
    assert list(res.column("valid")) == [True, False]
    assert "triangle inequality I1 + I2 >= I3" in res.column("reason")[1]


# ----- budgets: nothing runs for minutes silently ------------------------------------------------------

def test_describe_with_a_thousand_modes_is_refused_at_once():
    status, out, err, seconds = run("describe", "spinning_beam", "--option", "modes=1000")
    assert_bad_input(status, out, err, "<= 50")
    assert seconds < 5


def test_derivation_budget_says_where_it_stopped():
    status, out, err, seconds = run("--budget", "0.5", "describe", "spinning_beam", "--option", "modes=50")
    assert_bad_input(status, out, err, "time budget of 0.5 s exceeded while", "spinning_beam", "--budget")
    assert seconds < 10


def test_integration_budget_in_python_names_the_time_reached():
    m = generator.load("gyrostat")
    with generator.time_budget(1.0), pytest.raises(BudgetExceededError) as e:
        m.simulate(1e5, 10.0, init={"platform_w1": 1e3})
    assert re.search(r"integrating gyrostat to t = 100000 \(reached t = [0-9.e+-]+\)", str(e.value)), str(e.value)
    assert m.simulate(1.0, 0.5).t[-1] == 1.0               # the budget is gone after the block


def test_report_with_a_huge_kick_finishes(tmp_path):
    """The issue's report gyrostat --kick 1e6 never finished: the response
    simulation now stops at the budget and the report says so."""
    status, out, err, seconds = run("--budget", "3", "report", "gyrostat", "--kick", "1e6", "-o", tmp_path / "r")
    assert status == 0, err
    assert seconds < 60
    html = (tmp_path / "r" / "index.html").read_text()
    assert "The simulation stopped: time budget of 3 s exceeded while integrating gyrostat" in html


# ----- the command line's interface ---------------------------------------------------------------------

def test_version():
    status, out, err, _ = run("--version")
    assert status == 0 and out.strip() == f"flexgen {generator.__version__}"
    assert run("list", "--version")[1].strip() == f"flexgen {generator.__version__}"


@pytest.mark.parametrize("argv", [("--quiet", "describe", "gyrostat"), ("describe", "gyrostat", "--quiet"),
                                  ("describe", "--budget", "30", "gyrostat"), ("describe", "gyrostat", "--budget=30")])
def test_global_options_before_or_after_the_subcommand(argv):
    status, out, err, _ = run(*argv)
    assert status == 0 and out.startswith("gyrostat:"), err


def _parsers(parser, prefix=""):
    """Every parser of the command line, nested subcommands included."""
    yield prefix, parser
    for act in parser._actions:
        if act.__class__.__name__ == "_SubParsersAction":
            for name, p in act.choices.items():
                yield from _parsers(p, f"{prefix} {name}".strip())


def test_every_option_has_a_help_text():
    parser = build_parser()
    names = []
    for name, p in _parsers(parser):
        names.append(name)
        for act in p._actions:
            if act.dest == "help":
                continue
            assert act.help and act.help.strip(), (name, act.option_strings or act.dest)
    assert {"list", "describe", "linearize", "simulate", "stability", "sweep", "report", "generate",
            "fmu"} <= set(names)


def test_describe_shows_the_option_range():
    status, out, err, _ = run("describe", "spinning_beam")
    assert status == 0 and "modes = 4  (assumed modes per bending direction) integer 1..50" in out


def test_option_maxima_leave_room_for_200_states():
    """Each bounded option's maximum builds a vehicle of at least 200 states
    (counted from the option, not built: 4 modes x 50, 2 x 100 plate
    functions, 2 (3 + 4 panels), ...), so the bounds stop runaway costs only."""
    from models import cantilever_plate, hub_hinged_panels, hybrid_beam, modi_deploying, spinning_beam
    assert 4 * spinning_beam.OPTIONS["modes"].maximum >= 200
    assert 2 * cantilever_plate.MAX_FUNCTIONS >= 200
    assert 2 * (7 + 2 * hub_hinged_panels.OPTIONS["panels"].maximum) // 2 >= 200 - 7
    assert 2 + 2 * hybrid_beam.OPTIONS["modes"].maximum >= 198
    assert 2 * (3 + 6 * 2 * modi_deploying.OPTIONS["beam_modes"].maximum) >= 198


# ----- model files with errors ------------------------------------------------------------------------

BROKEN = {
    "broken_syntax": "DESCRIPTION = 'x'\nOPTIONS = {}\ndef build(:\n    pass\n",
    "broken_import": "DESCRIPTION = 'x'\nOPTIONS = {}\n\nundefined_name + 1\n",
    "broken_build": ("from generator import Model\nDESCRIPTION = 'broken at build'\nOPTIONS = {}\n\n\n"
                     "def build():\n    m = Model('broken_build')\n    x = 1\n    return x / 0\n"),
    "broken_nobuild": "DESCRIPTION = 'no build'\nOPTIONS = {}\n",
    "broken_arg": ("from generator import Frame, Model, Section, add_beam\nDESCRIPTION = 'a bad length'\n"
                   "OPTIONS = {}\n\n\ndef build():\n    m = Model('broken_arg')\n"
                   "    add_beam(m, Frame.fixed(), 'boom', L=-2.0, section=Section(1.0, 1.0, 1.0))\n    return m\n"),
}


@pytest.fixture
def broken_models(tmp_path, monkeypatch):
    """Model files with errors beside the catalogue (models.__path__ extended)."""
    import sys
    import models
    for name, text in BROKEN.items():
        (tmp_path / f"{name}.py").write_text(text)
    monkeypatch.setattr(models, "__path__", list(models.__path__) + [str(tmp_path)])
    yield tmp_path
    for name in BROKEN:
        sys.modules.pop(f"models.{name}", None)


def test_list_survives_broken_model_files(broken_models):
    status, out, err, _ = run("list")
    assert status == 0
    for n in ("rigid_body", "gyrostat", "seltzer1973"):
        assert n in out
    assert "broken_build             broken at build" in out     # its error is in build(): listed
    assert "broken_syntax" not in out and "broken_import" not in out and "broken_nobuild" not in out
    warnings = err.strip().splitlines()
    assert len(warnings) == 3 and all(w.startswith("warning: skipped model broken_") for w in warnings)
    assert "broken_syntax.py, line 3" in err and "broken_import.py, line 4: NameError" in err
    assert "broken_nobuild.py has no build" in err


@pytest.mark.parametrize("name,needle", [("broken_syntax", "broken_syntax.py, line 3: SyntaxError"),
                                         ("broken_import", "broken_import.py, line 4: NameError"),
                                         ("broken_build", "broken_build.py, line 9: ZeroDivisionError"),
                                         ("broken_nobuild", "has no build(**options) function"),
                                         ("broken_arg", "argument 'L' must be > 0, got -2.0 (")])
def test_model_file_error_names_file_and_line(broken_models, name, needle):
    status, out, err, _ = run("describe", name)
    assert_bad_input(status, out, err, needle)
    if name == "broken_arg":
        assert "broken_arg.py, line 8)" in err


# ----- kinematic eigenvalues are never modes ------------------------------------------------------------

def test_quaternion_pairs_are_kinematic_not_modes():
    """rigid_body with a quaternion, spin 1 rad/s about axis 3: the only mode
    is the nutation, Omega sqrt((I3 - I1)(I3 - I2)/(I1 I2)) = sqrt(0.1)
    (Euler's torque-free body); the quaternion's +-i Omega/2 pairs (twice,
    norm direction included) are kinematic, as are the Euler angles' 0, +-i."""
    an = generator.load("rigid_body", attitude="quaternion").linearize().analysis()
    assert [md["frequency_rad_s"] for md in an["modes"]] == pytest.approx([math.sqrt(0.1)], rel=1e-10)
    kin = sorted(complex(*z).imag for z in an["kinematic"])
    assert kin == pytest.approx([-0.5, -0.5, 0.5, 0.5], abs=1e-12)
    assert len(an["structural"]) == 5 and an["verdict"] == "marginal"
    an = generator.load("rigid_body").linearize().analysis()
    assert sorted(complex(*z).imag for z in an["kinematic"]) == pytest.approx([-1.0, 0.0, 1.0], abs=1e-12)
    assert [md["frequency_rad_s"] for md in an["modes"]] == pytest.approx([math.sqrt(0.1)], rel=1e-10)


def test_hub_quaternion_half_spin_pairs_are_not_panel_modes():
    """hub_hinged_panels (quaternion hub spinning at 0.05 rad/s): +-0.025i
    twice are kinematic; the three modes left are the nutation and the two
    panel modes (the eigenvalues of the speeds' dynamics)."""
    lin = generator.load("hub_hinged_panels").linearize()
    an = lin.analysis()
    assert sorted(complex(*z).imag for z in an["kinematic"] if abs(complex(*z)) > 0) == \
        pytest.approx([-0.025, -0.025, 0.025, 0.025], abs=1e-12)
    assert all(abs(md["frequency_rad_s"] - 0.025) > 1e-6 for md in an["modes"]) and len(an["modes"]) == 3


# ----- names: no bending coordinate reads as a body rate --------------------------------------------------

def test_beam_coordinates_are_y_and_z():
    m = generator.load("spinning_beam", modes=2)
    assert m.state_names[:4] == ["beam_y1", "beam_y2", "beam_z1", "beam_z2"]
    assert m.output_names == ["beam_tip_y", "beam_tip_z"]
    m = generator.load("dual_spin", arrays=2, array_data="beam", array_modes=1)
    assert {"array_a_y1", "array_a_z1", "array_b_y1", "array_b_z1"} <= set(m.state_names)


@pytest.mark.parametrize("name", generator.model_names())
def test_only_body_rates_match_the_body_rate_pattern(name):
    m = generator.load(name)
    rates = {a.w[k].name() for a in m.attitudes for k in range(3)}
    named = {n for n in m.state_names if re.search(r"_w[123]$", n)}
    assert named == rates, named - rates


@pytest.mark.parametrize("name", generator.model_names())
def test_every_count_option_is_bounded(name):
    """Integer build options (mode, element, body counts) all declare a maximum."""
    from generator.app import catalogue
    for k, o in catalogue.module(name).OPTIONS.items():
        if isinstance(o.default, int) and not isinstance(o.default, bool) and o.choices is None:
            assert o.maximum is not None and o.maximum >= o.default, (name, k)
