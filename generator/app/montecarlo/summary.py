"""Statistics of a results table: ``montecarlo summary``.

* runs by status;
* per metric (over the ``ok`` runs, n of them): the percentiles
  :data:`PERCENTILES` (``numpy.quantile``, linear interpolation) and for each
  the distribution-free 95 % confidence interval of the quantile from order
  statistics, [x_(l), x_(u)] with l, u the 2.5 % and 97.5 % points of
  Binomial(n, q) (``null`` when n is too small for one); for the 99.73 %
  ("3 sigma") point also the one-sided 95 % upper confidence bound x_(k),
  k the smallest order with P(Binomial(n, q) < k) >= 0.95 (Wilks; it needs
  n >= 1109);
* per requirement: failures k among the n runs where it was evaluated, the
  failure probability k/n and its 95 % Clopper-Pearson interval
  [B(0.025; k, n-k+1), B(0.975; k+1, n-k)], and the runs where it could
  not be evaluated (not ``ok``);
* per metric, the dispersed inputs (``param.*``, ``init.*`` that vary) ranked
  by |Spearman rank correlation| with the metric over the ``ok`` runs;
* with ``plot``: a histogram per metric and scatter plots of each metric
  against its (up to) four most influential inputs.
"""
import json
import math
import os

import numpy as np

PERCENTILES = (1.0, 5.0, 50.0, 95.0, 99.0, 99.73)
CONFIDENCE = 0.95


def order_statistic_interval(n, q, conf=CONFIDENCE):
    """1-based orders ``(l, u)`` with P(x_(l) <= x_q <= x_(u)) >= conf, or None."""
    from scipy import stats
    if n < 1:
        return None
    a = (1 - conf) / 2
    lo = int(stats.binom.ppf(a, n, q))            # P(B <= lo) >= a
    hi = int(stats.binom.ppf(1 - a, n, q)) + 1
    if lo < 1 or hi > n:
        return None
    return lo, hi


def upper_bound_order(n, q, conf=CONFIDENCE):
    """Smallest 1-based order k with P(x_(k) >= x_q) >= conf, or None (n too small)."""
    from scipy import stats
    k = int(stats.binom.ppf(conf, n, q)) + 1
    while k > 1 and stats.binom.cdf(k - 2, n, q) >= conf:
        k -= 1
    while k <= n and stats.binom.cdf(k - 1, n, q) < conf:
        k += 1
    return k if k <= n else None


def clopper_pearson(k, n, conf=CONFIDENCE):
    """Exact binomial interval of a proportion k/n."""
    from scipy import stats
    if n == 0:
        return None
    a = (1 - conf) / 2
    lo = 0.0 if k == 0 else float(stats.beta.ppf(a, k, n - k + 1))
    hi = 1.0 if k == n else float(stats.beta.ppf(1 - a, k + 1, n - k))
    return lo, hi


def _num(v):
    """A finite float, or None."""
    return None if v is None or not math.isfinite(v) else float(v)


def _metric_stats(x):
    """n, mean, std and the percentiles with their confidence of samples ``x``."""
    n = len(x)
    out = {"n": n, "mean": _num(float(np.mean(x))) if n else None,
           "std": _num(float(np.std(x, ddof=1))) if n > 1 else None, "percentiles": {}}
    s = np.sort(x)
    for q in PERCENTILES:
        e = {"value": _num(float(np.quantile(x, q / 100))) if n else None, "ci95": None}
        oi = order_statistic_interval(n, q / 100)
        if oi:
            e["ci95"] = [float(s[oi[0] - 1]), float(s[oi[1] - 1])]
        if q == 99.73:
            k = upper_bound_order(n, q / 100) if n else None
            e["upper95"] = float(s[k - 1]) if k else None
            e["upper95_needs_runs"] = _runs_for_upper(q / 100)
        out["percentiles"][f"{q:g}"] = e
    return out


def _runs_for_upper(q, conf=CONFIDENCE):
    """Runs needed for the largest sample to bound x_q at ``conf`` (Wilks): ceil(ln(1-conf)/ln q)."""
    return int(math.ceil(math.log(1 - conf) / math.log(q)))


def inputs(df):
    """The dispersed input columns: param.* and init.* that vary over the table."""
    cols = [c for c in df.columns if c.startswith(("param.", "init."))]
    return [c for c in cols if df[c].nunique(dropna=True) > 1]


def sensitivity(df, metric):
    """``[(input, rho)]`` sorted by |rho| (Spearman, ok runs)."""
    from scipy import stats
    ok = df[df["status"] == "ok"]
    out = []
    y = ok[metric].to_numpy(float)
    for c in inputs(df):
        x = ok[c].to_numpy(float)
        good = np.isfinite(x) & np.isfinite(y)
        if good.sum() < 3 or np.ptp(x[good]) == 0 or np.ptp(y[good]) == 0:
            continue
        rho = float(stats.spearmanr(x[good], y[good]).statistic)
        if math.isfinite(rho):
            out.append((c, rho))
    out.sort(key=lambda a: (-abs(a[1]), a[0]))
    return out


