"""The ``tcscframe`` command line: ``plugins [NAME]``, ``schema result|experiment``,
``validate FILE...``, ``run FILE [--out DIR]``, ``sites FILE [--out FILE]``,
``study FILE [--out DIR] [--jobs N] [--executor ...] [--resume]``.

User errors (:class:`tcscframe.errors.TcscframeError`) are printed as one line each (for
configuration errors ``FILE:LINE: dotted.path: message``) and exit with the error's code; any
other exception is a bug: its traceback is printed, then ``tcscframe: internal error``, and the
exit status is 1. SIGINT exits with 130 and SIGTERM with 143 (also when a library turned the
signal into another error), both after removing the run's staging folder
(``docs/guarantees.md``).
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import signal
import sys
import threading
from pathlib import Path

from .errors import ConfigurationError, ExitCode, TcscframeError, Terminated


def _print_table(rows, columns, stream):
    widths = {c: max(len(c), *(len(str(r.get(c, ""))) for r in rows)) if rows else len(c)
              for c in columns}
    print("  ".join(c.upper().ljust(widths[c]) for c in columns), file=stream)
    for row in rows:
        print("  ".join(str(row.get(c, "")).ljust(widths[c]) for c in columns).rstrip(),
              file=stream)


def cmd_plugins(args, stream=None) -> int:
    stream = stream or sys.stdout
    from .registry import get_registry

    registry = get_registry()
    if args.name:
        from .describe import describe_plugin

        lines = describe_plugin(registry, args.name)
        if not lines:
            from .errors import PluginError

            raise PluginError(f"no plugin called {args.name!r}; 'tcscframe plugins' lists them")
        print("\n".join(lines), file=stream)
        return ExitCode.OK
    rows = registry.table()
    for row in rows:
        if row["licence"]:
            row["status"] = f"{row['status']}; {row['licence']}"
    _print_table(rows, ["kind", "name", "distribution", "version", "status"], stream)
    if registry.conflicts:
        print("\nNAME CONFLICTS (experiments using these names are refused):", file=stream)
        for conflict in registry.conflicts.values():
            print(f"  {conflict.message}", file=stream)
    if registry.broken:
        print("\nBROKEN PLUGINS (not loaded):", file=stream)
        for broken in registry.broken:
            print(f"  {broken.source} ({broken.distribution or 'unknown distribution'}): "
                  f"{broken.error}", file=stream)
    # a broken or conflicting plugin is an installation to repair: scripts and CI see it
    return ExitCode.CONFIGURATION if registry.broken or registry.conflicts else ExitCode.OK


def cmd_schema(args, stream=None) -> int:
    import json

    from .describe import experiment_schema, result_schema

    schema = result_schema() if args.which == "result" else experiment_schema()
    print(json.dumps(schema, indent=2), file=stream or sys.stdout)
    return ExitCode.OK


def cmd_validate(args, stream=None) -> int:
    stream = stream or sys.stdout
    from .schema import load_experiment

    status = ExitCode.OK
    for file in args.files:
        try:
            load_experiment(file)
            print(f"{file}: ok", file=stream)
        except ConfigurationError as exc:
            for line in exc.format_lines():
                print(line, file=sys.stderr)
            status = ExitCode.CONFIGURATION
    return status


def cmd_run(args, stream=None) -> int:
    stream = stream or sys.stdout
    from .pipeline import run_experiment

    out = Path(args.out) if args.out else Path("runs") / Path(args.file).stem
    limits = _limit_overrides(args.limit)
    if args.executor in (None, "inprocess") and args.jobs <= 1:
        result = run_experiment(args.file, out, force=args.force, limits=limits)
    else:  # the executor runs the experiment's maps (tcscframe.run.maps)
        from .run.executors import make_executor, use_executor

        executor = make_executor(args.executor or "process", args.jobs, args.scheduler)
        try:
            with use_executor(executor):
                result = run_experiment(args.file, out, force=args.force, limits=limits)
        finally:
            executor.close()
    print(f"{args.file}: {result.status}; results in {out}/", file=stream)
    return ExitCode.OK


def _limit_overrides(items) -> dict:
    """``--limit NAME=VALUE`` options as a mapping (validated with the ``limits:`` section)."""
    overrides = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ConfigurationError([("--limit", None, item, "expected NAME=VALUE, e.g. "
                                       "--limit lmi_unknowns=50000")])
        overrides[name.strip()] = None if value.strip().lower() in ("none", "null") \
            else value.strip()
    return overrides


def cmd_study(args, stream=None) -> int:
    stream = stream or sys.stdout
    from .study.study import run_study

    limits = _limit_overrides(args.limit)
    if args.dry_run:
        from .study.spec import load_study

        study = load_study(args.file, limits=limits)
        for c in study.combinations:
            values = ", ".join(f"{k}={v}" for k, v in c.values.items())
            print(f"{c.id}  {c.sweep}  {values}" + (f"  (invalid: {c.invalid})" if c.invalid
                                                    else ""), file=stream)
        print(f"{args.file}: ok, {len(study.combinations)} combinations", file=stream)
        return ExitCode.OK
    out = Path(args.out) if args.out else Path("runs") / Path(args.file).stem
    executor = args.executor or ("process" if args.jobs > 1 else "inprocess")
    rows = run_study(args.file, out, executor, args.jobs, args.scheduler, args.resume,
                     force=args.force, limits=limits)
    failed = sum(r["status"] != "ok" for r in rows)
    print(f"{args.file}: {len(rows)} combinations, {failed} not ok; table in {out}/study.md",
          file=stream)
    return ExitCode.OK


def cmd_sites(args, stream=None) -> int:
    """Rank candidate actuators and signals for the target modes (``tcscframe sites``)."""
    stream = stream or sys.stdout
    from .analysis.targets import ModeSelector
    from .pipeline import Pipeline, Progress
    from .run.siting import site
    from .schema import load_experiment

    from .schema import SitingSpec

    loaded = load_experiment(args.file)
    # the command line, else the experiment's siting section, else that section's defaults
    spec = loaded.experiment.siting or SitingSpec()
    band = tuple(args.band) if args.band else spec.band_hz
    kind = args.kind or spec.kind
    selectors = (ModeSelector(band, kind),) if band is not None or kind is not None else None
    context = Pipeline(loaded, progress=Progress()).context
    result = site(context, args.inputs or spec.inputs, args.outputs or spec.outputs,
                  selectors=selectors,
                  max_damping=_given(args.max_damping, spec.max_damping),
                  pairing=args.pairing or spec.pairing,
                  reach_fraction=_given(args.reach, spec.reach_fraction),
                  sites_per_mode=_given(args.per_mode, spec.sites_per_mode))
    print(result.table(_given(args.top, spec.top)), file=stream)
    if args.out:
        _write_sites(Path(args.out), result)
        print(f"table in {args.out}", file=stream)
    return ExitCode.OK


def _given(value, default):
    return default if value is None else value


def _write_sites(path: Path, result) -> None:
    """``result`` as JSON, or as CSV (one row per mode and site) for a ``.csv`` name;
    atomically (a temporary file renamed)."""
    import csv
    import io
    import os

    from .results import create_file_exclusively, write_json

    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() != ".csv":
        write_json(path, result.as_dict())
        return
    buffer = io.StringIO()
    rows = [m.as_dict() for mode in result.modes for m in result.ranking(mode.label)]
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]) if rows else ["mode"])
    writer.writeheader()
    writer.writerows(rows)
    fd, tmp = create_file_exclusively(path.parent, f".{path.name}.", ".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as handle:
            handle.write(buffer.getvalue())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _executor_arguments(parser):
    parser.add_argument("--jobs", type=int, default=1, help="parallel workers (default 1; for "
                        "'run', the workers of its robustness maps)")
    parser.add_argument("--executor", choices=["inprocess", "process", "dask"],
                        help="where to run (default: inprocess, or process with --jobs > 1)")
    parser.add_argument("--scheduler", help="Dask scheduler address (default: a LocalCluster)")


def _limit_argument(parser, scope: str):
    parser.add_argument("--limit", action="append", metavar="NAME=VALUE",
                        help=f"raise (or lower) one of the experiment's limits for {scope}, "
                        "e.g. --limit lmi_unknowns=50000 or --limit max_wall_time=600 (see "
                        "the 'limits:' section, docs/guarantees.md)")


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(prog="tcscframe", description=(
        "Robust damping-controller design for power systems (polytopic LMI synthesis, order "
        "reduction, verification)."))
    parser.add_argument("--version", action="version", version=f"tcscframe {__version__}")
    loudness = parser.add_mutually_exclusive_group()
    loudness.add_argument("-v", "--verbose", action="store_true",
                          help="also show debugging records of the 'tcscframe' logger")
    loudness.add_argument("-q", "--quiet", action="store_true",
                          help="no progress lines on stderr, only warnings and errors")
    sub = parser.add_subparsers(dest="command", required=True)
    plugins = sub.add_parser("plugins", help="list every plugin by kind, and the broken ones; "
                             "with NAME, that plugin's parameters (types, defaults, meaning)")
    plugins.add_argument("name", nargs="?")
    plugins.set_defaults(handler=cmd_plugins)
    schema = sub.add_parser("schema", help="print the JSON Schema of result.json or of an "
                            "experiment file (for editors' completion)")
    schema.add_argument("which", choices=["result", "experiment"])
    schema.set_defaults(handler=cmd_schema)
    validate = sub.add_parser("validate", help="validate experiment files")
    validate.add_argument("files", nargs="+")
    validate.set_defaults(handler=cmd_validate)
    run = sub.add_parser("run", help="run an experiment")
    run.add_argument("file")
    run.add_argument("--out", help="output folder (default runs/<file stem>); an existing "
                     "folder is replaced only when tcscframe wrote it for this experiment")
    run.add_argument("--force", action="store_true", help="also replace a folder tcscframe "
                     "wrote for another experiment, or whose files were edited (never a "
                     "folder holding files tcscframe did not write)")
    _limit_argument(run, "this run")
    _executor_arguments(run)
    run.set_defaults(handler=cmd_run)
    study = sub.add_parser("study", help="run a study: many experiments and one comparison table")
    study.add_argument("file")
    study.add_argument("--out", help="output folder (default runs/<file stem>); an existing "
                       "folder is used only when it holds nothing but what this study wrote")
    study.add_argument("--force", action="store_true", help="also replace combination folders "
                       "whose files were edited (never a file the study did not write)")
    _limit_argument(study, "every combination of this study")
    _executor_arguments(study)
    study.add_argument("--resume", action="store_true",
                       help="skip combinations whose folder holds a finished row")
    study.add_argument("--dry-run", action="store_true",
                       help="validate the study and list its combinations; run nothing")
    study.set_defaults(handler=cmd_study)
    sites = sub.add_parser("sites", help="rank candidate actuators and signals by modal "
                           "controllability, observability and residue of the target modes, "
                           "worst case over the operating points, and propose a set of sites "
                           "(options not given: the experiment's 'siting' section, if any)")
    sites.add_argument("file")
    sites.add_argument("--inputs", nargs="+", help="candidate inputs (default: the plant's)")
    sites.add_argument("--outputs", nargs="+", help="candidate outputs (default: the plant's)")
    sites.add_argument("--pairing", choices=["local", "all"],
                       help="local (default): each input with its own device's output "
                       "(G9.Vref with G9.omega); all: every input with every output")
    sites.add_argument("--band", nargs=2, type=float, metavar=("LOW", "HIGH"),
                       help="target modes in this band, Hz (instead of the experiment's "
                       "validation.modes or the damping threshold)")
    sites.add_argument("--kind", choices=["inter-area", "local"],
                       help="target modes of this kind (participation factors)")
    sites.add_argument("--max-damping", type=float,
                       help="without other selection: modes below this damping ratio at some "
                       "operating point (default 0.05)")
    sites.add_argument("--reach", type=float, help="a site reaches a mode at this "
                       "fraction of the best site's joint measure (default 0.5)")
    sites.add_argument("--per-mode", type=int, help="each target mode covered by up to this "
                       "many proposed sites (default 1)")
    sites.add_argument("--top", type=int, help="sites shown per mode (default 5)")
    sites.add_argument("--out", help="write the ranking: .json (everything) or .csv")
    sites.set_defaults(handler=cmd_sites)
    return parser


def _raise_terminated(signum, frame):
    raise Terminated(signum)


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """SIGTERM unwinds like Ctrl-C while a command runs (main thread only: Python delivers
    signals there, and ``signal.signal`` refuses elsewhere)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


