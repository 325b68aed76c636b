"""Issue 14: the structured path against the straight-line one, on a rigid
hub (quaternion attitude) with N radial ``add_beam`` beams, 2 modes per
bending direction, roots and axes all different (bench/structured_prototype.py's
vehicle; 7 + 8 N states).

For each N and path the vehicle is exported as a variant (build, equations,
C: the "generate" time), every C unit is compiled on its own at the
optimization level its Makefile uses (wall time and peak memory of the
compiler, from getrusage of a wrapper process), and the public C functions
are timed in a C loop (bench/ctiming.py's harness: rhs, dense jac, jvp, vjp,
us per call).  The straight-line path is only built up to OLD_MAX beams: its
Jacobian unit grows as n^2 and beyond ~55 states takes minutes and GBs to
compile.  Writes the log-log plot docs/img/structured.png with the fitted
exponents.  Usage: python bench/structured.py [N ...]
"""
import json
import os
import shlex
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import ctiming  # noqa: E402
import structured_prototype  # noqa: E402

SIZES = (2, 6, 12, 24)
#: Harness runs per row (the best is reported).
REPEATS = 3
OLD_MAX = 6
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PLOT = os.path.join(ROOT, "docs", "img", "structured.png")
#: Runs a compiler command and prints its wall time (s) and peak resident
#: memory (MB): getrusage of the children of this wrapper, so per unit.
_WRAP = ("import resource, subprocess, sys, time, json; t = time.perf_counter(); "
         "r = subprocess.run(sys.argv[1:], capture_output=True, text=True); "
         "print(json.dumps([r.returncode, time.perf_counter() - t, "
         "resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024, r.stderr[-2000:]]))")


def _compile(src, include, obj):
    cmd = ctiming.find_compiler() + list(ctiming.SHARED_FLAGS) + [ctiming.default_opt(src), f"-I{include}", "-c",
                                                                  src, "-o", obj]
    rc, secs, mb, err = json.loads(subprocess.run([sys.executable, "-c", _WRAP] + cmd, capture_output=True,
                                                  text=True, check=True).stdout)
    if rc:
        raise RuntimeError(f"{shlex.join(cmd)}: {err}")
    return secs, mb


def point(N, structured_path, build=None, label=None):
    """One row: sizes, generate, compile and per-call figures (``build``:
    the model, hub + N beams when None; ``label`` its name in the table)."""
    from generator.app import export
    from generator.core import structured
    saved = structured.MIN_STATES
    structured.MIN_STATES = 0 if structured_path else 10 ** 9
    try:
        v = f"hub{N}" if build is None else "modi"
        with tempfile.TemporaryDirectory(prefix=f"bench-structured-{v}-") as d:
            t0 = time.perf_counter()
            m = structured_prototype.global_model(N) if build is None else build()
            export.write_variant(m, d, v)
            gen = time.perf_counter() - t0
            srcs = [os.path.join(d, n) for n in ctiming.variant_sources(d)]
            units = {}
            for s in srcs:
                units[os.path.basename(s)] = (os.path.getsize(s),) + _compile(s, d, s + ".o")
            hsrc = os.path.join(d, "bench_harness.c")
            with open(hsrc, "w") as fh:
                fh.write(ctiming.HARNESS.replace("{v}", v).replace("{V}", v.upper()).replace("{kick}", "0.05"))
            cc = ctiming.find_compiler()
            exe = os.path.join(d, "bench_harness")
            subprocess.run(cc + ["-std=c99", "-O2", f"-I{d}", "-c", hsrc, "-o", hsrc + ".o"], check=True)
            subprocess.run(cc + ["-o", exe, hsrc + ".o"] + [s + ".o" for s in srcs] + ["-lm"], check=True)
            # the best of three runs of the harness (each the best of five loops): the
            # shared host's timings drift by up to 2x over seconds
            runs = [ctiming.run_harness(exe) for _ in range(REPEATS)]
            calls = {k: min(r[k] for r in runs) for k in runs[0]}
    finally:
        structured.MIN_STATES = saved
    return {"N": N if label is None else label, "nx": m.x.numel(),
            "path": "structured" if structured_path else "straight-line",
            "generate_s": gen, "units": units, **{k: calls[k] / 1e3 for k in ("rhs", "jac", "jvp", "vjp")}}


