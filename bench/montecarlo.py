"""Dispersion campaigns (issue 19): the compiled plant and Dask throughput on ``modi_deploying``.

* one 600 s deployment (54 states, BDF, rtol 1e-11, atol 1e-12, dt = 10 s),
  the integrator already built: CasADi's virtual machine against the
  compiled ``casadi.external`` plant (built once into the user cache;
  minutes the first time);
* a 100-run deployment campaign on two workers (a LocalCluster): the body
  inertias, beam stiffnesses and mass and the deployment time dispersed
  (with initial libration kicks of 0.01 rad each run takes about four times
  longer: CVODES then follows the excited libration), wall time from the
  command to the results file, set-up included;
* throughput with one and with two workers: runs per second from each
  campaign's own rows (workers / mean run time) and from wall time.

Usage: python bench/montecarlo.py  (env BENCH_MC_RUNS, default 100; BENCH_MC_RUNS1,
default 30: runs of the one-worker campaign)
"""
import os
import sys
import tempfile
import time

SPEC = """\
model = "modi_deploying"
runs = {runs}
seed = 19
t_end = 600.0
dt = 10.0
method = "bdf"
[parameters]
Ixx = {{ dist = "normal", rel_std = 0.05 }}
Iyy = {{ dist = "normal", rel_std = 0.05 }}
Izz = {{ dist = "normal", rel_std = 0.05 }}
EI_v = {{ dist = "lognormal", sigma = 0.1 }}
EI_w = {{ dist = "lognormal", sigma = 0.1 }}
rhoA = {{ dist = "uniform", low = 0.18, high = 0.22 }}
t_deploy = {{ dist = "normal", mean = 600.0, std = 20.0 }}
[metrics]
gamma_peak = "max_abs(body_gamma)"
alpha_final = "final(body_alpha)"
tip_peak = "max_abs(beam1_tip_y)"
[requirements]
gamma_ok = "gamma_peak < 1e-3"
"""


def single():
    """Seconds of one 600 s deployment on the VM and on the compiled plant (integrator built)."""
    import numpy as np
    import generator
    from generator.analysis.integrator import Integrator
    from generator.app.montecarlo import plant
    m = generator.load("modi_deploying")
    grid = np.arange(61) * 10.0
    p = np.array(m.param_vector())
    F = m.functions()
    x0, u0 = (np.array(a, float).ravel() for a in F["operating_point"](p))
    t0 = time.perf_counter()
    P = plant.compiled_plant(m)
    t_lib = time.perf_counter() - t0
    out = {"library_s": t_lib}
    for kind, pl in (("compiled", P), ("vm", None)):
        t0 = time.perf_counter()
        itg = Integrator(m, grid, "bdf", plant=pl)
        build = time.perf_counter() - t0
        t0 = time.perf_counter()
        X = itg.run(x0, u0, p)
        out[kind] = (build, time.perf_counter() - t0, X)
    out["diff"] = float(np.max(np.abs(out["compiled"][2] - out["vm"][2])) / max(1.0, np.max(np.abs(out["vm"][2]))))
    return out


def campaign(runs, workers):
    """(wall s, table) of a modi campaign of ``runs`` on ``workers`` local workers."""
    import generator
    with tempfile.TemporaryDirectory() as d:
        f = os.path.join(d, "modi.toml")
        with open(f, "w") as fh:
            fh.write(SPEC.format(runs=runs))
        t0 = time.perf_counter()
        df = generator.montecarlo(f, workers=workers, output=os.path.join(d, "r.parquet"))
        wall = time.perf_counter() - t0
        for _, r in df[df.status != "ok"].iterrows():
            print(f"run {r['run']}: {r['status']} ({r['reason']})", flush=True)
        return wall, df


def table(s, c2, c1):
    (w2, df2), (w1, df1) = c2, c1
    ok2, ok1 = df2[df2.status == "ok"], df1[df1.status == "ok"]
    thr2 = 2 / ok2.wall_s.mean()
    thr1 = 1 / ok1.wall_s.mean()
    rows = [
        "| benchmark | result |",
        "|---|---|",
        f"| 600 s modi deployment, integration (integrator built), virtual machine | {s['vm'][1]:.1f} s |",
        f"| 600 s modi deployment, integration (integrator built), compiled plant | {s['compiled'][1]:.2f} s "
        f"(integrator build {s['compiled'][0]:.1f} s; max relative difference to the VM {s['diff']:.1e}) |",
        f"| compiled plant library (cached after the first build) | {s['library_s']:.1f} s this run |",
        f"| {len(df2)}-run modi campaign, 2 workers, wall (cluster, set-up, runs, file) | {w2:.0f} s "
        f"({(df2.status == 'ok').sum()} ok) |",
        f"| throughput, 2 workers: runs/s from rows (2 / mean run); from wall | {thr2:.3f}; "
        f"{len(df2) / w2:.3f} |",
        f"| throughput, 1 worker ({len(df1)} runs): runs/s from rows; from wall | {thr1:.3f}; "
        f"{len(df1) / w1:.3f} |",
        f"| 2-vs-1 worker throughput (rows) | {thr2 / thr1:.2f}x |",
    ]
    return "\n".join(rows)


def main():
    runs = int(os.environ.get("BENCH_MC_RUNS", "100"))
    runs1 = int(os.environ.get("BENCH_MC_RUNS1", "30"))
    s = single()
    print(f"single: compiled {s['compiled'][1]:.2f} s, vm {s['vm'][1]:.1f} s", flush=True)
    c2 = campaign(runs, 2)
    print(f"campaign 2 workers: {c2[0]:.0f} s", flush=True)
    c1 = campaign(runs1, 1)
    print(f"campaign 1 worker: {c1[0]:.0f} s", flush=True)
    print(table(s, c2, c1))


if __name__ == "__main__":
    sys.exit(main())
