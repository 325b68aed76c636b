"""Running a campaign on Dask.

The client draws every sample (cheap, deterministic), sends runs to the
workers in batches, writes each finished batch as a part file and, at the
end, the whole table.  Workers are processes with one thread each: by
default a ``LocalCluster`` on 127.0.0.1 with one worker per CPU this process
may use, or an existing cluster (``scheduler``, or a ``distributed.Client``).
A worker runs its batches through its :class:`~.executor.Executor` (one
child process holding the model and integrator, built once).

Batches: with ``batch`` fixed, ``batch`` runs per task; by default the first
tasks hold one run each and later ones as many as take about
:data:`TASK_SECONDS` at the median run time seen so far (at most a quarter
of the remaining runs per worker, so the end of the campaign balances).
Nothing about batching, the number of workers, the order in which batches
finish or an interruption can change a row (wall time aside): a run's
values are drawn from its own streams and its integration depends on them
only.

A batch whose worker died is retried by Dask; one that keeps killing
workers (``KilledWorker``) is split into single runs, and a single run that
does is a ``crashed`` row.
"""
import math
import os
import shutil
import sys
import tempfile
import time

from ... import __version__
from .. import progress
from . import results
from .executor import CampaignSetupError, worker_executor
from .spec import SpecError

#: Target duration of one task (s): long enough that scheduling overhead is small.
TASK_SECONDS = 2.0
SAVE_MODES = ("failed", "all", "worst")


def cpus():
    """The CPUs this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def parse_save(text):
    """``(mode, n)`` of ``--save-trajectories``: failed, all or worst:N."""
    if text is None:
        return None
    if text in ("failed", "all"):
        return text, None
    if text.startswith("worst:"):
        try:
            n = int(text.split(":", 1)[1])
        except ValueError:
            n = 0
        if n >= 1:
            return "worst", n
    raise SpecError(f"--save-trajectories must be failed, all or worst:N (N >= 1), got {text!r}")


def run_batch(job, items, run_timeout, keep):
    """The Dask task: rows (and trajectories when ``keep`` is ``"all"`` or
    ``"failed"``) of ``items`` = ``[(run, values)]``."""
    ex = worker_executor()
    hashes = ex.ensure(job)
    rows, trajs = [], {}
    for run, values in items:
        row, traj = ex.run(job, run, values, run_timeout, trajectory=keep is not None)
        rows.append(row)
        if traj is not None and (keep == "all" or failed(row)):
            trajs[run] = traj
    return {"rows": rows, "trajectories": trajs, "hashes": {_key_text(k): h for k, h in hashes.items()}}


def failed(row):
    """A run that did not finish, or broke a requirement."""
    return row["status"] != "ok" or any(v is False for k, v in row.items() if k.startswith("req."))


def _key_text(key):
    """Structural values as text, the key of a model hash in the metadata."""
    return ",".join(f"{n}={v!r}" for n, v in key) or "nominal"


class _Progress:
    """One redrawn line on a terminal: runs done, failed, runs per second, time left."""

    def __init__(self, total, done):
        self.total, self.done0, self.done, self.failed = total, done, done, 0
        self.t0 = time.perf_counter()
        self.show = progress.enabled()
        self.last = 0.0

    def update(self, rows, force=False):
        self.done += len(rows)
        self.failed += sum(r["status"] != "ok" for r in rows)
        now = time.perf_counter()
        if not self.show or (now - self.last < 0.2 and not force):
            return
        self.last = now
        rate = (self.done - self.done0) / max(1e-9, now - self.t0)
        left = (self.total - self.done) / rate if rate > 0 else math.inf
        eta = f"{left:.0f} s left" if math.isfinite(left) else "--"
        sys.stderr.write(f"\r\x1b[2K{progress.PREFIX}montecarlo {self.done}/{self.total} runs, "
                         f"{self.failed} failed, {rate:.3g} runs/s, {eta}")
        sys.stderr.flush()

    def close(self):
        if self.show:
            self.update([], force=True)
            sys.stderr.write("\n")
            sys.stderr.flush()


def _check_parts(spec, output, resume):
    """Rows and metadata of existing parts; refuse them without --resume or for another spec."""
    rows, metas = results.read_parts(output)
    if (rows or os.path.isdir(results.parts_dir(output))) and not resume:
        if rows:
            raise SpecError(f"{results.parts_dir(output)} holds the parts of an unfinished campaign: "
                            "continue it with --resume (resume=True) or remove the folder")
    for m in metas:
        if m is None or m.get("spec_hash") != spec.hash:
            raise SpecError(f"cannot resume: the spec changed since the parts in "
                            f"{results.parts_dir(output)} were written (spec hash "
                            f"{(m or {}).get('spec_hash', '?')[:12]} there, {spec.hash[:12]} now); "
                            "rerun without --resume into another output or remove the folder")
    return rows, metas


def metadata(spec, hashes, plant):
    """The results file's metadata (see :mod:`.results`)."""
    import casadi
    h = dict(sorted(hashes.items()))
    return {"spec_text": spec.text, "spec_hash": spec.hash, "spec_path": spec.path and os.path.abspath(spec.path),
            "base_dir": spec.base_dir, "seed": spec.seed, "runs": spec.runs,
            "generator_version": __version__, "casadi_version": casadi.__version__,
            "model_hash": next(iter(h.values())) if len(h) == 1 else h,
            "model_hashes": h, "plant": (plant or {}).get("kind", "vm"), "plant_info": plant_meta(plant),
            **spec.input_spec.meta()}


