"""The CLI's documented interface and its one-line errors (exit status 2)."""
import csv
import io
import json
import subprocess
import sys

import numpy as np
import pytest

import generator
from generator.core import errors


def run(*args, ok=True):
    r = subprocess.run([sys.executable, "-m", "generator", *args], capture_output=True, text=True)
    if ok:
        assert r.returncode == 0, r.stderr
    return r


def test_list_names_every_model():
    out = run("list").stdout
    for n in generator.model_names():
        assert n in out
    assert {"rigid_body", "gyrostat", "double_pendulum"} <= set(generator.model_names())


def test_linearize_json_never_nan_and_keys():
    d = json.loads(run("linearize", "double_pendulum", "--json").stdout)
    assert d["M"] is not None and d["C"] is not None and d["K"] is not None and d["F"] is not None
    assert d["operating_point"] == {"x": {n: 0.0 for n in d["states"]}, "u": {"tau": 0.0}}
    assert "NaN" not in json.dumps(d)


def test_simulate_json_and_csv_agree_with_python_api():
    """CLI output equals the Python API's trajectory (same code path; exact)."""
    args = ["simulate", "rigid_body", "--init", "body_w1=0.02", "--t-end", "2", "--dt", "0.5"]
    d = json.loads(run(*args, "--json").stdout)
    assert set(d) == {"t", "states", "energy", "outputs", "inputs", "units"}      # the first three as always
    assert set(d["energy"]) == {"T", "V", "E", "jacobi"}
    tr = generator.load("rigid_body").simulate(2.0, 0.5, init={"body_w1": 0.02})
    assert np.allclose(d["states"]["body_w1"], tr.state("body_w1"), rtol=0, atol=0)
    rows = list(csv.reader(io.StringIO(run(*args, "--csv").stdout)))
    assert rows[0] == ["t"] + tr.names + ["E"]
    assert len(rows) == 1 + len(tr.t)
    assert float(rows[-1][1 + tr.names.index("body_w2")]) == tr.state("body_w2")[-1]


def test_option_changes_structure():
    d = json.loads(run("linearize", "rigid_body", "--option", "attitude=quaternion", "--json").stdout)
    assert d["states"][:4] == ["body_q0", "body_q1", "body_q2", "body_q3"]


@pytest.mark.parametrize("args,needle", [
    (("linearize", "gyrostatt"), "did you mean 'gyrostat'"),
    (("linearize", "gyrostat", "--set", "Omega_rr=1"), "did you mean 'Omega_r'"),
    (("linearize", "rigid_body", "--option", "atitude=321"), "did you mean 'attitude'"),
    (("linearize", "rigid_body", "--option", "attitude=313"), "'313'"),
    (("linearize", "gyrostat", "--set", "I1=-5"), "'I1'"),
    (("linearize", "gyrostat", "--set", "I1=abc"), "'I1'"),
    (("linearize", "rigid_body", "--set", "I3=500"), "triangle inequality I1 + I2 >= I3"),
    (("simulate", "gyrostat", "--init", "platform_w9=1", "--t-end", "1", "--dt", "1"),
     "did you mean 'platform_w"),
])
def test_bad_input_one_line_exit_2(args, needle):
    r = run(*args, ok=False)
    assert r.returncode == 2
    assert needle in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_debug_shows_traceback():
    r = run("--debug", "linearize", "gyrostatt", ok=False)
    assert r.returncode != 0 and "Traceback" in r.stderr


def test_operating_point_residual_reported():
    """A declared point that is not steady names the accelerating state."""
    m = generator.load("double_pendulum")
    m.set_operating_point({"link1_angle": 0.3}, kind="equilibrium")
    with pytest.raises(errors.OperatingPointError, match="link1_angle_dot"):
        m.linearize()


def test_singular_mass_matrix_named():
    """coupled_probe (tests/codegen_support.py): pivot 2 over M_22 is eps, so
    eps = 0.5e-12 fails the test d_k > 1e-12 |M_kk| at speed c_q2_dot."""
    import codegen_support as cs
    with pytest.raises(errors.SingularMassMatrixError, match="c_q2_dot"):
        cs.coupled_probe().linearize(params={"eps": 0.5e-12})


def test_tiny_link_is_regular_not_singular():
    """l2 = 1e-30 m: M = [[(m1+m2) l1^2, m2 l1 l2 c], [m2 l1 l2 c, m2 l2^2]]
    spans 1e60 but each pivot is a fraction m1/(m1+m2) or 1 of its own
    diagonal entry, so the model is regular (the pivot test is per pivot,
    unit-free).  Its fast mode is the closed form of the limit l2 << l1,
    w^2 = g (m1+m2) / (m1 l2) (relative corrections O(l2/l1) = 1e-30),
    matched to 1e-9; the slow pair, w^2 = g / l1 in the limit, to 1e-5 (the
    eigenvalues span 1e15, and eig of the balanced A loses ~1e-6 on the
    small pair, measured 5.7e-7)."""
    lin = generator.load("double_pendulum").linearize(params={"l2": 1e-30})
    w = np.sort(np.abs(np.imag(lin.eigenvalues)))
    g, l1, m1, m2, l2 = 9.81, 1.0, 1.0, 0.5, 1e-30
    assert w[-1] == pytest.approx(np.sqrt(g * (m1 + m2) / (m1 * l2)), rel=1e-9)
    assert w[0] == pytest.approx(np.sqrt(g / l1), rel=1e-5)


def test_gimbal_lock_is_an_error():
    """321 angles driven through th2 = 90 deg: a clear SimulationError."""
    m = generator.load("rigid_body")
    with pytest.raises(errors.SimulationError, match="gimbal lock"):
        m.simulate(4.0, 0.001, x0=[0, 1.5, 0, 0, 0.1, 0])
