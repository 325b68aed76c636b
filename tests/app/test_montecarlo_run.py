"""Campaigns on Dask (issue 19, part b): each run's metric against a closed
form at its own sampled values, bit-identical results for any number of
workers, batch size, interruption and resume, a remote scheduler with two
worker processes on 127.0.0.1, failures (impossible sample, timeout, a
killed run process, a killed worker) as rows, crash-safe parts.

Every cluster listens on 127.0.0.1 only; every wait is bounded."""
import hashlib
import json
import os
import pathlib
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pandas as pd
import pytest

import generator
from generator.app.montecarlo import results, runner
from generator.app.montecarlo.evaluate import model_hash

ROOT = pathlib.Path(__file__).resolve().parents[2]
PY = sys.executable

SPEC = """\
model = "rigid_body"
runs = 24
seed = 11
t_end = 20.0
dt = 0.5
[parameters]
I1 = { dist = "normal", mean = 80.0, std = 2.0 }
I2 = { dist = "uniform", low = 95.0, high = 105.0 }
I3 = { dist = "normal", mean = 120.0, std = 3.0 }
Omega = { dist = "uniform", low = 0.5, high = 1.5 }
[init]
body_w1 = { dist = "normal", mean = 0.02, std = 0.005 }
[metrics]
E_final = "final(E)"
w1_peak = "max_abs(body_w1)"
[requirements]
w1_small = "w1_peak < 0.025"
"""

OSC = '''\
import casadi as ca
from generator import Model

DESCRIPTION = "a mass on a spring about x = 2 with a force c sqrt(x); output log(x)"


def build():
    m = Model("osc", DESCRIPTION)
    mass = m.parameter("m", 1.0, "kg", "mass (any sign: a negative one is not positive definite)")
    k = m.parameter("k", 1.0, "N/m", "stiffness", ">0")
    c = m.parameter("c", 0.0, "N/m^0.5", "force coefficient")
    x, xd = m.coordinate("body", "x", "m")
    m.add_kinetic_energy(0.5 * mass * xd ** 2)
    m.add_potential_energy(0.5 * k * (x - 2) ** 2)
    m.add_force(c * ca.sqrt(x + (1 - c) * 10), xd)     # NaN for c = 1 and x < 0 only
    m.add_output("logx", ca.log(x), "", "log of x")
    m.set_operating_point({"body_x": 2.0}, kind="equilibrium")
    return m
'''

FAIL = """\
model = "models/osc.py"
runs = 16
seed = 23
t_end = 20.0
dt = 0.1
[parameters]
k = { dist = "choice", values = [1.0, 1.0, 1.0, 1.0, -1.0, 1e10] }
m = { dist = "choice", values = [1.0, 1.0, -1.0] }
c = { dist = "choice", values = [0.0, 1.0] }
[init]
body_x = { dist = "choice", values = [1.5, -0.5] }
[metrics]
E_final = "final(E)"
logx_max = "max(logx)"
"""


@pytest.fixture(scope="module")
def client():
    """A local cluster of two single-threaded worker processes, shared by the module."""
    import logging
    from distributed import Client, LocalCluster
    cl = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.CRITICAL,
                      scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
    c = Client(cl)
    yield c
    c.close(timeout=20)
    cl.close(timeout=30)


def _write(tmp_path, text, name="campaign.toml"):
    f = tmp_path / name
    f.write_text(text)
    return f


def assert_identical(a, b):
    """Same rows, columns, dtypes and bits (NaN at the same places), wall time aside."""
    a, b = a.drop(columns="wall_s"), b.drop(columns="wall_s")
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    for c in a.columns:
        if a[c].dtype == np.float64:
            assert a[c].to_numpy().tobytes() == b[c].to_numpy().tobytes(), c


def _cli(args, timeout=240, **kw):
    return subprocess.run([PY, "-m", "generator", *args], cwd=kw.pop("cwd", ROOT), capture_output=True,
                          text=True, timeout=timeout, **kw)


