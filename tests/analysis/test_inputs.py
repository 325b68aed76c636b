"""Issue 16: inputs that vary (tables, callables, casadi.Function feedback)
in ``Model.simulate``, against closed forms derived by hand from the
gyrostat's Lagrangian.

The gyrostat (models/gyrostat.py) spinning about its axis of symmetry 3
(w1 = w2 = 0, which stays so: Euler's transverse equations are then
homogeneous in w1, w2) has, with platform rate w3 and rotor rate sigma_dot
relative to the platform,

    T = 1/2 I3 w3^2 + 1/2 Is (w3 + sigma_dot)^2,      Q_sigma = tau (the motor torque),

and Lagrange's equations in (w3, sigma_dot) are

    d/dt [(I3 + Is) w3 + Is sigma_dot] = 0            (the axial angular momentum h)
    d/dt [Is (w3 + sigma_dot)]        = tau.

Eliminating w3_dot = -Is sigma_ddot / (I3 + Is) from the first:

    sigma_ddot = a tau,   a = (I3 + Is) / (I3 Is),    w3_dot = -tau / I3,

so sigma_dot(t) = sigma_dot(0) + a * integral_0^t tau, h constant, and with
proportional control tau = -k (sigma_dot - Omega_ref) the error decays as
exp(-t / T_c), T_c = I3 Is / (k (I3 + Is)); held every Ts (zero-order hold)
the error is multiplied by exactly (1 - a k Ts) per period and is linear in
t between samples.  Defaults: I3 = 40, Is = 60 kg m^2, so a = 1/24 1/(kg m^2);
the operating point has w3 = 0.1 and sigma_dot = 10 rad/s.

Tolerances.  Tables: within each segment the solution is a polynomial of
degree <= 2 in t, which the integration (restarted at every row) reproduces
to round-off (measured <= 4e-15 rad/s); 1e-9 rad/s (1e-10 of the 10 rad/s
rate, 10 x rtol = 1e-11) is the global-error allowance of CVODES at the
default tolerances, far below any smearing of a kink or step (a step of
1 N m smeared over one CVODES step of ~0.1 s would leave a * 0.05 ~ 2e-3
rad/s).  Exponential feedback: measured <= 1.2e-10 rad/s, tolerance 1e-8
rad/s (1e-9 relative, 100 x rtol for a solution that is not polynomial);
a time constant wrong by 1e-6 relative would already give ~7e-7 rad/s.
The sampled loop is piecewise linear: measured <= 5e-15, tolerance 1e-9.
"""
import math

import casadi as ca
import numpy as np
import pytest

import generator
from generator.core.errors import DomainError, NonFiniteError, UnknownNameError, ValueTypeError

I3, IS = 40.0, 60.0
A = (I3 + IS) / (I3 * IS)
W0, S0 = 0.1, 10.0          # the operating point's platform and relative rotor rates
ISD, IW3 = 7, 6             # state indices of rotor_angle_dot and platform_w3
TOL_TABLE, TOL_EXP = 1e-9, 1e-8


@pytest.fixture(scope="module")
def gyro():
    return generator.load("gyrostat")


def h_axial(tr):
    return (I3 + IS) * tr.state("platform_w3") + IS * tr.state("rotor_angle_dot")


def ramp_integral(t, t0=1.0, t1=5.0, c=0.5):
    """integral_0^t tau for tau = 0 before t0, c (t - t0) on [t0, t1], c (t1 - t0) after."""
    t = np.asarray(t, float)
    on = np.clip(t, t0, t1) - t0
    return c * on ** 2 / 2 + c * (t1 - t0) * np.maximum(t - t1, 0.0)


