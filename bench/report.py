"""Time of ``python -m generator report`` for every catalogue variant
(models.VARIANTS): the whole command, from process start to index.html
(imports, derivation, linearization, typesetting, mode shapes, the simulated
response).  Wall time, the target (under 5 s each: what the user waits),
and the CPU time of the process and its children (user + system; the
response simulation runs in a forked child on the second core while the
parent typesets, so CPU exceeds wall on a 2-core machine).  A run past BENCH_REPORT_TIMEOUT seconds (default 300) is stopped
and reported as such.  Usage: python bench/report.py [VARIANT ...]
"""
import os
import resource
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TARGET = 5.0


def _children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def time_variant(name, opts, variant, timeout):
    """``{"wall", "cpu", "error"}`` of one report run."""
    argv = [sys.executable, "-m", "generator", "report", name, "--quiet"]
    for k, v in opts.items():
        argv += ["--option", f"{k}={v}"]
    with tempfile.TemporaryDirectory() as tmp:
        c0, t0 = _children_cpu(), time.perf_counter()
        try:
            r = subprocess.run(argv + ["-o", os.path.join(tmp, variant)], cwd=ROOT, capture_output=True,
                               text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return {"wall": None, "cpu": None, "error": f"> {timeout:g} s (stopped)"}
        wall, cpu = time.perf_counter() - t0, _children_cpu() - c0
    if r.returncode:
        return {"wall": wall, "cpu": cpu, "error": r.stderr.strip()[-300:]}
    return {"wall": wall, "cpu": cpu, "error": None}


def run(only=None, log=print, timeout=None):
    import models
    timeout = float(os.environ.get("BENCH_REPORT_TIMEOUT", "300")) if timeout is None else timeout
    rows = []
    for name, opts, variant in models.VARIANTS:
        if only and variant not in only:
            continue
        r = dict(time_variant(name, opts, variant, timeout), variant=variant)
        rows.append(r)
        log(f"  report {variant}: " + (r["error"] or f"{r['wall']:.2f} s wall, {r['cpu']:.2f} s CPU"),
            file=sys.stderr, flush=True)
    return rows


def table(rows):
    out = ["| variant | report wall (s) | report CPU (s) | wall < 5 s |", "|---|---|---|---|"]
    for r in rows:
        if r["error"]:
            out.append(f"| `{r['variant']}` | {r['error']} | — | no |")
        else:
            ok = "yes" if r["wall"] < TARGET else "no"
            out.append(f"| `{r['variant']}` | {r['wall']:.2f} | {r['cpu']:.2f} | {ok} |")
    return "\n".join(out)


if __name__ == "__main__":
    print(table(run(set(sys.argv[1:]) or None)))
