"""``nedyn check`` (the release gate) and ``nedyn report`` (a report rebuilt from a check's
JSON): commands the harness adds to nedyn's command line, as entry points of the group
``nedyn.commands`` (pyproject.toml). The library imports nothing of the harness.

nedyn check: exit 0 when nothing fails and nothing regressed, 1 otherwise, 2 for bad input
(one line, before any work), 130 when interrupted (Ctrl-C), 143 when terminated (SIGTERM).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys

from .. import registry

MODES = {"native": ("native",), "canonical": ("canonical",), "both": ("native", "canonical")}


def add_check_arguments(ck: argparse.ArgumentParser) -> None:
    """The options of ``nedyn check`` (also read back from a JSON file's command line)."""
    ck.add_argument("models", metavar="MODEL", nargs="*",
                    help="names or paths (default: every built-in and example-robot-data model nedyn loads)")
    ck.add_argument("--engines", metavar="NAME[,NAME...]", help=", ".join(registry.names()))
    ck.add_argument("--base", choices=("fixed", "floating"),
                    help="the models' base: fixed (the default for models given), or floating (the root link a "
                         "free body; MODEL@floating says it for one model); without models, the default set has "
                         "both, the floating one for the mobile robots, and --base picks one of them")
    ck.add_argument("--mode", choices=list(MODES), default="both")
    ck.add_argument("--samples", type=int, default=8, help="random states of each kind per model (default 8)")
    ck.add_argument("--seed", type=int, default=0)
    ck.add_argument("--jobs", type=int, default=1, help="engine processes run in parallel")
    ck.add_argument("--timeout", type=float, default=600.0,
                    help="seconds one engine may take on one model before it counts as hung (default 600)")
    ck.add_argument("--json", metavar="FILE", help="write every record, the versions and the command line")
    ck.add_argument("--report", metavar="DIR", help="write the HTML report")
    ck.add_argument("--baseline", metavar="FILE", help="fail when a status or an error got worse than this")
    ck.add_argument("--update-baseline", action="store_true", help="write the baseline instead of comparing")
    ck.add_argument("--strict", action="store_true",
                    help="fail the gate also when an engine crashed, hung or failed (they are 'unsupported' otherwise)")


def check_command(subparsers):
    """Entry point: add ``nedyn check`` to nedyn's command line; returns its handler."""
    add_check_arguments(subparsers.add_parser(
        "check", help="cross-check nedyn against the reference engines (the release gate)"))
    return check


def report_command(subparsers):
    """Entry point: add ``nedyn report CHECK.json --out DIR``; returns its handler."""
    rp = subparsers.add_parser("report", help="write the HTML report of a check from its JSON file")
    rp.add_argument("check_json", metavar="CHECK.json", help="the file 'nedyn check --json' wrote")
    rp.add_argument("--out", metavar="DIR", required=True, help="folder for the report")
    return report


def check(args, argv: list) -> int:
    """Run the check described by parsed args; returns the exit status. Bad input is one
    line on stderr and status 2; a fault inside the harness is not disguised as bad input."""
    import nedyn

    try:
        engines, cases, old = _validated(args)
    except (ValueError, nedyn.ModelError) as e:
        print(f"nedyn: error: {e}", file=sys.stderr)
        return 2
    try:
        with _terminated_as_interrupt():
            return _run(args, argv, engines, cases, old)
    except BrokenPipeError:             # nedyn check | head
        sys.stderr.close()
        return 0
    except KeyboardInterrupt as e:      # Ctrl-C or SIGTERM: the engine processes are ended already
        why = e.args[0] if e.args else "interrupted"
        print(f"nedyn: {why}: no output written beyond what was complete", file=sys.stderr)
        return 143 if why == "terminated" else 130


@contextlib.contextmanager
def _terminated_as_interrupt():
    """SIGTERM (a CI runner cancelling the job) ends the run as Ctrl-C does: the engine
    processes are ended and one line is printed."""
    def raise_interrupt(signum, frame):
        raise KeyboardInterrupt("terminated")

    try:
        previous = signal.signal(signal.SIGTERM, raise_interrupt)
    except ValueError:                  # not the main thread: leave the signal alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _validated(args) -> tuple:
    """The engines, the cases (each model read once, here) and the baseline to compare with
    (None), every output path checked first: ValueError/ModelError before any work."""
    from . import baseline, files
    from .cases import build_case, default_cases, unique_labels

    engines = _engines(args.engines)
    if args.samples < 1 or args.jobs < 1:
        raise ValueError("--samples and --jobs must be at least 1")
    if not args.timeout > 0:
        raise ValueError("--timeout must be positive")
    if args.update_baseline and not args.baseline:
        raise ValueError("--update-baseline needs --baseline FILE")
    if args.json:
        files.check_file_target(args.json, "--json")
    if args.report:
        files.check_folder_target(args.report, "--report")
    old = None
    if args.baseline and args.update_baseline:
        files.check_file_target(args.baseline, "--baseline")
    elif args.baseline:
        if not os.path.isfile(args.baseline):
            raise ValueError(f"--baseline {args.baseline}: no such file (write one with --update-baseline)")
        old = baseline.read_baseline(args.baseline)
    if not args.models:
        bases = (args.base,) if args.base else ("fixed", "floating")
        return engines, default_cases(args.samples, args.seed, bases), old
    return engines, unique_labels([build_case(m, args.samples, args.seed, args.base or "fixed")
                                   for m in args.models]), old


def _engines(option: str | None) -> tuple:
    """The engines --engines names (default: every registered one), each importable."""
    names = registry.names()
    if option is None:
        engines = names
    else:
        engines = tuple(e.strip() for e in option.split(","))
        if not all(engines):
            raise ValueError(f"--engines {option!r}: an empty engine name (engines: {', '.join(names)})")
    unknown = [e for e in engines if e not in names]
    if unknown:
        raise ValueError(f"--engines: unknown engine {unknown[0]!r} (engines: {', '.join(names)})")
    twice = sorted({e for e in engines if engines.count(e) > 1})
    if twice:
        raise ValueError(f"--engines: engine {twice[0]!r} is given twice")
    for name in engines:        # an engine that cannot be imported is the installation's fault, not the model's
        problem = registry.engine_class(name).import_problem()
        if problem:
            raise ValueError(f"engine {name!r} cannot be imported ({problem}): the installation is broken; "
                             f"reinstall it (pip install -e \".[engines]\") or leave it out with --engines")
    return engines


def _run(args, argv: list, engines: tuple, cases: list, old) -> int:
    from . import baseline, files, output
    from .run import run

    results = run(cases, engines, MODES[args.mode], args.jobs, progress=sys.stderr.isatty(), timeout=args.timeout)
    print(output.summary(results, strict=args.strict))
    command = ["nedyn"] + argv
    json_text = output.to_json(results, command, args.seed) if args.json else None
    inside = args.json and args.report and _inside(args.json, args.report)
    if args.json and not inside:
        files.write_atomically(args.json, json_text)
    if args.report:
        from .report import write_report
        extra = {os.path.relpath(os.path.abspath(args.json), os.path.abspath(args.report)): json_text} if inside else {}
        print(f"report: {write_report(results, args.report, command, extra, jobs=args.jobs)}")
    failed = output.fails_gate(results, strict=args.strict)
    regressed = []
    if args.baseline and args.update_baseline:
        files.write_atomically(args.baseline, baseline.baseline_of(results))
        print(f"baseline written: {args.baseline}")
    elif old is not None:
        comparison = baseline.compare(results, old)
        regressed = comparison.regressed
        print("\n".join(comparison.lines()))
    return 1 if failed or regressed else 0


def _inside(path: str, folder: str) -> bool:
    """Whether path is inside folder (the JSON written into the report folder)."""
    path, folder = os.path.abspath(path), os.path.abspath(folder)
    return os.path.commonpath([path, folder]) == folder and path != folder


def report(args, argv: list) -> int:
    """Rebuild the report of a check from its JSON file alone: the records as they were,
    the models read again (for the figures) from the specs and sample counts recorded."""
    from .files import check_folder_target
    from .report import results_from_json, write_report

    try:
        check_folder_target(args.out, "--out")
        with open(args.check_json) as f:
            text = f.read()
        results, command = results_from_json(text, args.check_json)
    except OSError as e:
        print(f"nedyn: error: {args.check_json}: cannot read: {e.strerror}", file=sys.stderr)
        return 2
    except ValueError as e:
        print(f"nedyn: error: {e}", file=sys.stderr)
        return 2
    # a JSON read from inside the folder being replaced goes into the new report, not away
    extra = {os.path.relpath(os.path.abspath(args.check_json), os.path.abspath(args.out)): text} \
        if _inside(args.check_json, args.out) else {}
    print(f"report: {write_report(results, args.out, command, extra, jobs=min(2, os.cpu_count() or 1))}")
    return 0
