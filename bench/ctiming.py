"""Time generated C functions in a C loop (no Python or ctypes overhead).

:func:`time_variant` writes a flexgen variant with the exporter's public API
(``generator.app.export.write_variant``), compiles its two units the way
``generator.codegen`` does (``compile_library``'s flags and its -O choice:
-O2, -O1 for a CasADi unit above 256 KB) plus a small harness, and runs the
harness: each function is called in a loop long enough to take >= 50 ms,
five times, and the best ns per call is reported.  The state is the model's
operating point plus a deterministic perturbation (or a deterministic
pseudo-random state for models without one), the parameters the defaults.
"""
import os
import shlex
import subprocess
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

from generator.app import export
from generator.codegen.build import SHARED_FLAGS, default_opt, find_compiler, variant_sources

TIMER = r"""
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <time.h>
static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
static volatile double sink;
#define TIME(label, call, out)                                           \
  do {                                                                 \
    long n_ = 1, k_;                                                   \
    int r_;                                                            \
    double best_ = 1e300, t0_;                                         \
    for (;;) {                                                         \
      t0_ = now();                                                     \
      for (k_ = 0; k_ < n_; k_++) { call; sink += (out); }             \
      if (now() - t0_ > 0.05) break;                                   \
      n_ *= 2;                                                         \
    }                                                                  \
    for (r_ = 0; r_ < 5; r_++) {                                       \
      t0_ = now();                                                     \
      for (k_ = 0; k_ < n_; k_++) { call; sink += (out); }             \
      if ((now() - t0_) / n_ < best_) best_ = (now() - t0_) / n_;      \
    }                                                                  \
    printf("%s %.6g\n", label, best_ * 1e9);                           \
  } while (0)
"""

HARNESS = TIMER + r"""
#include "{v}.h"
#define NX {V}_NX
static double work[{V}_WORK_SIZE + 1];
static double x[NX], u[{V}_NU + 1], p[{V}_NP + 1], xd[NX], dx[NX], dxd[NX];
static double jx[NX * NX + 1], ju[NX * {V}_NU + 1], jp[NX * {V}_NP + 1];
static double xb[NX], ub[{V}_NU + 1], pb[{V}_NP + 1], xbar[NX];
int main(void)
{
  int k, st;
  {v}_default_params(p);
  {v}_operating_point_w(p, x, u, work);
  for (k = 0; k < NX; k++) {
    x[k] += {kick} * sin(1.7 * k + 0.3);
    dx[k] = cos(0.9 * k + 0.1);
    xbar[k] = sin(1.3 * k + 0.7);
  }
  for (k = 0; k < {V}_NU; k++) u[k] = 0.1 * sin(k + 1.0);
  st = {v}_rhs_w(0.0, x, u, p, xd, work);
  if (st) { printf("status %d\n", st); return 1; }
  TIME("rhs", {v}_rhs_w(0.0, x, u, p, xd, work), xd[0]);
  TIME("jac", {v}_jac_w(0.0, x, u, p, jx, ju, jp, work), jx[0]);
  TIME("jvp", {v}_jvp_w(0.0, x, u, p, dx, NULL, NULL, xd, dxd, work), dxd[0]);
  TIME("vjp", {v}_vjp_w(0.0, x, u, p, xbar, xb, ub, pb, work), xb[0]);
  return 0;
}
"""


class CompileTimeout(RuntimeError):
    """A unit did not compile within the benchmark's budget."""


def _cc(args, what, timeout=None):
    try:
        r = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise CompileTimeout(f"{what}: more than {timeout:.0f} s") from None
    if r.returncode != 0:
        raise RuntimeError(f"{what} failed: {r.stdout[-2000:]}{r.stderr[-2000:]}")


def compile_units(sources, include, out_dir, harness_src, exe, opt=None, timeout=None):
    """Compile the units (default_opt each, unless ``opt``; as many at once as
    there are cores, as ``make -j`` would) and the harness at -O2, link
    ``exe``; returns the wall time of compiling the units (s).  ``timeout``:
    budget (s) for each unit, else :class:`CompileTimeout`."""
    cc = find_compiler()
    objs = [os.path.join(out_dir, os.path.basename(src) + ".o") for src in sources]
    t0 = time.perf_counter()
    # the largest first, so that the wall time is close to the longest unit
    order = sorted(range(len(sources)), key=lambda k: -os.path.getsize(sources[k]))
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        jobs = [pool.submit(_cc, cc + list(SHARED_FLAGS) + [opt or default_opt(sources[k]),
                                                              f"-I{include}", "-c", sources[k],
                                                              "-o", objs[k]],
                            f"compiling {os.path.basename(sources[k])}", timeout) for k in order]
        for j in jobs:
            j.result()
    t_units = time.perf_counter() - t0
    hobj = os.path.join(out_dir, "harness.o")
    _cc(cc + ["-std=c99", "-O2", f"-I{include}", "-c", harness_src, "-o", hobj], "compiling harness")
    _cc(cc + ["-o", exe, hobj] + objs + ["-lm"], "linking harness")
    return t_units