def test_each_run_matches_the_closed_form(tmp_path, client):
    """Torque-free rigid body spinning at Omega about axis 3 with w1(0) given,
    w2(0) = 0: E = 1/2 (I1 w1(0)^2 + I3 Omega^2) at the run's own sampled
    values (energy conserved to ~1e-9 relative at rtol 1e-11), and
    max |w1| = |w1(0)| (w1^2 is extremal where w2 = 0, at t = 0; the grid
    holds t = 0).  The table, its order and its metadata are as documented."""
    f = _write(tmp_path, SPEC)
    out = tmp_path / "r.parquet"
    df = generator.montecarlo(str(f), client=client, output=str(out))
    assert list(df["run"]) == list(range(24))
    assert list(df.columns) == ["run", "status", "reason", "wall_s", "param.I1", "param.I2", "param.I3",
                                "param.Omega", "init.body_w1", "metric.E_final", "metric.w1_peak",
                                "req.w1_small"]
    assert (df["status"] == "ok").all() and (df["reason"] == "").all()
    E = 0.5 * (df["param.I1"] * df["init.body_w1"] ** 2 + df["param.I3"] * df["param.Omega"] ** 2)
    assert np.max(np.abs(df["metric.E_final"] / E - 1)) < 1e-9
    assert np.max(np.abs(df["metric.w1_peak"] / df["init.body_w1"].abs() - 1)) < 1e-8
    assert (df["req.w1_small"] == (df["metric.w1_peak"] < 0.025)).all()
    assert 0 < int(df["req.w1_small"].sum()) < 24          # both outcomes occur at this seed
    meta = results.read_meta(str(out))
    assert meta["spec_text"] == SPEC and meta["spec_hash"] == hashlib.sha256(SPEC.encode()).hexdigest()
    assert meta["seed"] == 11 and meta["generator_version"] == generator.__version__
    assert meta["model_hash"] == model_hash(generator.load("rigid_body"))
    assert meta["plant"] == "compiled" and meta["plant_info"]["libraries"]["nominal"]["key"]
    assert not os.path.exists(str(out) + ".parts")
    # the same campaign on CasADi's virtual machine: the same numbers to integration accuracy
    vm = generator.montecarlo(SPEC, client=client, compiled=False)
    assert np.max(np.abs(vm["metric.E_final"] / df["metric.E_final"] - 1)) < 1e-9
    assert (vm[[c for c in df.columns if c.startswith(("param.", "init."))]] ==
            df[[c for c in df.columns if c.startswith(("param.", "init."))]]).all().all()


def test_results_do_not_depend_on_workers_or_batches(tmp_path, client):
    """1 worker (its own local cluster), 2 workers with one run per task, and
    2 workers with 7 runs per task: bit-identical tables."""
    f = _write(tmp_path, SPEC)
    a = generator.montecarlo(str(f), workers=1, output=str(tmp_path / "a.parquet"))
    b = generator.montecarlo(str(f), client=client, output=str(tmp_path / "b.parquet"), batch=1)
    c = generator.montecarlo(str(f), client=client, output=str(tmp_path / "c.parquet"), batch=7)
    assert_identical(a, b)
    assert_identical(a, c)


