"""What a check says: the one-screen summary and the JSON file (baselines: baseline.py;
writing files whole: files.py)."""

from __future__ import annotations

import dataclasses
import importlib.metadata
import json
import platform

import numpy as np

import nedyn
from nedyn.catalogue import ERD

from .. import registry
from .compare import IDENTITY_ENGINE, UNDEFINED, Record
from .config import BUDGET_OVERRIDE, accepted, stale
from .verdict import GATE_FAILS, STATUSES, UNEXPLAINED

#: the version of the JSON layout (schema: ``reference/check/schema/check.schema.json``): 2
#: added this field, 3 each model card's file and sha256, 4 the cards' tags, the run's
#: settings (samples, engines, mode, config) and a shard's place; the records are as in 1.
#: Older files are read (what they lack is taken from the recorded command line); newer
#: ones are refused, naming both versions.
FORMAT_VERSION = 4
READS = (1, 2, 3, 4)


def versions() -> dict:
    """Python, numpy, nedyn, every registered engine's package, and the URDF catalogue."""
    packages = {name: registry.engine_class(name).package for name in registry.names()}
    packages[ERD] = ERD
    out = {"python": platform.python_version(), "numpy": np.__version__, "nedyn": nedyn.__version__}
    for name, package in packages.items():
        if package is None:          # stored figures have no package
            continue
        try:
            out[name] = importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


def record_fields(record: Record) -> dict:
    """A record as the JSON keeps it: every field but the deviation (the engine's answers,
    which only the verdict needs)."""
    return {f.name: getattr(record, f.name) for f in dataclasses.fields(record) if f.name != "deviation"}


def records_of(results) -> list:
    return [r for result in results for r in result.records]


def to_json(results, command: list, seed: int, settings: dict | None = None, shard: dict | None = None,
            recorded_versions: dict | None = None) -> str:
    """All records, lint, versions, the command line, the seed and the settings (samples,
    engines, mode, config; ``cli.Settings.recorded``), and a shard's place among the
    others: same inputs, same text. recorded_versions: those of the runs merged (default:
    this installation's)."""
    doc = {
        "format_version": FORMAT_VERSION,
        "command": command,
        "seed": seed,
        "versions": recorded_versions or versions(),
        "models": {r.model: {"card": r.card, "lint": r.lint} for r in results},
        "records": [record_fields(r) for r in records_of(results)],
    }
    if settings is not None:
        doc["settings"] = settings
    if shard is not None:
        doc["shard"] = shard
    return json.dumps(doc, indent=1, sort_keys=True) + "\n"


def from_json(text: str, where: str = "the JSON file") -> dict:
    """A check's JSON read back: {"command", "seed", "versions", "models" (label -> card and
    lint), "records" (Record)}. Raises ValueError naming what is wrong."""
    try:
        doc = json.loads(text)
    except ValueError as e:
        raise ValueError(f"{where} is not the JSON of nedyn check (not JSON: {e})") from None
    version = doc.get("format_version", 1) if isinstance(doc, dict) else None
    if isinstance(version, int) and version not in READS:         # before its records, whose fields may differ
        raise ValueError(f"{where}: format_version {version}, written by a newer nedyn; this one reads "
                         f"{', '.join(map(str, READS))}")
    try:
        doc["records"] = [Record(**r) for r in doc["records"]]
        models, seed, command = doc["models"], doc["seed"], doc["command"]
    except (ValueError, KeyError, TypeError) as e:
        raise ValueError(f"{where} is not the JSON of nedyn check ({type(e).__name__}: {e})") from None
    if not (isinstance(models, dict) and isinstance(seed, int) and isinstance(command, list)):
        raise ValueError(f"{where} is not the JSON of nedyn check (models, seed or command of the wrong type)")
    return doc


def witnesses(result) -> dict:
    """quantity -> the engines that answer it on this model (any mode; nedyn's identities
    aside), or None where the model does not define it at any sampled state (forward
    dynamics with M(q) singular, the Cartesian inertia with J M^-1 J^T singular)."""
    from nedyn.quantities import QUANTITIES

    out = {q: set() for q in QUANTITIES}
    for r in result.records:
        if r.engine == IDENTITY_ENGINE or r.quantity not in out or out[r.quantity] is None:
            continue
        if UNDEFINED in (r.evidence or {}):
            out[r.quantity] = None
        elif r.status != "unsupported":
            out[r.quantity].add(r.engine)
    return out


