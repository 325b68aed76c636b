"""Campaign ``[inputs]`` that vary (issue 19): an input file, a controller
``package.module:function`` (continuous or sampled), checked before
anything runs, and part of the spec hash that ``--resume`` compares.

The references are closed forms of the gyrostat about its axis of symmetry
(the derivation of tests/analysis/test_inputs.py, docs/inputs.md): with
w1 = w2 = 0 (the operating point; they stay 0) the Lagrangian is
T = 1/2 I3 w3^2 + 1/2 Is (w3 + sigma_dot)^2, the motor torque tau does work
on sigma, and Lagrange's equations

    d/dt [(I3 + Is) w3 + Is sigma_dot] = 0,     d/dt [Is (w3 + sigma_dot)] = tau

give, eliminating w3_dot = -Is sigma_ddot / (I3 + Is),

    sigma_ddot = a tau,   a = (I3 + Is) / (I3 Is),   w3_dot = -tau / I3.

So sigma_dot(T) = Omega_r + a * integral_0^T tau and w3(T) = Omega_p -
integral_0^T tau / I3 at each run's own sampled I3, Is, Omega_r.  With
tau = -k (sigma_dot - ref) held every Ts the error e = sigma_dot - ref obeys
e' = -a k e_n on [n Ts, (n+1) Ts), so exactly e_{n+1} = e_n (1 - a k Ts);
continuous, e(t) = e_0 exp(-a k t).

Tolerances: 1e-9 rad/s for the table and the sampled loop (piecewise exact
inputs, rtol 1e-11; measured at most 5e-12 for the linear ramp, 4e-15 zoh,
1e-14 for the sampled loop), 1e-8 rad/s for the continuous loops (the
exponential through the integrator's error control; measured 5e-11).
"""
import hashlib
import math

import numpy as np
import pytest

import generator
from generator.app import cli
from generator.app.montecarlo import results
from generator.app.montecarlo import spec as sp
from generator.app.montecarlo.api import rerun
from generator.app.montecarlo.evaluate import Context

BASE = """\
model = "gyrostat"
runs = {runs}
seed = 5
t_end = 10.0
dt = 0.5
[parameters]
I3 = {{ dist = "uniform", low = 35.0, high = 45.0 }}
Is = {{ dist = "uniform", low = 55.0, high = 65.0 }}
Omega_r = {{ dist = "uniform", low = 8.0, high = 12.0 }}
[metrics]
rate = "final(rotor_angle_dot)"
w3 = "final(platform_w3)"
[inputs]
"""
OMEGA_P = 0.1           # the gyrostat's nominal platform spin (not dispersed)
RAMP = "t,T_motor\n1,0\n5,2\n"          # tau = 0.5 (t - 1) from 1 to 5 s, then 2 N m held
K, REF, TS = 5.0, 9.0, 0.5

LOOP = f"""\
K, REF = {K!r}, {REF!r}
RATE = 7                      # rotor_angle_dot in the gyrostat's state order


def loop(t, x):
    return [-K * (x[RATE] - REF)]


def gain_from_params(t, x, params):
    return [-K * params["Is"] / 60.0 * (x[RATE] - REF)]
"""


def _spec(tmp_path, inputs, runs=6, files=None):
    for name, text in (files or {}).items():
        (tmp_path / name).write_text(text)
    f = tmp_path / "campaign.toml"
    f.write_text(BASE.format(runs=runs) + inputs + "\n")
    return f


def _a(df):
    return (df["param.I3"] + df["param.Is"]) / (df["param.I3"] * df["param.Is"])


def _without_wall(df):
    return df.drop(columns=["wall_s"]).reset_index(drop=True)


@pytest.mark.parametrize("hold, integral", [("linear", 0.5 * 4.0 ** 2 / 2 + 2.0 * 5.0), ("zoh", 2.0 * 5.0)])
def test_input_file_ramp_matches_the_closed_form_at_each_runs_inertias(tmp_path, hold, integral):
    """The ramp file on the compiled plant: tau = 0.5 (t - 1) on [1, 5] then
    2 N m (linear: integral_0^10 tau = 0.5 * 4^2 / 2 + 2 * 5 = 14 N m s), or
    held row by row (zoh: 0 until 5 s, then 2: 10 N m s).  Each run's final
    rotor rate is Omega_r + a * integral, its platform rate Omega_p -
    integral / I3, at its own sampled I3, Is, Omega_r, to 1e-9 rad/s.  The
    metadata holds the file's path, sha256 and hold."""
    f = _spec(tmp_path, f'file = "ramp.csv"\nhold = "{hold}"', files={"ramp.csv": RAMP})
    out = tmp_path / "r.parquet"
    df = generator.montecarlo(str(f), workers=1, output=str(out))
    assert (df["status"] == "ok").all(), df["reason"].tolist()
    np.testing.assert_allclose(df["metric.rate"], df["param.Omega_r"] + _a(df) * integral, rtol=0, atol=1e-9)
    np.testing.assert_allclose(df["metric.w3"], OMEGA_P - integral / df["param.I3"], rtol=0, atol=1e-9)
    meta = results.read(str(out))[1]
    assert meta["input_file"] == {"path": str(tmp_path / "ramp.csv"), "hold": hold,
                                  "sha256": hashlib.sha256(RAMP.encode()).hexdigest()}
    assert meta["controller"] is None and meta["plant"] == "compiled"


