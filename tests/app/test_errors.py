"""Bad input, item by item (issue 9's list): each raises a specific
``generator.core.errors`` exception whose message names the culprit, and the CLI
turns it into one line on stderr with exit status 2 (no traceback).

References: the exception type and the name in the message are the contract;
where a message carries a number (an operating-point residual) it is checked
against a closed form; where a rejection rests on physics (an inertia that is
positive definite yet not physical) numpy's eigenvalues of the matrix are the
independent check that the rejected input really is invalid and the defaults
really are valid.
"""
import functools
import math
import os
import re
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest

import generator
from generator import Model
from generator.app import catalogue, export
from generator.core import fileio, kinematics
from generator.components.beam import add_beam
from generator.core.errors import (CompilerNotFoundError, ConstraintError, DomainError, FlexgenError,
    OperatingPointError, SimulationError, SingularMassMatrixError, UnknownNameError, ValueTypeError)
from generator.components.plate import add_plate
from generator import Frame, Section

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@functools.lru_cache(maxsize=None)
def load(name, **opts):
    return generator.load(name, **opts)


def cli(*args, env=None):
    """Run the CLI; return (status, stderr)."""
    r = subprocess.run([sys.executable, "-m", "generator", *args], cwd=ROOT, capture_output=True,
                       text=True, env=env)
    return r.returncode, r.stderr


def assert_one_line(status, err, *needles):
    assert status == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert err.startswith("error: ")
    for n in needles:
        assert n in err, (n, err)


# ----- unknown names, with a did-you-mean suggestion --------------------------------------

@pytest.mark.parametrize("call,needle", [
    (lambda: catalogue.load("seltzer1937"), "unknown model 'seltzer1937'; did you mean 'seltzer1973'"),
    (lambda: catalogue.load("spinning_beam", mode=3), "unknown option 'mode' of model spinning_beam; "
                                                      "did you mean 'modes'"),
    (lambda: load("seltzer1973").linearize(params={"Gama2": 20.0}), "did you mean 'Gamma2'"),
    (lambda: load("rigid_body").simulate(1.0, 0.5, inputs={"L4": 1.0}), "unknown input 'L4'"),
    (lambda: load("gyrostat").simulate(1.0, 0.5, init={"platfrom_w1": 1.0}),
     "did you mean 'platform_w1'"),
    (lambda: catalogue.load("rigid_body", attitude="quaternoin"), "did you mean 'quaternion'"),
])
def test_unknown_name_suggests(call, needle):
    with pytest.raises(UnknownNameError) as e:
        call()
    assert needle in str(e.value)


# ----- wrong value types ----------------------------------------------------------------

@pytest.mark.parametrize("call,needle", [
    (lambda: load("rigid_body").linearize(params={"I1": "heavy"}), "parameter 'I1' needs a number"),
    (lambda: load("rigid_body").linearize(params={"I1": None}), "parameter 'I1' needs a number"),
    (lambda: catalogue.load("spinning_beam", modes="four"), "option 'modes' of spinning_beam needs an integer"),
    (lambda: catalogue.load("spinning_beam", modes=2.5), "option 'modes' of spinning_beam needs an integer"),
])
def test_wrong_type(call, needle):
    with pytest.raises(ValueTypeError) as e:
        call()
    assert needle in str(e.value)


# ----- values outside the declared domain -----------------------------------------------

@pytest.mark.parametrize("model,name,value,needle", [
    ("seltzer1973", "m0", 0.0, "must be > 0"),              # zero mass
    ("double_pendulum", "m1", -1.0, "must be > 0"),         # negative mass
    ("spinning_beam", "L", -10.0, "must be > 0"),           # negative length
    ("seltzer1973", "k1", -320.0, "must be >= 0"),          # negative stiffness
    ("spinning_beam", "EI_flap", -400.0, "must be > 0"),    # negative bending stiffness
    ("samin_flap", "ct", -2.0, "must be >= 0"),             # negative damping
    ("rigid_body", "I1", math.inf, "must be finite"),
    ("hybrid_beam", "L", -13.0, "must be > 0"),             # structural parameter (rebuilds)
])
def test_outside_domain(model, name, value, needle):
    with pytest.raises(DomainError) as e:
        load(model).linearize(params={name: value})
    assert f"parameter {name!r}" in str(e.value) and needle in str(e.value)