#: modi_deploying (docs/structured.md): (cm_shift, beams, beam_modes per
#: bending direction).  ``on`` is the headline, the shifting mass centre
#: coupling every beam (the auxiliary velocity of the structured path);
#: ``off`` holds the mass centre at O_r.
MODI = tuple(("on", nb, k) for nb, k in ((2, 2), (6, 2), (6, 4), (6, 6))) \
    + tuple(("off", nb, k) for nb, k in ((2, 2), (6, 2), (6, 4), (6, 6)))


def modi_rows(configs=MODI, log=print):
    """The modi rows, structured path only (the straight-line C of 6 x 4
    cannot be compiled in practice: the README's frozen table)."""
    import generator
    rows = []
    for cm, nb, k in configs:
        r = point(None, True, lambda: generator.load("modi_deploying", cm_shift=cm, n_beams=nb, beam_modes=k),
                  f"modi {nb} x {k}, cm_shift={cm}")
        log(_line(r))
        rows.append(r)
    return rows


def run(sizes=SIZES, log=print):
    rows = []
    for N in sizes:
        for path in ((True, False) if N <= OLD_MAX else (True,)):
            r = point(N, path)
            log(_line(r))
            rows.append(r)
    return rows


def _line(r):
    u = r["units"]
    total = sum(b for b, _, _ in u.values())
    worst = max(u.items(), key=lambda kv: kv[1][1])
    unit = worst[0][:-2].split("_casadi")
    unit = "api" if len(unit) == 1 else (unit[1].lstrip("_") or "base")
    return (f"| {r['N']} | {r['nx']} | {r['path']} | {total / 1e3:.0f} | "
            f"{max(b for b, _, _ in u.values()) / 1e3:.0f} | {r['generate_s']:.1f} | "
            f"{worst[1][1]:.1f} ({unit}) | "
            f"{max(mb for _, _, mb in u.values()):.0f} | {r['rhs']:.2f} | {r['jvp']:.2f} "
            f"({r['jvp'] / r['rhs']:.1f}x) | {r['vjp']:.2f} ({r['vjp'] / r['rhs']:.1f}x) | {r['jac']:.1f} |")


HEADER = ("| beams | states | path | C total (KB) | largest unit (KB) | generate (s) | slowest unit compile (s) | "
          "peak compiler memory (MB) | rhs (us) | jvp (us) | vjp (us) | dense jac (us) |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|---|")


def table(rows):
    return HEADER + "\n" + "\n".join(_line(r) for r in rows) + "\n\n" + exponents(rows)


def _fit(rows, key):
    s = [r for r in rows if r["path"] == "structured"]
    if len(s) < 2:
        return float("nan")
    x = np.log([r["nx"] for r in s])
    y = np.log([key(r) for r in s])
    return float(np.polyfit(x, y, 1)[0])


def _total(r):
    return sum(b for b, _, _ in r["units"].values())


def exponents(rows):
    return ("Structured path, fitted exponents against the number of states: C total n^{:.2f}, "
            "rhs n^{:.2f}, jvp n^{:.2f}, vjp n^{:.2f}, dense jac n^{:.2f}.".format(
                _fit(rows, _total), _fit(rows, lambda r: r["rhs"]), _fit(rows, lambda r: r["jvp"]),
                _fit(rows, lambda r: r["vjp"]), _fit(rows, lambda r: r["jac"])))


def plot(rows, path=PLOT):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for label, style in (("structured", "o-"), ("straight-line", "s--")):
        s = [r for r in rows if r["path"] == label]
        if not s:
            continue
        n = [r["nx"] for r in s]
        a1.loglog(n, [_total(r) / 1e3 for r in s], style, label=label)
        for key in ("rhs", "jac"):
            a2.loglog(n, [r[key] for r in s], style, label=f"{key}, {label}")
    a1.set_xlabel("states")
    a1.set_ylabel("generated C (KB)")
    a2.set_xlabel("states")
    a2.set_ylabel("us per call")
    for a in (a1, a2):
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle("hub + N beams: structured vs straight-line generated C")
    fig.tight_layout()
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)
    return path


if __name__ == "__main__":
    sizes = tuple(int(a) for a in sys.argv[1:]) or SIZES
    print(HEADER)
    rows = run(sizes)
    print("\n" + exponents(rows))
    print("plot:", plot(rows))
    print(HEADER.replace("| beams |", "| vehicle |"))
    modi_rows()
