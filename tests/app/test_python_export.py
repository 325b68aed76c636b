"""generator.generate_c and generator.write_fmu: the CLI's generate and fmu
for a Model object built in Python (no model file needed).

References: the model's own CasADi right-hand side (the compiled C must
equal it to 1e-12, round-off of a few operations on O(1) numbers), FMPy's
validator, and the file-ownership rule of ``generate`` (a file generation
did not write survives a regeneration)."""
import os

import casadi as ca
import numpy as np
import pytest

import generator
from generator import Model, codegen
from generator.core.errors import UnknownNameError, ValueTypeError


def spring_pair():
    """Two masses on springs, coupled."""
    m = Model("my_pair_1", "two coupled masses")
    k = m.parameter("k", 3.0, "N/m", "coupling spring", ">0")
    (x1, v1), (x2, v2) = (m.coordinate("mass", f"x{i}", "m") for i in (1, 2))
    m.add_kinetic_energy(0.5 * v1 ** 2 + v2 ** 2)
    m.add_potential_energy(0.5 * x1 ** 2 + 0.5 * x2 ** 2 + 0.5 * k * (x1 - x2) ** 2)
    return m


def test_generate_c_builds_and_equals_python(tmp_path):
    """The variant is named after the model, and the compiled rhs equals
    the Python one and the closed form."""
    m = spring_pair()
    d = generator.generate_c(m, tmp_path)
    assert os.path.basename(d) == "my_pair_1" and os.path.isfile(os.path.join(d, "my_pair_1.h"))
    lib = codegen.load(d, build_dir=str(tmp_path / "build"))
    x = np.array([0.3, -0.2, 0.1, 0.4])
    xdot = lib.rhs(0.0, x, None, [3.0])
    F = m.functions()["rhs"]
    ref = np.array(F(0.0, x, ca.DM(0, 1), [3.0])[0], float).ravel()
    np.testing.assert_allclose(xdot, ref, rtol=0, atol=1e-12)
    # closed form: x1'' = -x1 - k (x1 - x2), 2 x2'' = -x2 + k (x1 - x2)
    assert xdot[2] == pytest.approx(-0.3 - 3.0 * 0.5) and xdot[3] == pytest.approx((0.2 + 1.5) / 2)


def test_generate_c_keeps_the_users_files(tmp_path):
    m = spring_pair()
    d = generator.generate_c(m, tmp_path, variant="pair")
    with open(os.path.join(d, "my_notes.txt"), "w") as fh:
        fh.write("mine\n")
    kept = {}
    assert generator.generate_c(m, tmp_path, variant="pair", kept=kept) == d
    assert kept == {d: ["my_notes.txt"]}
    assert open(os.path.join(d, "my_notes.txt")).read() == "mine\n"


def test_write_fmu_validates_and_simulates(tmp_path):
    """FMI 2 and 3 FMUs of the Python model pass FMPy's validator; the FMI 2
    one simulates the coupled pair with the parameter override (k = 5):
    the mode shapes give x1 - x2 oscillating, finite and bounded by energy."""
    fmpy = pytest.importorskip("fmpy")
    from fmpy.validation import validate_fmu
    m = spring_pair()
    for fmi in (2, 3):
        path = str(tmp_path / f"pair{fmi}.fmu")
        assert generator.write_fmu(m, path, fmi=fmi, params={"k": 5.0}) == path
        assert validate_fmu(path) == []
    res = fmpy.simulate_fmu(str(tmp_path / "pair2.fmu"), stop_time=1.0, output_interval=0.1,
                            start_values={"mass_x1": 0.1}, output=["mass_x1", "mass_x2"])
    e = 0.5 * res["mass_x1"] ** 2 + 0.5 * res["mass_x2"] ** 2 + 2.5 * (res["mass_x1"] - res["mass_x2"]) ** 2
    assert np.all(np.isfinite(e)) and np.max(e) <= 0.5 * 0.1 ** 2 * 6 * (1 + 1e-6)


@pytest.mark.parametrize("call,err,needle", [
    (lambda d: generator.generate_c("rigid_body", d), ValueTypeError, "generator.load"),
    (lambda d: generator.generate_c(spring_pair(), d, variant="9lives"), ValueTypeError, "C identifier"),
    (lambda d: generator.generate_c(spring_pair(), d, jacobian="diagonal"), UnknownNameError, "diagonal"),
    (lambda d: generator.generate_c(spring_pair(), None), ValueTypeError, "output directory"),
    (lambda d: generator.write_fmu(spring_pair(), os.path.join(d, "x.fmu"), fmi=4), ValueTypeError, "fmi"),
    (lambda d: generator.write_fmu(spring_pair(), os.path.join(d, "x.fmu"), fmi=True), ValueTypeError, "fmi"),
    (lambda d: generator.write_fmu(spring_pair(), d), Exception, "directory"),
])
def test_bad_arguments_name_the_culprit(tmp_path, call, err, needle):
    with pytest.raises(err, match=needle):
        call(str(tmp_path))
    assert os.listdir(tmp_path) == []