@pytest.mark.parametrize("model,name", [
    ("spinning_beam", "R"),        # hub radius: a beam clamped on the spin axis
    ("seltzer1973", "k1"),         # spring stiffness
    ("seltzer1973", "d2"),         # damping
    ("seltzer1973", "Gamma3"),     # boom roots at the centre of mass
    ("double_pendulum", "g"),      # no gravity
])
def test_zero_is_legal_where_the_domain_says_nonnegative(model, name):
    """``>=0`` domains accept 0 and the model linearizes there: finite A."""
    m = load(model)
    assert m.param(name).domain == ">=0"
    lin = m.linearize(params={name: 0.0})
    assert lin.params[name] == 0.0 and np.all(np.isfinite(lin.A))


# ----- inertia matrices: positive definite and the triangle inequality --------------------

#: Every catalogue model with inertia parameters (unit kg*m^2), with a value
#: that breaks the inertia and the words that must name what is broken.
INERTIA_CASES = [
    ("rigid_body", {"I3": 500.0}, "triangle inequality I1 + I2 >= I3"),
    ("gyrostat", {"Is": 500.0}, "triangle inequality I1 + I2 >= I3 + Is"),
    ("seltzer1973", {"I3": 5.0e6}, "total inertia in steady spin: triangle inequality I1 + I2 >= I3"),
    ("seltzer1973", {"I1": 0.5e6}, "core inertia J11"),
    ("samin_flap", {"IC": 300.0}, "hub triangle inequality IA + IB >= IC"),
    ("samin_inplane", {"IA": 300.0}, "hub triangle inequality IB + IC >= IA"),
    ("samin_slider", {"IB": 300.0}, "hub triangle inequality IC + IA >= IB"),
    ("hub_hinged_panels", {"panel1_I1": 200.0}, "panel 1 inertia: triangle inequality I2 + I3 >= I1"),
    ("hub_hinged_panels", {"hub_J12": 1000.0}, "positive definite"),
    ("hub_spinning_body", {"hub_J12": 800.0}, "triangle inequality of the second moments"),
    ("hub_spinning_body", {"rotor_I33": 30.0}, "triangle inequality rotor_I11 + rotor_I22 >= rotor_I33"),
    ("hybrid_beam", {"J1": -1.0}, "parameter 'J1'"),   # planar: a scalar rotary inertia >= 0
    ("rigid_libration", {"Izz": 3000.0}, "inertia triangle Ixx + Iyy >= Izz"),
    ("modi_deploying", {"Iyy": 3000.0}, "inertia triangle Izz + Ixx >= Iyy"),
    ("dual_spin", {"I12": 2000.0}, "platform inertia (1-2 block) > 0"),
    ("fe_spacecraft", {"hub_J3": 1000.0}, "hub inertia: triangle inequality hub_J1 + hub_J2 >= hub_J3"),
]
_MODELS = set(generator.model_names())
INERTIA_CASES = [c for c in INERTIA_CASES if c[0] in _MODELS]   # models that have landed


@pytest.mark.parametrize("model,bad,needle", INERTIA_CASES)
def test_inertia_not_physical(model, bad, needle):
    m = load(model)
    m.resolve_params()                          # the defaults are valid
    with pytest.raises(DomainError) as e:
        m.linearize(params=bad)
    msg = str(e.value)
    assert needle in msg
    for k in bad:                               # the offending parameter is named
        assert k in msg


def test_every_model_with_inertias_is_covered():
    """Each catalogue model declaring a kg*m^2 parameter appears in INERTIA_CASES."""
    covered = {c[0] for c in INERTIA_CASES}
    for name in generator.model_names():
        m = load(name)
        if any(p.unit == "kg*m^2" for p in m.params + m.structurals):
            assert name in covered, f"add a broken-inertia case for model {name} to INERTIA_CASES"


def test_positive_definite_but_not_physical_inertia_is_rejected():
    """hub_J12 = 800 with diagonal (900, 800, 1000): J is positive definite
    (numpy eigenvalues > 0) but no mass distribution has it, since
    P = tr(J)/2 E - J = int r r^T dm has a negative eigenvalue; the diagonal
    triangle inequalities alone (450, 550, 350 >= 0) would accept it."""
    J = np.array([[900.0, 800.0, 0.0], [800.0, 800.0, 0.0], [0.0, 0.0, 1000.0]])
    assert np.all(np.linalg.eigvalsh(J) > 0)
    P = 0.5 * np.trace(J) * np.eye(3) - J
    assert np.all(np.diag(P) >= 0) and np.min(np.linalg.eigvalsh(P)) < 0
    with pytest.raises(DomainError, match="second moments"):
        load("hub_spinning_body").resolve_params({"hub_J12": 800.0})


