"""fe_spacecraft (issue 18: FE bodies) from model file to shared library: the
build (FE assembly, reduction, invariants), the derivation of M and f, the
generation of C, the compilation of the units (in parallel, -O1 above 256
KB) and the cost per call of rhs, jac, jvp and vjp in a C loop.  Not in the
catalogue's generated/ (its C is over the per-variant budget), so exported
here.  Usage: python bench/fe.py
"""
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(__file__))
import ctiming  # noqa: E402

MODEL = "fe_spacecraft"


def run(budget=None):
    """Build, derive, generate, compile (``BENCH_FE_COMPILE_BUDGET`` s,
    default 1500: the 8.6 MB jac unit at -O1 is the long pole) and time
    fe_spacecraft at its default options."""
    import generator
    from generator.app import export
    budget = float(os.environ.get("BENCH_FE_COMPILE_BUDGET", "1500")) if budget is None else budget
    t0 = time.perf_counter()
    m = generator.load(MODEL)
    t_build = time.perf_counter() - t0
    t1 = time.perf_counter()
    eq = m.equations()
    _ = (eq.M, eq.f, eq.xdot)
    t_derive = time.perf_counter() - t1
    t2 = time.perf_counter()
    files = export.variant_files(m, MODEL)
    t_emit = time.perf_counter() - t2
    with tempfile.TemporaryDirectory(prefix="bench-fe-") as d:
        for fn, text in files.items():
            with open(os.path.join(d, fn), "w") as fh:
                fh.write(text)
        sizes = {fn: os.path.getsize(os.path.join(d, fn)) for fn in files}
        ev = ctiming.time_directory(d, MODEL, timeout=budget)
    return {"nx": eq.nx, "build_s": t_build, "derive_s": t_derive, "emit_s": t_emit, "sizes": sizes,
            "rhs_ops": m.functions()["rhs"].n_instructions(), **ev}


def table(r):
    total = sum(v for k, v in r["sizes"].items() if k.endswith((".c", ".h")))
    comp = f"> {r['timeout']:.0f} (not finished)" if "timeout" in r else f"{r['compile_s']:.2f}"
    out = [f"Model: `{MODEL}` (defaults), {r['nx']} states, rhs {r['rhs_ops']} CasADi instructions.", "",
           "| step | time (s) |", "|---|---|",
           f"| build (FE assembly, reduction, invariants) | {r['build_s']:.2f} |",
           f"| derive M, f | {r['derive_s']:.2f} |",
           f"| generate C (rhs, jac, jvp, vjp, linearize, ...) | {r['emit_s']:.2f} |",
           f"| compile the units ({r['opt']}, {os.cpu_count()} at once) | {comp} |", ""]
    if "rhs" in r:
        out += ["| evaluation | per call (µs) | / rhs |", "|---|---|---|"]
        for k in ("rhs", "jac", "jvp", "vjp"):
            out.append(f"| {k} | {r[k] / 1000:.2f} | {r[k] / r['rhs']:.1f} |")
        out.append("")
    out.append(f"Generated C: {total / 1024:.0f} KB (" + ", ".join(
        f"`{k}` {v / 1024:.0f} KB" for k, v in sorted(r["sizes"].items()) if k.endswith(".c")) + ").")
    return "\n".join(out)


if __name__ == "__main__":
    print(table(run()))