def witness_lines(results) -> list:
    """The summary's witness count: per quantity the fewest engines answering on any model,
    the model x quantity cells that rest on fewer than two, and those the model does not define."""
    loaded = [r for r in results if r.records]
    if not loaded:
        return []
    tables = {r.model: witnesses(r) for r in loaded}
    quantities = list(next(iter(tables.values())))
    fewest = {q: min((len(t[q]) for t in tables.values() if t[q] is not None), default=0) for q in quantities}
    thin = [(m, q, sorted(t[q])) for m, t in tables.items() for q in quantities if t[q] is not None and len(t[q]) < 2]
    undefined = [f"{m} {q}" for m, t in tables.items() for q in quantities if t[q] is None]
    lines = ["  witnesses (engines answering), fewest on any model: "
             + ", ".join(f"{q} {k}" for q, k in fewest.items())
             + f"; {len(thin)} of {len(tables) * len(quantities) - len(undefined)} model x quantity cells rest on "
               "fewer than two"]
    for m, q, engines in thin[:5]:
        lines.append(f"    {m} {q}: {', '.join(engines) or 'none'}")
    if len(thin) > 5:
        lines.append(f"    ... and {len(thin) - 5} more (see --json or --report)")
    for q in quantities:
        models = [m for m, t in tables.items() if t[q] is None]
        if models:
            shown = ", ".join(models[:4]) + (f" and {len(models) - 4} more" if len(models) > 4 else "")
            lines.append(f"    undefined at every sampled state, so not counted: {q} on {len(models)} "
                         f"model{'s' if len(models) > 1 else ''} ({shown}; the records say why)")
    return lines


def faults(results) -> list:
    """(model, engine, reason) of every engine process that crashed, hung or failed, once
    per model and engine."""
    from .run import FAULT

    seen = {}
    for r in records_of(results):
        if FAULT in (r.evidence or {}):
            seen.setdefault((r.model, r.engine), r.cause)
    return [(m, e, why) for (m, e), why in seen.items()]


def gate_failures(results) -> list:
    """The records that fail the gate: a failing status (``GATE_FAILS``) that the
    configuration does not accept."""
    return [r for r in records_of(results) if r.status in GATE_FAILS and not accepted(r)]


def fails_gate(results, strict: bool = False) -> bool:
    """Whether the run fails the gate: a record in ``gate_failures``, or, with strict, an
    engine process that crashed, hung or failed."""
    return bool(gate_failures(results)) or (strict and bool(faults(results)))


def summary(results, strict: bool = False, config=None) -> str:
    """One screen: counts by status, then every record that is not 'agree' or 'unsupported',
    unexplained ones first."""
    records = records_of(results)
    counts = {s: sum(r.status == s for r in records) for s in STATUSES}
    unexplained = sum(r.cause == UNEXPLAINED and r.status not in ("agree", "unsupported") for r in records)
    lines = [f"nedyn check: {len(results)} models, {len(records)} comparisons: "
             + ", ".join(f"{k} {v}" for k, v in counts.items()) + f"; {unexplained} unexplained"]
    failed_to_load = [r for r in results if "error" in r.card]
    for r in failed_to_load:
        lines.append(f"  not loaded: {r.card['error']}")
    broken = faults(results)
    if broken:
        lines.append(f"  engine faults: {len(broken)} (their records are unsupported; "
                     + ("--strict: they fail the gate)" if strict else "--strict makes them fail the gate)"))
        lines += [f"    {engine} on {model}: {why}" for model, engine, why in broken[:20]]
        if len(broken) > 20:
            lines.append(f"    ... and {len(broken) - 20} more (see --json or --report)")
    findings = [r for r in records if r.status not in ("agree", "unsupported")]
    findings.sort(key=lambda r: (r.cause != UNEXPLAINED, r.status not in GATE_FAILS, -STATUSES.index(r.status), r.key))
    width = max((len(r.status) for r in findings[:20]), default=0)
    for r in findings[:20]:
        lines.append(f"  {r.status:<{width}} {r.key}: {r.max_rel_err:.2e} (budget {r.budget:.0e}) at "
                     f"{r.worst_state}, joint {r.worst_joint}; cause: {r.cause}"
                     + ("; accepted" if accepted(r) else ""))
    if len(findings) > 20:
        lines.append(f"  ... and {len(findings) - 20} more (see --json or --report)")
    worst = max((r for r in records if r.status == "agree" and r.engine != IDENTITY_ENGINE),
                key=lambda r: r.max_rel_err / r.budget, default=None)
    if worst is not None:
        lines.append(f"  closest to its budget: {worst.key} {worst.max_rel_err:.2e} (budget {worst.budget:.0e})")
    lines += witness_lines(results)
    taken = [r for r in records if accepted(r)]
    if taken or (config is not None and config.accepted):
        lines.append(f"  accepted disagreements ({config.source if config else 'the configuration'}): "
                     f"{len(taken)} records; they fail no gate")
    lines += [f"  stale accepted disagreement: {rule} matches no record of this run ({rule.reason})"
              for rule in stale(config, records)]
    overridden = sum(BUDGET_OVERRIDE in (r.evidence or {}) for r in records)
    if overridden:
        lines.append(f"  budgets overridden by the configuration: {overridden} records")
    lint = sum(len(r.lint) for r in results)
    lines.append(f"  lint: {lint} warnings on {sum(bool(r.lint) for r in results)} models")
    return "\n".join(lines)
