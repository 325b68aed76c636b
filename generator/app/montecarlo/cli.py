"""``python -m generator montecarlo run|summary|rerun`` (README "Monte Carlo campaigns").

:func:`add_parser` registers the subcommand on the main parser's
subparsers; :func:`main` runs it.  Exit status: 0 when the campaign
completed (failed runs are data), 2 for a bad spec or argument (one line),
130 on Ctrl-C and 143 on SIGTERM (the CLI's signal handling; complete part
files are kept for ``--resume``).
"""
import argparse
import sys


def _integer_at_least(what, low):
    """An argparse type: an integer >= ``low``."""
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} needs an integer >= {low}, got {text!r}") from None
        if v < low:
            raise argparse.ArgumentTypeError(f"{what} must be >= {low}, got {v}")
        return v
    return parse


def _seconds(text):
    """An argparse type: a finite number of seconds > 0."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--run-timeout needs a number of seconds, got {text!r}") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"--run-timeout must be a finite number > 0, got {text!r}")
    return v


def add_parser(sub, common=None):
    """Add ``montecarlo`` and its three commands to ``sub`` (argparse
    subparsers); ``common``: a parent parser of the global options."""
    parents = [common] if common is not None else []
    mc = sub.add_parser("montecarlo", help="dispersion campaigns on Dask: run, summary, rerun",
                        description="dispersion campaigns on Dask: run, summary, rerun", parents=parents)
    cmds = mc.add_subparsers(dest="mc_cmd", required=True, metavar="run|summary|rerun",
                             help="run a campaign, summarize its results, or repeat one run")
    r = cmds.add_parser("run", help="run a campaign spec (TOML) into a parquet results file",
                        description="run a campaign spec (TOML) into a parquet results file", parents=parents)
    r.add_argument("spec", metavar="SPEC.toml", help="the campaign spec (README 'Monte Carlo campaigns')")
    r.add_argument("-o", "--output", required=True, metavar="RESULTS.parquet",
                   help="the results table (parquet); its parts go to RESULTS.parquet.parts/ meanwhile")
    g = r.add_mutually_exclusive_group()
    g.add_argument("--workers", type=_integer_at_least("--workers", 1), metavar="N",
                   help="local worker processes (default: the CPUs this process may use)")
    g.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://host:8786")
    r.add_argument("--batch", type=_integer_at_least("--batch", 1), metavar="B",
                   help="runs per task (default: about 2 s of work)")
    r.add_argument("--run-timeout", type=_seconds, default=600.0, metavar="S",
                   help="seconds after which a run is stopped and recorded as timeout (default 600)")
    r.add_argument("--resume", action="store_true", help="continue from RESULTS.parquet.parts/")
    r.add_argument("--save-trajectories", metavar="failed|worst:N|all",
                   help="save the trajectories of the failed runs, the N worst or all (CSV)")
    r.add_argument("--trajectories", metavar="DIR", help="folder of the saved trajectories (CSV)")
    r.add_argument("--vm", action="store_true",
                   help="integrate on CasADi's virtual machine instead of the compiled plant")
    s = cmds.add_parser("summary", help="statistics of a results file",
                        description="statistics of a results file", parents=parents)
    s.add_argument("results", metavar="RESULTS.parquet", help="a results file of montecarlo run")
    s.add_argument("--json", action="store_true", help="one JSON object instead of tables")
    s.add_argument("--plot", metavar="DIR", help="write histograms and scatter plots (PNG) into DIR")
    e = cmds.add_parser("rerun", help="repeat one run exactly and save its trajectory",
                        description="repeat one run exactly and save its trajectory", parents=parents)
    e.add_argument("results", metavar="RESULTS.parquet", help="a results file of montecarlo run")
    e.add_argument("run", type=_integer_at_least("RUN", 0), metavar="RUN", help="the run index (the table's run column)")
    e.add_argument("-o", "--output", required=True, metavar="DIR",
                   help="folder of run_<RUN>.csv (trajectory) and run_<RUN>.json (row)")
    return mc


def main(args):
    """Run ``args.mc_cmd``; returns None (success) or raises FlexgenError / KeyboardInterrupt."""
    from .. import progress
    if args.mc_cmd == "run":
        from .api import montecarlo
        if args.save_trajectories and not args.trajectories:
            from .spec import SpecError          # here: spec imports scipy.stats (2 s of every command's start)
            raise SpecError("--save-trajectories needs --trajectories DIR")
        df = montecarlo(args.spec, workers=args.workers, output=args.output, resume=args.resume,
                        scheduler=args.scheduler, batch=args.batch, run_timeout=args.run_timeout,
                        save_trajectories=args.save_trajectories, trajectories=args.trajectories,
                        compiled=not args.vm)
        counts = df["status"].value_counts()
        if not args.quiet:
            print(f"wrote {args.output}: {len(df)} runs (" +
                  ", ".join(f"{k} {int(v)}" for k, v in sorted(counts.items())) + ")")
        return
    from . import results, summary
    if args.mc_cmd == "summary":
        df, meta = results.read(args.results)
        s = summary.summarize(df, meta)
        if args.plot:
            with progress.stage(f"plotting into {args.plot}"):
                s["plots"] = summary.plot(df, s, args.plot)
        sys.stdout.write(summary.to_json(s) + "\n" if args.json else summary.text(s))
        return
    from .api import rerun
    row, same = rerun(args.results, args.run, args.output)
    if not args.quiet:
        print(f"run {args.run}: {row['status']}{' (' + row['reason'] + ')' if row['reason'] else ''}; "
              f"{'identical to' if same else 'DIFFERS from'} the stored row; wrote {args.output}")