def check_axial(tr, tau_integral, tol=TOL_TABLE):
    np.testing.assert_allclose(tr.state("rotor_angle_dot"), S0 + A * tau_integral, rtol=0, atol=tol)
    np.testing.assert_allclose(tr.state("platform_w3"), W0 - tau_integral / I3, rtol=0, atol=tol)
    h = h_axial(tr)
    assert np.max(np.abs(h - h[0])) <= 1e-10 * abs(h[0])
    assert np.max(np.abs(tr.x[:, [4, 5]])) == 0.0              # no transverse motion at all


# ----- a. a motor-torque ramp from a table ------------------------------------------------------

def test_ramp_table_array_holds_before_and_after(gyro):
    """Rows (1, 0), (5, 2): tau = 0 before t = 1 (the first row held), the ramp
    0.5 (t - 1) N m to t = 5, then 2 N m held; sigma_dot follows
    S0 + a * integral tau (module docstring), h stays constant."""
    tr = gyro.simulate(8.0, 0.25, inputs=np.array([[1.0, 0.0], [5.0, 2.0]]))
    check_axial(tr, ramp_integral(tr.t))
    np.testing.assert_allclose(tr.input("T_motor"), 0.5 * (np.clip(tr.t, 1, 5) - 1), rtol=0, atol=1e-15)


def test_ramp_table_dict_form_equals_array_form(gyro):
    a = gyro.simulate(8.0, 0.25, inputs=np.array([[1.0, 0.0], [5.0, 2.0]]))
    b = gyro.simulate(8.0, 0.25, inputs={"t": [1.0, 5.0], "T_motor": [0.0, 2.0]})
    assert np.array_equal(a.x, b.x)


def test_zoh_holds_each_row_until_the_next(gyro):
    """Zero-order hold of the same rows: tau = 0 until t = 5, then 2 N m."""
    tr = gyro.simulate(8.0, 0.25, inputs=np.array([[1.0, 0.0], [5.0, 2.0]]), input_hold="zoh")
    check_axial(tr, 2.0 * np.maximum(tr.t - 5.0, 0.0))


def test_repeated_time_is_a_step_not_smeared(gyro):
    """Rows (0, 0), (2.05, 0), (2.05, 1), (4, 1): a 1 N m step at t = 2.05
    (between two samples, so only the restart at the row keeps it sharp),
    sigma_dot = S0 + a (t - 2.05) after it; the sampled input is
    right-continuous."""
    tab = np.array([[0.0, 0.0], [2.05, 0.0], [2.05, 1.0], [4.0, 1.0]])
    tr = gyro.simulate(6.0, 0.1, inputs=tab)
    check_axial(tr, np.maximum(tr.t - 2.05, 0.0))
    tr = gyro.simulate(6.0, 0.05, inputs=tab)
    k = int(np.argmin(np.abs(tr.t - 2.05)))
    assert tr.input("T_motor")[k] == 1.0 and tr.input("T_motor")[k - 1] == 0.0


def test_other_inputs_and_a_single_row(gyro):
    """One row: its value held for ever (a constant)."""
    tr = gyro.simulate(3.0, 0.5, inputs={"t": [0.0], "T_motor": [1.5]})
    check_axial(tr, 1.5 * tr.t)


# ----- b. feedback on the rotor rate ------------------------------------------------------------

K, REF = 5.0, 12.0
TC = I3 * IS / (K * (I3 + IS))           # 4.8 s


def exponential(t):
    return REF + (S0 - REF) * np.exp(-t / TC)


def test_continuous_callable_feedback_converges_with_the_time_constant(gyro):
    """tau = -k (sigma_dot - Omega_ref) as a Python callable (continuous):
    sigma_dot = Omega_ref + (S0 - Omega_ref) exp(-t / T_c), T_c = 4.8 s,
    at every sample to t = 10 T_c (converged to 2 e^-10 ~ 9e-5 rad/s)."""
    tr = gyro.simulate(10 * TC, 0.2, inputs=lambda t, x: [-K * (x[ISD] - REF)])
    np.testing.assert_allclose(tr.state("rotor_angle_dot"), exponential(tr.t), rtol=0, atol=TOL_EXP)
    assert abs(tr.state("rotor_angle_dot")[-1] - REF) < 1e-4
    h = h_axial(tr)
    assert np.max(np.abs(h - h[0])) <= 1e-10 * abs(h[0])
    np.testing.assert_allclose(tr.input("T_motor"), -K * (tr.state("rotor_angle_dot") - REF), rtol=0, atol=1e-14)