class _StderrHandler(logging.StreamHandler):
    """Records to whatever ``sys.stderr`` is when they are emitted (test runners swap it)."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):  # StreamHandler.__init__ assigns it; the property decides
        pass


@contextlib.contextmanager
def _log_to_stderr(verbose: bool, quiet: bool):
    """Show the ``tcscframe`` logger's records on stderr while a command runs: INFO (the
    progress lines) by default, DEBUG with ``-v``, WARNING with ``-q``; removed afterwards, so
    that a program calling :func:`main` keeps its own logging set-up."""
    logger = logging.getLogger("tcscframe")
    handler = _StderrHandler()
    handler.setFormatter(logging.Formatter("%(message)s"))
    previous = logger.level, logger.disabled
    logger.setLevel(logging.DEBUG if verbose else logging.WARNING if quiet else logging.INFO)
    # logging.config's disable_existing_loggers (import-linter uses it) disables loggers created
    # before it: the command's own lines are shown all the same
    logger.disabled = False
    logger.addHandler(handler)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(previous[0])
        logger.disabled = previous[1]


def _interruption_in(exc: BaseException) -> KeyboardInterrupt | None:
    """The Ctrl-C or SIGTERM (:class:`Terminated`) behind ``exc``, if any: the first
    ``KeyboardInterrupt`` among its causes and contexts. A library may turn the signal into
    another error: a compiled extension interrupted while it is imported (scipy.optimize's
    HiGHS module, imported by the reduction stage) raises ``ImportError: initialization
    failed`` from it."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        try:
            with _sigterm_as_interrupt(), _log_to_stderr(args.verbose, args.quiet):
                return int(args.handler(args))
        except Exception as exc:  # the signal behind another error still ends the command
            interrupted = _interruption_in(exc)
            if interrupted is None:
                raise
            raise interrupted from None
    except ConfigurationError as exc:
        for line in exc.format_lines():
            print(line, file=sys.stderr)
        return exc.exit_code
    except TcscframeError as exc:
        print(f"tcscframe: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except Terminated as exc:
        print("tcscframe: terminated", file=sys.stderr)
        return 128 + exc.signum
    except KeyboardInterrupt:
        print("tcscframe: interrupted", file=sys.stderr)
        return 130
    except Exception:  # a bug (of tcscframe or of a plugin), never a user error: its traceback
        import traceback

        traceback.print_exc()
        print("tcscframe: internal error: the traceback above is a bug in tcscframe or in a "
              "plugin, not a problem with the input; please report it", file=sys.stderr)
        return ExitCode.INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