def run(spec, output=None, client=None, workers=None, scheduler=None, batch=None, run_timeout=600.0,
        resume=False, save=None, trajectories=None, plant=None):
    """Run campaign ``spec`` (a validated :class:`Spec`); returns the results as
    a pandas DataFrame, also written to ``output`` (a parquet path; None: a
    temporary file, removed).  ``plant``: a plant description for the workers
    (None: the virtual machine).  See the module docstring."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise SpecError(f"workers must be an integer >= 1, got {workers!r}")
    if batch is not None and (isinstance(batch, bool) or not isinstance(batch, int) or batch < 1):
        raise SpecError(f"batch must be an integer >= 1, got {batch!r}")
    if not (isinstance(run_timeout, (int, float)) and run_timeout > 0):
        raise SpecError(f"the run timeout must be > 0 s, got {run_timeout!r}")
    if sum(x is not None for x in (client, scheduler, workers)) > 1:
        raise SpecError("give at most one of client, scheduler and workers")
    save = parse_save(save) if isinstance(save, str) or save is None else save
    if save and not trajectories:
        raise SpecError("--save-trajectories needs --trajectories DIR")
    if save and save[0] == "worst" and not spec.metrics:
        raise SpecError("--save-trajectories worst:N needs a metric in [metrics]")
    tmp = None
    if output is None:
        tmp = tempfile.mkdtemp(prefix="flexgen-mc-")
        output = os.path.join(tmp, "results.parquet")
    _check_output(output)
    try:
        return _run(spec, output, client, workers, scheduler, batch, float(run_timeout), resume, save,
                    trajectories, plant)
    finally:
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)


def _run(spec, output, client, workers, scheduler, batch, run_timeout, resume, save, traj_dir, plant):
    """The campaign after its arguments are checked (see :func:`run`)."""
    from . import results as res
    if resume and not os.path.isdir(res.parts_dir(output)) and os.path.exists(output):
        meta = res.read_meta(output)
        if meta and meta.get("spec_hash") == spec.hash:
            return res.read(output)[0]          # already complete
    old_rows, metas = _check_parts(spec, output, resume)
    done = {r["run"] for r in old_rows}
    todo = [r for r in range(spec.runs) if r not in done]
    hashes = {}
    for m in metas:
        hashes.update(m.get("model_hashes", {}))
    all_runs = list(range(spec.runs))
    samples = spec.samples(all_runs) if all_runs else {}
    values = {r: {n: float(a[r]) for n, a in samples.items()} for r in todo}
    keys = spec.structural_keys()
    job = {"key": spec.hash + "|" + plant_id(plant), "spec_text": spec.text, "spec_path": spec.path,
           "base_dir": spec.base_dir, "keys": [list(map(list, k)) for k in keys], "plant": plant}
    keep = save[0] if save and save[0] in ("all", "failed") else None
    meta_parts = {"spec_hash": spec.hash}
    if traj_dir:
        os.makedirs(traj_dir, exist_ok=True)
    new_rows = []
    if todo:
        with _cluster(client, workers, scheduler) as cl:
            new_rows = _schedule(cl, spec, output, job, todo, values, batch, run_timeout, keep, traj_dir,
                                 hashes, meta_parts, len(done))
            if save and save[0] == "worst":
                _save_worst(cl, spec, job, old_rows + new_rows, values_for(spec, samples), save[1],
                            run_timeout, traj_dir)
    meta = metadata(spec, hashes, plant)
    results.finalize(spec, output, old_rows + new_rows, meta)
    return results.read(output)[0]


def plant_id(plant):
    """A short text naming the plant: ``vm`` or the library keys."""
    if not plant:
        return "vm"
    return ",".join(v["key"][:16] for _, v in sorted(plant["libraries"].items()))


def plant_meta(plant):
    """The plant description without the library bytes (for the file's metadata)."""
    if not plant:
        return None
    return {"kind": plant["kind"], "platform": plant["platform"],
            "libraries": {k: {n: v for n, v in lib.items() if n != "data"}
                          for k, lib in plant["libraries"].items()}}


def values_for(spec, samples):
    """A function run -> its sampled values."""
    return lambda r: {n: float(a[r]) for n, a in samples.items()}


class _cluster:
    """The Dask client of a campaign (and its LocalCluster, closed on exit)."""

    def __init__(self, client, workers, scheduler):
        self.given, self.workers, self.scheduler = client, workers, scheduler
        self.cluster = self.client = None

    def __enter__(self):
        import logging
        from distributed import Client, LocalCluster
        if self.given is not None:
            self.client = self.given
        elif self.scheduler:
            try:
                self.client = Client(self.scheduler, timeout=30)
            except (OSError, TimeoutError) as exc:
                raise SpecError(f"cannot connect to the Dask scheduler {self.scheduler}: "
                                f"{str(exc).splitlines()[0]}") from None
        else:
            n = self.workers or cpus()
            # everything on the loopback interface; no dashboard (its HTTP server on a free port);
            # the workers ignore SIGINT (worker_init): Ctrl-C stops the campaign from this process
            self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                                        dashboard_address=None, silence_logs=logging.CRITICAL,
                                        scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                                        preload=["generator.app.montecarlo.worker_init"])
            self.client = Client(self.cluster)
        self.client.wait_for_workers(1, timeout=120)
        return self.client

    def __exit__(self, *exc):
        if self.given is None and self.client is not None:
            try:
                self.client.close(timeout=10)
            except Exception:
                pass
        if self.cluster is not None:
            try:
                self.cluster.close(timeout=20)
            except Exception:
                pass
        return False