def test_seltzer_inertia_reference():
    """seltzer1973: the total inertias must satisfy the triangle inequality
    (numpy: P = tr(J)/2 E - J >= 0 for J = diag(I1, I2, I3)), accepted at the
    boundary I3 = I1 + I2 and rejected just past it; and the core, total minus
    the tip point inertias (model docstring: J11 = I1 - 2 m0 (Gamma2^2 +
    Gamma3^2)), must be positive definite."""
    def p_min(I1, I2, I3):
        J = np.diag([I1, I2, I3])
        return np.min(np.linalg.eigvalsh(0.5 * np.trace(J) * np.eye(3) - J))
    m = load("seltzer1973")
    assert p_min(2.0e6, 2.4e6, 4.4e6) >= 0 and p_min(2.0e6, 2.4e6, 4.4e6 + 1.0) < 0
    m.resolve_params({"I3": 4.4e6})
    with pytest.raises(DomainError, match="I1 \\+ I2 >= I3"):
        m.resolve_params({"I3": 4.4e6 + 1.0})
    J11 = 2.0e6 - 2 * 1000.0 * (20.0 ** 2 + 2.0 ** 2)          # 1.192e6 at the defaults
    m.resolve_params({"I1": 2.0e6 - J11 + 1.0, "I3": 3.0e6})   # core J11 = 1 kg m^2 > 0
    with pytest.raises(DomainError, match="core inertia J11"):
        m.resolve_params({"I1": 2.0e6 - J11 - 1.0, "I3": 3.0e6})


# ----- numbers of modes -----------------------------------------------------------------

@pytest.mark.parametrize("model,opts,needle", [
    ("spinning_beam", {"modes": 0}, "option 'modes' of spinning_beam must be >= 1, got 0"),
    ("spinning_beam", {"modes": -2}, "option 'modes' of spinning_beam must be >= 1, got -2"),
    ("cantilever_plate", {"modes_width": 0}, "option 'modes_width' of cantilever_plate must be >= 1"),
    ("cantilever_plate", {"modes_length": -1}, "option 'modes_length' of cantilever_plate must be >= 1"),
    ("hybrid_beam", {"modes": -1}, "option 'modes' of hybrid_beam must be >= 0"),
    ("hybrid_beam", {"modes": 11}, "option 'modes' of hybrid_beam must be <= ritz_functions - 2 = 10"),
    ("hub_hinged_panels", {"panels": 0}, "option 'panels' of hub_hinged_panels must be >= 1"),
])
def test_bad_number_of_modes(model, opts, needle):
    with pytest.raises(DomainError) as e:
        catalogue.load(model, **opts)
    assert needle in str(e.value)


def test_zero_modes_is_the_documented_rigid_limit_of_hybrid_beam():
    """hybrid_beam with modes=0 is the rigid frame angle alone: a free
    rotation, so the only eigenvalues are the double zero."""
    lin = load("hybrid_beam", modes=0).linearize()
    assert lin.states == ["frame_alpha", "frame_alpha_dot"]
    assert np.max(np.abs(lin.eigenvalues)) == 0.0


@pytest.mark.parametrize("modes", [-1, 2.0])
def test_component_refuses_bad_mode_counts(modes):
    m = Model("bad_modes", "")
    with pytest.raises(DomainError, match="beam 'boom': modes must be an integer >="):
        add_beam(m, Frame.fixed(), "boom", L=1.0, section=Section(1.0, 1.0, 1.0), modes=modes)
    for bad in (modes, 0):
        with pytest.raises(DomainError, match="plate 'panel': modes_width must be an integer >= 1"):
            add_plate(m, Frame.fixed(), "panel", a=1.0, b=1.0, rho_h=1.0, D=1.0, nu=0.3,
                      modes_length=2, modes_width=bad)


# ----- rotation sequences -----------------------------------------------------------------

