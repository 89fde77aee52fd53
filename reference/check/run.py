"""Running a check: every engine on every case in a process of its own, every mode,
every quantity; then the verdict."""

from __future__ import annotations

import ctypes
import dataclasses
import gc
import importlib
import multiprocessing
import os
import signal
import sys
import time
from typing import NamedTuple

import numpy as np

import nedyn
from nedyn.quantities import QUANTITIES

from .. import registry
from ..base import Unsupported, variant
from .cases import Case
from .compare import Record, compare, self_checks
from .config import with_acceptance, with_budgets
from .verdict import ablations, decide


class ModelResult(NamedTuple):
    """A model's records after the verdict, its lint and card, and its case (None when
    the result was read back from a JSON file whose model no longer loads)."""

    model: str
    records: list
    lint: list
    card: dict
    case: Case | None = None


#: the evidence key of a record whose engine process crashed, hung ("timeout") or raised
#: ("error"): unsupported, and listed in the summary (``--strict`` fails the gate on them)
FAULT = "fault"

# an ablation explains a disagreement when it takes the error back within the budget and
# shrinks it this many times: dipping just under the budget is no explanation
VANISHES = 100.0


def _diagnose(found: list, case: Case, engine, mode: str) -> list:
    """Try the known causes, in order, on the disagreeing records of one engine and mode:
    each rebuild once for all of them; the first that makes a record's disagreement vanish
    is its cause."""
    pending = {k for k, r in enumerate(found) if r.disagrees and r.cause is None}
    out = list(found)
    engine_class = type(engine)
    for cause, options, rebuild_mode, compared, explains, quantities in (ablations(engine, case.robot, mode)
                                                                        if pending else ()):
        tried = {k for k in pending if quantities is None or found[k].quantity in quantities}
        if not tried:
            continue
        try:
            with engine_class(**options).load(case.robot, rebuild_mode) as instance:
                if compared is not None:
                    instance.compared_robot = variant(case.robot, compared)
                afters = {k: compare(instance, found[k].quantity, case.states, found[k].model) for k in tried}
        except Unsupported:
            continue
        for k, after in afters.items():
            before = found[k].max_rel_err
            # the disagreement vanishes: back within the budget, and by a factor of 100 at least
            if after.status != "unsupported" and not after.disagrees and after.max_rel_err <= before / VANISHES:
                out[k] = _explained(found[k], cause, options, rebuild_mode, compared, explains, after)
                pending.discard(k)
        if not pending:
            break
    return out


def _explained(record: Record, cause: str, options: dict, mode: str, compared, explains: str, after: Record) -> Record:
    """The record with the cause an ablation found, and its evidence."""
    rebuilt = f"{record.engine} {mode}" + (f" with {options}" if options else "")
    if compared is not None:
        rebuilt += (", compared with nedyn's reading of the file as the engine changed it" if callable(compared)
                    else f", compared with robot.{compared}()")
    before = record.max_rel_err
    return dataclasses.replace(record, cause=f"{cause}: {before:.2g} -> {after.max_rel_err:.2g}", evidence={
        **(record.evidence or {}), "before": before, "after": after.max_rel_err, "explains": explains,
        "rebuilt": rebuilt})


def engine_records(case: Case, engine_name: str, modes: tuple) -> list:
    """The records of one engine on one case, before the verdict (run in its own process)."""
    engine = registry.engine(engine_name)
    records = []
    for mode in modes:
        if mode not in engine.modes:
            continue
        try:
            instance = engine.load(case.robot, mode)
        except Unsupported as e:
            records += _unsupported(case.label, engine, (mode,), str(e))
            continue
        with instance:
            found = [compare(instance, q, case.states, case.label) for q in QUANTITIES]
        records += _diagnose(found, case, engine, mode)
    return [_lean(r) for r in records]


def _lean(record: Record) -> Record:
    """The record without its deviation where the verdict will not weigh it (it agrees):
    the engine's answers are not sent back through the pipe for nothing."""
    return record if record.disagrees or record.deviation is None else dataclasses.replace(record, deviation=None)


def _unsupported(label: str, engine, modes: tuple, reason: str) -> list:
    return [Record(label, engine.name, mode, q, status="unsupported", cause=reason, budget=engine.budget,
                   compared_with=engine.compared_with) for mode in modes if mode in engine.modes for q in QUANTITIES]


