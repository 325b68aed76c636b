"""FMI 2.0 and 3.0 FMUs of issue 17: directional (and FMI 3 adjoint)
derivatives equal ``linearize``'s A and B, ModelStructure dependencies cover
the Jacobian's non-zeros, BaseUnits, a standard ``time`` variable, only FMI
symbols exported, start values that follow the parameters, and FMI 3
simulated by FMPy (Model Exchange and Co-Simulation) like the Python
integrator."""
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile

import casadi as ca
import numpy as np
import pytest

import generator
from generator.codegen import fmu

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Model  # noqa: E402
from fmpy.fmi3 import FMU3Model  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
#: double_pendulum: an input and outputs; seltzer1973: the issue's model
#: (parameter conditions, a preload that depends on Omega)
MODELS = ["double_pendulum", "seltzer1973"]
_BUILT = {}
#: The FMU's C and linearize's CasADi evaluate the same implicit Jacobian
#: (with and without common-subexpression merging): 1e-12 relative.
TOL = 1e-12
#: FMU against the Python integrator (as tests/codegen/test_fmu.py): CVODE at
#: 1e-10 against CVODES at 1e-11, RK4 at cs_max_step.
SIM_TOL = 1e-7


def _fmu(tmp_path_factory, name, version):
    key = (name, version)
    if key not in _BUILT:
        d = tmp_path_factory.mktemp(f"fmu{version}")
        path = str(d / f"{name}.fmu")
        fmu.build_fmu(generator.load(name), path, extra=("-Werror",), fmi_version=version)
        _BUILT[key] = path
    return _BUILT[key]


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    return lambda name, version: _fmu(tmp_path_factory, name, version)


class Instance:
    """An FMPy Model Exchange instance of a flexgen FMU, by variable name."""

    def __init__(self, path, version):
        self.md = read_model_description(path)
        self.version = version
        cls = FMU2Model if version == 2 else FMU3Model
        self.f = cls(guid=self.md.guid, unzipDirectory=extract(path),
                     modelIdentifier=self.md.modelExchange.modelIdentifier, instanceName="t")
        self.f.instantiate()
        if version == 2:
            self.f.setupExperiment(startTime=0.0)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}

    def set(self, values):
        refs = [self.vr[k] for k in values]
        (self.f.setReal if self.version == 2 else self.f.setFloat64)(refs, list(values.values()))

    def get(self, names):
        refs = [self.vr[n] for n in names]
        return np.array((self.f.getReal if self.version == 2 else self.f.getFloat64)(refs))

    def enter_init(self):
        self.f.enterInitializationMode()

    def exit_init(self):
        self.f.exitInitializationMode()

    def initialize(self, values=None):
        self.set(values or {})
        self.enter_init()
        self.exit_init()

    def directional(self, unknowns, known, seed=1.0):
        u = [self.vr[n] for n in unknowns]
        return np.array(self.f.getDirectionalDerivative(u, [self.vr[known]], [seed]))

    def jacobian(self, unknowns, knowns):
        return np.column_stack([self.directional(unknowns, k) for k in knowns])

    def adjoint(self, unknowns, knowns):
        u, k = [self.vr[n] for n in unknowns], [self.vr[n] for n in knowns]
        rows = [self.f.getAdjointDerivative(u, k, list(e), nSensitivity=len(k))
                for e in np.eye(len(u))]
        return np.array(rows)

    def close(self):
        self.f.terminate()
        self.f.freeInstance()