@pytest.mark.parametrize("seq", ["322", "124", "3-2-1", "xyz", "3210"])
def test_unsupported_rotation_sequence(seq):
    m = Model("bad_sequence", "")
    with pytest.raises(DomainError) as e:
        m.attitude("body", seq)
    assert f"unsupported rotation sequence {seq!r}" in str(e.value) and "321" in str(e.value)
    with pytest.raises(DomainError, match="unsupported rotation sequence"):
        kinematics.dcm_from_euler(seq, ca.SX.sym("th", 3))


def test_all_twelve_sequences_are_accepted():
    """Positive control: the 12 proper Euler and Tait-Bryan sequences build
    and give orthonormal DCMs (C C^T = E to 1e-15 at a random angle)."""
    th = np.array([0.3, -0.7, 1.1])
    for seq in kinematics.SEQUENCES:
        C = np.array(ca.DM(kinematics.dcm_from_euler(seq, ca.DM(th))))
        assert np.max(np.abs(C @ C.T - np.eye(3))) < 1e-15
        Model("ok", "").attitude("body", seq)


# ----- operating points -----------------------------------------------------------------

def test_operating_point_residual_matches_closed_form():
    """Double pendulum declared at rest with theta1 = 0.3, theta2 = 0: the
    reported residual is the actual angular acceleration, from the closed-form
    equations M(th) th'' = -dV/dth (absolute angles), to the 3 digits printed."""
    m = generator.load("double_pendulum")
    m.set_operating_point({"link1_angle": 0.3}, kind="equilibrium")
    with pytest.raises(OperatingPointError) as e:
        m.linearize()
    msg = str(e.value)
    m1, m2, l1, l2, g, th1 = 1.0, 0.5, 1.0, 0.7, 9.81, 0.3
    M = np.array([[(m1 + m2) * l1 ** 2, m2 * l1 * l2 * np.cos(th1)], [m2 * l1 * l2 * np.cos(th1), m2 * l2 ** 2]])
    acc = np.linalg.solve(M, -np.array([(m1 + m2) * g * l1 * np.sin(th1), 0.0]))
    for name, ref in zip(("link1_angle_dot", "link2_angle_dot"), acc):
        got = float(re.search(rf"d\({name}\)/dt = (\S+?)[,\s]", msg).group(1))
        assert got == pytest.approx(ref, rel=5e-3)


def test_operating_point_not_steady_for_these_parameters():
    """A statically unbalanced rotor (centre of mass 0.1 m off its axis) makes
    the declared dual spin of hub_spinning_body not a steady motion."""
    with pytest.raises(OperatingPointError, match=r"not an equilibrium or steady motion: residual d\(hub_w"):
        load("hub_spinning_body").linearize(params={"rotor_rc1": 0.1})


def _bead(extra=None):
    """A unit mass in a plane on springs, held on the x axis by a constraint."""
    m = Model("bead", "point mass on springs, constrained to the x axis")
    x, xd = m.coordinate("bead", "x", "m")
    y, yd = m.coordinate("bead", "y", "m")
    m.add_kinetic_energy(0.5 * (xd ** 2 + yd ** 2))
    m.add_potential_energy(0.5 * (x ** 2 + y ** 2))
    m.add_holonomic_constraint("on_axis", y)
    if extra == "redundant":
        m.add_holonomic_constraint("on_axis_twice", 2 * y)
    elif extra == "inconsistent":
        m.add_holonomic_constraint("shifted_axis", y - 1.0)
    return m


def test_operating_point_off_the_constraints():
    m = _bead()
    m.set_operating_point({"bead_y": 0.5}, kind="equilibrium")
    with pytest.raises(OperatingPointError, match="violates constraint 'on_axis': residual 0.5"):
        m.linearize()


# ----- mass matrix ----------------------------------------------------------------------

def test_singular_mass_matrix_names_the_speed():
    """A coordinate without kinetic energy: the LDL^T pivot of its speed is 0."""
    m = Model("massless", "")
    x, xd = m.coordinate("cart", "x", "m")
    y, yd = m.coordinate("slider", "y", "m")
    m.add_kinetic_energy(0.5 * xd ** 2)
    m.add_potential_energy(0.5 * (x ** 2 + y ** 2))
    with pytest.raises(SingularMassMatrixError, match="at speed 'slider_y_dot'"):
        m.linearize()