def test_failures_are_rows_and_the_campaign_completes(tmp_path, client):
    """A model file (path relative to the spec) and choices that give every
    status: k < 0 is outside its domain (bad_param), m < 0 a mass matrix that
    is not positive definite, k = 1e10 a run far longer than the 2 s timeout,
    x(0) < 0 with c = 1 a NaN right-hand side (integration_failed), x(0) < 0
    with c = 0 a NaN output log(x) (nonfinite).  Ok runs: E = k (x0 - 2)^2 / 2."""
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "osc.py").write_text(OSC)
    f = _write(tmp_path, FAIL)
    t0 = time.perf_counter()
    df = generator.montecarlo(str(f), client=client, output=str(tmp_path / "r.parquet"), run_timeout=2.0)
    assert time.perf_counter() - t0 < 120
    assert len(df) == 16
    for _, r in df.iterrows():
        k, m, c, x0 = r["param.k"], r["param.m"], r["param.c"], r["init.body_x"]
        want = ("bad_param" if k < 0 else "mass_not_pd" if m < 0 else "timeout" if k > 10 else
                "integration_failed" if (x0 < 0 and c > 0) else "nonfinite" if x0 < 0 else "ok")
        assert r["status"] == want, (r.to_dict(), want)
        assert (r["reason"] == "") == (want == "ok")
        if want == "ok" and c == 0:
            assert r["metric.E_final"] == pytest.approx(0.5 * k * (x0 - 2) ** 2, rel=1e-8)
        if want == "timeout":
            assert "timeout of 2 s" in r["reason"] and r["wall_s"] >= 2.0
    assert set(df["status"]) == {"ok", "bad_param", "mass_not_pd", "timeout", "integration_failed", "nonfinite"}
    assert df["metric.E_final"][df["status"] == "bad_param"].isna().all()
    assert df["req.w1_small"].isna().all() if "req.w1_small" in df else True


def _executor_children():
    import psutil
    out = []
    for p in psutil.process_iter(["cmdline"]):
        cmd = p.info.get("cmdline") or []
        if "generator.app.montecarlo.executor" in cmd and p.ppid() != os.getpid():
            out.append(p)
    return out


def _busy_child(children, window=0.5):
    """A child process using the CPU (running a run)."""
    import psutil
    before = {}
    for p in children:
        try:
            before[p.pid] = sum(p.cpu_times()[:2])
        except psutil.Error:
            pass
    time.sleep(window)
    for p in children:
        try:
            if sum(p.cpu_times()[:2]) - before.get(p.pid, 1e9) > 0.3 * window:
                return p
        except psutil.Error:
            pass
    return None


def test_a_killed_run_process_is_a_crashed_row(tmp_path, client):
    """Runs of a few seconds (spin 1500-2000 rad/s); the process running one
    of them is killed (SIGKILL) mid-run, once the first run has finished: that
    run is a crashed row naming the signal, every other run is ok, and the
    campaign completes."""
    spec = SPEC.replace("runs = 24", "runs = 4").replace(
        'Omega = { dist = "uniform", low = 0.5, high = 1.5 }',
        'Omega = { dist = "uniform", low = 1500.0, high = 2000.0 }')
    f = _write(tmp_path, spec)
    killed = {}
    parts = pathlib.Path(str(tmp_path / "r.parquet") + ".parts")

    def killer():
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and not parts.is_dir():     # set up and running
            time.sleep(0.05)
        while time.monotonic() < deadline and "pid" not in killed:
            kids = [p for p in _executor_children()]
            p = _busy_child(kids) if kids else None
            if p is not None:
                killed["pid"] = p.pid
                os.kill(p.pid, signal.SIGKILL)
            time.sleep(0.1)
    th = threading.Thread(target=killer, daemon=True)
    th.start()
    df = generator.montecarlo(str(f), client=client, output=str(tmp_path / "r.parquet"), batch=1)
    th.join(timeout=100)
    assert "pid" in killed
    assert len(df) == 4
    crashed = df[df["status"] == "crashed"]
    assert len(crashed) == 1, df[["run", "status", "reason"]]
    assert "SIGKILL" in crashed["reason"].iloc[0]
    assert (df["status"][df["status"] != "crashed"] == "ok").all()


