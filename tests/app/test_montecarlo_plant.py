"""The compiled plant in the integrator (issue 19, part e): the variant's
``casadi.external`` library (issue 17's ``make casadi``), cached by key;
simulation with any CasADi Functions of the rhs/jac signature; compiled and
virtual-machine trajectories agree; no compiler means the virtual machine
with a one-line warning; breakpoints keep the virtual machine.

Libraries are built into the user cache (``~/.cache/flexgen/plants``, as in
use), so a second run of these tests compiles nothing."""
import os
import warnings

import casadi as ca
import numpy as np
import pytest

import generator
from generator.app import cli
from generator.app.montecarlo import plant as pl
from generator.core.errors import CompilerNotFoundError, UnsupportedModelError

#: The issue's agreement test: model, options, initial kick, method.
CASES = [
    ("gyrostat", {}, {"platform_w1": 0.01}, None),
    ("seltzer1973", {}, {"core_w1": 0.01}, None),
    ("spinning_beam", {}, {"beam_z1": 0.01}, None),
    ("modi_deploying", {}, {}, "bdf"),          # the nominal deployment (bends the beams by Coriolis)
]


def _agree(name, options, init, method):
    """||x_compiled - x_vm||_inf <= 1e-6 max(1, ||x_vm||_inf) at every sample over 100 s, rtol 1e-10."""
    m = generator.load(name, **options)
    names = m.state_names
    assert set(init) <= set(names)
    F = pl.compiled_plant(m)
    assert F is not None
    kw = dict(rtol=1e-10, atol=1e-12, method=method, init=init or None)
    vm = m.simulate(100.0, 1.0, **kw)
    cp = m.simulate(100.0, 1.0, plant=F, **kw)
    err = np.max(np.abs(cp.x - vm.x), axis=1)
    scale = np.maximum(1.0, np.max(np.abs(vm.x), axis=1))
    assert np.all(err <= 1e-6 * scale), (name, float(np.max(err / scale)))
    assert np.max(np.abs(cp.energy["E"] - vm.energy["E"])) <= 1e-6 * max(1.0, np.max(np.abs(vm.energy["E"])))
    return float(np.max(err / scale))


def test_gyrostat_compiled_agrees_with_the_virtual_machine():
    _agree(*CASES[0])


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES[1:3], ids=[c[0] for c in CASES[1:3]])
def test_flexible_models_compiled_agree_with_the_virtual_machine(case):
    _agree(*case)


@pytest.mark.slow
def test_modi_deploying_compiled_agrees_with_the_virtual_machine():
    """The 54-state deployment (its library takes minutes to compile once; then cached)."""
    _agree(*CASES[3])


def test_any_functions_with_the_rhs_and_jac_signature():
    """The function table's own SX Functions as the plant give the virtual
    machine's trajectory bit for bit (same operations); a Function of the wrong
    signature is refused naming it."""
    m = generator.load("gyrostat")
    F = m.functions()
    a = m.simulate(20.0, 1.0, init={"platform_w1": 0.01})
    b = m.simulate(20.0, 1.0, init={"platform_w1": 0.01}, plant={"rhs": F["rhs"], "jac": F["jac"]})
    assert np.array_equal(a.x, b.x)
    with pytest.raises(UnsupportedModelError, match="flexgen_energy"):
        m.simulate(1.0, 1.0, plant={"rhs": F["energy"], "jac": F["jac"]})