def summarize(df, meta):
    """The summary as a JSON-ready dict."""
    import tomllib
    try:
        texts = tomllib.loads(meta.get("spec_text", "")).get("requirements", {})
    except tomllib.TOMLDecodeError:
        texts = {}
    n = len(df)
    status = {k: int(v) for k, v in df["status"].value_counts().sort_index().items()}
    ok = df[df["status"] == "ok"]
    metrics = {}
    for c in [c for c in df.columns if c.startswith("metric.")]:
        x = ok[c].to_numpy(float)
        x = x[np.isfinite(x)]
        m = _metric_stats(x)
        m["sensitivity"] = [{"input": a, "spearman": r} for a, r in sensitivity(df, c)]
        metrics[c[len("metric."):]] = m
    reqs = {}
    for c in [c for c in df.columns if c.startswith("req.")]:
        col = df[c]
        evaluated = col.notna()
        ne = int(evaluated.sum())
        k = int((col[evaluated] == False).sum())  # noqa: E712 (nullable boolean)
        name = c[len("req."):]
        reqs[name] = {"text": texts.get(name) if isinstance(texts, dict) else None,
                      "evaluated": ne, "failures": k, "not_evaluated": int(n - ne),
                      "p_fail": (k / ne) if ne else None, "ci95": clopper_pearson(k, ne)}
        if reqs[name]["ci95"] is not None:
            reqs[name]["ci95"] = list(reqs[name]["ci95"])
    return {"runs": n, "status": status, "seed": meta.get("seed"), "spec_hash": meta.get("spec_hash"),
            "model_hash": meta.get("model_hash"), "plant": meta.get("plant"),
            "metrics": metrics, "requirements": reqs}


def _g(v):
    return "-" if v is None else f"{v:.6g}"


def text(s):
    """The summary as plain-text tables."""
    lines = [f"runs: {s['runs']}  (" + ", ".join(f"{k} {v}" for k, v in s["status"].items()) + ")"]
    for name, m in s["metrics"].items():
        lines.append(f"\nmetric {name} ({m['n']} ok runs; mean {_g(m['mean'])}, std {_g(m['std'])})")
        lines.append(f"  {'percentile':>10}  {'value':>14}  {'95% interval (order statistics)':>34}")
        for q, e in m["percentiles"].items():
            ci = f"[{_g(e['ci95'][0])}, {_g(e['ci95'][1])}]" if e["ci95"] else "(too few runs)"
            lines.append(f"  {q:>10}  {_g(e['value']):>14}  {ci:>34}")
            if "upper95" in e:
                ub = _g(e["upper95"]) if e["upper95"] is not None else \
                    f"(needs >= {e['upper95_needs_runs']} runs)"
                lines.append(f"  {'':>10}  95% upper bound of the {q} % point: {ub}")
        if m["sensitivity"]:
            lines.append("  sensitivity (Spearman): " + ", ".join(
                f"{a['input']} {a['spearman']:+.3f}" for a in m["sensitivity"][:6]))
    for name, r in s["requirements"].items():
        ci = f"[{r['ci95'][0]:.4g}, {r['ci95'][1]:.4g}]" if r["ci95"] else "-"
        p = f"{r['p_fail']:.4g}" if r["p_fail"] is not None else "-"
        lines.append(f"\nrequirement {name} ({r['text']}): {r['failures']} of {r['evaluated']} runs fail, "
                     f"P(fail) = {p}, 95% Clopper-Pearson {ci}"
                     + (f"; {r['not_evaluated']} runs not evaluated" if r["not_evaluated"] else ""))
    return "\n".join(lines) + "\n"


def plot(df, s, folder):
    """Histograms and scatter plots as PNG files in ``folder``; returns their paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from ...core.fileio import _writable_dir
    folder = _writable_dir(folder)
    ok = df[df["status"] == "ok"]
    paths = []
    for name, m in s["metrics"].items():
        x = ok[f"metric.{name}"].to_numpy(float)
        x = x[np.isfinite(x)]
        if not len(x):
            continue
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.hist(x, bins=max(10, min(60, int(np.sqrt(len(x))))), color="#4878a8")
        for q in ("1", "50", "99"):
            v = m["percentiles"][q]["value"]
            if v is not None:
                ax.axvline(v, color="k", ls="--", lw=0.8)
                ax.text(v, ax.get_ylim()[1] * 0.95, f" {q}%", fontsize=8, va="top")
        ax.set_xlabel(name)
        ax.set_ylabel("runs")
        ax.set_title(f"{name}: {len(x)} ok runs")
        fig.tight_layout()
        p = os.path.join(folder, f"hist_{name}.png")
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
        top = m["sensitivity"][:4]
        if top:
            fig, axes = plt.subplots(1, len(top), figsize=(3.2 * len(top), 3.2), squeeze=False)
            for ax, a in zip(axes[0], top):
                ax.plot(ok[a["input"]].to_numpy(float), ok[f"metric.{name}"].to_numpy(float), ".", ms=3,
                        color="#4878a8")
                ax.set_xlabel(a["input"])
                ax.set_title(f"rho = {a['spearman']:+.2f}", fontsize=9)
            axes[0][0].set_ylabel(name)
            fig.tight_layout()
            p = os.path.join(folder, f"scatter_{name}.png")
            fig.savefig(p, dpi=110)
            plt.close(fig)
            paths.append(p)
    return paths


def to_json(s):
    """The summary as strict JSON text."""
    return json.dumps(s, indent=1, allow_nan=False)
