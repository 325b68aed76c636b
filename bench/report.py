"""Wall time of ``python -m generator report`` for every catalogue variant
(models.VARIANTS): the whole command, from process start to index.html
(derivation, linearization, typesetting, the simulated response).  Target:
under 5 s each.  Usage: python bench/report.py [VARIANT ...]
"""
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TARGET = 5.0


def time_variant(name, opts, variant):
    """Seconds of one report run (None and the error text when it fails)."""
    argv = [sys.executable, "-m", "generator", "report", name, "--quiet"]
    for k, v in opts.items():
        argv += ["--option", f"{k}={v}"]
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        r = subprocess.run(argv + ["-o", os.path.join(tmp, variant)], cwd=ROOT, capture_output=True, text=True)
        dt = time.perf_counter() - t0
    return (dt, None) if r.returncode == 0 else (None, r.stderr.strip()[-300:])


def run(only=None, log=print):
    import models
    rows = []
    for name, opts, variant in models.VARIANTS:
        if only and variant not in only:
            continue
        dt, err = time_variant(name, opts, variant)
        rows.append({"variant": variant, "seconds": dt, "error": err})
        log(f"  report {variant}: " + (f"{dt:.2f} s" if dt is not None else f"failed: {err}"), file=sys.stderr)
    return rows


def table(rows):
    out = ["| variant | report (s) | < 5 s |", "|---|---|---|"]
    for r in rows:
        if r["seconds"] is None:
            out.append(f"| `{r['variant']}` | failed | — |")
        else:
            out.append(f"| `{r['variant']}` | {r['seconds']:.2f} | {'yes' if r['seconds'] < TARGET else 'no'} |")
    return "\n".join(out)


if __name__ == "__main__":
    print(table(run(set(sys.argv[1:]) or None)))
