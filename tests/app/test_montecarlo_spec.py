"""Campaign specs (issue 19, part a): validation before anything runs,
distributions (Kolmogorov-Smirnov at a fixed seed), per-(run, name) random
streams, correlated blocks, metrics and requirements, quaternion
normalization and constraint projection of the recorded initial state.

No Dask here: runs are evaluated in-process (``evaluate.Context``)."""
import math
import textwrap

import numpy as np
import pytest
from scipy import stats

from generator.app import cli
from generator.app.montecarlo import metrics as mx
from generator.app.montecarlo import spec as sp
from generator.app.montecarlo.evaluate import Context
from generator.analysis.simulate import Trajectory

BASE = """
model = "rigid_body"
runs = 4
seed = 7
t_end = 10.0
dt = 1.0
"""


def _spec(body, runs=None, sampling_=None):
    text = BASE + textwrap.dedent(body)
    if runs:
        text = text.replace("runs = 4", f"runs = {runs}")
    if sampling_:
        text = text.replace("seed = 7", f"seed = 7\nsampling = \"{sampling_}\"")
    return sp.parse(text)


BAD = [
    ("runz = 3", "runz"),                                                         # unknown top key
    ("[parameters]\nI9 = 1.0", "I9"),                                             # unknown parameter
    ("[parameters]\nI1 = { dist = \"gauss\", std = 1.0 }", "gauss"),              # unknown distribution
    ("[parameters]\nI1 = { dist = \"normal\" }", "std"),                          # no std
    ("[parameters]\nI1 = { dist = \"normal\", std = -1.0 }", "I1"),               # negative std
    ("[parameters]\nI1 = { dist = \"uniform\", low = 2.0, high = 1.0 }", "low"),  # empty interval
    ("[parameters]\nI1 = { dist = \"lognormal\", sigma = 0.0 }", "sigma"),
    ("[parameters]\nI1 = { dist = \"choice\", values = [] }", "values"),
    ("[parameters]\nI1 = -5.0", "I1"),                                           # fixed outside its domain
    ("[parameters]\nI1 = { dist = \"normal\", std = 1.0, scale = 2 }", "scale"),  # unknown key
    ("[init]\nbody_w9 = 0.1", "body_w9"),                                        # unknown state
    ("[init]\nbody_w1 = { dist = \"normal\", std = 0.1 }", "mean"),               # no nominal initial value
    ("[init]\nbody_w1 = 0.1\n[init_delta]\nbody_w1 = 0.1", "both"),
    ("[inputs]\nL7 = 1.0", "L7"),
    ("[inputs]\nfile = \"u.csv\"", "file"),
    ("[metrics]\nm = \"maximum(body_w1)\"", "maximum"),
    ("[metrics]\nm = \"max(body_w7)\"", "body_w7"),
    ("[metrics]\nm = \"max body_w1\"", "function(name)"),
    ("[metrics]\nm = \"max(E)\"\n[requirements]\nr = \"mm < 1\"", "mm"),
    ("[metrics]\nm = \"max(E)\"\n[requirements]\nr = \"m << 1\"", "OP"),
    ("[metrics]\nm = \"max(E)\"\n[requirements]\nr = \"m < one\"", "one"),
    ("[[correlated]]\nnames = [\"I1\", \"I2\"]\nmean = [80.0, 100.0]\ncovariance = [[1.0, 2.0], [2.0, 1.0]]",
     "positive definite"),
    ("[[correlated]]\nnames = [\"I1\", \"I2\"]\nmean = [80.0]\ncovariance = [[1.0, 0.0], [0.0, 1.0]]", "mean"),
    ("[parameters]\nI1 = 80.0\n[[correlated]]\nnames = [\"I1\"]\nmean = [80.0]\ncovariance = [[1.0]]",
     "twice"),
    ("sampling = \"halton\"", "halton"),
    ("method = \"rk4\"", "rk4"),
    ("[options]\nattitude = \"213\"", "213"),
    ("[parameters\nI1 = 1", "TOML"),
]