def test_sampled_rate_controller_is_the_discrete_closed_form_on_one_and_two_workers(tmp_path):
    """tau = -k (sigma_dot - ref) sampled every Ts = 0.5 s (k = 5 N m s,
    ref = 9 rad/s), the controller a module beside the spec: the final error
    after N = 20 periods is e_0 (1 - a k Ts)^N, e_0 = Omega_r - ref, at each
    run's sampled values, to 1e-9 rad/s.  One worker and two workers give
    the same table bit for bit (wall time aside); the metadata names the
    controller, its period and its source's sha256."""
    f = _spec(tmp_path, f'controller = "mc_rate_loop:loop"\ncontrol_period = {TS!r}', files={"mc_rate_loop.py": LOOP})
    one = generator.montecarlo(str(f), workers=1, output=str(tmp_path / "one.parquet"), compiled=False)
    two = generator.montecarlo(str(f), workers=2, output=str(tmp_path / "two.parquet"), compiled=False,
                               batch=1)
    assert (one["status"] == "ok").all(), one["reason"].tolist()
    e0 = one["param.Omega_r"] - REF
    np.testing.assert_allclose(one["metric.rate"] - REF, e0 * (1 - _a(one) * K * TS) ** 20, rtol=0, atol=1e-9)
    a, b = _without_wall(one), _without_wall(two)
    assert list(a.columns) == list(b.columns)
    for c in a.columns:
        if a[c].dtype.kind == "f":
            assert a[c].to_numpy().tobytes() == b[c].to_numpy().tobytes(), c
        else:
            assert a[c].tolist() == b[c].tolist(), c
    meta = results.read(str(tmp_path / "two.parquet"))[1]
    assert meta["controller"] == {"ref": "mc_rate_loop:loop", "control_period": TS,
                                  "source_sha256": hashlib.sha256(LOOP.encode()).hexdigest()}
    assert meta["input_file"] is None


def _runs_in_process(spec, n=3):
    """Rows of the first ``n`` runs, evaluated in this process (no cluster)."""
    ctx = Context(spec)
    x = spec.samples(range(n))
    return [ctx.run(r, {k: float(v[r]) for k, v in x.items()})[0] for r in range(n)]


def test_continuous_controller_with_params_and_a_casadi_function(tmp_path):
    """The two other controller forms, continuous (no control_period):
    ``f(t, x, params)`` gets the run's parameters (here k = 5 Is / 60, so
    a k = 5 (I3 + Is) / (60 I3)), and a casadi.Function (t, x, p) -> u
    (k = 5).  e(10) = e_0 exp(-a k 10) at each run's values, to 1e-8 rad/s."""
    fn = ('import casadi as ca\nt, x, p = ca.SX.sym("t"), ca.SX.sym("x", 8), ca.SX.sym("p", 6)\n'
          f'F = ca.Function("loop", [t, x, p], [-{K!r} * (x[7] - {REF!r})])\n')
    for ref, gain in (("mc_param_loop:gain_from_params", lambda I3, Is: K * Is / 60.0),
                      ("mc_casadi_loop:F", lambda I3, Is: K)):
        files = {"mc_param_loop.py": LOOP, "mc_casadi_loop.py": fn}
        s = sp.load(str(_spec(tmp_path, f'controller = "{ref}"', files=files)))
        assert s.input_spec.wants_params == ref.endswith("params")
        for row in _runs_in_process(s):
            assert row["status"] == "ok", row["reason"]
            I3, Is = row["param.I3"], row["param.Is"]
            a = (I3 + Is) / (I3 * Is)
            want = (row["param.Omega_r"] - REF) * math.exp(-a * gain(I3, Is) * 10.0)
            assert abs(row["metric.rate"] - REF - want) < 1e-8, (ref, row)


