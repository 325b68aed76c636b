"""`montecarlo summary` (issue 19, part c) on a synthetic results table with
known statistics: percentiles, order-statistics confidence, Wilks' bound,
Clopper-Pearson intervals (published values), Spearman ranking, plots."""
import json
import math

import numpy as np
import pytest
from scipy import stats

from generator.app import cli
from generator.app.montecarlo import results, summary
from generator.app.montecarlo import spec as sp

TEXT = """
model = "rigid_body"
runs = 2000
seed = 1
t_end = 1.0
dt = 1.0
[parameters]
I1 = { dist = "normal", mean = 80.0, std = 2.0 }
I2 = { dist = "normal", mean = 100.0, std = 2.0 }
[metrics]
y = "final(E)"
[requirements]
y_ok = "y < 2.5"
"""


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    """2000 rows: y = exp(z) with z = (I1 - 80) / 2 a standard normal (so y is
    lognormal(0, 1), a monotone function of I1 and independent of I2); 20
    runs timed out (no metric, requirement not evaluated)."""
    s = sp.parse(TEXT)
    rng = np.random.default_rng(5)
    i1, i2 = 80 + 2 * rng.standard_normal(2000), 100 + 2 * rng.standard_normal(2000)
    rows = []
    for r in range(2000):
        y = math.exp((i1[r] - 80) / 2)
        bad = r % 100 == 7
        rows.append({"run": r, "status": "timeout" if bad else "ok", "reason": "x" if bad else "",
                     "wall_s": 0.01, "param.I1": i1[r], "param.I2": i2[r],
                     "metric.y": math.nan if bad else y, "req.y_ok": None if bad else y < 2.5})
    path = tmp_path_factory.mktemp("summary") / "r.parquet"
    results.finalize(s, str(path), rows, {"spec_text": TEXT, "spec_hash": s.hash, "seed": 1, "runs": 2000,
                                          "model_hash": "h", "plant": "vm"})
    ok = np.array([r["metric.y"] for r in rows if r["status"] == "ok"])
    return path, ok


def test_counts_percentiles_and_order_statistics(table):
    path, y = table
    df, meta = results.read(str(path))
    s = summary.summarize(df, meta)
    assert s["runs"] == 2000 and s["status"] == {"ok": 1980, "timeout": 20}
    m = s["metrics"]["y"]
    assert m["n"] == 1980
    ys = np.sort(y)
    for q in summary.PERCENTILES:
        e = m["percentiles"][f"{q:g}"]
        assert e["value"] == np.quantile(y, q / 100)
    # the median's 95 % interval: orders n/2 -+ 1.96 sqrt(n)/2 (normal approximation of the binomial), +-1
    lo, hi = m["percentiles"]["50"]["ci95"]
    half = 1.959964 * math.sqrt(1980) / 2
    assert np.searchsorted(ys, lo) + 1 == pytest.approx(990 - half, abs=1.5)
    assert np.searchsorted(ys, hi) + 1 == pytest.approx(990 + half + 1, abs=1.5)
    # the 99.73 % point of lognormal(0, 1) is exp(2.7822) = 16.2; its interval holds it
    e = m["percentiles"]["99.73"]
    assert e["ci95"][0] <= math.exp(stats.norm.ppf(0.9973)) <= e["ci95"][1]
    assert e["upper95"] >= e["value"] and e["upper95_needs_runs"] == 1109
    # 1 % point: 19.8 expected below; binomial interval exists at n = 1980
    assert m["percentiles"]["1"]["ci95"] is not None


def test_wilks_and_clopper_pearson_closed_forms():
    """Wilks: the largest of n samples bounds the q-quantile with confidence
    1 - q^n; for q = 0.9973 at 95 % that needs n = 1109 (0.9973^1108 = 0.050005).
    Clopper-Pearson: k = 0 of 10: upper 1 - 0.025^(1/10) = 0.30850; k = 3 of 10:
    [0.06674, 0.65245] (published exact interval)."""
    assert summary.upper_bound_order(1108, 0.9973) is None
    assert summary.upper_bound_order(1109, 0.9973) == 1109
    k = summary.upper_bound_order(5000, 0.9973)
    assert stats.binom.cdf(k - 1, 5000, 0.9973) >= 0.95 > stats.binom.cdf(k - 2, 5000, 0.9973)
    lo, hi = summary.clopper_pearson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(1 - 0.025 ** 0.1, rel=1e-10)
    lo, hi = summary.clopper_pearson(3, 10)
    assert lo == pytest.approx(0.06674, abs=5e-6) and hi == pytest.approx(0.65245, abs=5e-6)
    assert summary.clopper_pearson(10, 10)[1] == 1.0
    assert summary.order_statistic_interval(5, 0.5) is None       # too few for 95 %


def test_requirement_failure_probability_and_sensitivity(table):
    path, y = table
    df, meta = results.read(str(path))
    s = summary.summarize(df, meta)
    r = s["requirements"]["y_ok"]
    k = int(np.sum(y >= 2.5))
    assert r["evaluated"] == 1980 and r["failures"] == k and r["not_evaluated"] == 20
    assert r["p_fail"] == k / 1980
    assert r["ci95"] == list(summary.clopper_pearson(k, 1980))
    assert r["ci95"][0] < 1 - stats.norm.cdf(math.log(2.5)) < r["ci95"][1]   # the true P(z > ln 2.5)
    sens = s["metrics"]["y"]["sensitivity"]
    assert [a["input"] for a in sens] == ["param.I1", "param.I2"]
    assert sens[0]["spearman"] == pytest.approx(1.0, abs=1e-12)       # y is monotone in I1
    assert abs(sens[1]["spearman"]) < 0.1                              # independent: |rho| ~ 1/sqrt(n)


def test_cli_summary_json_text_and_plots(table, tmp_path, capsys):
    path, _ = table
    assert cli.main(["montecarlo", "summary", str(path), "--json", "--plot", str(tmp_path / "plots")]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["status"]["ok"] == 1980 and "y" in d["metrics"] and "y_ok" in d["requirements"]
    pngs = sorted(p.name for p in (tmp_path / "plots").iterdir())
    assert pngs == ["hist_y.png", "scatter_y.png"]
    for p in pngs:
        assert (tmp_path / "plots" / p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert cli.main(["montecarlo", "summary", str(path)]) == 0
    out = capsys.readouterr().out
    assert "runs: 2000  (ok 1980, timeout 20)" in out and "Clopper-Pearson" in out
    bad = tmp_path / "not.parquet"
    bad.write_text("no")
    assert cli.main(["montecarlo", "summary", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "not.parquet" in err