def _check_output(output):
    """The results file's folder is writable and the name is not a folder (one-line errors)."""
    from ...core.fileio import _writable_dir
    if os.path.isdir(output):
        raise SpecError(f"the results file {output} is a folder; give a file name such as results.parquet")
    _writable_dir(os.path.dirname(os.path.abspath(output)))


def _nworkers(client):
    """The number of workers of ``client``'s cluster (at least 1)."""
    try:
        info = client.scheduler_info(n_workers=-1)
    except TypeError:                    # older distributed: every worker is listed
        info = client.scheduler_info()
    return max(1, len(info["workers"]))


def _schedule(client, spec, output, job, todo, values, batch, run_timeout, keep, traj_dir, hashes, meta,
              ndone):
    """Submit ``todo`` in batches, write each finished batch as a part; returns the new rows."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker
    nw = _nworkers(client)
    queue = list(todo)
    walls = []
    rows_out = []
    bar = _Progress(spec.runs, ndone)
    ac = as_completed()
    pending = {}
    tries = {}

    job_f = client.scatter(job, broadcast=True, hash=False)     # sent once per worker (library bytes)

    def submit(items):
        fut = client.submit(run_batch, job_f, items, run_timeout, keep, pure=False)
        pending[fut] = items
        ac.add(fut)

    def size():
        if batch:
            return batch
        if not walls:
            return 1
        med = sorted(walls[-200:])[len(walls[-200:]) // 2]
        want = math.ceil(TASK_SECONDS / max(med, 1e-6))
        return max(1, min(want, math.ceil(len(queue) / (4 * nw))))

    def fill():
        while queue and len(pending) < 2 * nw:
            n = size()
            items = [(r, values[r]) for r in queue[:n]]
            del queue[:n]
            submit(items)

    try:
        fill()
        for fut in ac:
            items = pending.pop(fut)
            try:
                out = fut.result()
            except CampaignSetupError:
                raise
            except KilledWorker as exc:
                if len(items) > 1:
                    for it in items:
                        submit([it])
                    continue
                out = {"rows": [_crashed(spec, items[0], f"its worker died repeatedly ({exc})")],
                       "trajectories": {}, "hashes": {}}
            except Exception as exc:         # a lost connection, a worker restarted: split, then retry once
                tries[items[0][0]] = tries.get(items[0][0], 0) + 1
                if len(items) > 1 or tries[items[0][0]] < 2:
                    for it in items:
                        submit([it])
                    continue
                out = {"rows": [_crashed(spec, items[0], f"{type(exc).__name__}: {exc}")],
                       "trajectories": {}, "hashes": {}}
            hashes.update(out["hashes"])
            rows = out["rows"]
            results.write_part(spec, output, rows, dict(meta, model_hashes=dict(hashes)))
            rows_out += rows
            walls += [r["wall_s"] for r in rows if r["status"] == "ok"]
            for run, traj in out["trajectories"].items():
                results.write_trajectory(os.path.join(traj_dir, f"run_{run:06d}.csv"), traj)
            bar.update(rows)
            fill()
    except BaseException:
        for fut in list(pending):
            fut.cancel()
        raise
    finally:
        bar.close()
    return rows_out


def _crashed(spec, item, reason):
    """The crashed row of ``item`` = (run, values)."""
    from .evaluate import base_row
    row = base_row(spec, *item)
    row.update(status="crashed", reason=reason.splitlines()[0][:500])
    return row


def worst_runs(spec, rows, n):
    """The ``n`` ok runs with the worst value of the first requirement's metric
    (largest for ``<``/``<=``, smallest for ``>``/``>=``), or of the first
    metric (largest) without requirements; ties by run."""
    if spec.requirements:
        r = next(iter(spec.requirements.values()))
        metric, sign = r.metric, (1.0 if r.op in ("<", "<=") else -1.0)
    else:
        metric, sign = next(iter(spec.metrics)), 1.0
    ok = [row for row in rows if row["status"] == "ok"]
    ok.sort(key=lambda row: (-sign * row[f"metric.{metric}"], row["run"]))
    return [row["run"] for row in ok[:n]]


def _save_worst(client, spec, job, rows, values, n, run_timeout, traj_dir):
    """Run the ``n`` worst runs again and save their trajectories."""
    runs = worst_runs(spec, rows, n)
    if not runs:
        return
    fut = client.submit(run_batch, job, [(r, values(r)) for r in runs], run_timeout, "all", pure=False)
    for run, traj in fut.result()["trajectories"].items():
        results.write_trajectory(os.path.join(traj_dir, f"run_{run:06d}.csv"), traj)