BAD_MODULE = "import casadi as ca\nVALUE = 3\n\ndef f(t, x):\n    return [0.0]\n\n" \
             "F = ca.Function('F', [ca.SX.sym('t'), ca.SX.sym('x', 3)], [ca.SX(1.0)])\n"
BAD = [
    ('file = "missing.csv"', "missing.csv"),
    ('file = "text.csv"', "row 3, column 2"),                     # the input_file errors, row and column
    ('file = "unknown.csv"', "T_motr"),
    ('file = "u.csv"\nT_motor = 1.0', "given both"),
    ('T_motr = 1.0', "T_motr"),
    ('file = "u.csv"\nhold = "cubic"', "cubic"),
    ('hold = "zoh"', "hold"),
    ('controller = "mc_no_such_module:f"', "mc_no_such_module"),
    ('controller = "mc_bad_ctl:nope"', "'nope'"),
    ('controller = "mc_bad_ctl:VALUE"', "not a callable"),
    ('controller = "mc_bad_ctl:F"', "sizes"),                    # a casadi.Function of the wrong shape
    ('controller = "no colon"', "package.module:function"),
    ('controller = "mc_raising_ctl:f"', "ZeroDivisionError"),     # the module fails to import
    ('controller = "mc_bad_ctl:f"\ncontrol_period = 0.0', "control_period"),
    ('controller = "mc_bad_ctl:f"\ncontrol_period = inf', "control_period"),
    ('controller = "mc_bad_ctl:f"\ncontrol_period = "fast"', "control_period"),
    ('control_period = 0.5', "control_period"),
    ('file = "u.csv"\ncontroller = "mc_bad_ctl:f"', "not both"),
    ('controller = "mc_bad_ctl:f"\nT_motor = 1.0', "T_motor"),
]


@pytest.mark.parametrize("inputs, culprit", BAD)
def test_bad_inputs_are_one_line_exit_2_before_anything_runs(tmp_path, capsys, inputs, culprit):
    """Every bad [inputs] is refused by the CLI before any run: exit 2, one
    line on stderr naming the [inputs] key and the culprit, nothing written."""
    files = {"u.csv": RAMP, "text.csv": "t,T_motor\n0,0\n1,abc\n", "unknown.csv": "t,T_motr\n0,1\n",
             "mc_bad_ctl.py": BAD_MODULE, "mc_raising_ctl.py": "1 / 0\n"}
    f = _spec(tmp_path, inputs, files=files)
    out = tmp_path / "r.parquet"
    rc = cli.main(["montecarlo", "run", str(f), "-o", str(out), "--vm"])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and err.startswith("error:"), err
    assert "[inputs]" in err and culprit in err, err
    assert not out.exists() and not (tmp_path / "r.parquet.parts").exists()


def test_resume_and_rerun_refuse_a_changed_input_file(tmp_path, capsys):
    """The input file's sha256 is part of the spec hash: parts written with
    one file are refused by --resume once the file changed (exit 2, one
    line), and accepted again when it is restored, giving the uninterrupted
    campaign's table bit for bit; rerun refuses too."""
    f = _spec(tmp_path, 'file = "ramp.csv"', runs=5, files={"ramp.csv": RAMP})
    full = tmp_path / "full.parquet"
    ref = generator.montecarlo(str(f), workers=1, output=str(full), compiled=False)
    s = sp.load(str(f))
    out = tmp_path / "r.parquet"         # an interrupted campaign: the parts of runs 0..2
    results.write_part(s, str(out), ref.to_dict("records")[:3], {"spec_hash": s.hash})
    (tmp_path / "ramp.csv").write_text(RAMP.replace("5,2", "5,2.5"))
    assert sp.load(str(f)).hash != s.hash
    assert cli.main(["montecarlo", "run", str(f), "-o", str(out), "--resume", "--vm"]) == 2
    err = capsys.readouterr().err.strip()
    assert "spec changed" in err and len(err.splitlines()) == 1, err
    with pytest.raises(sp.SpecError, match="input file or controller"):
        rerun(str(full), 0, str(tmp_path / "again"))
    (tmp_path / "ramp.csv").write_text(RAMP)
    assert cli.main(["montecarlo", "run", str(f), "-o", str(out), "--resume", "--vm", "--workers", "1"]) in (0, None)
    resumed, _ = results.read(str(out))
    a, b = _without_wall(ref), _without_wall(resumed)
    for c in a.columns:
        assert a[c].tolist() == b[c].tolist(), c
    assert rerun(str(full), 0, str(tmp_path / "again"))[1]