def _result(case: Case, engine_records_by_engine: list, config=None) -> ModelResult:
    """Decide the statuses of a case's records (with the configured budgets; the accepted
    disagreements marked after) and wrap them with the model's card and lint."""
    records = [_lean(r) for r in self_checks(case.robot, case.states, case.label)]
    for found in engine_records_by_engine:
        records += found
    by_quantity = {}
    for r in with_budgets(records, config):
        by_quantity.setdefault(r.quantity, []).append(r)
    records = with_acceptance([r for group in by_quantity.values() for r in decide(group)], config)
    return ModelResult(case.label, sorted(records, key=lambda r: r.key), case.lint, case.card, case)


def check_case(case: Case, engines: tuple, modes: tuple, config=None) -> ModelResult:
    """Every comparison of one case, in this process (see run() for the isolated way)."""
    return _result(case, [engine_records(case, e, modes) for e in engines], config)


# seconds a process that has sent its records may take to exit (a thread it left behind
# would otherwise keep the run waiting past --timeout): then it is killed
EXIT_GRACE = 2.0
_PR_SET_PDEATHSIG = 1


def _child(conn, task, parent: int) -> None:
    _die_with(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)     # Ctrl-C is the parent's to handle: it ends us
    try:
        conn.send(("ok", engine_records(*task)))
    except BaseException as e:          # never lose the run: the parent turns it into records
        conn.send(("error", f"{type(e).__name__}: {e}"))
    finally:
        conn.close()


