"""``nedyn check`` (the release gate), ``nedyn report`` (a report rebuilt from a check's
JSON) and ``nedyn merge`` (shards combined: merge.py): commands the harness adds to
nedyn's command line, as entry points of the group ``nedyn.commands`` (pyproject.toml).
The library imports nothing of the harness.

nedyn check: exit 0 when nothing fails and nothing regressed, 1 otherwise, 2 for bad input
(one line, before any work), 130 when interrupted (Ctrl-C), 143 when terminated (SIGTERM).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
from typing import TYPE_CHECKING, NamedTuple

from nedyn.cli import add_file_options, file_options

from .. import registry

if TYPE_CHECKING:
    from .config import Config

MODES = {"native": ("native",), "canonical": ("canonical",), "both": ("native", "canonical")}


def add_check_arguments(ck: argparse.ArgumentParser) -> None:
    """The options of ``nedyn check`` (also read back from a JSON file's command line).
    Those the configuration may set (``config.py``) default to None here."""
    ck.add_argument("models", metavar="MODEL", nargs="*",
                    help="names or paths (default: the configured set, else every model 'nedyn models' lists "
                         "that nedyn loads)")
    add_file_options(ck)
    ck.add_argument("--config", metavar="FILE",
                    help="the configuration (default: [tool.nedyn.check] of ./pyproject.toml, if it has one)")
    ck.add_argument("--engines", metavar="NAME[,NAME...]", help=", ".join(registry.names()))
    ck.add_argument("--base", choices=("fixed", "floating"),
                    help="the models' base: fixed, or floating (the root link a free body; MODEL@floating says it "
                         "for one model); for models given, the default is the file's (fixed, but an MJCF's free "
                         "joint floats); without models, the default set has both, the floating one for the mobile "
                         "robots and the MJCF models with a free joint, and --base picks one of them")
    ck.add_argument("--mode", choices=list(MODES), help="native, canonical or both (the default)")
    ck.add_argument("--samples", type=int, help="random states of each kind per model (default 8)")
    ck.add_argument("--seed", type=int, help="the seed of the states (default 0)")
    ck.add_argument("--jobs", type=int, default=1, help="engine processes run in parallel")
    ck.add_argument("--timeout", type=float, default=600.0,
                    help="seconds one engine may take on one model before it counts as hung (default 600)")
    ck.add_argument("--shard", metavar="K/N", help="check only the K-th of N deterministic shares of the models "
                    "(combine the shards' JSON files with nedyn merge)")
    add_output_arguments(ck)
    ck.add_argument("--strict", action="store_true",
                    help="fail the gate also when an engine crashed, hung or failed (they are 'unsupported' otherwise)")


def add_output_arguments(parser: argparse.ArgumentParser) -> None:
    """The outputs of a check, shared by ``nedyn check`` and ``nedyn merge``."""
    parser.add_argument("--json", metavar="FILE", help="write every record, the versions and the command line")
    parser.add_argument("--report", metavar="DIR", help="write the HTML report")
    parser.add_argument("--junit", metavar="FILE", help="write a JUnit XML file: one testcase per record")
    parser.add_argument("--summary-md", metavar="FILE",
                        help="write a Markdown summary (for a CI step summary or a pull-request comment)")
    parser.add_argument("--baseline", metavar="FILE",
                        help="fail when a status or an error got worse than this (default: the configured "
                             "baseline, when the configured model set is checked)")
    parser.add_argument("--update-baseline", action="store_true", help="write the baseline instead of comparing")
    parser.add_argument("--error-growth", type=float, metavar="X",
                        help="an error that grew more than X times is a regression (default: the configured "
                             "error_growth, else 10)")


def check_command(subparsers):
    """Entry point: add ``nedyn check`` to nedyn's command line; returns its handler."""
    add_check_arguments(subparsers.add_parser(
        "check", help="cross-check nedyn against the reference engines (the release gate)"))
    return check


def merge_command(subparsers):
    """Entry point: add ``nedyn merge PARTS... [outputs]``; returns its handler."""
    mg = subparsers.add_parser("merge", help="combine the JSON files of the shards of a check (--shard K/N) into one")
    mg.add_argument("parts", metavar="PART.json", nargs="+", help="the JSON file of every shard")
    add_output_arguments(mg)
    mg.add_argument("--strict", action="store_true", help="fail the gate also on engine faults")
    from .merge import merge
    return merge


def report_command(subparsers):
    """Entry point: add ``nedyn report CHECK.json --out DIR``; returns its handler."""
    rp = subparsers.add_parser("report", help="write the HTML report of a check from its JSON file")
    rp.add_argument("check_json", metavar="CHECK.json", help="the file 'nedyn check --json' wrote")
    rp.add_argument("--out", metavar="DIR", required=True, help="folder for the report")
    return report


class Settings(NamedTuple):
    """What a check runs with: the command line over the configuration over the defaults."""

    engines: tuple
    mode: str
    samples: int
    seed: int
    config: "Config"
    baseline: str | None        # the baseline to compare with (or to write, with --update-baseline)
    growth: float
    shard: tuple | None         # (k, n): the k-th of n shares of the models

    def recorded(self) -> dict:
        """The settings a JSON file keeps (so that a report or a merge can reproduce them)."""
        return {"samples": self.samples, "engines": list(self.engines), "mode": self.mode,
                "config": self.config.source}


def check(args, argv: list) -> int:
    """Run the check described by parsed args; returns the exit status. Bad input is one
    line on stderr and status 2; a fault inside the harness is not disguised as bad input."""
    import nedyn

    try:
        settings, cases, old = _validated(args)
    except (ValueError, nedyn.ModelError) as e:
        print(f"nedyn: error: {e}", file=sys.stderr)
        return 2
    try:
        with _terminated_as_interrupt():
            return _run(args, argv, settings, cases, old)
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
    """The settings, the cases (each model read once, here) and the baseline to compare
    with (None), every output path checked first: ValueError/ModelError before any work."""
    from . import config as configuration
    from .cases import build_case, default_cases, unique_labels

    config = configuration.load(args.config)
    engines = _engines(args.engines if args.engines is not None else
                       (",".join(config.engines) if config.engines else None))
    mode = args.mode or config.mode or "both"
    samples = args.samples if args.samples is not None else (config.samples or 8)
    seed = args.seed if args.seed is not None else (config.seed or 0)
    growth = args.error_growth if args.error_growth is not None else config.error_growth
    if samples < 1 or args.jobs < 1:
        raise ValueError("--samples and --jobs must be at least 1")
    if seed < 0:
        raise ValueError("--seed must be at least 0")
    if not args.timeout > 0:
        raise ValueError("--timeout must be positive")
    if not growth > 1:
        raise ValueError(f"--error-growth {growth:g}: must be more than 1")
    shard = _shard(args.shard)
    # the configured baseline is the configured model set's: not that of models named here
    settings = Settings(engines, mode, samples, seed, config,
                        args.baseline or (config.baseline if not args.models else None), growth, shard)
    old = outputs_checked(args, settings)
    if args.models:
        cases = unique_labels([build_case(m, samples, seed, args.base, **file_options(args)) for m in args.models])
    else:
        base = args.base or config.base
        cases = [c for c in default_cases(samples, seed, (base,) if base else ("fixed", "floating"))
                 if config.selects(c.label, c.card)]
        if not cases:
            raise ValueError(f"{config.source}: the configured models {list(config.models)} "
                             f"(exclude {list(config.exclude)}) select no model")
    if shard is not None:
        k, n = shard
        cases = cases[k - 1::n]
    return settings, cases, old


def outputs_checked(args, settings: Settings):
    """Check every output path before any work; the baseline to compare with, read, or None."""
    from . import baseline, files

    if args.update_baseline and not settings.baseline:
        raise ValueError("--update-baseline needs --baseline FILE (or a configured baseline)")
    for path, option in ((args.json, "--json"), (args.junit, "--junit"), (args.summary_md, "--summary-md")):
        if path:
            files.check_file_target(path, option)
    if args.report:
        files.check_folder_target(args.report, "--report")
    if settings.baseline and args.update_baseline:
        files.check_file_target(settings.baseline, "--baseline")
        return None
    if settings.baseline:
        if not os.path.isfile(settings.baseline):
            raise ValueError(f"--baseline {settings.baseline}: no such file (write one with --update-baseline)")
        return baseline.read_baseline(settings.baseline)
    return None


def _shard(option: str | None):
    """(k, n) of --shard K/N, 1 <= k <= n, or None."""
    if option is None:
        return None
    try:
        k, n = (int(x) for x in option.split("/"))
    except ValueError:
        raise ValueError(f"--shard {option!r}: write it K/N, e.g. 2/4") from None
    if not 1 <= k <= n:
        raise ValueError(f"--shard {option!r}: K must be between 1 and N")
    return k, n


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
                             "reinstall it (pip install -e \".[engines]\" -c constraints/pinned.txt) or leave it out "
                             "with --engines")
    return engines