@pytest.mark.parametrize("method", ["adams", "bdf"])
def test_casadi_function_feedback_exact_jacobian(gyro, method):
    """The same loop as a casadi.Function (t, x, p) -> u compiled into the
    right-hand side (SX and MX Functions); BDF's Newton matrix then has the
    exact d tau / d sigma_dot."""
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 8), ca.SX.sym("p", 6)
    F = ca.Function("rate_loop", [t, x, p], [-K * (x[ISD] - REF)])
    tm, xm, pm = ca.MX.sym("t"), ca.MX.sym("x", 8), ca.MX.sym("p", 6)
    G = ca.Function("rate_loop_mx", [tm, xm, pm], [-K * (xm[ISD] - REF)])
    for f in (F, G):
        tr = gyro.simulate(10 * TC, 0.2, inputs=f, method=method)
        np.testing.assert_allclose(tr.state("rotor_angle_dot"), exponential(tr.t), rtol=0, atol=TOL_EXP)


@pytest.mark.parametrize("Ts", [0.5, 0.3])
def test_sampled_feedback_matches_the_discrete_closed_form(gyro, Ts):
    """control_period = Ts: the error e_n = e_0 (1 - a k Ts)^n at t = n Ts and
    e(t) = e_n (1 - a k (t - n Ts)) between (u held); the samples at dt = 0.1
    fall between control instants for Ts = 0.3.  Also as a casadi.Function."""
    def exact(t):
        n = np.floor(t / Ts * (1 + 1e-12))
        en = (S0 - REF) * (1 - A * K * Ts) ** n
        return REF + en * (1 - A * K * (t - n * Ts))
    calls = []

    def loop(t, x):
        calls.append(t)
        return [-K * (x[ISD] - REF)]
    tr = gyro.simulate(12.0, 0.1, inputs=loop, control_period=Ts)
    np.testing.assert_allclose(tr.state("rotor_angle_dot"), exact(tr.t), rtol=0, atol=TOL_TABLE)
    ks = np.array(sorted(set(calls))) / Ts               # evaluated at the control instants only, each once
    assert np.allclose(ks, np.round(ks), rtol=0, atol=1e-9) and len(calls) == len(ks)
    assert set(np.round(ks).astype(int)) >= set(range(int(12.0 / Ts - 1e-9) + 1))
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 8), ca.SX.sym("p", 6)
    F = ca.Function("rate_loop", [t, x, p], [-K * (x[ISD] - REF)])
    tr2 = gyro.simulate(12.0, 0.1, inputs=F, control_period=Ts)
    np.testing.assert_allclose(tr2.state("rotor_angle_dot"), exact(tr2.t), rtol=0, atol=TOL_TABLE)


def test_max_step_reaches_cvodes(gyro):
    """At rtol = 0.1, atol = 1 the exponential loop is far off (measured
    0.37 rad/s); max_step = 1e-3 s forces >= 20,000 low-order steps whose
    error is O(max_step) (measured 1.5e-3 rad/s): the option is applied.
    Bounds: 0.1 and 5e-3 rad/s (factor 3 margin on each)."""
    loop = lambda t, x: [-K * (x[ISD] - REF)]
    loose = gyro.simulate(20.0, 1.0, inputs=loop, rtol=0.1, atol=1.0)
    fine = gyro.simulate(20.0, 1.0, inputs=loop, rtol=0.1, atol=1.0, max_step=1e-3)
    err = lambda tr: np.max(np.abs(tr.state("rotor_angle_dot") - exponential(tr.t)))
    assert err(fine) < 5e-3 and err(loose) > 0.1


