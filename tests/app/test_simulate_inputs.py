"""Issue 16: ``simulate --input-file`` (and ``--input-hold``), ``--rtol``,
``--atol``, ``--max-step``, outputs and units in the JSON and CSV, and
``--plot``; with their bad input (exit 2, one line naming the row and
column, no traceback).

The gyrostat closed forms are derived in tests/analysis/test_inputs.py:
sigma_dot(t) = 10 + a * integral_0^t tau, w3(t) = 0.1 - integral tau / I3,
a = (I3 + Is) / (I3 Is) = 1/24; the same 1e-9 rad/s tolerance (10 x rtol
of a 10 rad/s rate; the piecewise quadratic solution is reproduced to
round-off, measured <= 4e-15).  The double pendulum's outputs are checked
against their definitions (bob 2 at l1 sin th1 + l2 sin th2, -l1 cos th1 -
l2 cos th2, l1 = 1, l2 = 0.7 m) to 1e-14 m: the same expressions evaluated
in another order (round-off of sums of O(1) terms).
"""
import csv
import io
import json

import numpy as np
import pytest

import generator
from tests.app.cli_support import assert_bad_input, assert_clean, run, strict_json

A, I3 = 1.0 / 24.0, 40.0
TOL = 1e-9


def write(tmp_path, text, name="u.csv"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def sim(*argv):
    status, out, err, _ = run("simulate", "gyrostat", *argv)
    assert_clean(status, out, err)
    assert status == 0, err
    return strict_json(out)


def rates(d):
    t = np.array(d["t"])
    return t, np.array(d["states"]["rotor_angle_dot"]), np.array(d["states"]["platform_w3"])


# ----- a. the ramp from a file -------------------------------------------------------------------

def test_ramp_file_follows_the_closed_form_and_equals_the_python_table(tmp_path):
    """Rows (1, 0), (5, 2) with comments-free CSV and spaces: tau = 0 before
    t = 1, 0.5 (t - 1) to t = 5, 2 after; the axial momentum
    (I3 + Is) w3 + Is sigma_dot stays constant; the CLI equals the Python
    table bit for bit (one code path)."""
    f = write(tmp_path, "t, T_motor\n1, 0\n\n5, 2\n")
    d = sim("--input-file", f, "--t-end", "8", "--dt", "0.25")
    t, sd, w3 = rates(d)
    integral = 0.5 * (np.clip(t, 1, 5) - 1) ** 2 / 2 + 2.0 * np.maximum(t - 5, 0)
    np.testing.assert_allclose(sd, 10 + A * integral, rtol=0, atol=TOL)
    np.testing.assert_allclose(w3, 0.1 - integral / I3, rtol=0, atol=TOL)
    h = 100 * w3 + 60 * sd
    assert np.max(np.abs(h - h[0])) <= 1e-10 * abs(h[0])
    np.testing.assert_allclose(d["inputs"]["T_motor"], 0.5 * (np.clip(t, 1, 5) - 1), rtol=0, atol=1e-15)
    tr = generator.load("gyrostat").simulate(8.0, 0.25, inputs=np.array([[1.0, 0.0], [5.0, 2.0]]))
    assert np.array_equal(sd, tr.state("rotor_angle_dot"))


# ----- c. edge cases of the file -------------------------------------------------------------------

def test_step_zoh_and_hold_via_the_cli(tmp_path):
    """A repeated t is a step (the later row from that time on); zoh holds
    each row to the next; before the first row its values, after the last
    row the last."""
    step = write(tmp_path, "t,T_motor\n0,0\n2.05,0\n2.05,1\n4,1\n")
    t, sd, _ = rates(sim("--input-file", step, "--t-end", "6", "--dt", "0.1"))
    np.testing.assert_allclose(sd, 10 + A * np.maximum(t - 2.05, 0), rtol=0, atol=TOL)
    ramp = write(tmp_path, "t,T_motor\n1,0\n5,2\n", "r.csv")
    t, sd, _ = rates(sim("--input-file", ramp, "--input-hold", "zoh", "--t-end", "8", "--dt", "0.25"))
    np.testing.assert_allclose(sd, 10 + A * 2.0 * np.maximum(t - 5, 0), rtol=0, atol=TOL)


def test_inputs_not_in_the_file_keep_their_input_or_nominal_value(tmp_path):
    """rigid_body (inputs L1, L2, L3): L1 from the file (a ramp), L3 from
    --input, L2 its nominal 0; the sampled inputs in the JSON say so exactly."""
    f = write(tmp_path, "t,L1\n0,0\n2,1\n")
    status, out, err, _ = run("simulate", "rigid_body", "--input-file", f, "--input", "L3=0.25",
                              "--t-end", "3", "--dt", "0.5")
    assert status == 0, err
    u = strict_json(out)["inputs"]
    t = np.arange(0, 3.01, 0.5)
    np.testing.assert_allclose(u["L1"], np.minimum(t / 2, 1.0), rtol=0, atol=1e-15)
    assert u["L2"] == [0.0] * 7 and u["L3"] == [0.25] * 7


def test_input_given_by_file_and_input_is_refused(tmp_path):
    f = write(tmp_path, "t,T_motor\n0,1\n")
    status, out, err, _ = run("simulate", "gyrostat", "--input-file", f, "--input", "T_motor=2",
                              "--t-end", "1", "--dt", "0.5")
    assert_bad_input(status, out, err, "'T_motor'", "given both", "--input")


BAD_FILES = [
    ("t,T_motor\n0,0\n2,nan\n", ("row 3", "column 2", "'T_motor'", "not finite")),
    ("t,T_motor\n0,0\n2,inf\n", ("row 3", "column 2", "not finite")),
    ("t,T_motor\n0,0\n1,abc\n", ("row 3", "column 2", "'abc'", "not a number")),
    ("t,T_motor\nzero,0\n", ("row 2", "column 1", "'t'", "'zero'")),
    ("t,T_motr\n0,0\n", ("row 1", "column 2", "unknown input 'T_motr'", "did you mean 'T_motor'")),
    ("t,T_motor,T_motor\n0,0,0\n", ("row 1", "column 3", "appears twice")),
    ("time,T_motor\n0,0\n", ("row 1", "column 1", "must start with 't'")),
    ("t,T_motor\n0,0\n2,1,3\n", ("row 3", "3 fields", "header has 2")),
    ("t,T_motor\n0,0\n2,1\n1,1\n", ("row 4", "'t'", "before the previous row")),
    ("t,T_motor\n0,0\n1,1\n1,2\n1,3\n", ("row 5", "three times")),
    ("t,T_motor\n", ("no rows",)),
    ("t\n0\n", ("no input columns",)),
    ("", ("is empty",)),
]


@pytest.mark.parametrize("text,needles", BAD_FILES, ids=[t.split("\n")[1] if "\n" in t else "empty"
                                                         for t, _ in BAD_FILES])
def test_bad_input_file_is_one_line_naming_row_and_column(tmp_path, text, needles):
    f = write(tmp_path, text)
    status, out, err, _ = run("simulate", "gyrostat", "--input-file", f, "--t-end", "1", "--dt", "0.5")
    assert_bad_input(status, out, err, f, *needles)


@pytest.mark.parametrize("argv,needles", [
    (("--input-file", "{tmp}/missing.csv"), ("cannot read the input file", "missing.csv")),
    (("--input-file", "{tmp}"), ("cannot read the input file",)),
    (("--input-hold", "zoh"), ("--input-hold needs --input-file",)),
    (("--input-hold", "cubic"), ("--input-hold", "invalid choice")),
    (("--rtol", "0"), ("--rtol", "[1e-15, 0.1]")),
    (("--rtol", "nan"), ("--rtol",)),
    (("--atol", "0"), ("--atol", "(0, 1]")),
    (("--atol", "2"), ("--atol",)),
    (("--max-step", "0"), ("--max-step", "> 0")),
    (("--max-step", "inf"), ("--max-step", "finite")),
    (("--plot-vars", "platform_w3"), ("--plot-vars needs --plot",)),
    (("--plot", "{tmp}/p.png", "--plot-vars", "rotor_rate"), ("unknown state, output or input 'rotor_rate'",)),
    (("--plot", "/proc/flexgen/p.png"), ("/proc/flexgen",)),
])
def test_bad_simulate_options(tmp_path, argv, needles):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    status, out, err, _ = run("simulate", "gyrostat", "--t-end", "1", "--dt", "0.5", *argv)
    assert_bad_input(status, out, err, *needles)
    assert not (tmp_path / "p.png").exists()


@pytest.mark.parametrize("argv,needles", [
    (("--rtol", "1"), ("--rtol",)), (("--atol", "-1"), ("--atol",)), (("--max-step", "0"), ("--max-step",))])
def test_bad_report_tolerances(tmp_path, argv, needles):
    status, out, err, _ = run("report", "gyrostat", "-o", str(tmp_path / "r"), *argv)
    assert_bad_input(status, out, err, *needles)


def test_tolerances_reach_the_integrator(tmp_path):
    """The ramp 0.5 t N m: rotor angle sigma = 10 t + a 0.5 t^3 / 6 exactly.
    At the defaults it is met to 1e-8 rad (10 x rtol of ~100 rad; measured
    ~1e-13); --rtol 0.1 --atol 1 is far off (measured 3.1 rad, bound > 1);
    adding --max-step 0.001 forces low-order steps of 1 ms whose error is
    O(step) (measured 0.010 rad, bound 0.03)."""
    f = write(tmp_path, "t,T_motor\n0,0\n10,5\n")
    run_ = lambda *extra: sim("--input-file", f, "--t-end", "10", "--dt", "1", *extra)
    err = lambda d: np.max(np.abs(np.array(d["states"]["rotor_angle"]) - (10 * np.array(d["t"])
                                                                            + A * 0.5 * np.array(d["t"]) ** 3 / 6)))
    assert err(run_()) < 1e-8
    assert err(run_("--rtol", "0.1", "--atol", "1")) > 1.0
    assert err(run_("--rtol", "0.1", "--atol", "1", "--max-step", "0.001")) < 0.03


# ----- d. outputs, units, plot ----------------------------------------------------------------------

def _pendulum_outputs(st):
    th1, th2 = np.array(st["link1_angle"]), np.array(st["link2_angle"])
    return np.sin(th1) + 0.7 * np.sin(th2), -np.cos(th1) - 0.7 * np.cos(th2)


def test_outputs_and_units_in_json_csv_and_to_dict(tmp_path):
    args = ["simulate", "double_pendulum", "--init", "link1_angle=0.3", "--t-end", "2", "--dt", "0.5"]
    status, out, err, _ = run(*args)
    assert status == 0, err
    d = strict_json(out)
    x, y = _pendulum_outputs(d["states"])
    np.testing.assert_allclose(d["outputs"]["bob2_x"], x, rtol=0, atol=1e-14)
    np.testing.assert_allclose(d["outputs"]["bob2_y"], y, rtol=0, atol=1e-14)
    assert d["units"] == {"link1_angle": "rad", "link2_angle": "rad", "link1_angle_dot": "rad/s",
                          "link2_angle_dot": "rad/s", "tau": "N*m", "bob2_x": "m", "bob2_y": "m"}
    tr = generator.load("double_pendulum").simulate(2.0, 0.5, init={"link1_angle": 0.3})
    td = tr.to_dict()
    assert td["outputs"] == d["outputs"] and td["units"] == d["units"] and td["states"] == d["states"]
    assert tr.output_names == ["bob2_x", "bob2_y"] and tr.units["bob2_x"] == "m"
    status, out, err, _ = run(*args, "--csv")
    rows = list(csv.reader(io.StringIO(out)))
    assert rows[0] == ["t"] + tr.names + ["bob2_x", "bob2_y", "E"]
    col = np.array([float(r[rows[0].index("bob2_y")]) for r in rows[1:]])
    assert np.array_equal(col, tr.output("bob2_y"))


def test_model_without_outputs_has_an_empty_outputs_object():
    """A model without outputs gives an empty ``outputs`` object (not a missing key)."""
    d = generator.load("gyrostat").simulate(1.0, 0.5).to_dict()
    assert d["outputs"] == {} and d["inputs"]["T_motor"] == [0.0, 0.0, 0.0]


PNG = b"\x89PNG\r\n\x1a\n"


def test_plot_file_and_figure_labels(tmp_path):
    png = tmp_path / "dp.png"
    status, out, err, _ = run("simulate", "double_pendulum", "--init", "link1_angle=0.3", "--t-end", "2",
                              "--dt", "0.05", "--plot", png, "--plot-vars", "bob2_x,link1_angle,tau")
    assert status == 0, err
    data = png.read_bytes()
    assert data[:8] == PNG and len(data) > 5000
    assert json.loads(out)["t"][-1] == 2.0                  # the JSON is still written
    tr = generator.load("double_pendulum").simulate(2.0, 0.05, init={"link1_angle": 0.3})
    fig = tr.plot()
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == ["link1_angle, link2_angle [rad]", "link1_angle_dot, link2_angle_dot [rad/s]",
                      "bob2_x, bob2_y [m]"]
    assert fig.axes[-1].get_xlabel() == "t [s]"
    fig = tr.plot(["bob2_y", "tau"], path=tmp_path / "two.png")
    assert [ax.get_ylabel() for ax in fig.axes] == ["bob2_y [m]", "tau [N*m]"]
    assert (tmp_path / "two.png").read_bytes()[:8] == PNG
    line = fig.axes[0].get_lines()[0]
    assert np.array_equal(line.get_ydata(), tr.output("bob2_y"))
    with pytest.raises(generator.UnknownNameError, match="did you mean 'bob2_y'"):
        tr.plot(["bob2_z"])


def test_report_runs_its_response_at_the_given_tolerances(tmp_path, monkeypatch):
    """``report --rtol --atol --max-step``: the response simulation sees them
    (recorded inside simulate as the defaults in force, in a file: the
    response runs in a forked child, generator.app.background) and the
    report is written."""
    from generator.analysis import simulate as sim_mod, vehicle
    log = tmp_path / "seen.txt"

    def spy(*a, **kw):
        with open(log, "a") as f:
            f.write(repr((sim_mod._setting("rtol", kw.get("rtol"), sim_mod.RTOL),
                          sim_mod._setting("atol", kw.get("atol"), sim_mod.ATOL),
                          sim_mod._setting("max_step", kw.get("max_step"), None))) + "\n")
        return sim_mod.simulate(*a, **kw)
    monkeypatch.setattr(vehicle, "simulate", spy)
    status, out, err, _ = run("report", "gyrostat", "-o", tmp_path / "r", "--rtol", "1e-8", "--atol", "1e-9",
                              "--max-step", "0.5", "--quiet")
    assert status == 0, err
    assert log.read_text().splitlines() == [repr((1e-8, 1e-9, 0.5))]
    assert (tmp_path / "r" / "index.html").exists()


def test_compiled_plant_with_an_input_file_and_a_feedback(tmp_path):
    """--compiled with --input-file (the ramp 0.5 t: sigma_dot = 10 + a t^2 / 4)
    and the Python plant= with a casadi.Function loop (exponential of
    tests/analysis/test_inputs.py, 1e-8 rad/s): the varying inputs reach the
    compiled right-hand side too (or the virtual machine without a compiler)."""
    import casadi as ca
    from generator.app.montecarlo.plant import compiled_plant
    f = write(tmp_path, "t,T_motor\n0,0\n10,5\n")
    t, sd, _ = rates(sim("--compiled", "--input-file", f, "--t-end", "10", "--dt", "1"))
    np.testing.assert_allclose(sd, 10 + A * 0.5 * t ** 2 / 2, rtol=0, atol=TOL)
    m = generator.load("gyrostat")
    tt, x, p = ca.SX.sym("t"), ca.SX.sym("x", 8), ca.SX.sym("p", 6)
    F = ca.Function("loop", [tt, x, p], [-5.0 * (x[7] - 12.0)])
    tr = m.simulate(20.0, 1.0, inputs=F, plant=compiled_plant(m), method="bdf")
    np.testing.assert_allclose(tr.state("rotor_angle_dot"), 12 - 2 * np.exp(-tr.t / 4.8), rtol=0, atol=1e-8)