def _rel(a, b):
    return float(np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b))))


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("name", MODELS)
def test_fmu_is_valid_with_base_units_and_time(fmus, name, version):
    """fmpy validates it; every SI unit has a BaseUnit; ``time`` is the
    standard independent variable (vr 0, continuous, unit s, no start, no
    initial); the binary exports FMI functions only."""
    path = fmus(name, version)
    assert validate_fmu(path) == []
    with zipfile.ZipFile(path) as zf:
        xml = ET.fromstring(zf.read("modelDescription.xml"))
        binary = [n for n in zf.namelist() if n.startswith("binaries/")]
        d = extract(path)
    assert xml.get("fmiVersion") == f"{version}.0"
    units = {u.get("name"): u.find("BaseUnit") for u in xml.iter("Unit")}
    assert units["s"].attrib == {"s": "1"}
    assert units["kg*m^2" if name == "seltzer1973" else "kg"].get("kg") == "1"
    if name == "seltzer1973":
        assert units["kg*m^2"].attrib == {"kg": "1", "m": "2"}
        assert units["N*m"].attrib == {"kg": "1", "m": "2", "s": "-2"}
    assert all(b is not None for b in units.values()), units
    if version == 2:
        tv = next(v for v in xml.iter("ScalarVariable") if v.get("name") == "time")
        real = tv.find("Real")
    else:
        tv = real = next(v for v in xml.iter("Float64") if v.get("name") == "time")
    assert (tv.get("valueReference"), tv.get("causality"), tv.get("variability")) == \
        ("0", "independent", "continuous")
    assert tv.get("initial") is None and real.get("start") is None and real.get("unit") == "s"
    assert len(binary) == 1
    out = subprocess.run(["nm", "-D", "--defined-only", os.path.join(d, binary[0])],
                         capture_output=True, text=True, check=True).stdout
    syms = [ln.split()[-1] for ln in out.splitlines() if ln.strip()]
    assert syms and all(s.startswith(f"fmi{version}") for s in syms), \
        [s for s in syms if not s.startswith(f"fmi{version}")]


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("name", MODELS)
def test_directional_derivatives_equal_linearize(fmus, name, version):
    """At the operating point, d der(x) / d(x, u) from
    GetDirectionalDerivative is linearize's (A, B); d y / d(x, u) that of
    the outputs Function; FMI 3's adjoint gives the rows (A^T seeds)."""
    m = generator.load(name)
    lin = m.linearize()
    fi = Instance(fmus(name, version), version)
    fi.initialize()
    S, U, Y = m.state_names, m.input_names, m.output_names
    D = [f"der({s})" for s in S]
    assert _rel(fi.get(S), lin.x0) <= TOL
    assert _rel(fi.jacobian(D, S), lin.A) <= TOL
    assert _rel(fi.jacobian(D, U), lin.B) <= TOL
    eq = m.equations()
    Jy = ca.Function("jy", [eq.x, eq.u, eq.p], [ca.jacobian(eq.y, ca.vertcat(eq.x, eq.u))])
    Cy = np.array(Jy(lin.x0, lin.u0, m.param_vector()), float)
    assert _rel(fi.jacobian(Y, S + U), Cy) <= TOL
    if version == 2:              # FMI 2.0: parameters are knowns in Initialization Mode only
        with pytest.raises(Exception):
            fi.directional(D, m.param_names[0])
    if version == 3:
        assert _rel(fi.adjoint(D, S), lin.A) <= TOL
        assert _rel(fi.adjoint(D + Y, S + U), np.vstack([np.hstack([lin.A, lin.B]), Cy])) <= TOL
        # FMI 3 lists parameters as knowns outside Initialization Mode too
        P = m.param_names
        Jp = np.array(m.functions()["jac"](0.0, lin.x0, lin.u0, m.param_vector())[2], float)
        assert _rel(fi.jacobian(D, P), Jp) <= TOL
        assert _rel(fi.adjoint(D, P), Jp) <= TOL
    fi.close()


@pytest.mark.parametrize("version", [2, 3])
def test_initialization_mode_derivatives_follow_the_start_rule(fmus, version):
    """In Initialization Mode the states are unknowns: d x / d p is the
    operating point's derivative (CasADi Jacobian of x0(p)); a state the
    importer set does not move; d der(x) / d p goes through x0(p)."""
    m = generator.load("seltzer1973")
    eq = m.equations()
    p = np.array(m.param_vector(), float)
    from generator.core.paramcheck import mass_test_function
    x0 = mass_test_function(eq)(p)[0]
    X0 = ca.Function("x0", [eq.p], [ca.jacobian(mass_test_function(eq)(eq.p)[0], eq.p)])
    J0 = np.array(X0(p), float)
    fi = Instance(fmus("seltzer1973", version), version)
    fi.set({"core_w1": 0.0})                         # set by the importer: kept, d/dp = 0
    fi.enter_init()
    S, P = m.state_names, m.param_names
    got = fi.jacobian(S, P)
    k1 = S.index("core_w1")
    ref = J0.copy()
    ref[k1, :] = 0.0
    assert _rel(got, ref) <= TOL and np.any(ref[S.index("core_w3")] != 0)
    # d der(x)/dp in Initialization Mode = J_x dx0/dp + J_p (set state excluded)
    Jx, _, Jp = (np.array(a, float) for a in m.functions()["jac"](0.0, np.array(x0).ravel(),
                                                                    [0, 0, 0], p)[:3])
    assert _rel(fi.jacobian([f"der({s})" for s in S], P), Jx @ ref + Jp) <= TOL
    with pytest.raises(Exception):
        fi.directional(["der(core_w3)"], "core_w3")   # a state is not a known here
    if version == 3:
        ad = fi.adjoint([f"der({s})" for s in S], P)
        assert _rel(ad, Jx @ ref + Jp) <= TOL
    fi.exit_init()
    fi.close()


