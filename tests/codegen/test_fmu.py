"""FMI 2.0 FMUs: valid for FMPy's validator, simulate in FMPy (Model Exchange
and Co-Simulation) like the Python integrator, tunable parameters, errors."""
import os
import shutil
import subprocess
import sys
import zipfile
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import generator
from generator.codegen import fmu
from generator.codegen.build import c_headers, c_sources

fmpy = pytest.importorskip("fmpy")
from fmpy.validation import validate_fmu  # noqa: E402

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MODELS = ["rigid_body", "gyrostat", "double_pendulum"]
_FMUS = {}


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    """One FMU per model, built once with -Werror (fmu.c included)."""
    if not _FMUS:
        d = tmp_path_factory.mktemp("fmu")
        for name in MODELS:
            path = str(d / f"{name}.fmu")
            fmu.build_fmu(generator.load(name), path, extra=("-Werror",))
            _FMUS[name] = path
    return _FMUS


def _kick(m, kick=0.1):
    from generator.analysis.simulate import initial_state
    eq = m.equations()
    x0, _ = initial_state(m, eq, np.array(m.param_vector(), float))
    x0[eq.q.numel():] += kick
    return dict(zip(m.state_names, x0)), x0


@pytest.mark.parametrize("name", MODELS)
def test_fmu_is_valid(fmus, name):
    assert validate_fmu(fmus[name]) == []
    with zipfile.ZipFile(fmus[name]) as zf:
        names = zf.namelist()
        xml = ET.fromstring(zf.read("modelDescription.xml"))
    assert f"binaries/linux64/{name}.so" in names
    assert {f"sources/{n}" for n in c_sources(name) + c_headers(name)} | {
        "sources/fmu.c", "sources/fmi2_flexgen.h"} <= set(names)
    assert xml.find("ModelExchange") is not None and xml.find("CoSimulation") is not None
    m = generator.load(name)
    sv = {v.get("name"): v for v in xml.iter("ScalarVariable")}
    for p in m.params:
        v = sv[p.name]
        assert (v.get("causality"), v.get("variability")) == ("parameter", "tunable")
        assert v.find("Real").get("unit") == p.unit and float(v.find("Real").get("start")) == p.default
    for n in m.state_names + m.input_names + m.output_names:
        assert n in sv
    for s, _ in m.outputs:
        assert sv[s.name].get("causality") == "output"


#: FMPy's Model Exchange run uses CVODE at rtol 1e-10 against flexgen's CVODES
#: at 1e-11: both track the solution to ~1e-9 relative over 3 s, so 1e-7 *
#: (1 + |x|) is loose.  Co-Simulation uses the FMU's RK4 with steps of
#: cs_max_step = 1e-3: global error ~1e-10 here (see the demo test), same bound.
FMU_TOL = 1e-7


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("kind", ["ModelExchange", "CoSimulation"])
def test_fmu_matches_python_integrator(fmus, name, kind):
    m = generator.load(name)
    start, x0 = _kick(m)
    T, dt = 3.0, 0.5
    opts = dict(relative_tolerance=1e-10) if kind == "ModelExchange" else {}
    res = fmpy.simulate_fmu(fmus[name], fmi_type=kind, stop_time=T, output_interval=dt,
                            start_values=start, output=m.state_names, **opts)
    tr = m.simulate(T, dt, x0=x0)
    assert np.allclose(res["time"], tr.t)
    got = np.column_stack([res[n] for n in m.state_names])
    err = np.max(np.abs(got - tr.x) / (1 + np.abs(tr.x)))
    assert err <= FMU_TOL, err


