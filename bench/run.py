"""`make bench`: every benchmark, side by side, printed as the README's tables.

Environment: BENCH_SYMPY_BUDGET (s per SymPy derivation, default 150),
BENCH_SYMPY_C_BUDGET (s per SymPy derive + C + compile, default 150),
BENCH_SKIP (comma-separated: derivation, pipeline, fe, evaluation, scaling, structured, report,
montecarlo),
BENCH_REPORT_TIMEOUT (s per report, default 300),
BENCH_COMPILE_BUDGET (s, pipeline compile, default 300), BENCH_FE_COMPILE_BUDGET (s, fe_spacecraft
compile, default 1500), BENCH_VARIANT_BUDGET (s per
catalogue variant compile, default 120), BENCH_MC_RUNS / BENCH_MC_RUNS1 (runs of the two- and
one-worker modi campaigns of bench/montecarlo.py, default 100 / 30).
"""
import os
import platform
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)


def machine():
    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    mem = ""
    try:
        with open("/proc/meminfo") as fh:
            kb = int(fh.readline().split()[1])
            mem = f", {kb / 2 ** 20:.0f} GiB RAM"
    except (OSError, ValueError, IndexError):
        pass
    cc = ""
    try:
        cc = subprocess.run(["cc", "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    except (OSError, IndexError):
        pass
    import casadi
    import sympy
    return (f"{cpu}, {os.cpu_count()} cores{mem}, {platform.system()} {platform.release()}, "
            f"Python {platform.python_version()}, CasADi {casadi.__version__}, SymPy {sympy.__version__}"
            + (f", {cc}" if cc else ""))


def main():
    import derivation
    import evaluation
    import fe
    import pipeline
    import scaling
    skip = set(filter(None, os.environ.get("BENCH_SKIP", "").split(",")))
    budget = float(os.environ.get("BENCH_SYMPY_BUDGET", "150"))
    cbudget = float(os.environ.get("BENCH_SYMPY_C_BUDGET", "150"))
    t0 = time.perf_counter()
    print(f"Machine: {machine()}\n", flush=True)
    deriv = None
    if "derivation" not in skip:
        print("## Derivation: mass matrix and forcing, hub + N beams (same Lagrangian)\n")
        deriv = derivation.run(budget)
        print(derivation.table(deriv, budget) + "\n", flush=True)
    if "pipeline" not in skip:
        print("## Model file to shared library (largest catalogue model)\n")
        print(pipeline.table(pipeline.run()) + "\n", flush=True)
    if "fe" not in skip:
        print("## FE bodies: fe_spacecraft from model file to shared library\n")
        print(fe.table(fe.run()) + "\n", flush=True)
    if "evaluation" not in skip:
        print("## Evaluation cost per catalogue variant (generated C in a C loop; CasADi VM)\n")
        print(evaluation.table(evaluation.catalogue_rows()) + "\n", flush=True)
    if "scaling" not in skip:
        print("## Scaling with DOF: hub + N beams, flexgen C vs CasADi VM vs SymPy-generated C\n")
        rows = scaling.run(cbudget)
        print(scaling.table(rows, cbudget) + "\n")
        path = scaling.plot(rows, deriv)
        print(f"Plot: {os.path.relpath(path, os.path.dirname(HERE))}\n")
    if "structured" not in skip:
        import structured
        print("## Structured path against straight-line C: hub + N add_beam beams (issue 14)\n")
        srows = structured.run(log=lambda line: None)
        print(structured.table(srows) + "\n", flush=True)
        path = structured.plot(srows)
        print(f"Plot: {os.path.relpath(path, os.path.dirname(HERE))}\n")
        print("### modi_deploying (the headline, cm_shift=on, and with the mass centre held), structured path\n")
        print(structured.HEADER.replace("| beams |", "| vehicle |") + "\n"
              + "\n".join(structured._line(r) for r in structured.modi_rows(log=lambda line: None)) + "\n",
              flush=True)
    if "report" not in skip:
        import report
        print("## Report: python -m generator report, every catalogue variant\n")
        print(report.table(report.run()) + "\n", flush=True)
    if "montecarlo" not in skip:
        import montecarlo
        print("## Dispersion campaigns: compiled plant, Dask throughput (modi_deploying)\n")
        s = montecarlo.single()
        c2 = montecarlo.campaign(int(os.environ.get("BENCH_MC_RUNS", "100")), 2)
        c1 = montecarlo.campaign(int(os.environ.get("BENCH_MC_RUNS1", "30")), 1)
        print(montecarlo.table(s, c2, c1) + "\n", flush=True)
    print(f"(total benchmark time {time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