def _run(args, argv: list, settings: Settings, cases: list, old) -> int:
    from .run import run

    results = run(cases, settings.engines, MODES[settings.mode], args.jobs, progress=sys.stderr.isatty(),
                  timeout=args.timeout, config=settings.config)
    shard = None
    if settings.shard is not None:
        shard = {"index": settings.shard[0], "count": settings.shard[1], "models": [r.model for r in results]}
    return emit(results, args, ["nedyn"] + argv, settings, old, shard=shard)


def emit(results, args, command: list, settings: Settings, old, shard: dict | None = None,
         recorded_versions: dict | None = None) -> int:
    """Print the summary, write the outputs args asks for, compare with or write the
    baseline; returns the exit status (``nedyn check`` and ``nedyn merge``)."""
    from . import baseline, ci, files, output

    print(output.summary(results, strict=args.strict, config=settings.config))
    json_text = output.to_json(results, command, settings.seed, settings.recorded(), shard, recorded_versions) \
        if args.json else None
    comparison = None
    if settings.baseline and args.update_baseline:
        files.write_atomically(settings.baseline, baseline.baseline_of(results, settings.samples, settings.seed))
        print(f"baseline written: {settings.baseline}")
    elif old is not None:
        comparison = baseline.compare(results, old, settings.growth, settings.samples, settings.seed)
        print("\n".join(comparison.lines()))
    inside = args.json and args.report and _inside(args.json, args.report)
    if args.json and not inside:
        files.write_atomically(args.json, json_text)
    if args.report:
        from .report import write_report
        extra = {os.path.relpath(os.path.abspath(args.json), os.path.abspath(args.report)): json_text} if inside else {}
        print(f"report: {write_report(results, args.report, command, extra, jobs=args.jobs, comparison=comparison)}")
    if args.junit:
        files.write_atomically(args.junit, ci.junit(results, comparison))
    if args.summary_md:
        files.write_atomically(args.summary_md, ci.summary_markdown(results, command, comparison, args.report,
                                                                    args.summary_md, strict=args.strict))
    failed = output.fails_gate(results, strict=args.strict)
    return 1 if failed or (comparison is not None and comparison.regressed) else 0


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