def test_fmu_of_a_structured_vehicle_holds_its_staged_units(tmp_path):
    """A vehicle on the structured path (tests/structured_models.py's
    hub_beams, 43 states) calls its jac in stages, one of them in a unit of
    its own (jac_local): the FMU ships, lists and compiles every unit
    (-Werror, so the binary links), FMPy validates it, and its Model
    Exchange derivatives at a state equal CasADi's rhs to 1e-12 (the same
    graph: TOL of test_codegen's C against CasADi).  Its trajectories are not
    compared: the modes are stiff, and FMPy's CVode at its tolerances drifts
    by ~1e-6 from a tight reference."""
    import ctypes
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Model
    sys.path.insert(0, os.path.join(ROOT, "tests"))
    import structured_models as sm
    m = sm.hub_beams()
    path = str(tmp_path / "hb.fmu")
    fmu.build_fmu(m, path, variant="hb", extra=("-Werror",))
    assert validate_fmu(path) == []
    with zipfile.ZipFile(path) as zf:
        names = set(zf.namelist())
        xml = ET.fromstring(zf.read("modelDescription.xml"))
    listed = {f.get("name") for f in xml.iter("File")}
    units = {n[len("sources/"):] for n in names if n.startswith("sources/") and n.endswith(".c")}
    assert "hb_casadi_jac_local.c" in units and units == listed
    md = read_model_description(path)
    inst = FMU2Model(guid=md.guid, unzipDirectory=extract(path, unzipdir=str(tmp_path / "hb")),
                     modelIdentifier=md.modelExchange.modelIdentifier, instanceName="hb")
    inst.instantiate()
    inst.setupExperiment(startTime=0.0)
    inst.enterInitializationMode()
    inst.exitInitializationMode()
    inst.enterContinuousTimeMode()
    nx = md.numberOfContinuousStates
    x = 0.1 * np.random.default_rng(0).standard_normal(nx)
    inst.setTime(0.3)
    inst.setContinuousStates((ctypes.c_double * nx)(*x), nx)
    dx = (ctypes.c_double * nx)()
    inst.getDerivatives(dx, nx)
    inst.terminate()
    inst.freeInstance()
    ref = np.array(m.functions()["rhs"](0.3, x, np.zeros(m.u.numel()), np.array(m.param_vector(), float))[0]).ravel()
    assert np.max(np.abs(np.array(dx) - ref)) <= 1e-12 * np.max(np.abs(ref))


def test_fmu_parameters_are_tunable_and_outputs_computed(fmus):
    """Start values of parameters change the dynamics as in Python; the named
    outputs are the model's."""
    m = generator.load("double_pendulum")
    start, x0 = _kick(m)
    start.update({"l2": 0.9, "c": 0.05})
    res = fmpy.simulate_fmu(fmus["double_pendulum"], stop_time=2.0, output_interval=0.5,
                            start_values=start, relative_tolerance=1e-10,
                            output=m.state_names + m.output_names)
    tr = m.simulate(2.0, 0.5, params={"l2": 0.9, "c": 0.05}, x0=x0)
    got = np.column_stack([res[n] for n in m.state_names])
    assert np.max(np.abs(got - tr.x) / (1 + np.abs(tr.x))) <= FMU_TOL
    assert np.max(np.abs(np.column_stack([res[n] for n in m.output_names]) - tr.y)) <= FMU_TOL


def test_fmu_rejects_invalid_parameters(fmus):
    """A parameter outside its domain, or an inertia set violating the
    triangle inequality, makes initialization fail (fmi2Error), not a NaN run."""
    for bad in ({"I1": -80.0}, {"I3": 500.0}):
        with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
            fmpy.simulate_fmu(fmus["rigid_body"], stop_time=1.0, start_values=bad)


def test_fmu_cli_with_set(tmp_path):
    """``python -m generator fmu MODEL --set`` writes the parameter as the
    start value and the states at the operating point of that value."""
    path = tmp_path / "rb.fmu"
    r = subprocess.run([sys.executable, "-m", "generator", "fmu", "rigid_body", "--option",
                        "attitude=quaternion", "--set", "Omega=2.5", "-o", str(path)],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert validate_fmu(str(path)) == []
    with zipfile.ZipFile(path) as zf:
        xml = ET.fromstring(zf.read("modelDescription.xml"))
    sv = {v.get("name"): v.find("Real").get("start") for v in xml.iter("ScalarVariable")}
    assert xml.get("modelName") == "rigid_body_attitudequaternion"
    assert float(sv["Omega"]) == 2.5 and float(sv["body_w3"]) == 2.5 and float(sv["body_q0"]) == 1.0
    res = fmpy.simulate_fmu(str(path), stop_time=1.0, output_interval=0.5, output=["body_w3"])
    assert np.allclose(res["body_w3"], 2.5)


def test_fmu_is_deterministic(tmp_path):
    """The FMU's text members (XML, sources, GUID) do not depend on the run."""
    a, _ = fmu.fmu_files(generator.load("gyrostat"))
    b, _ = fmu.fmu_files(generator.load("gyrostat"))
    assert a == b