@pytest.mark.parametrize("version", [2, 3])
def test_model_structure_dependencies_cover_the_jacobian(fmus, version):
    """Every non-zero of the numeric Jacobian at a random state is listed
    among the dependencies (FMI 3 includes the parameters), and time is
    listed only for explicitly time-dependent equations (none here)."""
    m = generator.load("double_pendulum")
    md = read_model_description(fmus("double_pendulum", version))
    name_of = {v.valueReference: v.name for v in md.modelVariables}
    deps = {u.variable.name: {d.name for d in u.dependencies} for u in md.derivatives}
    rng = np.random.default_rng(2)
    x, uu, p = rng.standard_normal(4), rng.standard_normal(1), np.array(m.param_vector(), float)
    A, B, Pj = (np.array(a, float) for a in m.functions()["jac"](0.0, x, uu, p)[:3])
    for i, s in enumerate(m.state_names):
        need = {m.state_names[j] for j in range(4) if A[i, j] != 0}
        need |= {m.input_names[j] for j in range(1) if B[i, j] != 0}
        if version == 3:
            need |= {m.param_names[j] for j in range(len(p)) if Pj[i, j] != 0}
        got = deps[f"der({s})"]
        assert need <= got and "time" not in got, (s, need - got)
        assert got <= set(m.state_names) | set(m.input_names) | (
            set(m.param_names) if version == 3 else set())
    assert name_of[0] == "time"


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("kind", ["ModelExchange", "CoSimulation"])
def test_start_values_follow_the_parameters(fmus, version, kind):
    """The issue's case: Omega = 0.6 set alone (FMU built for 0.4).  The
    states start at the steady spin for 0.6 with the preload of 0.6, so over
    10 s nothing moves (was: a 12 m tip swing); a state the importer sets is
    kept (an initial perturbation), as simulate's --init."""
    m = generator.load("seltzer1973")
    path = fmus("seltzer1973", version)
    S = m.state_names
    opts = dict(relative_tolerance=1e-10) if kind == "ModelExchange" else {}
    res = fmpy.simulate_fmu(path, fmi_type=kind, stop_time=10.0, output_interval=2.0,
                            start_values={"Omega": 0.6}, output=S, **opts)
    got = np.column_stack([res[n] for n in S])
    assert np.allclose(got[:, S.index("core_w3")], 0.6, rtol=0, atol=1e-9)
    tips = [k for k, n in enumerate(S) if n.startswith("tip")]
    assert np.max(np.abs(got[:, tips])) <= 1e-9
    res = fmpy.simulate_fmu(path, fmi_type=kind, stop_time=4.0, output_interval=1.0,
                            start_values={"Omega": 0.6, "core_w1": 0.01}, output=S, **opts)
    tr = m.simulate(4.0, 1.0, params={"Omega": 0.6}, init={"core_w1": 0.01})
    got = np.column_stack([res[n] for n in S])
    assert got[0, S.index("core_w1")] == 0.01
    assert np.max(np.abs(got - tr.x) / (1 + np.abs(tr.x))) <= SIM_TOL


