"""Issue 16 item 1: a model file given by path wherever a catalogue name is
taken (``python -m generator COMMAND path/to/file.py``, ``generator.load``).

The user's file lives outside the repository (in ``tmp_path``) beside a
helper module it imports: a free hub with a cantilever boom and a momentum
wheel, built from the public API.  Reference: the same vehicle built here in
Python by :func:`reference` (its own code, not the file), whose
linearization, energy-momentum test, trajectory, compiled C and FMU the
command line's results must equal: 1e-12 for linearization and stability
(the same arithmetic), 1e-9 relative for CVODES runs of the same
equations, 1e-12 for the compiled RHS against CasADi, 1e-7 (1 + |x|) for
the FMU (FMPy's CVODE at rtol 1e-10, as tests/codegen/test_fmu.py).
"""
import os
import shutil
import subprocess
import sys
import textwrap
import zipfile

import casadi as ca
import numpy as np
import pytest

import generator
from generator import Frame, Model, Option, Section, add_beam, add_rigid_body, add_rotor
from generator.app import catalogue, model_files

from cli_support import assert_bad_input, run, strict_json

HELPER = '''\
"""Helpers of the user's vehicle (a sibling module of the model file)."""
from generator import Section


def hub_inertia(m):
    return m.structural("J0", 400.0, "kg*m^2", "hub inertia about each axis")


def boom_section(m):
    return Section(rhoA=m.parameter("rhoA", 1.5, "kg/m", "boom mass per length", ">0"),
                   EI_v=m.parameter("EI", 900.0, "N*m^2", "boom bending stiffness", ">0"), EI_w=600.0)
'''

VEHICLE = '''\
"""Hub with a boom and a momentum wheel (a user's model file)."""
import casadi as ca
from generator import Frame, Model, Option, add_beam, add_rigid_body, add_rotor
from vehicle_parts import boom_section, hub_inertia

DESCRIPTION = "user vehicle: hub, boom, wheel"
OPTIONS = {"modes": Option(1, "bending modes per direction", minimum=1, maximum=4),
           "wheel": Option("on", "the momentum wheel", choices=("on", "off"))}


def build(modes=1, wheel="on"):
    m = Model("user_vehicle", DESCRIPTION)
    J = hub_inertia(m)
    Oh = m.parameter("Omega", 0.2, "rad/s", "hub spin rate about axis 3")
    hub = add_rigid_body(m, Frame.fixed(), "hub", inertia=J * ca.DM.eye(3), attitude="321")
    add_beam(m, hub.frame, "boom", L=m.parameter("L", 8.0, "m", "boom length", ">0"),
             section=boom_section(m), root=(1.0, 0, 0), axes=ca.DM.eye(3), modes=modes)
    if wheel == "on":
        Is = m.parameter("Is", 2.0, "kg*m^2", "wheel axial inertia", ">0")
        Om = m.parameter("Omega_r", 50.0, "rad/s", "wheel rate relative to the hub")
        add_rotor(m, hub.frame, "wheel", Is=Is, friction=0.01, motor="T_motor")
        m.set_operating_point({"hub_w3": Oh, "wheel_angle_dot": Om}, u={"T_motor": 0.01 * Om}, kind="steady")
    else:
        m.set_operating_point({"hub_w3": Oh}, kind="steady")
    m.add_structural_rate(Oh)
    return m
'''


def reference(modes=1, J0=400.0, wheel="on"):
    """The user's vehicle built directly in Python (the reference)."""
    m = Model("user_vehicle", "user vehicle: hub, boom, wheel")
    J = m.structural("J0", J0, "kg*m^2", "hub inertia about each axis")
    Oh = m.parameter("Omega", 0.2, "rad/s", "hub spin rate about axis 3")
    hub = add_rigid_body(m, Frame.fixed(), "hub", inertia=J * ca.DM.eye(3), attitude="321")
    L = m.parameter("L", 8.0, "m", "boom length", ">0")
    sec = Section(rhoA=m.parameter("rhoA", 1.5, "kg/m", "boom mass per length", ">0"),
                  EI_v=m.parameter("EI", 900.0, "N*m^2", "boom bending stiffness", ">0"), EI_w=600.0)
    add_beam(m, hub.frame, "boom", L=L, section=sec, root=(1.0, 0, 0), axes=ca.DM.eye(3), modes=modes)
    if wheel == "on":
        Is = m.parameter("Is", 2.0, "kg*m^2", "wheel axial inertia", ">0")
        Om = m.parameter("Omega_r", 50.0, "rad/s", "wheel rate relative to the hub")
        add_rotor(m, hub.frame, "wheel", Is=Is, friction=0.01, motor="T_motor")
        m.set_operating_point({"hub_w3": Oh, "wheel_angle_dot": Om}, u={"T_motor": 0.01 * Om}, kind="steady")
    else:
        m.set_operating_point({"hub_w3": Oh}, kind="steady")
    m.add_structural_rate(Oh)
    return m