@pytest.mark.parametrize("body, culprit", BAD)
def test_bad_spec_is_one_line_exit_2(tmp_path, capsys, body, culprit):
    """Every bad spec is refused before anything runs: exit 2, one line on
    stderr naming the culprit, nothing written."""
    f = tmp_path / "c.toml"
    f.write_text(BASE + body + "\n")
    out = tmp_path / "r.parquet"
    rc = cli.main(["montecarlo", "run", str(f), "-o", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and err.startswith("error:"), err
    assert culprit in err, err
    assert not out.exists() and not (tmp_path / "r.parquet.parts").exists()


def test_structural_parameter_only_with_choice(tmp_path, capsys):
    """hybrid_beam's L is structural (a Ritz eigen-decomposition): normal refused, choice accepted."""
    text = 'model = "hybrid_beam"\nruns = 2\nt_end = 1.0\ndt = 0.5\n[parameters]\n'
    with pytest.raises(sp.SpecError, match="structural.*choice"):
        sp.parse(text + 'L = { dist = "normal", std = 0.1 }\n')
    s = sp.parse(text + 'L = { dist = "choice", values = [10.0, 12.0] }\n')
    assert s.structural == ("L",)
    with pytest.raises(sp.SpecError, match="L"):
        sp.parse(text + 'L = { dist = "choice", values = [10.0, -1.0] }\n')   # outside its domain


def test_missing_spec_file_and_unknown_model(tmp_path, capsys):
    assert cli.main(["montecarlo", "run", str(tmp_path / "nope.toml"), "-o", str(tmp_path / "r.parquet")]) == 2
    assert "nope.toml" in capsys.readouterr().err
    f = tmp_path / "c.toml"
    f.write_text(BASE.replace("rigid_body", "rigid_bodyy"))
    assert cli.main(["montecarlo", "run", str(f), "-o", str(tmp_path / "r.parquet")]) == 2
    assert "rigid_bodyy" in capsys.readouterr().err


# ----- distributions -------------------------------------------------------------------------------
DISTS = """
[parameters]
I1 = { dist = "normal", mean = 80.0, std = 2.0 }
I2 = { dist = "uniform", low = 95.0, high = 105.0 }
I3 = { dist = "truncnormal", mean = 120.0, std = 5.0, low = 115.0, high = 130.0 }
Omega = { dist = "lognormal", median = 1.0, sigma = 0.1 }
"""


@pytest.mark.parametrize("scheme", ["random", "lhs", "sobol"])
def test_samples_pass_kolmogorov_smirnov(scheme):
    """2000 samples of each distribution, seed 7: KS p-value > 0.01 against
    the scipy.stats distribution (an independent implementation of each CDF)."""
    s = _spec(DISTS, runs=2000, sampling_=scheme)
    x = s.samples(range(2000))
    ref = {"I1": stats.norm(80, 2), "I2": stats.uniform(95, 10),
           "I3": stats.truncnorm((115 - 120) / 5, (130 - 120) / 5, loc=120, scale=5),
           "Omega": stats.lognorm(0.1, scale=1.0)}
    for name, dist in ref.items():
        assert stats.kstest(x[name], dist.cdf).pvalue > 0.01, (scheme, name)
    assert np.all((x["I3"] >= 115) & (x["I3"] <= 130))
    if scheme != "random":        # stratified: far closer to the distribution than random sampling
        assert stats.kstest(x["I2"], ref["I2"].cdf).statistic < 0.005


def test_choice_frequencies_and_rel_std_nominal():
    s = _spec('[parameters]\nI1 = { dist = "choice", values = [70.0, 80.0, 90.0] }\n'
              'I3 = { dist = "normal", rel_std = 0.05 }\n', runs=3000)
    x = s.samples(range(3000))
    counts = [int(np.sum(x["I1"] == v)) for v in (70.0, 80.0, 90.0)]
    assert stats.chisquare(counts).pvalue > 0.01
    # rel_std is relative to the nominal (default) value: I3 = 120, std 6
    assert s.parameters["I3"].a == 120.0 and s.parameters["I3"].b == pytest.approx(6.0, rel=1e-15)
    assert stats.kstest(x["I3"], stats.norm(120, 6).cdf).pvalue > 0.01


@pytest.mark.parametrize("scheme", ["random", "lhs"])
def test_adding_a_dispersed_name_keeps_the_others(scheme):
    """Per-(run, name) streams: adding I2 and an initial rate, or changing the
    order, leaves I1's and I3's samples bit-identical; a different seed changes them."""
    a = _spec('[parameters]\nI1 = { dist = "normal", std = 1.0 }\nI3 = { dist = "uniform", low = 110.0, '
              'high = 130.0 }\n', runs=50, sampling_=scheme)
    b = _spec('[parameters]\nI3 = { dist = "uniform", low = 110.0, high = 130.0 }\nI2 = { dist = "normal", '
              'std = 1.0 }\nI1 = { dist = "normal", std = 1.0 }\n[init]\nbody_w1 = { dist = "normal", '
              'mean = 0.0, std = 0.1 }\n', runs=50, sampling_=scheme)
    xa, xb = a.samples(range(50)), b.samples(range(50))
    for n in ("I1", "I3"):
        assert xa[n].tobytes() == xb[n].tobytes()
    # a subset of runs draws the same values as the whole campaign
    assert a.samples([3, 17])["I1"].tobytes() == xa["I1"][[3, 17]].tobytes()
    c = sp.parse(a.text.replace("seed = 7", "seed = 8"))
    assert not np.array_equal(c.samples(range(50))["I1"], xa["I1"])


def test_sobol_appended_name_keeps_the_others():
    a = _spec('[parameters]\nI1 = { dist = "uniform", low = 70.0, high = 90.0 }\n', runs=64, sampling_="sobol")
    b = _spec('[parameters]\nI1 = { dist = "uniform", low = 70.0, high = 90.0 }\n'
              'I2 = { dist = "uniform", low = 90.0, high = 110.0 }\n', runs=64, sampling_="sobol")
    xa, xb = a.samples(range(64)), b.samples(range(64))
    assert xa["I1"].tobytes() == xb["I1"].tobytes()
    # a digitally shifted Sobol' net: each of the 64 strata of width 20/64 holds exactly one point
    assert sorted(np.floor((xa["I1"] - 70.0) / (20.0 / 64)).astype(int).tolist()) == list(range(64))


def test_correlated_block_reproduces_its_covariance():
    """4000 draws of a 3-variable inertia block: every sample covariance entry
    within 4 standard errors sqrt((C_ii C_jj + C_ij^2)/n) of the given one,
    the mean within 4 sqrt(C_ii/n)."""
    n = 4000
    C = np.array([[4.0, 1.2, -0.8], [1.2, 9.0, 2.1], [-0.8, 2.1, 1.0]])
    mean = [80.0, 100.0, 120.0]
    s = _spec(f'[[correlated]]\nnames = ["I1", "I2", "I3"]\nmean = {mean}\ncovariance = {C.tolist()}\n',
              runs=n)
    x = s.samples(range(n))
    X = np.column_stack([x["I1"], x["I2"], x["I3"]])
    S = np.cov(X.T)
    se = np.sqrt((np.outer(np.diag(C), np.diag(C)) + C * C) / n)
    assert np.all(np.abs(S - C) < 4 * se), (S, C)
    assert np.all(np.abs(X.mean(axis=0) - mean) < 4 * np.sqrt(np.diag(C) / n))
    assert s.param_names() == ["I1", "I2", "I3"]


# ----- metrics -------------------------------------------------------------------------------------
def test_metric_functions_closed_forms():
    """On y = 3 - 2 t sampled at t = 0..10 (trapezoid exact for linear and
    for the mean), y = sin(t) on a fine grid (rms 1/sqrt(2) over whole periods)."""
    t = np.linspace(0.0, 10.0, 11)
    y = 3.0 - 2.0 * t
    assert mx.value("final", t, y) == -17.0 and mx.value("max", t, y) == 3.0
    assert mx.value("min", t, y) == -17.0 and mx.value("max_abs", t, y) == 17.0
    assert mx.value("time_of_max_abs", t, y) == 10.0
    assert mx.value("mean", t, y) == pytest.approx(3.0 - 10.0, abs=1e-14)
    # rms of a linear function: trapezoid of y^2 = exact integral + (h^2/6) sum(y'^2) h... use the sum
    assert mx.value("rms", t, y) == pytest.approx(math.sqrt(np.trapezoid(y * y, t) / 10.0), rel=1e-15)
    ts = np.linspace(0.0, 4 * np.pi, 4001)
    assert mx.value("rms", ts, np.sin(ts)) == pytest.approx(1 / math.sqrt(2), rel=1e-6)
    assert mx.value("mean", ts, np.sin(ts)) == pytest.approx(0.0, abs=1e-12)


def test_metrics_read_states_outputs_and_energy():
    tr = Trajectory(np.array([0.0, 1.0]), np.array([[1.0, 2.0], [3.0, -4.0]]), ["a", "b"],
                    {"T": np.array([1.0, 2.0]), "V": np.zeros(2), "E": np.array([1.0, 2.0]),
                     "jacobi": np.zeros(2)}, np.array([[5.0], [7.0]]))
    ms = {k: mx.parse_metric(k, v, ["a", "b", "y1", "T", "V", "E", "jacobi"])
          for k, v in {"p": "max_abs(b)", "q": "final(y1)", "e": "mean(E)"}.items()}
    assert mx.evaluate(ms, tr, ["y1"]) == {"p": 4.0, "q": 7.0, "e": 1.5}
    r = mx.parse_requirement("ok", "p <= 4", ms)
    assert r.holds(4.0) and not r.holds(4.0000001) and not r.holds(math.nan)


# ----- initial states ------------------------------------------------------------------------------
def test_quaternion_initial_values_are_normalized():
    """rigid_body with a quaternion: [init] q0 = 2, q1 ~ N(0.5, 0.1): the run
    uses and records q / |q|, and energy 1/2 sum I w^2 is unchanged."""
    text = BASE + textwrap.dedent('''
        [options]
        attitude = "quaternion"
        [init]
        body_q0 = 2.0
        body_q1 = { dist = "normal", mean = 0.5, std = 0.1 }
        [metrics]
        E = "final(E)"
        ''')
    s = sp.parse(text)
    assert s.init_columns == ("body_q0", "body_q1", "body_q2", "body_q3")
    ctx = Context(s)
    x = s.samples([0])
    row, traj = ctx.run(0, {k: float(v[0]) for k, v in x.items()}, trajectory=True)
    assert row["status"] == "ok", row
    q1 = float(x["body_q1"][0])
    nq = math.hypot(2.0, q1)
    assert row["init.body_q0"] == pytest.approx(2.0 / nq, rel=1e-15)
    assert row["init.body_q1"] == pytest.approx(q1 / nq, rel=1e-15)
    assert row["init.body_q2"] == 0.0 and row["init.body_q3"] == 0.0
    q = traj.x[:, :4]
    assert np.max(np.abs(np.sum(q * q, axis=1) - 1.0)) < 1e-8
    assert row["metric.E"] == pytest.approx(0.5 * 120.0 * 1.0 ** 2, rel=1e-9)   # spin Omega = 1 about I3


def test_constrained_model_records_the_projected_state():
    """samin_flap in the mean frame (linear holonomic constraint I theta_rel +
    Z^T beta = 0): with the arms undeflected (beta = 0) the only consistent
    hub angle is 0, so a dispersed hub_rel_th1 ~ N(0.01, 0.001) is recorded as 0."""
    s = sp.parse('model = "samin_flap"\nruns = 3\nt_end = 2.0\ndt = 1.0\n[options]\nframe = "mean"\n'
                 '[init]\nhub_rel_th1 = { dist = "normal", mean = 0.01, std = 0.001 }\n'
                 '[metrics]\nE = "final(E)"\n')
    ctx = Context(s)
    x = s.samples(range(3))
    for r in range(3):
        row, _ = ctx.run(r, {k: float(v[r]) for k, v in x.items()})
        assert row["status"] == "ok", row
        assert abs(float(x["hub_rel_th1"][r]) - 0.01) < 0.005
        assert abs(row["init.hub_rel_th1"]) < 1e-12


def test_integrator_built_once_and_model_once_per_structural_value(monkeypatch):
    """hybrid_beam with its structural length L dispersed by choice among
    three values: 12 runs build the model (and its integrator) once per
    valid value, and each row records the value it used; L = 10 m puts the
    second body's station (y2 = 11 m) off the beam, so its runs are bad_param
    rows, built (and refused) once."""
    from generator.app.montecarlo import evaluate
    built = []
    real = evaluate.Integrator

    def counting(model, *a, **k):
        built.append(model)
        return real(model, *a, **k)
    monkeypatch.setattr(evaluate, "Integrator", counting)
    loads = []
    real_load = evaluate.load_model
    monkeypatch.setattr(evaluate, "load_model", lambda *a, **k: loads.append(k) or real_load(*a, **k))
    s = sp.parse('model = "hybrid_beam"\nruns = 12\nseed = 2\nt_end = 1.0\ndt = 0.5\n[parameters]\n'
                 'L = { dist = "choice", values = [10.0, 12.0, 14.0] }\nzeta = { dist = "uniform", low = 0.01, '
                 'high = 0.02 }\n[metrics]\nE = "final(E)"\n')
    assert s.structural_keys() == [(("L", 10.0),), (("L", 12.0),), (("L", 14.0),)]
    ctx = Context(s)
    x = s.samples(range(12))
    rows = [ctx.run(r, {k: float(v[r]) for k, v in x.items()})[0] for r in range(12)]
    for r in rows:
        assert r["status"] == ("bad_param" if r["param.L"] == 10.0 else "ok"), r
    assert "beyond the beam length" in next(r["reason"] for r in rows if r["param.L"] == 10.0)
    assert len(built) == 2 and sorted(p.value for m in built for p in m.structurals if p.name == "L") == [12.0, 14.0]
    assert len(loads) == 3
    assert {r["param.L"] for r in rows} == {10.0, 12.0, 14.0}


def test_the_readme_example_spec_is_valid():
    """docs/montecarlo/gyrostat.toml (the README's example) passes validation
    and disperses what the README says: four parameters and one initial rate."""
    import pathlib
    s = sp.load(str(pathlib.Path(__file__).resolve().parents[2] / "docs" / "montecarlo" / "gyrostat.toml"))
    assert s.runs == 1200 and s.sampling == "lhs" and list(s.parameters) == ["I1", "I2", "Is", "Omega_r"]
    assert s.init_columns == ("platform_w1",) and list(s.requirements) == ["nutation_ok"]
    assert s.grid()[-1] == 60.0 and len(s.grid()) == 1201