@pytest.mark.slow
def test_a_killed_worker_is_retried_and_changes_nothing(tmp_path, client):
    """A Dask worker process killed during the campaign: Dask reruns its batch
    elsewhere, every run is a row, and the table equals the undisturbed one."""
    import psutil
    f = _write(tmp_path, SPEC.replace('low = 0.5, high = 1.5', 'low = 100.0, high = 150.0'))
    ref = generator.montecarlo(str(f), client=client, output=str(tmp_path / "ref.parquet"), batch=2)
    pids = list(client.run(os.getpid).values())
    killed = {}
    parts = pathlib.Path(str(tmp_path / "r.parquet") + ".parts")

    def killer():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not parts.is_dir():
            time.sleep(0.05)
        while time.monotonic() < deadline and not killed:
            kids = [c for pid in pids if psutil.pid_exists(pid)
                    for c in psutil.Process(pid).children() if "executor" in " ".join(c.cmdline())]
            if kids and _busy_child(kids, 0.3):
                os.kill(pids[0], signal.SIGKILL)
                killed["pid"] = pids[0]
            time.sleep(0.05)
    th = threading.Thread(target=killer, daemon=True)
    th.start()
    df = generator.montecarlo(str(f), client=client, output=str(tmp_path / "r.parquet"), batch=2)
    th.join(timeout=70)
    assert killed
    assert_identical(ref, df)
    client.wait_for_workers(2, timeout=60)


def _wait_parts(parts, n, proc, timeout=120):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise AssertionError(f"campaign ended early: {proc.communicate()}")
        if parts.is_dir() and len([p for p in parts.iterdir() if p.name.startswith("part-")]) >= n:
            return
        time.sleep(0.1)
    raise AssertionError("no parts appeared")


SLOW = SPEC.replace("runs = 24", "runs = 30").replace('low = 0.5, high = 1.5', 'low = 100.0, high = 150.0')


