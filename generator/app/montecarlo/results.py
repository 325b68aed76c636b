"""The results table: its columns, the crash-safe part files and the final parquet file.

Columns, in order: ``run`` (int64), ``status`` and ``reason`` (strings),
``wall_s`` (float64), ``param.<name>``, ``init.<name>``, ``metric.<name>``
(float64) and ``req.<name>`` (boolean, null when the run did not finish).
Rows are sorted by run.  The file's key-value metadata ``flexgen.montecarlo``
is a JSON object: ``spec_text``, ``spec_hash``, ``spec_path``, ``seed``,
``runs``, ``generator_version``, ``casadi_version``, ``model_hash`` (one
hash, or ``{structural values: hash}`` when a structural parameter is
dispersed), ``plant`` (``vm`` or ``compiled``), ``input_file`` (``path``,
``sha256``, ``hold``; null without one) and ``controller`` (``ref``,
``control_period``, ``source_sha256``; null without one).  ``spec_hash`` is
the sha256 of the spec text, and of the input file's and the controller
module's sha256 when the spec names them (:mod:`.inputs`).

Each finished batch is a part file ``RESULTS.parquet.parts/part-<first>-<last>-<n>.parquet``
written to a temporary name and renamed into place, so the folder only ever
holds complete parts; :func:`finalize` writes the whole table the same way
and then removes the folder.
"""
import contextlib
import json
import os
import shutil
import tempfile

META_KEY = b"flexgen.montecarlo"


def columns(spec):
    """``[(name, kind)]`` of the table of ``spec``; kind in int, str, float, bool."""
    cols = [("run", "int"), ("status", "str"), ("reason", "str"), ("wall_s", "float")]
    cols += [(f"param.{n}", "float") for n in spec.param_names()]
    cols += [(f"init.{n}", "float") for n in spec.init_columns]
    cols += [(f"metric.{n}", "float") for n in spec.metrics]
    cols += [(f"req.{n}", "bool") for n in spec.requirements]
    return cols


def table(spec, rows, meta=None):
    """A pyarrow Table of ``rows`` (dicts), sorted by run, with ``meta`` (a dict) as metadata."""
    import pyarrow as pa
    types = {"int": pa.int64(), "str": pa.string(), "float": pa.float64(), "bool": pa.bool_()}
    rows = sorted(rows, key=lambda r: r["run"])
    cols = columns(spec)
    arrays = [pa.array([r.get(n) for r in rows], type=types[k]) for n, k in cols]
    t = pa.Table.from_arrays(arrays, names=[n for n, _ in cols])
    if meta is not None:
        t = t.replace_schema_metadata({META_KEY: json.dumps(meta, sort_keys=True).encode()})
    return t


def _write_atomic(tbl, path):
    """Write a parquet table under a temporary name, then rename it to ``path``."""
    import pyarrow.parquet as pq
    d = os.path.dirname(os.path.abspath(path)) or "."
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".parquet", dir=d)
    os.close(fd)
    try:
        pq.write_table(tbl, tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def parts_dir(output):
    """The folder of the part files of results file ``output``."""
    return os.path.abspath(output) + ".parts"


def write_part(spec, output, rows, meta):
    """One complete part file of ``rows``; returns its path."""
    d = parts_dir(output)
    os.makedirs(d, exist_ok=True)
    runs = sorted(r["run"] for r in rows)
    path = os.path.join(d, f"part-{runs[0]:09d}-{runs[-1]:09d}-{len(runs)}.parquet")
    _write_atomic(table(spec, rows, meta), path)
    return path


def read_meta(path):
    """The ``flexgen.montecarlo`` metadata of a parquet file (None if absent)."""
    import pyarrow.parquet as pq
    md = pq.read_schema(path).metadata or {}
    if META_KEY not in md:
        return None
    return json.loads(md[META_KEY])


def read_parts(output):
    """``(rows, metas)`` of the part files of ``output`` (none: empty lists).
    Temporary files of an interrupted write are ignored (and removed)."""
    import pyarrow.parquet as pq
    d = parts_dir(output)
    rows, metas = [], []
    if not os.path.isdir(d):
        return rows, metas
    for name in sorted(os.listdir(d)):
        p = os.path.join(d, name)
        if name.startswith(".tmp-"):
            with contextlib.suppress(OSError):
                os.unlink(p)
            continue
        if not (name.startswith("part-") and name.endswith(".parquet")):
            continue
        metas.append(read_meta(p))
        rows += pq.read_table(p).to_pylist()
    return rows, metas


def finalize(spec, output, rows, meta):
    """Write the whole table to ``output`` atomically, then remove the parts."""
    out = os.path.abspath(output)
    os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
    _write_atomic(table(spec, rows, meta), out)
    shutil.rmtree(parts_dir(output), ignore_errors=True)
    return out


def read(path):
    """``(DataFrame, meta)`` of a results file."""
    import pyarrow.parquet as pq
    from .spec import SpecError
    try:
        t = pq.read_table(path)
    except (OSError, ValueError) as exc:
        raise SpecError(f"cannot read results file {path}: {str(exc).splitlines()[0]}") from None
    md = (t.schema.metadata or {}).get(META_KEY)
    if md is None:
        raise SpecError(f"{path} is not a flexgen campaign results file (no {META_KEY.decode()} metadata)")
    return t.to_pandas(types_mapper=_types), json.loads(md)


def _types(pa_type):
    """Nullable pandas dtypes for booleans (requirements may be null)."""
    import pandas as pd
    import pyarrow as pa
    if pa_type == pa.bool_():
        return pd.BooleanDtype()
    return None


def write_trajectory(path, traj):
    """A run's trajectory (the executor's plain-array form) as CSV: ``t``,
    the states, the outputs, ``T, V, E, jacobi``; written atomically."""
    import csv
    import io
    from ...core.fileio import write_text
    names = list(traj["names"]) + list(traj["output_names"]) + ["T", "V", "E", "jacobi"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["t"] + names)
    y = traj["y"]
    for k in range(len(traj["t"])):
        vals = [traj["t"][k]] + list(traj["x"][k]) + (list(y[k]) if y is not None else []) + \
            [traj["energy"][e][k] for e in ("T", "V", "E", "jacobi")]
        w.writerow([repr(float(v)) for v in vals])
    write_text(path, buf.getvalue())