def test_library_cache_key_and_reuse(tmp_path, monkeypatch):
    """The library lands in $FLEXGEN_CACHE_DIR/plants/<sha256>/; a second call
    finds it (no compiler run); the key depends on the compiler command."""
    monkeypatch.setenv("FLEXGEN_CACHE_DIR", str(tmp_path))
    m = generator.load("rigid_body")
    path, key = pl.library(m)
    assert path == str(tmp_path / "plants" / key / "librigid_body_casadi.so") and len(key) == 64
    mtime = os.path.getmtime(path)
    assert pl.library(m) == (path, key) and os.path.getmtime(path) == mtime
    assert pl.cache_key(m, ["gcc"]) != pl.cache_key(m, ["clang"])
    assert not [n for n in os.listdir(tmp_path / "plants") if n.startswith(".")]   # no temporary left
    f = ca.external("rigid_body_external_rhs", path)
    xdot, status = f(0.0, [0, 0, 0, 0.01, 0, 1.0], [0, 0, 0], [80, 100, 120, 1.0])
    assert float(status) == 0.0
    # Euler: I1 w1' = (I2 - I3) w2 w3 = 0, I2 w2' = (I3 - I1) w3 w1 = 40 * 0.01
    assert float(xdot[4]) == pytest.approx(40 * 0.01 / 100, rel=1e-14)
    # a worker of the same platform gets the bytes and stores them in its own cache
    info = {"kind": "compiled", "platform": pl.platform_tag(),
            "libraries": {"nominal": {"key": key, "name": os.path.basename(path), "data": open(path, "rb").read()}}}
    monkeypatch.setenv("FLEXGEN_CACHE_DIR", str(tmp_path / "worker"))
    F = pl.plant_factory(info)(m, ())
    assert os.path.isfile(tmp_path / "worker" / "plants" / key / "librigid_body_casadi.so")
    assert float(F["rhs"](0.0, [0, 0, 0, 0.01, 0, 1.0], [0, 0, 0], [80, 100, 120, 1.0])[0][4]) == float(xdot[4])


def test_no_compiler_falls_back_to_the_virtual_machine(tmp_path, monkeypatch, capsys):
    """Without a compiler on PATH (and no CC): `simulate --compiled` prints one
    warning line and integrates on the virtual machine (same numbers); a
    campaign's plant description is None (virtual machine)."""
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setenv("FLEXGEN_CACHE_DIR", str(tmp_path / "cache"))
    args = ["simulate", "gyrostat", "--t-end", "2", "--dt", "1", "--csv"]
    assert cli.main(args + ["--compiled"]) == 0
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: no compiled plant") and "virtual machine" in lines[0]
    assert cli.main(args) == 0
    assert capsys.readouterr().out == out
    from generator.app.montecarlo import spec as sp
    s = sp.parse('model = "gyrostat"\nruns = 2\nt_end = 1.0\ndt = 1.0\n')
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        assert pl.campaign_plant(s) is None
    assert len(w) == 1 and "virtual machine" in str(w[0].message)
    with pytest.raises(CompilerNotFoundError):
        pl.library(generator.load("gyrostat"))


def test_breakpoints_keep_the_virtual_machine():
    """A constant-rate deployment stops impulsively at t_deploy (a breakpoint
    with a momentum jump): the compiled plant is refused by simulate and the
    campaign stays on the virtual machine, with a warning."""
    m = generator.load("modi_deploying", n_beams=1, beam_modes=1, profile="constant_rate")
    assert m.breakpoints
    F = m.functions()
    with pytest.raises(UnsupportedModelError, match="breakpoints"):
        m.simulate(1.0, 1.0, plant={"rhs": F["rhs"], "jac": F["jac"]})
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        assert pl.compiled_plant(m) is None
    assert "breakpoints" in str(w[0].message)


def test_simulate_compiled_from_the_cli(capsys):
    """`simulate --compiled` integrates the compiled plant: the CSV equals the
    virtual machine's to integration accuracy (1e-7 of the largest state)."""
    args = ["simulate", "gyrostat", "--init", "platform_w1=0.01", "--t-end", "20", "--dt", "1", "--csv"]
    assert cli.main(args + ["--compiled"]) == 0
    out_c, err = capsys.readouterr()
    assert "warning" not in err
    assert cli.main(args) == 0
    out_v = capsys.readouterr().out

    def rows(text):
        return np.array([[float(v) for v in ln.split(",")] for ln in text.strip().splitlines()[1:]])
    c, v = rows(out_c), rows(out_v)
    assert c.shape == v.shape == (21, 10)
    assert np.max(np.abs(c - v)) <= 1e-7 * np.max(np.abs(v))
