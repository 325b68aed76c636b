"""The Python entry points: :func:`montecarlo` and :func:`rerun`.

Dask starts worker processes with ``spawn``, which imports the calling
script again: call :func:`montecarlo` under ``if __name__ == "__main__":``
in a script (not needed in notebooks or the CLI).
"""
import math
import os


def _spec(spec):
    """A :class:`Spec` from a Spec, a TOML file path or TOML text."""
    from . import spec as sp
    if isinstance(spec, sp.Spec):
        return spec
    if isinstance(spec, os.PathLike) or (isinstance(spec, str) and "\n" not in spec and "=" not in spec):
        return sp.load(os.fspath(spec))
    if isinstance(spec, str):
        return sp.parse(spec)
    raise sp.SpecError(f"spec must be a TOML file path or TOML text, got {type(spec).__name__}")


def montecarlo(spec, client=None, workers=None, output=None, resume=False, *, scheduler=None, batch=None,
               run_timeout=600.0, save_trajectories=None, trajectories=None, compiled=True):
    """Run the dispersion campaign ``spec`` (a TOML file path, or TOML text
    whose model paths are relative to the working directory) and return its
    results table as a pandas DataFrame (README "Monte Carlo campaigns").

    ``client``: a ``distributed.Client`` to run on; else ``scheduler`` (an
    address) or a local cluster of ``workers`` processes (default: the CPUs
    this process may use).  ``output``: the parquet file to write (None: not
    kept); ``resume=True`` continues from its part files.  ``batch``: runs
    per task (default: sized to about two seconds); ``run_timeout`` (s);
    ``save_trajectories`` ("failed", "all", "worst:N") into folder
    ``trajectories``.  ``compiled``: integrate the compiled plant (falls back
    to the virtual machine with a warning when it cannot be built);
    ``False``: CasADi's virtual machine."""
    from . import plant, runner
    s = _spec(spec)
    info = plant.campaign_plant(s) if compiled else None
    return runner.run(s, output, client=client, workers=workers, scheduler=scheduler, batch=batch,
                      run_timeout=run_timeout, resume=resume, save=save_trajectories,
                      trajectories=trajectories, plant=info)


def rerun(results_path, run, output_dir):
    """Repeat run ``run`` of a results file in this process, exactly as the
    campaign ran it (same spec, samples and plant), and write its trajectory
    ``run_<run>.csv`` and row ``run_<run>.json`` into ``output_dir``.  Returns
    ``(row, identical)``: ``identical`` is whether the row equals the stored
    one bit for bit (wall time aside)."""
    import json
    from ...core.fileio import _writable_dir, write_text
    from . import results
    from .evaluate import Context
    from .plant import plant_factory
    from .spec import SpecError, parse
    df, meta = results.read(results_path)
    if isinstance(run, bool) or not isinstance(run, int) or not 0 <= run < meta["runs"]:
        raise SpecError(f"run must be an integer in [0, {meta['runs'] - 1}], got {run!r}")
    s = parse(meta["spec_text"], path=meta.get("spec_path"), base_dir=meta.get("base_dir"))
    if meta.get("spec_hash") not in (None, s.hash):
        raise SpecError(f"cannot rerun from {results_path}: the campaign's input file or controller "
                        "module changed since it ran (its sha256 differs)")
    values = {n: float(a[0]) for n, a in s.samples([run]).items()}
    info = meta.get("plant_info")
    ctx = Context(s, plant_factory(info))
    row, traj = ctx.run(run, values, trajectory=True)
    folder = _writable_dir(output_dir)
    if traj is not None:
        key = tuple((n, row[f"param.{n}"]) for n in s.structural)
        m = ctx.variant(key).model
        results.write_trajectory(os.path.join(folder, f"run_{run:06d}.csv"),
                                 {"t": traj.t, "x": traj.x, "names": traj.names, "energy": traj.energy,
                                  "y": traj.y, "output_names": list(m.output_names)})
    write_text(os.path.join(folder, f"run_{run:06d}.json"),
               json.dumps({k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()},
                          indent=1) + "\n")
    stored = df[df["run"] == run]
    identical = False
    if len(stored) == 1:
        old = stored.iloc[0].to_dict()
        identical = all(_same(old.get(k), v) for k, v in row.items() if k != "wall_s")
    return row, identical


def _same(a, b):
    """Whether a stored value and a new one are the same (floats bit for bit, NaN equal)."""
    import numpy as np
    try:
        import pandas as pd
        if a is pd.NA:
            a = None
    except ImportError:
        pass
    if a is None or b is None:
        return a is None and b is None
    if isinstance(b, float):
        a = float(a)
        return (math.isnan(a) and math.isnan(b)) or np.float64(a).tobytes() == np.float64(b).tobytes()
    if isinstance(b, bool):
        return bool(a) == b
    return a == b