@pytest.fixture(scope="module")
def user_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("user_models")
    (d / "vehicle_parts.py").write_text(HELPER)
    path = d / "my-vehicle 2.py"
    path.write_text(VEHICLE)
    return str(path)


def _frequencies(d):
    return np.array(sorted(md["frequency_rad_s"] for md in d["modes"]))


def _eig(m, **kw):
    z = m.linearize(**kw).eigenvalues
    return np.array(sorted(z, key=lambda v: (round(v.imag, 9), v.real)))


def test_paths_and_names():
    for ref in ("my.py", "./gyrostat", "dir/model", os.path.join("a", "b.py")):
        assert model_files.is_path(ref)
    for ref in ("gyrostat", "spinning_beam", "my_model"):
        assert not model_files.is_path(ref)
    assert model_files.variant_stem("/x/my-vehicle 2.py") == "my_vehicle_2"
    assert model_files.variant_stem("2stage.py") == "model_2stage"
    assert model_files.variant_stem("_x.py") == "model__x"


def test_describe_and_linearize_from_the_cli(user_file):
    status, out, err, _ = run("describe", user_file, "--option", "modes=2")
    assert status == 0, err
    assert out.startswith("user_vehicle: user vehicle: hub, boom, wheel")
    assert "modes = 2" in out and "boom_y2_dot" in out and "wheel_angle_dot" in out
    for modes in (1, 2):
        status, out, err, _ = run("linearize", user_file, "--option", f"modes={modes}", "--json")
        assert status == 0, err
        d = strict_json(out)
        ref = reference(modes).linearize()
        want = np.array(sorted(md["frequency_rad_s"] for md in ref.to_dict()["modes"]))
        got = _frequencies(d)
        assert len(got) == len(want) == 1 + 2 * modes    # the wheel-hub nutation and the boom modes
        np.testing.assert_allclose(got, want, rtol=1e-12)
        np.testing.assert_allclose(np.array(d["A"]), ref.A, rtol=1e-12, atol=1e-12)


def test_structural_set_rebuilds_the_file(user_file, tmp_path, monkeypatch):
    """--set of the structural J0 rebuilds the model from the file (its
    helper imported again), from another working directory too."""
    monkeypatch.chdir(tmp_path)
    status, out, err, _ = run("linearize", user_file, "--set", "J0=650", "--set", "EI=1200", "--json")
    assert status == 0, err
    want = reference(J0=650.0).linearize(params={"EI": 1200.0}).to_dict()
    np.testing.assert_allclose(_frequencies(strict_json(out)), _frequencies(want), rtol=1e-12)
    assert abs(_frequencies(want)[0] - _frequencies(reference().linearize().to_dict())[0]) > 1e-3


def test_stability_from_the_cli(user_file):
    from generator.analysis import energy_momentum
    status, out, err, _ = run("stability", user_file, "--option", "wheel=off", "--set", "Omega=0.5", "--json")
    assert status == 0, err
    d = strict_json(out)
    want = energy_momentum.stability(reference(wheel="off"), None, {"Omega": 0.5})
    assert want["S_eigenvalues"] is not None and len(want["S_eigenvalues"]) >= 2
    assert d["eigen_verdict"] == want["eigen_verdict"] and d["agree"] == want["agree"]
    if want["S_eigenvalues"] is None:
        assert d["S_eigenvalues"] is None
    else:
        np.testing.assert_allclose(d["S_eigenvalues"], want["S_eigenvalues"], rtol=1e-12, atol=1e-12)