def test_cli_singular_mass_matrix_of_a_model_file(tmp_path):
    """The same massless coordinate from a user's model file on the command
    line: exit 2, one line naming the speed whose pivot fails."""
    f = tmp_path / "massless.py"
    f.write_text(
        "from generator import Model\n\n\n"
        "def build():\n"
        "    m = Model('massless', 'a slider without mass')\n"
        "    x, xd = m.coordinate('cart', 'x', 'm')\n"
        "    y, yd = m.coordinate('slider', 'y', 'm')\n"
        "    m.add_kinetic_energy(0.5 * xd ** 2)\n"
        "    m.add_potential_energy(0.5 * (x ** 2 + y ** 2))\n"
        "    return m\n")
    assert_one_line(*cli("linearize", str(f)), "singular", "slider_y_dot")


# ----- gimbal lock ----------------------------------------------------------------------

def test_gimbal_lock_is_an_error_naming_the_part_and_sequence():
    """321 angles driven through th2 = 90 deg (w2 = 0.1 rad/s from 1.5 rad):
    SimulationError; the same motion with a quaternion integrates fine and
    keeps |q| = 1 to 1e-9 (positive control)."""
    with pytest.raises(SimulationError) as e:
        load("rigid_body").simulate(4.0, 0.001, x0=[0, 1.5, 0, 0, 0.1, 0])
    assert "attitude of 'body' (321 Euler angles) reached gimbal lock" in str(e.value)
    assert "quaternion" in str(e.value)
    c, s = math.cos(0.75), math.sin(0.75)            # the same initial attitude: rotation 1.5 about axis 2
    tr = load("rigid_body", attitude="quaternion").simulate(4.0, 0.01, x0=[c, 0, s, 0, 0, 0.1, 0])
    assert np.max(np.abs(np.sum(tr.x[:, :4] ** 2, axis=1) - 1)) < 1e-9


def test_gimbal_lock_approach_warns():
    """Held at th2 = 1.565 rad (|cos th2| = 5.8e-3, between the error
    threshold 1e-4 and the warning threshold 1e-2): a RuntimeWarning."""
    with pytest.warns(RuntimeWarning, match="of gimbal lock of sequence 321"):
        load("rigid_body").simulate(1.0, 0.5, x0=[0, 1.565, 0, 0, 0, 0])


# ----- constraints ----------------------------------------------------------------------

@pytest.mark.parametrize("kind,culprit", [("redundant", "on_axis_twice"), ("inconsistent", "shifted_axis")])
def test_redundant_or_inconsistent_constraints_named(kind, culprit):
    """Both give dependent rows of A (singular A M^-1 A^T): linearize names the
    dependent constraint; simulate stops before integrating (the redundant
    pair at the KKT pivots, the inconsistent pair because no state satisfies
    y = 0 and y = 1)."""
    with pytest.raises(ConstraintError) as e:
        _bead(kind).linearize()
    assert culprit in str(e.value) and "redundant or inconsistent" in str(e.value)
    with pytest.raises(ConstraintError) as e:
        _bead(kind).simulate(1.0, 0.5)
    assert culprit in str(e.value) or "on_axis" in str(e.value)
    assert isinstance(e.value, SingularMassMatrixError)        # a subclass: old callers still catch it


def test_consistent_constraints_pass():
    """Positive control: one constraint, the bead oscillates on the axis with
    omega = 1 (k = m = 1): eigenvalues +-i on the tangent space."""
    lin = _bead().linearize()
    assert np.min(np.abs(lin.eigenvalues - 1j)) < 1e-12


# ----- output directories -----------------------------------------------------------------

def test_output_directory_not_writable(tmp_path):
    """A path under a regular file, and one under /proc (not writable even as
    root): OutputError naming the path; nothing is left behind."""
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    with pytest.raises(fileio.OutputError) as e:
        export.generate([("rigid_body", {}, None)], str(blocker / "out"))
    assert str(blocker) in str(e.value) and "cannot create output directory" in str(e.value)
    with pytest.raises(fileio.OutputError, match="/proc/flexgen_out"):
        fileio.write_text("/proc/flexgen_out/x.csv", "t\n")
    assert os.listdir(tmp_path) == ["a_file"]
    if os.geteuid() != 0:            # a read-only directory stops only unprivileged users
        ro = tmp_path / "ro"
        ro.mkdir(mode=0o555)
        with pytest.raises(fileio.OutputError, match="not writable"):
            export.generate([("rigid_body", {}, None)], str(ro))