def _die_with(parent: int) -> None:
    """Have the kernel kill this process when its parent dies (SIGKILL of the parent
    included, which no handler sees); Linux only, a no-op elsewhere."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:          # the parent died before the call
        os._exit(1)


def _isolated(tasks: list, jobs: int, timeout: float, done) -> list:
    """Run engine_records(*task) for every task in its own process, at most jobs at a time,
    each within timeout seconds: a crash or a hang becomes an outcome, not the end of the run.
    Returns (kind, value) per task: ("ok", records), ("error", text), ("crash", signal or
    exit code) or ("timeout", seconds). Every process is ended when this returns or is
    interrupted, and none outlives the parent."""
    ctx = multiprocessing.get_context("fork")
    pending, running, outcomes = list(enumerate(tasks)), {}, [None] * len(tasks)
    exiting = []            # (process, deadline): answered, not yet exited
    try:
        while pending or running:
            while pending and len(running) < jobs:
                k, task = pending.pop(0)
                receive, send = ctx.Pipe(duplex=False)
                process = ctx.Process(target=_child, args=(send, task, os.getpid()), daemon=True)
                process.start()
                send.close()
                running[k] = (process, receive, time.monotonic())
            for k, (process, receive, started) in list(running.items()):
                if receive.poll():
                    try:
                        outcomes[k] = receive.recv()
                    except EOFError:                # died before it could say anything
                        process.join()
                        outcomes[k] = ("crash", process.exitcode)
                elif not process.is_alive():
                    outcomes[k] = ("crash", process.exitcode)
                elif time.monotonic() - started > timeout:
                    process.kill()
                    outcomes[k] = ("timeout", timeout)
                else:
                    continue
                exiting.append((process, time.monotonic() + EXIT_GRACE))
                receive.close()
                del running[k]
                done(k)
            exiting = [(p, deadline) for p, deadline in exiting if not _reaped(p, deadline)]
            time.sleep(0.002)
        for process, deadline in exiting:
            while not _reaped(process, deadline):
                time.sleep(0.002)
    finally:                                        # interrupted, or done: no process left behind
        for process in [p for p, _, _ in running.values()] + [p for p, _ in exiting]:
            if process.is_alive():
                process.kill()
            process.join()
    return outcomes


def _reaped(process, deadline: float) -> bool:
    """Join a process that has answered if it has exited; kill it past its deadline."""
    if process.is_alive() and time.monotonic() < deadline:
        return False
    if process.is_alive():
        process.kill()
    process.join()
    return True


def _records_of(outcome, task) -> list:
    kind, value = outcome
    if kind == "ok":
        return value
    case, engine_name, modes = task
    if kind == "crash":
        name = signal.Signals(-value).name if value is not None and value < 0 else f"exit code {value}"
        reason = f"the {engine_name} process died ({name}) while checking {case.label}"
    elif kind == "timeout":
        reason = f"the {engine_name} process did not finish within {value:g} s on {case.label}"
    else:
        reason = f"the check of {engine_name} on {case.label} failed: {value}"
    return [dataclasses.replace(r, evidence={FAULT: kind}) for r in
            _unsupported(case.label, registry.engine(engine_name), modes, reason)]


def _refused(case: Case, engine_name: str, modes: tuple):
    """("ok", records) of an engine that refuses the case in every mode by ``Engine.refusal``
    (the robot alone says so), found in this process; None when a mode must be loaded, in
    a process of its own (and when asking raised: that process reports it)."""
    try:
        engine = registry.engine(engine_name)
        reasons = {mode: engine.refusal(case.robot, mode) for mode in modes if mode in engine.modes}
    except Exception:           # a faulty adapter: its own process turns this into records
        return None
    if not reasons or any(reason is None for reason in reasons.values()):
        return None
    return "ok", [r for mode, reason in reasons.items() for r in _unsupported(case.label, engine, (mode,), reason)]


def _preload(engines: tuple, cases: list) -> None:
    """Import the engines, and load nedyn's compiled kernels, once before the processes
    fork: each process then starts in milliseconds (its engine state, made after the fork,
    is still its own). Each kernel a comparison calls is loaded from numba's disk cache
    by evaluating every quantity on one case of each kind (fixed chain, fixed tree,
    floating): a process that loads them itself spends about 70 ms doing so."""
    for name in engines:
        for module in registry.engine_class(name).preload:
            try:
                importlib.import_module(module)
            except ImportError:          # the engine's own load says so, as Unsupported
                pass
    kinds = {}
    for case in cases:
        kinds.setdefault((case.robot.floating, case.robot.is_chain), case)
    for case in kinds.values():
        with np.errstate(all="ignore"):
            for quantity in QUANTITIES.values():
                try:
                    quantity.evaluate(case.robot, **case.states._asdict())
                except Exception:        # the comparison itself reports it, in its process
                    pass


def run(cases: list, engines: tuple | None = None, modes: tuple = ("native", "canonical"), jobs: int = 1,
        progress: bool = False, timeout: float = 600.0, config=None) -> list:
    """Check the cases (``cases.build_case``); returns one ModelResult per case, in the order given.

    engines: registered engine names (default: every registered engine). Each engine runs
    on each case in a fresh process of its own (fresh engine state, and a segmentation
    fault or a hang costs only that engine's records, as 'unsupported' with the reason),
    at most jobs processes at a time, each within timeout seconds; an engine that refuses
    the case in every mode by ``Engine.refusal`` gets its records here, without a process.
    config (``config.Config``): its budgets and accepted disagreements.
    """
    engines = registry.names() if engines is None else tuple(engines)
    tasks = [(case, e, tuple(modes)) for case in cases for e in engines]
    _preload(engines, cases)
    outcomes = [_refused(*task) for task in tasks]          # decided here: no process for a refusal
    forked = [k for k, outcome in enumerate(outcomes) if outcome is None]
    count = [len(tasks) - len(forked)]

    def done(k):
        count[0] += 1
        _progress(progress, count[0], len(tasks), tasks[forked[k]][0].label)

    gc.freeze()         # the collector of a forked process then leaves the parent's objects (and their pages) alone
    try:
        for k, outcome in zip(forked, _isolated([tasks[k] for k in forked], jobs, timeout, done)):
            outcomes[k] = outcome
    finally:
        gc.unfreeze()
    results = [_result(case, [_records_of(o, t) for o, t in zip(outcomes, tasks) if t[0] is case], config)
               for case in cases]
    if progress:
        sys.stderr.write("\n")
    return results


def _progress(show: bool, done: int, total: int, model: str) -> None:
    if show:
        width = 30
        bar = "#" * (width * done // total) + "." * (width - width * done // total)
        sys.stderr.write(f"\r[{bar}] {done}/{total} {model[:30]:<30}")
        sys.stderr.flush()