def _interrupted(f, out, sig, extra):
    """Start a CLI campaign, send ``sig`` once two more parts exist; its exit status and stderr."""
    parts = pathlib.Path(str(out) + ".parts")
    before = len(list(parts.iterdir())) if parts.is_dir() else 0
    proc = subprocess.Popen([PY, "-m", "generator", "montecarlo", "run", str(f), "-o", str(out), "--batch", "1",
                             *extra], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_parts(parts, before + 2, proc)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            proc.kill()
    return proc.returncode, err


@pytest.mark.slow
def test_interrupt_and_resume_give_the_same_table(tmp_path, client, capsys):
    """SIGTERM after a few runs: exit 143, only complete part files remain
    (each a readable table of exactly the runs its name gives), no results
    file.  Without --resume, or with an edited spec, the parts are refused
    (exit 2, one line).  A --resume (on the module's cluster, through
    --scheduler) interrupted by SIGINT exits 130; the next --resume finishes,
    removes the parts, and the table equals an uninterrupted campaign's bit
    for bit."""
    f = _write(tmp_path, SLOW)
    out = tmp_path / "r.parquet"
    parts = pathlib.Path(str(out) + ".parts")
    address = client.scheduler.address
    rc, err = _interrupted(f, out, signal.SIGTERM, ["--workers", "1"])
    assert rc == 143, err
    assert not out.exists()

    def check_parts():
        names = [p.name for p in parts.iterdir()]
        assert names and all(n.startswith("part-") and n.endswith(".parquet") for n in names), names
        done = set()
        for p in parts.iterdir():
            t = pd.read_parquet(p)
            a, b, n = (int(v) for v in p.stem.split("-")[1:])
            assert len(t) == n and t["run"].min() == a and t["run"].max() == b
            done |= set(t["run"])
        assert 0 < len(done) < 30
        return done
    first = check_parts()
    from generator.app import cli
    assert cli.main(["montecarlo", "run", str(f), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "--resume" in err and len(err.splitlines()) == 1
    f.write_text(SLOW.replace("seed = 11", "seed = 12"))
    assert cli.main(["montecarlo", "run", str(f), "-o", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.strip()
    assert "spec changed" in err and len(err.splitlines()) == 1
    f.write_text(SLOW)
    rc, err = _interrupted(f, out, signal.SIGINT, ["--resume", "--scheduler", address])
    assert rc == 130, err
    assert check_parts() > first
    r = _cli(["montecarlo", "run", str(f), "-o", str(out), "--resume", "--scheduler", address])
    assert r.returncode == 0, r.stderr
    assert not parts.exists()
    resumed, _ = results.read(str(out))
    ref = generator.montecarlo(str(f), client=client, output=str(tmp_path / "ref.parquet"))
    assert_identical(ref, resumed)


@pytest.mark.slow
def test_scheduler_and_two_workers_on_localhost_match_the_local_cluster(tmp_path, client):
    """`dask scheduler` and `dask worker --nworkers 2 --nthreads 1` on
    127.0.0.1 (a cluster stand-in), the campaign through the CLI's
    --scheduler: the table is bit-identical to the local cluster's (two
    workers, the default on two CPUs; the worker count does not matter, see
    test_results_do_not_depend_on_workers_or_batches)."""
    f = _write(tmp_path, SPEC)
    sched_file = tmp_path / "scheduler.json"
    dask = [PY, "-m", "distributed.cli.dask_scheduler"]
    procs = [subprocess.Popen(dask + ["--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                      "--dashboard-address", "127.0.0.1:0", "--scheduler-file",
                                      str(sched_file)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              cwd=ROOT)]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        procs.append(subprocess.Popen([PY, "-m", "distributed.cli.dask_worker", address, "--nworkers", "2",
                                       "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT))
        r = _cli(["montecarlo", "run", str(f), "-o", str(tmp_path / "remote.parquet"), "--scheduler", address])
        assert r.returncode == 0, r.stderr
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
    local = generator.montecarlo(str(f), client=client, output=str(tmp_path / "local.parquet"))
    assert_identical(local, results.read(str(tmp_path / "remote.parquet"))[0])


def test_saved_trajectories_and_rerun(tmp_path, client, capsys):
    """--save-trajectories worst:3 saves the three runs with the largest
    w1_peak (the requirement's metric); failed saves the runs breaking it;
    `montecarlo rerun` repeats a run bit for bit and writes the same trajectory."""
    from generator.app import cli
    f = _write(tmp_path, SPEC)
    out = tmp_path / "r.parquet"
    df = generator.montecarlo(str(f), client=client, output=str(out), save_trajectories="worst:3",
                              trajectories=str(tmp_path / "worst"))
    worst = df.sort_values(["metric.w1_peak", "run"], ascending=[False, True])["run"][:3]
    assert sorted(os.listdir(tmp_path / "worst")) == sorted(f"run_{r:06d}.csv" for r in worst)
    df2 = generator.montecarlo(str(f), client=client, output=str(tmp_path / "r2.parquet"),
                               save_trajectories="failed", trajectories=str(tmp_path / "failed"))
    bad = df2["run"][~df2["req.w1_small"].astype(bool)]
    assert sorted(os.listdir(tmp_path / "failed")) == sorted(f"run_{r:06d}.csv" for r in bad)
    r = int(worst.iloc[0])
    assert cli.main(["montecarlo", "rerun", str(out), str(r), "-o", str(tmp_path / "again")]) == 0
    assert "identical to the stored row" in capsys.readouterr().out
    saved = pd.read_csv(tmp_path / "worst" / f"run_{r:06d}.csv")
    again = pd.read_csv(tmp_path / "again" / f"run_{r:06d}.csv")
    pd.testing.assert_frame_equal(saved, again, check_exact=True)
    row = json.loads((tmp_path / "again" / f"run_{r:06d}.json").read_text())
    assert row["metric.w1_peak"] == df["metric.w1_peak"][r]
    assert np.max(np.abs(saved["body_w1"])) == pytest.approx(df["metric.w1_peak"][r], rel=1e-15)
    assert cli.main(["montecarlo", "rerun", str(out), "99", "-o", str(tmp_path / "x")]) == 2


def test_progress_line(monkeypatch, capsys):
    """On a terminal: runs done, failed, runs per second and time left, redrawn on one line."""
    from generator.app import progress
    monkeypatch.setattr(progress, "enabled", lambda stream=None: True)
    bar = runner._Progress(10, 0)
    bar.update([{"status": "ok"}, {"status": "timeout"}], force=True)
    bar.close()
    err = capsys.readouterr().err
    assert "montecarlo 2/10 runs, 1 failed" in err and "runs/s" in err and "s left" in err
    assert err.endswith("\n") and "\r" in err