@pytest.mark.parametrize("kind", ["ModelExchange", "CoSimulation"])
def test_fmi3_simulates_like_the_python_integrator(fmus, kind):
    m = generator.load("double_pendulum")
    from generator.analysis.simulate import initial_state
    eq = m.equations()
    x0, _ = initial_state(m, eq, np.array(m.param_vector(), float))
    x0[eq.q.numel():] += 0.1
    start = dict(zip(m.state_names, x0), l2=0.9)
    opts = dict(relative_tolerance=1e-10) if kind == "ModelExchange" else {}
    res = fmpy.simulate_fmu(fmus("double_pendulum", 3), fmi_type=kind, stop_time=3.0,
                            output_interval=0.5, start_values=start,
                            output=m.state_names + m.output_names, **opts)
    tr = m.simulate(3.0, 0.5, params={"l2": 0.9}, x0=x0)
    got = np.column_stack([res[n] for n in m.state_names])
    assert np.max(np.abs(got - tr.x) / (1 + np.abs(tr.x))) <= SIM_TOL
    assert np.max(np.abs(np.column_stack([res[n] for n in m.output_names]) - tr.y)) <= SIM_TOL


@pytest.mark.parametrize("version", [2, 3])
def test_parameters_are_rechecked_when_they_change(fmus, version):
    """A parameter made invalid after initialization fails the next
    evaluation with an error naming it (not a NaN trajectory)."""
    fi = Instance(fmus("double_pendulum", version), version)
    fi.initialize()
    fi.set({"m1": -1.0})
    with pytest.raises(Exception):
        fi.get(["der(link1_angle)" if "der(link1_angle)" in fi.vr else
                next(n for n in fi.vr if n.startswith("der("))])
    fi.close()


def test_cli_writes_fmi3_and_fmi2_stays_the_default(tmp_path):
    for extra, version in (([], "2.0"), (["--fmi", "3"], "3.0")):
        path = tmp_path / f"rb{version}.fmu"
        r = subprocess.run([sys.executable, "-m", "generator", "fmu", "rigid_body", *extra,
                            "-o", str(path)], cwd=ROOT, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        assert validate_fmu(str(path)) == []
        with zipfile.ZipFile(path) as zf:
            xml = ET.fromstring(zf.read("modelDescription.xml"))
            names = zf.namelist()
        assert xml.get("fmiVersion") == version
        if version == "3.0":
            assert "sources/buildDescription.xml" in names
            assert any(n.startswith("binaries/x86_64-linux/") for n in names) or \
                not sys.platform.startswith("linux")
    r = subprocess.run([sys.executable, "-m", "generator", "fmu", "rigid_body", "--fmi", "4",
                        "-o", str(tmp_path / "x.fmu")], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 2 and "--fmi" in r.stderr


@pytest.mark.parametrize("version", [2, 3])
def test_time_is_a_known_of_a_time_dependent_model(fmus, version):
    """rigid_libration (a Kepler orbit prescribed in time): the derivatives
    and outputs depend on t explicitly; ModelStructure lists time for them,
    and the directional derivative with respect to time equals a central
    difference in t of the Python rhs and outputs (h = 1e-4: truncation
    h^2 |d3f/dt3| / 6 and rounding ~1e-16 / h, both far below 1e-7 here); FMI 3's
    adjoint gives the same number."""
    m = generator.load("rigid_libration")
    path = fmus("rigid_libration", version)
    md = read_model_description(path)
    deps = {u.variable.name: {d.name for d in u.dependencies}
            for u in md.derivatives + md.outputs}
    assert md.modelVariables[0].name == "time_"      # the model has an output called time
    assert md.modelVariables[0].causality == "independent"
    assert any("time_" in d for d in deps.values())
    fi = Instance(path, version)
    fi.initialize()
    S, Y = m.state_names, m.output_names
    D = [f"der({s})" for s in S]
    x, p = fi.get(S), np.array(m.param_vector(), float)
    u = np.zeros(len(m.input_names))
    F = m.functions()
    h = 1e-4
    def at(k, t):
        return np.array(F[k].call([t, x, u, p])[0], float).ravel()
    ref = np.concatenate([(at(k, h) - at(k, -h)) / (2 * h) for k in ("rhs", "outputs")])
    got = fi.directional(D + Y, "time_")
    assert np.max(np.abs(got - ref)) <= 1e-7 * max(1.0, np.max(np.abs(ref)))
    for k, n in enumerate(D + Y):                     # a non-zero d/dt is listed
        assert got[k] == 0.0 or "time_" in deps[n], n
    assert "time_" not in deps["der(body_gamma)"]     # q' = v: no explicit t
    if version == 3:
        ad = fi.adjoint(D + Y, ["time_"])[:, 0]
        assert np.max(np.abs(ad - got)) <= 1e-13 * max(1.0, np.max(np.abs(got)))
    fi.close()
