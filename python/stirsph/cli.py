"""The ``stirsph`` command.

    stirsph run CASE.toml [--out DIR] [--set section.key=value ...] [--dry-run] [--quiet]
    stirsph resume RUN_DIR [--quiet]
    stirsph compare RUN_A RUN_B
    stirsph sweep CASE.toml --grid section.key=v1,v2,... [--grid ...] [--set ...]
                  [--scheduler ADDRESS] [--workers N] [--out DIR]
    stirsph materials
    stirsph verify [NAME ...] [--fine] [--out DIR] [--no-run] [--docs]

Exit codes: 0 done; 1 internal error (such as a core that is not built); 2 bad input or usage
(the message on stderr, no traceback); 3 unstable or not converged (the diagnosis on stderr,
the last good checkpoint kept); 4 ``stirsph verify`` with a bound missed; 5 ``stirsph compare``
found a difference; ``stirsph sweep``: 0 every cell done, 3 some cell not; 130 after SIGINT and
143 after SIGTERM (the outputs written so far stay valid, and ``stirsph resume`` continues).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import __version__, materials
from .case import CaseError, load_case, resolved_toml

EXIT_OK, EXIT_INTERNAL, EXIT_USAGE, EXIT_UNSTABLE = 0, 1, 2, 3
#: ``stirsph verify``: some bound was missed.
EXIT_VERIFY_FAILED = 4
#: ``stirsph compare``: the two runs' results differ.
EXIT_DIFFERENT = 5


def _err(message: str) -> None:
    print(f"stirsph: {message}", file=sys.stderr)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``stirsph`` command."""
    parser = argparse.ArgumentParser(
        prog="stirsph", description="SPH simulation of friction stir welding.")
    parser.add_argument("--version", action="version", version=f"stirsph {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = sub.add_parser("run", help="run a case file", description="Run a case file.")
    run.add_argument("case", metavar="CASE.toml", help="the case file")
    run.add_argument("--out", metavar="DIR", type=Path,
                     help="run folder (default: runs/<case name>/ in the current folder)")
    run.add_argument("--set", dest="overrides", metavar="section.key=value", action="append",
                     default=[], help="override a case key (the value is read as TOML, else as "
                     "a plain string); may be repeated")
    run.add_argument("--dry-run", action="store_true",
                     help="print the resolved case and the stages of a step; write nothing")
    run.add_argument("--quiet", action="store_true", help="no progress bar, no summary line")
    run.set_defaults(func=cmd_run)

    resume = sub.add_parser("resume", help="continue a run from its last checkpoint",
                            description="Continue a run from its last checkpoint.")
    resume.add_argument("run_dir", metavar="RUN_DIR", type=Path, help="the run folder")
    resume.add_argument("--quiet", action="store_true", help="no progress bar, no summary line")
    resume.set_defaults(func=cmd_resume)

    comp = sub.add_parser("compare", help="compare two run folders bit for bit",
                          description="Compare the results of two run folders bit for bit "
                          "(time series, lines, VTU frames, figures, summary less its wall times); "
                          "exit code 0 when equal, 5 when they differ.")
    comp.add_argument("run_a", metavar="RUN_A", type=Path, help="a run folder")
    comp.add_argument("run_b", metavar="RUN_B", type=Path, help="another run folder")
    comp.set_defaults(func=cmd_compare)

    mats = sub.add_parser("materials", help="list the material library with its sources",
                          description="List the material library with its sources.")
    mats.set_defaults(func=cmd_materials)

    ver = sub.add_parser("verify", help="run the verification suite and write its reports",
                         description="Run the verification cases (cases/verify/) against their "
                         "exact solutions; exit code 0 only when every bound passed.")
    ver.add_argument("names", metavar="NAME", nargs="*",
                     help="cases to run (name or label, e.g. couette or V1; default: all)")
    ver.add_argument("--fine", action="store_true",
                     help="also run finer resolutions and report the observed order in dx")
    ver.add_argument("--out", metavar="DIR", type=Path, default=Path("runs/verify"),
                     help="output folder (default: runs/verify)")
    ver.add_argument("--no-run", dest="run", action="store_false",
                     help="evaluate the runs already in the output folder instead of running")
    ver.add_argument("--docs", action="store_true",
                     help="then write docs/validation.md (and docs/validation/) from the reports; "
                          "with NAMEs, only those cases' rows and sections are replaced")
    ver.set_defaults(func=cmd_verify)

    swp = sub.add_parser(
        "sweep", help="run every combination of a grid of case values (a process window) on Dask",
        description="Run every combination of the --grid values as an ordinary run folder under "
        "DIR, each as `stirsph run CASE --set ... --quiet` would (with RAYON_NUM_THREADS=1 unless "
        "it is set), as Dask tasks: on a local cluster of the machine's cores, or on the Dask "
        "scheduler at ADDRESS. Resumable: done cells of the same case are kept, interrupted ones "
        "resumed from their checkpoint. Writes DIR/sweep.csv (one row per cell) and maps of T_max, "
        "each probe's peak T, torque, power and heat input against the swept keys (1 or 2 keys), "
        "the cells that reached T_melt marked. Exit code 0 when every cell is done, 3 when some "
        "cell failed, 2 for bad input (nothing run).",
        epilog="example: stirsph sweep cases/paper-validation.toml --grid "
        "tool.angular_velocity=20,40,60 --grid tool.travel_speed=1e-3,2e-3")
    swp.add_argument("case", metavar="CASE.toml", help="the case file")
    swp.add_argument("--grid", metavar="section.key=v1,v2,...", action="append", default=[],
                     required=True, help="a swept key and its values (each read as --set reads "
                     "it; commas inside [...] do not split); repeat for each key")
    swp.add_argument("--set", dest="overrides", metavar="section.key=value", action="append",
                     default=[], help="override a case key in every cell; may be repeated")
    swp.add_argument("--scheduler", metavar="ADDRESS",
                     help="run on the Dask scheduler at ADDRESS (e.g. tcp://head:8786; its "
                     "workers need stirsph and the same paths) instead of a local cluster")
    swp.add_argument("--workers", metavar="N", type=int,
                     help="worker processes of the local cluster (default: the number of cores)")
    swp.add_argument("--out", metavar="DIR", type=Path,
                     help="sweep folder (default: runs/sweep-<case name>/ in the current folder)")
    swp.set_defaults(func=cmd_sweep)
    return parser


def _report(summary: dict, run_dir: Path, quiet: bool) -> int:
    """Prints how a run ended and returns its exit code."""
    from .run import exit_code

    for warning in summary.get("warnings", []):
        _err(f"warning: {warning}")
    status, t = summary.get("status"), summary.get("t_s")
    if status == "done":
        if not quiet:
            T_max = summary.get("T_max_C")
            T_text = f", T_max {T_max:.1f} C" if isinstance(T_max, (int, float)) else ""
            print(f"done: t = {t:g} s, {summary.get('steps')} steps{T_text}, "
                  f"{summary.get('wall_time_s', 0.0):.1f} s wall time; outputs in {run_dir}")
    elif status == "unstable":
        _err(f"unstable after t = {t:g} s: {summary.get('diagnosis')}")
        _err(f"outputs up to the last good state are in {run_dir}; the last good checkpoint "
             "is kept")
    elif status == "interrupted":
        _err(f"{summary.get('signal')} at t = {t:g} s: outputs and a checkpoint written; "
             f"continue with `stirsph resume {run_dir}`")
    return exit_code(summary)


def cmd_run(args: argparse.Namespace) -> int:
    """``stirsph run``: validate (before touching the disk), then run or print the dry run."""
    from .run import new_simulation, run_case

    case = load_case(args.case, args.overrides)
    out = args.out if args.out is not None else Path("runs") / case["name"]
    if args.dry_run:
        print(resolved_toml(case, __version__, args.case), end="")
        sim = new_simulation(case)
        print(f"\n# run folder: {out}\n# stages of one step, in order:")
        for i, stage in enumerate(sim.stages(), start=1):
            print(f"#   {i:2d}. {stage}")
        return EXIT_OK
    summary = run_case(case, out, progress=not args.quiet, source=args.case)
    return _report(summary, out, args.quiet)


def cmd_resume(args: argparse.Namespace) -> int:
    """``stirsph resume``: continue from the last checkpoint."""
    from .run import resume

    summary = resume(args.run_dir, progress=not args.quiet)
    return _report(summary, args.run_dir, args.quiet)


def cmd_compare(args: argparse.Namespace) -> int:
    """``stirsph compare``: every difference of the two runs' results, one a line."""
    from .compare import compare_runs

    for d in (args.run_a, args.run_b):
        if not (d / "case.resolved.toml").is_file():
            raise CaseError(f"{d}: not a run folder (no case.resolved.toml)")
    diffs = compare_runs(args.run_a, args.run_b)
    for line in diffs:
        print(line)
    print(f"{args.run_a} and {args.run_b}: "
          + ("bitwise equal results" if not diffs else f"{len(diffs)} differences"))
    return EXIT_DIFFERENT if diffs else EXIT_OK


def cmd_materials(args: argparse.Namespace) -> int:
    """``stirsph materials``: the library, each entry with its values and sources."""
    print(f"material library ({materials.library_path()}); use material.library = \"NAME\"\n")
    print(materials.describe(), end="")
    return EXIT_OK


def cmd_verify(args: argparse.Namespace) -> int:
    """``stirsph verify``: run the cases, write the reports; 0 only when every bound passed."""
    from .verify import report, runner

    result = runner.verify(args.names or None, fine=args.fine, out=args.out, run=args.run)
    names = [runner.by_name(n).name for n in args.names] if args.names else None
    if args.docs:
        # A run of some cases replaces only their rows and sections of the page.
        path = report.write_docs(args.out, only=names)
        print(f"wrote {path}")
    ok = runner.all_passed(result, names)
    print(f"verification: {'every bound passed' if ok else 'some bounds FAILED'}; "
          f"reports in {args.out}")
    return EXIT_OK if ok else EXIT_VERIFY_FAILED


def cmd_sweep(args: argparse.Namespace) -> int:
    """``stirsph sweep``: the grid validated (every cell's case) before anything runs, then the
    cells on Dask; 0 when every cell is done, 3 when some cell is not (each reported)."""
    from .sweep import SweepStopped, parse_grid, sweep

    try:
        rows = sweep(args.case, parse_grid(args.grid), out=args.out, overrides=args.overrides,
                     scheduler=args.scheduler, workers=args.workers)
    except SweepStopped as e:
        _err(f"{e}: the running cells were stopped with a checkpoint; run the same sweep "
             "again to resume them")
        return 128 + e.signum
    failed = [r for r in rows if r["status"] != "done"]
    if failed:
        _err(f"{len(failed)} of {len(rows)} cells not done: "
             + ", ".join(f"{r['folder']} (exit code {r['exit_code']})" for r in failed))
    return EXIT_UNSTABLE if failed else EXIT_OK


def main(argv: list[str] | None = None) -> int:
    """Runs the command line ``argv`` (default: ``sys.argv[1:]``) and returns the exit code."""
    from .run import CoreMissing

    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse: usage errors (2), --help and --version (0)
        return e.code if isinstance(e.code, int) else EXIT_USAGE
    try:
        return args.func(args)
    except CaseError as e:
        lines = e.problems
        source = getattr(args, "case", None)
        where = f"error in {source}" if source and not lines[0].startswith(source) else "error"
        if len(lines) == 1:
            _err(f"{where}: {lines[0]}")
        else:
            _err(f"{where}:")
            for line in lines:
                print(f"  {line}", file=sys.stderr)
        return EXIT_USAGE
    except CoreMissing as e:
        _err(str(e))
        return EXIT_INTERNAL
    except KeyboardInterrupt:
        _err("interrupted")
        return 130


if __name__ == "__main__":
    sys.exit(main())