# ----- compiler missing -------------------------------------------------------------------

def _no_compiler_env(tmp_path):
    """PATH with only a link to this Python, CC unset: no cc, gcc or clang."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    os.symlink(sys.executable, bin_dir / "python")
    env = {k: v for k, v in os.environ.items() if k not in ("CC", "PATH")}
    env["PATH"] = str(bin_dir)
    return env


def test_compiler_missing(tmp_path, monkeypatch):
    """generate needs no compiler (the C is written); compiling says what is
    missing (the compilers tried, how to fix it) and that the C was written."""
    env = _no_compiler_env(tmp_path)
    status, err = cli("generate", "rigid_body", "-o", str(tmp_path / "out"), env=env)
    assert status == 0, err
    d = tmp_path / "out" / "rigid_body"
    assert (d / "rigid_body.c").stat().st_size > 0 and (d / "rigid_body_casadi.c").stat().st_size > 0
    monkeypatch.setenv("PATH", env["PATH"])
    monkeypatch.delenv("CC", raising=False)
    from generator import codegen
    with pytest.raises(CompilerNotFoundError) as e:
        codegen.load(str(d), build_dir=str(tmp_path / "build"))
    assert "no C compiler found (tried cc, gcc, clang)" in str(e.value)
    assert "set CC" in str(e.value) and "C sources were written" in str(e.value)
    monkeypatch.setenv("CC", "no-such-cc --flag")
    with pytest.raises(CompilerNotFoundError, match="tried no-such-cc"):
        codegen.load(str(d), build_dir=str(tmp_path / "build"))
    assert not (tmp_path / "build").exists() or not os.listdir(tmp_path / "build")


def test_compiler_missing_cli_fmu_still_writes_sources(tmp_path):
    env = _no_compiler_env(tmp_path)
    out = tmp_path / "g.fmu"
    status, err = cli("fmu", "gyrostat", "-o", str(out), env=env)
    assert_one_line(status, err, "no C compiler found", "source-only FMU")
    import zipfile
    names = zipfile.ZipFile(out).namelist()
    assert "sources/gyrostat.c" in names


# ----- the CLI: one line, exit status 2, for each kind ------------------------------------

@pytest.mark.parametrize("args,needles", [
    (("linearize", "seltzer1937"), ("did you mean 'seltzer1973'",)),
    (("linearize", "spinning_beam", "--option", "mode=2"), ("did you mean 'modes'",)),
    (("linearize", "spinning_beam", "--option", "modes=two"), ("'modes'", "integer")),
    (("linearize", "spinning_beam", "--option", "modes=0"), ("'modes'", ">= 1")),
    (("linearize", "spinning_beam", "--set", "L"), ("--set 'L' must be NAME=VALUE",)),
    (("linearize", "seltzer1973", "--set", "m0=0"), ("'m0'", "> 0")),
    (("linearize", "gyrostat", "--set", "Is=500"), ("triangle inequality", "Is=500")),
    (("linearize", "rigid_body", "--option", "attitude=3-2-1"), ("'3-2-1'", "321")),
    (("linearize", "hub_spinning_body", "--set", "rotor_rc1=0.1"), ("residual", "hub_w")),
    (("simulate", "rigid_body", "--init", "body_th2=1.5", "--init", "body_w2=0.1", "--init", "body_w3=0",
      "--t-end", "4", "--dt", "0.001"), ("gimbal lock", "'body'")),
    (("simulate", "rigid_body", "--t-end", "1", "--dt", "0.5", "--csv", "-o", "/proc/flexgen/x.csv"),
     ("/proc/flexgen",)),
    (("generate", "rigid_body", "-o", "/proc/flexgen"), ("/proc/flexgen",)),
])
def test_cli_one_line_exit_2(args, needles):
    assert_one_line(*cli(*args), *needles)


def test_every_error_is_a_flexgen_error():
    """The CLI catches FlexgenError: every exception type used above is one."""
    for t in (CompilerNotFoundError, ConstraintError, DomainError, OperatingPointError, SimulationError,
              SingularMassMatrixError, UnknownNameError, ValueTypeError, fileio.OutputError):
        assert issubclass(t, FlexgenError)