def test_simulate_from_the_cli(user_file):
    init = {"hub_w1": 0.01, "boom_z1": 0.02}
    status, out, err, _ = run("simulate", user_file, "--t-end", "2", "--dt", "0.5", "--set", "Omega_r=30",
                              *sum((["--init", f"{k}={v}"] for k, v in init.items()), []))
    assert status == 0, err
    d = strict_json(out)
    tr = reference().simulate(2.0, 0.5, params={"Omega_r": 30.0}, init=init)
    x = np.column_stack([d["states"][n] for n in tr.names])
    np.testing.assert_allclose(np.array(d["t"]), tr.t, rtol=1e-12)
    assert np.max(np.abs(x - tr.x) / (1 + np.abs(tr.x))) < 1e-9
    assert np.max(np.abs(tr.x[-1] - tr.x[0])) > 1e-3          # it moved


@pytest.mark.skipif(shutil.which("make") is None or shutil.which("gcc") is None, reason="needs make and gcc")
def test_generate_from_the_cli_compiles(user_file, tmp_path):
    """``generate PATH -o DIR`` writes DIR/my_vehicle_2/ (the file's stem as a
    C identifier), which builds under the strict flags of the C tests; its
    RHS equals CasADi's of the reference to 1e-12."""
    from codegen_support import STRICT
    from generator import codegen
    status, out, err, _ = run("generate", user_file, "-o", tmp_path)
    assert status == 0, err
    d = tmp_path / "my_vehicle_2"
    assert out.strip() == f"wrote {d}"
    assert (d / "my_vehicle_2.h").exists() and (d / "my_vehicle_2_casadi.c").exists()
    r = subprocess.run(["make", "-s", "-j2", "-C", str(d), f"CFLAGS={STRICT} -O2", f"CASADI_CFLAGS={STRICT} -O2",
                        "build/demo", "shared"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    lib = codegen.load(str(d), library=str(d / "build" / "libmy_vehicle_2.so"))
    m = reference()
    assert lib.param_names == m.param_names and lib.state_names == m.state_names
    F = m.functions()
    rng = np.random.default_rng(5)
    x = 0.3 * rng.standard_normal(lib.nx)
    u = 0.3 * rng.standard_normal(lib.nu)
    p = lib.default_params()
    ref = np.array(F["rhs"](0.0, x, u, p)[0], float).ravel()
    got = np.asarray(lib.rhs(0.0, x, u, p), float).ravel()
    assert np.max(np.abs(got - ref)) <= 1e-12 * (1 + np.max(np.abs(ref)))


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_fmu_from_the_cli(user_file, tmp_path):
    fmpy = pytest.importorskip("fmpy")
    from fmpy.validation import validate_fmu
    path = tmp_path / "vehicle.fmu"
    status, out, err, _ = run("fmu", user_file, "--set", "Omega_r=30", "-o", path)
    assert status == 0, err
    assert validate_fmu(str(path)) == []
    with zipfile.ZipFile(path) as zf:
        assert "binaries/linux64/my_vehicle_2.so" in zf.namelist()
    m = reference()
    kick = {"hub_w1": 0.01, "boom_z1": 0.02}
    res = fmpy.simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=2.0, output_interval=0.5,
                            start_values=kick, output=m.state_names, relative_tolerance=1e-10)
    tr = m.simulate(2.0, 0.5, params={"Omega_r": 30.0}, init=kick)
    got = np.column_stack([res[n] for n in m.state_names])
    assert np.max(np.abs(got - tr.x) / (1 + np.abs(tr.x))) <= 1e-7


def test_python_load_takes_a_path(user_file):
    m = generator.load(user_file, modes=2)
    assert m.name == "user_vehicle" and m.options == {"modes": 2, "wheel": "on"}
    np.testing.assert_allclose(_eig(m), _eig(reference(2)), rtol=1e-12, atol=1e-12)
    assert catalogue.describe(user_file) == "user vehicle: hub, boom, wheel"


# ----- imports: each file's own siblings, nothing left behind -----------------------------------

def _two_folders(tmp_path):
    """Two model files in different folders, each importing its own ``helpers``
    (at load and lazily in build); the stiffness differs."""
    out = []
    for k, stiffness in ((1, 4.0), (2, 9.0)):
        d = tmp_path / f"folder{k}"
        d.mkdir()
        (d / "helpers.py").write_text(f"K = {stiffness}\n")
        (d / "spring.py").write_text(textwrap.dedent('''\
            import helpers
            from generator import Model

            def build():
                import helpers as again           # a lazy import in build
                m = Model("spring")
                q, qd = m.coordinate("mass", "x", "m", "position")
                m.add_kinetic_energy(0.5 * qd ** 2)
                m.add_potential_energy(0.5 * helpers.K * again.K / helpers.K * q ** 2)
                return m
            '''))
        out.append(str(d / "spring.py"))
    return out


def test_sibling_modules_stay_private(tmp_path):
    path_before = list(sys.path)
    first, second = _two_folders(tmp_path)
    w = [abs(generator.load(p).linearize().eigenvalues[0].imag) for p in (first, second, first)]
    assert w == pytest.approx([2.0, 3.0, 2.0], rel=1e-14)
    assert sys.path == path_before
    assert "helpers" not in sys.modules
    # a helpers module cached by someone else does not shadow the file's own
    import types
    sys.modules["helpers"] = types.SimpleNamespace(K=100.0, __file__="/elsewhere/helpers.py")
    try:
        assert abs(generator.load(second).linearize().eigenvalues[0].imag) == pytest.approx(3.0, rel=1e-14)
        assert sys.modules["helpers"].K == 100.0
    finally:
        del sys.modules["helpers"]


def test_description_defaults_to_the_docstring(tmp_path):
    p = tmp_path / "osc.py"
    p.write_text('"""A unit oscillator.\n\nMore text."""\nfrom generator import Model\n\n\ndef build():\n'
                 '    m = Model("osc")\n    q, qd = m.coordinate("mass", "x", "m")\n'
                 '    m.add_kinetic_energy(0.5 * qd ** 2)\n    m.add_potential_energy(0.5 * q ** 2)\n    return m\n')
    assert catalogue.describe(str(p)) == "A unit oscillator."
    status, out, err, _ = run("describe", p)
    assert status == 0, err and "build options:" in out


# ----- errors: one line naming the file and line, exit 2 -----------------------------------------

BAD = {
    "syntax.py": ("def build(:\n    pass\n", "syntax.py, line 1: SyntaxError"),
    "raises.py": ("x = 1\nundefined_name + 1\n", "raises.py, line 2: NameError"),
    "nobuild.py": ("X = 1\n", "has no build(**options) function"),
    "inbuild.py": ("def build():\n    return 1 / 0\n", "inbuild.py, line 2: ZeroDivisionError"),
    "badhelper.py": ("import badsibling\n\ndef build():\n    pass\n", "badhelper.py, line 1: ZeroDivisionError"),
    "notmodel.py": ("def build():\n    return 3\n", "returned int, not a generator.Model"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_model_files_are_one_line(tmp_path, name):
    (tmp_path / "badsibling.py").write_text("y = 0\nz = 1 / y\n")
    text, needle = BAD[name]
    (tmp_path / name).write_text(text)
    status, out, err, _ = run("linearize", tmp_path / name)
    assert_bad_input(status, out, err, needle)
    assert "badsibling" not in sys.modules


def test_missing_model_file(tmp_path):
    missing = tmp_path / "nowhere.py"
    status, out, err, _ = run("describe", missing)
    assert_bad_input(status, out, err, f"model file {missing} does not exist")
    status, out, err, _ = run("generate", tmp_path / "sub" / "x.py", "-o", tmp_path / "out")
    assert_bad_input(status, out, err, "does not exist")
    assert not (tmp_path / "out").exists()
    with pytest.raises(generator.ModelDefinitionError, match="does not exist"):
        generator.load(str(missing))


def test_unknown_option_of_a_file(user_file):
    status, out, err, _ = run("describe", user_file, "--option", "mode=2")
    assert_bad_input(status, out, err, "mode", "modes")