def test_integration_options_are_the_defaults_inside_the_block(gyro):
    from generator.analysis.simulate import integration_options
    loop = lambda t, x: [-K * (x[ISD] - REF)]
    with integration_options(rtol=0.1, atol=1.0):
        loose = gyro.simulate(20.0, 1.0, inputs=loop)
        fine = gyro.simulate(20.0, 1.0, inputs=loop, rtol=1e-11, atol=1e-12)
    assert np.max(np.abs(fine.state("rotor_angle_dot") - exponential(fine.t))) < TOL_EXP
    assert np.max(np.abs(loose.state("rotor_angle_dot") - exponential(loose.t))) > 0.1


# ----- c. edge cases and bad input (Python) -------------------------------------------------------

NAN = float("nan")


def _fail_at(t_fail, value):
    def fn(t, x):
        return [value if t >= t_fail else 0.0]
    return fn


@pytest.mark.parametrize("inputs,kw,error,needles", [
    (np.zeros((3, 3)), {}, ValueTypeError, ("1 + 1 columns", "(3, 3)")),
    (np.zeros(4), {}, ValueTypeError, ("2-D",)),
    (np.array([[0.0, 1.0], [1.0, NAN]]), {}, NonFiniteError, ("row 2", "column 'T_motor'", "finite")),
    ([[0.0, 1.0], [1.0, "abc"]], {}, ValueTypeError, ("row 2", "column 'T_motor'", "'abc'")),
    ([[0.0, 1.0], [NAN, 1.0]], {}, NonFiniteError, ("row 2", "column 't'")),
    ([[0.0, 1.0], [2.0, 1.0], [1.0, 0.0]], {}, DomainError, ("row 3", "column 't'", "before")),
    ([[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [1.0, 2.0]], {}, DomainError, ("row 4", "three times")),
    ({"t": [0.0, 1.0], "T_motr": [0.0, 1.0]}, {}, UnknownNameError, ("T_motr", "did you mean 'T_motor'")),
    ({"t": [0.0, 1.0], "T_motor": [0.0]}, {}, ValueTypeError, ("'T_motor' has 1 values",)),
    ({"t": [], "T_motor": []}, {}, ValueTypeError, ("no rows",)),
    ({"T_motor": NAN}, {}, DomainError, ("'T_motor'",)),
    ("fast", {}, ValueTypeError, ("inputs of gyrostat",)),
    (np.array([[0.0, 1.0]]), {"input_hold": "cubic"}, UnknownNameError, ("input hold", "'cubic'")),
    ({"T_motor": 1.0}, {"control_period": 0.1}, ValueTypeError, ("control_period", "callable")),
    (lambda t, x: [0.0], {"control_period": 0.0}, DomainError, ("control_period", "> 0")),
    (lambda t, x: [0.0], {"control_period": NAN}, DomainError, ("control_period",)),
    (lambda t, x: [0.0], {"control_period": 1e-9}, DomainError, ("control samples",)),
    (lambda t, x: [0.0, 1.0], {}, ValueTypeError, ("returned 2 values at t = 0", "T_motor")),
    (lambda t, x: ["x"], {}, ValueTypeError, ("'x'", "'T_motor'", "t = 0")),
    (lambda t, x: [0.0, 1.0], {"control_period": 0.5}, ValueTypeError, ("returned 2 values at t = 0",)),
    (_fail_at(3.0, NAN), {"control_period": 0.5}, NonFiniteError, ("'T_motor'", "t = 3", "finite")),
    (_fail_at(3.0, NAN), {}, NonFiniteError, ("'T_motor'", "t = 3", "finite")),
    (_fail_at(3.0, math.inf), {}, NonFiniteError, ("'T_motor'", "t = 3")),
    (ca.Function("f", [ca.SX.sym("t"), ca.SX.sym("x", 8)], [ca.SX(0)]), {}, ValueTypeError,
     ("'f'", "[1, 8, 6]")),
    (ca.Function("g", [ca.SX.sym("t"), ca.SX.sym("x", 8), ca.SX.sym("p", 6)], [ca.SX.zeros(2)]), {},
     ValueTypeError, ("'g'", "returns 2 values")),
    ({"T_motor": 0.0}, {"max_step": 0.0}, DomainError, ("max_step", "> 0")),
    ({"T_motor": 0.0}, {"max_step": math.inf}, DomainError, ("max_step", "finite")),
    ({"T_motor": 0.0}, {"rtol": 1.0}, DomainError, ("rtol",)),
])
def test_bad_inputs_raise_naming_the_culprit(gyro, inputs, kw, error, needles):
    with pytest.raises(error) as exc:
        gyro.simulate(5.0, 0.5, inputs=inputs, **kw)
    for n in needles:
        assert n in str(exc.value), (n, str(exc.value))


def test_a_callable_s_own_exception_reaches_the_caller(gyro):
    """A bug in the user's controller inside the integrator: the original exception, not CasADi's."""
    def broken(t, x):
        if t > 1.0:
            raise ZeroDivisionError("my controller")
        return [0.0]
    with pytest.raises(ZeroDivisionError, match="my controller"):
        gyro.simulate(3.0, 0.5, inputs=broken)


def test_input_table_object_and_constants(gyro):
    """InputTable with a subset of inputs; with_constants adds columns, refusing a name given twice."""
    from generator import InputTable
    tab = InputTable([0.0, 2.0], [[0.0], [1.0]], ["T_motor"])
    tr = gyro.simulate(2.0, 0.5, inputs=tab)
    check_axial(tr, 0.5 * tr.t ** 2 / 2)
    with pytest.raises(ValueTypeError, match="given both"):
        tab.with_constants({"T_motor": 1.0})


# ----- repeated runs reuse the integrators (campaigns) --------------------------------------------

def test_repeated_runs_reuse_the_integrators_and_stay_exact():
    """Runs of one model with inputs of the same structure (tables of other
    values and times, other parameters) share one cached DAE and its CVODES
    integrators (one cache entry), and each still meets its own closed form
    (TOL_TABLE, as above); a second table structure (zoh vs linear has the
    same u_expr: one entry) and a casadi.Function controller (its own
    entry) do not disturb it; the first run's result is bit-identical when
    repeated on the warm cache (no state leaks from run to run)."""
    m = generator.load("gyrostat")
    first = m.simulate(8.0, 0.25, inputs={"t": [1.0, 5.0], "T_motor": [0.0, 2.0]})
    for c, t1 in ((0.25, 3.0), (1.5, 6.0), (-0.5, 4.0)):
        tr = m.simulate(8.0, 0.25, inputs={"t": [1.0, t1], "T_motor": [0.0, c * (t1 - 1.0)]})
        check_axial(tr, ramp_integral(tr.t, 1.0, t1, c))
    eq = m.equations()
    assert len(eq._simulation_segments) == 1
    t_, x_, p_ = ca.SX.sym("t"), ca.SX.sym("x", 8), ca.SX.sym("p", len(m.param_names))
    F = ca.Function("loop", [t_, x_, p_], [-5.0 * (x_[ISD] - 12.0)])
    tr = m.simulate(8.0, 0.25, inputs=F)
    e = 12.0 - tr.state("rotor_angle_dot")
    np.testing.assert_allclose(e, (12.0 - S0) * np.exp(-A * 5.0 * tr.t), rtol=0, atol=TOL_EXP)
    assert len(eq._simulation_segments) == 2
    again = m.simulate(8.0, 0.25, inputs={"t": [1.0, 5.0], "T_motor": [0.0, 2.0]})
    assert np.array_equal(again.x, first.x)
    assert len(eq._simulation_segments) == 2