def test_controller_failures_at_run_time_are_rows(tmp_path):
    """A controller's own exception is a crashed row with its message; a NaN
    answer a nonfinite row naming the input; the wrong number of values a
    bad_param row; the campaign goes on (each run in this process)."""
    mod = ("import math\n\ndef boom(t, x):\n    raise ZeroDivisionError('gain schedule empty')\n\n"
           "def nan(t, x):\n    return [math.nan if t > 1.0 else 0.0]\n\n"
           "def two(t, x):\n    return [0.0, 1.0]\n")
    for attr, status, needle in (("boom", "crashed", "gain schedule empty"), ("nan", "nonfinite", "T_motor"),
                                 ("two", "bad_param", "2 values")):
        s = sp.load(str(_spec(tmp_path, f'controller = "mc_failing_ctl:{attr}"\ncontrol_period = 0.5',
                              files={"mc_failing_ctl.py": mod})))
        rows = _runs_in_process(s, 2)
        assert [r["status"] for r in rows] == [status] * 2, rows
        assert needle in rows[0]["reason"], rows[0]


def test_the_documented_controller_campaign(tmp_path):
    """docs/montecarlo/gyrostat_controller.toml is valid, the README shows its
    [inputs] and rate_loop.py's function as they are, and its runs meet the
    discrete closed form: k = 0.2 Is, so a k Ts = 0.1 (I3 + Is) / I3, and
    after N = 30 periods e = e_0 (1 - a k Ts)^30 (ref 9 rad/s), to 1e-9 rad/s."""
    import pathlib
    root = pathlib.Path(__file__).resolve().parents[2]
    readme = (root / "README.md").read_text()
    toml = (root / "docs" / "montecarlo" / "gyrostat_controller.toml").read_text()
    code = (root / "docs" / "montecarlo" / "rate_loop.py").read_text()
    inputs = toml[toml.index("[inputs]"):toml.index("\n\n", toml.index("[inputs]"))]
    assert inputs in readme
    assert code[code.index("def rate_loop"):].strip() in readme
    s = sp.load(str(root / "docs" / "montecarlo" / "gyrostat_controller.toml"))
    assert s.input_spec.wants_params and s.input_spec.control_period == 0.5
    for row in _runs_in_process(s, 3):
        assert row["status"] == "ok", row["reason"]
        I3, Is = row["param.I3"], row["param.Is"]
        want = (row["param.Omega_r"] - 9.0) * (1 - 0.1 * (I3 + Is) / I3) ** 30
        assert abs(row["metric.rate_final"] - 9.0 - want) < 1e-9, row


def test_a_controller_module_is_the_spec_folders_own_and_its_edit_is_seen(tmp_path):
    """Two spec folders with a module of the same name, resolved in one
    process: each spec gets its own folder's function; editing the module
    between two loads gives the new function and a new spec hash."""
    specs = []
    for name, gain in (("a", 1.0), ("b", 2.0)):
        d = tmp_path / name
        d.mkdir()
        specs.append(sp.load(str(_spec(d, 'controller = "mc_same_name:f"',
                                       files={"mc_same_name.py": f"def f(t, x):\n    return [{gain!r}]\n"}))))
    assert [s.input_spec.function(0.0, None) for s in specs] == [[1.0], [2.0]]
    (tmp_path / "a" / "mc_same_name.py").write_text("def f(t, x):\n    return [3.0]\n")
    again = sp.load(str(tmp_path / "a" / "campaign.toml"))
    assert again.input_spec.function(0.0, None) == [3.0]
    assert again.hash != specs[0].hash


def test_a_worker_refuses_an_input_file_changed_after_the_campaign_started(tmp_path):
    """A worker's run process parses the spec and reads the input file
    itself; when the file's sha256 no longer gives the campaign's spec hash,
    it refuses to set up (CampaignSetupError naming the cause) instead of
    running other inputs."""
    from generator.app.montecarlo.executor import CampaignSetupError, Executor
    f = _spec(tmp_path, 'file = "ramp.csv"', runs=2, files={"ramp.csv": RAMP})
    s = sp.load(str(f))
    job = {"key": s.hash + "|vm", "spec_text": s.text, "spec_path": s.path, "base_dir": s.base_dir,
           "keys": [list(map(list, k)) for k in s.structural_keys()], "plant": None}
    values = {k: float(v[0]) for k, v in s.samples([0]).items()}
    ex = Executor()
    try:
        row, _ = ex.run(job, 0, values, 120.0)
        assert row["status"] == "ok", row["reason"]
        (tmp_path / "ramp.csv").write_text(RAMP.replace("5,2", "5,3"))
        fresh = dict(job, key=s.hash + "|vm2")          # a new set-up of the same campaign (same spec hash)
        with pytest.raises(CampaignSetupError, match="changed on disk"):
            ex.ensure(fresh)
    finally:
        ex.close()