def run_harness(exe):
    r = subprocess.run([exe], capture_output=True, text=True, timeout=600)
    if r.returncode != 0:
        raise RuntimeError(f"{exe}: {r.stdout}{r.stderr}")
    out = {}
    for line in r.stdout.splitlines():
        k, v = line.split()
        out[k] = float(v)
    return out


def time_directory(d, variant, kick=0.05, timeout=None):
    """Compile the variant written in ``d`` with the harness and time it.
    On a compile timeout: ``{"timeout": budget}`` plus the sizes."""
    srcs = [os.path.join(d, n) for n in variant_sources(d)]
    res = {"size_api": os.path.getsize(srcs[0]),
           "size_casadi": sum(os.path.getsize(s) for s in srcs[1:]),
           "opt": "/".join(sorted({default_opt(s) for s in srcs[1:]})),
           "cc": shlex.join(find_compiler())}
    hsrc = os.path.join(d, "bench_harness.c")
    with open(hsrc, "w") as fh:
        fh.write(HARNESS.replace("{v}", variant).replace("{V}", variant.upper())
                 .replace("{kick}", repr(float(kick))))
    exe = os.path.join(d, "bench_harness")
    try:
        res["compile_s"] = compile_units(srcs, d, d, hsrc, exe, timeout=timeout)
    except CompileTimeout:
        res["timeout"] = timeout
        return res
    res.update(run_harness(exe))
    return res


def time_variant(model, variant, kick=0.05, workdir=None, timeout=None):
    """``{rhs, jac, jvp, vjp}`` ns per call, the unit sizes (bytes) and the
    compile time of the two units (s) for ``model`` exported as ``variant``
    (``{"timeout": ...}`` instead of the times when compiling exceeds it)."""
    with tempfile.TemporaryDirectory(prefix=f"bench-{variant}-", dir=workdir) as d:
        t0 = time.perf_counter()
        export.write_variant(model, d, variant)
        t_emit = time.perf_counter() - t0
        res = time_directory(d, variant, kick, timeout)
        res["emit_s"] = t_emit
    return res


def time_casadi_functions(funs, values, workdir=None, opt=None):
    """ns per call of CasADi Functions compiled from CasADi's own
    CodeGenerator (one unit per function, default_opt each): ``funs`` maps a
    name to a Function, ``values`` maps it to the list of its numeric inputs.
    Returns ``{name: ns}`` and ``{name: unit bytes}``."""
    import casadi as ca
    import numpy as np
    with tempfile.TemporaryDirectory(prefix="bench-casadi-", dir=workdir) as d:
        srcs, calls, decls = [], [], []
        for name, f in funs.items():
            cg = ca.CodeGenerator(f"u_{name}", {"casadi_int": "int", "with_header": False,
                                                "avoid_stack": True, "prefix": f"u_{name}"})
            cg.add(f)
            cg.generate(d + os.sep)
            srcs.append(os.path.join(d, f"u_{name}.c"))
            fname = f.name()
            ins = values[name]
            data = []
            for k, v in enumerate(ins):
                v = np.asarray(v, float).ravel()
                data.append(f"static const double {name}_in{k}[] = {{ {', '.join(repr(float(a)) for a in v) or '0'} }};")
            outs = [f"static double {name}_out{k}[{max(1, f.nnz_out(k))}];" for k in range(f.n_out())]
            decls += data + outs + [
                f"int {fname}(const double** arg, double** res, int* iw, double* w, int mem);",
                f"static double {name}_w[{max(1, f.sz_w())}]; static int {name}_iw[{max(1, f.sz_iw())}];",
                f"static const double* {name}_arg[{max(1, f.sz_arg())}];",
                f"static double* {name}_res[{max(1, f.sz_res())}];"]
            setup = [f"  {name}_arg[{k}] = {name}_in{k};" for k in range(len(ins))]
            setup += [f"  {name}_res[{k}] = {name}_out{k};" for k in range(f.n_out())]
            calls.append("\n".join(setup) + f'\n  TIME("{name}", {fname}({name}_arg, {name}_res, '
                         f"{name}_iw, {name}_w, 0), {name}_out0[0]);")
        hsrc = os.path.join(d, "harness.c")
        with open(hsrc, "w") as fh:
            fh.write(TIMER + "\n".join(decls) + "\nint main(void)\n{\n" + "\n".join(calls)
                     + "\n  return 0;\n}\n")
        exe = os.path.join(d, "harness")
        t_cc = compile_units(srcs, d, d, hsrc, exe, opt=opt)
        res = run_harness(exe)
        sizes = {name: os.path.getsize(s) for name, s in zip(funs, srcs)}
    return res, sizes, t_cc


def time_casadi_vm(f, values, n=None):
    """ns per evaluation of CasADi Function ``f`` in CasADi's own virtual
    machine: ``f.map(n)`` evaluated once on n copies (the Python call overhead
    is amortized over n), best of 5."""
    import numpy as np
    if n is None:
        n = max(20, min(1000, int(2e6 / max(1, f.n_instructions()))))
    import casadi as ca
    F = f.map(n)
    args = [ca.DM(np.tile(np.asarray(v, float).reshape(-1, 1), (1, n))) for v in values]
    F(*args)
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        F(*args)
        best = min(best, time.perf_counter() - t0)
    return best / n * 1e9
