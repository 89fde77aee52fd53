"""Baselines: a check's statuses and errors, with a fingerprint of each model file and
the engines' versions, to compare a later run with.

A baseline is JSON (schema: ``reference/check/schema/baseline.schema.json``):
``{"format_version": 2, "samples": k, "seed": s, "versions": {package: version},
"models": {label: {"spec": name or path, "sha256": hex}}, "records": {key: {"status",
"max_rel_err", "budget"}}}``.

Compatibility: a baseline of format 1 (no samples and seed; the first ones had only
``records``) is read as it is, and cannot say when the samples, a model or an engine
changed; one of a format newer than this nedyn's is refused, naming both versions.
"""

from __future__ import annotations

import json
import math
from typing import NamedTuple

from .config import ERROR_GROWTH, GROWTH_FLOOR, accepted
from .output import records_of, versions
from .verdict import STATUSES

FORMAT_VERSION = 2
READS = (1, 2)
SEVERITY = {status: k for k, status in enumerate(STATUSES)}
# how many names of new or vanished records the comparison prints
SHOWN = 10


def baseline_of(results, samples: int, seed: int) -> str:
    """The baseline of a check's results, as text."""
    # the spec, not the file: a catalogue name stays the same on every machine, its path does not
    models = {r.model: {"spec": r.card.get("spec"), "sha256": r.card.get("sha256")} for r in results}
    entries = {r.key: {"status": r.status, "max_rel_err": r.max_rel_err, "budget": r.budget}
               for r in records_of(results)}
    return json.dumps({"format_version": FORMAT_VERSION, "samples": samples, "seed": seed, "versions": versions(),
                       "models": models, "records": entries}, indent=1, sort_keys=True) + "\n"


def read_baseline(path: str) -> dict:
    """The baseline at path, checked whole: ValueError (one line naming the file and what
    is wrong) for a file that cannot be read, is not JSON, or is not shaped as a baseline."""
    try:
        with open(path, "rb") as f:
            text = f.read().decode("utf-8")
        doc = json.loads(text)
    except OSError as e:
        raise ValueError(f"--baseline {path}: cannot read: {e.strerror}") from None
    except UnicodeDecodeError:
        raise ValueError(f"--baseline {path}: not a baseline of nedyn check (not text)") from None
    except ValueError as e:
        raise ValueError(f"--baseline {path}: not a baseline of nedyn check (not JSON: {e})") from None
    if isinstance(doc, dict) and isinstance(doc.get("format_version"), int) and doc["format_version"] not in READS:
        raise ValueError(f"--baseline {path}: format_version {doc['format_version']}, written by a newer nedyn; "
                         f"this one reads {', '.join(map(str, READS))}: update nedyn, or write the baseline anew "
                         "with --update-baseline")
    problem = _shape_problem(doc)
    if problem:
        raise ValueError(f"--baseline {path}: not a baseline of nedyn check ({problem}); "
                         "write one with --update-baseline")
    return doc


def _shape_problem(doc) -> str | None:
    if not isinstance(doc, dict) or not isinstance(doc.get("records"), dict):
        return "no 'records' table"
    version = doc.get("format_version", 1)
    if version not in READS:
        return f"format_version {version!r}, this nedyn reads {', '.join(map(str, READS))}"
    for key, entry in doc["records"].items():
        if not isinstance(entry, dict):
            return f"record {key!r} is not a table"
        if entry.get("status") not in STATUSES:
            return f"record {key!r} has status {entry.get('status')!r}"
        for field in ("max_rel_err", "budget"):
            value = entry.get(field)
            if not (value is None or (isinstance(value, (int, float)) and not isinstance(value, bool))):
                return f"record {key!r} has {field} {value!r}"
    for name in ("models", "versions"):
        if not isinstance(doc.get(name, {}), dict):
            return f"'{name}' is not a table"
    for name in ("samples", "seed"):
        if name in doc and not (isinstance(doc[name], int) and not isinstance(doc[name], bool)):
            return f"'{name}' is not an integer"
    return None


class Comparison(NamedTuple):
    """A run against a baseline: ``regressed`` fails the gate; the rest are said."""

    matched: int
    new: list           # keys in the run, not in the baseline
    vanished: list      # keys of a model checked in this run, in the baseline, not in the run
    not_checked: list   # baseline models this run did not check
    changed: list       # sentences: a model file, an engine version or the samples that changed
    regressed: list     # sentences: what got worse
    improved: tuple = ()    # sentences: what got better (--update-baseline takes them in)
    accepted: tuple = ()    # sentences: what got worse, but the configuration accepts
    new_models: tuple = ()  # models the baseline does not have at all (their records are all new)

    def new_of_known_models(self) -> list:
        """The new records of models the baseline has (the others are said per model)."""
        return [k for k in self.new if k.rsplit("/", 3)[0] not in self.new_models]

    def new_model_counts(self) -> list:
        """(model, number of records) of each model the baseline does not have."""
        counts: dict = {}
        for k in self.new:
            model = k.rsplit("/", 3)[0]
            if model in self.new_models:
                counts[model] = counts.get(model, 0) + 1
        return list(counts.items())

    def lines(self) -> list:
        """What ``nedyn check --baseline`` prints."""
        out = [f"baseline: {self.matched} records matched, {len(self.new)} new, {len(self.vanished)} vanished, "
               f"{len(self.regressed)} regressed, {len(self.improved)} improved"
               + (f"; {len(self.not_checked)} baseline models not checked in this run" if self.not_checked else "")]
        out += [f"baseline: {c}" for c in self.changed]
        if self.new_models:
            names = [m for m, _ in self.new_model_counts()]
            out.append(f"new: {len(names)} models the baseline does not have: {', '.join(names[:SHOWN])}"
                       + (f" and {len(names) - SHOWN} more" if len(names) > SHOWN else ""))
        known = self.new_of_known_models()
        out += [f"new: {k}" for k in known[:SHOWN]]
        if len(known) > SHOWN:
            out.append(f"new: ... and {len(known) - SHOWN} more")
        out += [f"improved: {r}" for r in self.improved[:SHOWN]]
        if len(self.improved) > SHOWN:
            out.append(f"improved: ... and {len(self.improved) - SHOWN} more (--update-baseline takes them in)")
        out += [f"accepted: {r}" for r in self.accepted]
        out += [f"regressed: {r}" for r in self.regressed]
        return out


def compare(results, doc: dict, growth: float = ERROR_GROWTH, samples: int | None = None,
            seed: int | None = None) -> Comparison:
    """Compare a run's results with a baseline read by ``read_baseline``. Regressions: a
    status that moved toward nedyn-fails, an error that grew past its budget or more than
    growth times (errors below GROWTH_FLOOR of the budget are rounding, and do not count),
    a record of a checked model that vanished, and a baseline that matches nothing of the
    run. A record the configuration accepts is said, not counted. Improvements: a status
    that moved toward agree, an error that shrank more than growth times."""
    old = doc["records"]
    records = records_of(results)
    checked = {r.model for r in results}
    baseline_models = doc.get("models") or {k.rsplit("/", 3)[0]: {} for k in old}
    regressed, improved, taken, new, matched = [], [], [], [], 0
    for r in records:
        before = old.get(r.key)
        if before is None:
            new.append(r.key)
            continue
        matched += 1
        worse, better = _change(r, before, growth)
        if worse:
            (taken if accepted(r) else regressed).append(f"{r.key}: {worse}")
        elif better:
            improved.append(f"{r.key}: {better}")
    keys = {r.key for r in records}
    vanished = sorted(k for k in old if k not in keys and k.rsplit("/", 3)[0] in checked)
    regressed += [f"{k}: vanished (it was {old[k]['status']} in the baseline)" for k in vanished]
    if old and not matched:
        regressed.append("the baseline matches no record of this run: it was made from other models or engines")
    changed = _changes(results, doc)
    for name, now in (("samples", samples), ("seed", seed)):
        if now is not None and doc.get(name) is not None and doc[name] != now:
            changed.append(f"--{name} {doc[name]} in the baseline, {now} in this run: the states differ")
    new_models = tuple(dict.fromkeys(k.rsplit("/", 3)[0] for k in new if k.rsplit("/", 3)[0] not in baseline_models))
    return Comparison(matched, new, vanished, sorted(m for m in baseline_models if m not in checked), changed,
                      regressed, improved, taken, new_models)


def _change(r, before: dict, growth: float) -> tuple:
    """(what got worse, what got better) of one record against its baseline entry."""
    if SEVERITY[r.status] > SEVERITY[before["status"]]:
        return f"status {before['status']} -> {r.status}", None
    if SEVERITY[r.status] < SEVERITY[before["status"]]:
        return None, f"status {before['status']} -> {r.status}"
    was, now = before["max_rel_err"], r.max_rel_err
    if now is None or was is None or r.budget is None:
        return None, None
    if r.disagrees and was <= r.budget:                     # grew past its budget
        return f"error {_e(was)} -> {_e(now)} (budget {r.budget:.0e})", None
    floor = GROWTH_FLOOR * r.budget
    if now > growth * max(was, floor):
        return f"error {_e(was)} -> {_e(now)}, {now / max(was, floor):.0f} times (more than {growth:g}; budget " \
               f"{r.budget:.0e})", None
    if was > growth * max(now, floor):
        return None, f"error {_e(was)} -> {_e(now)}"
    return None, None


def _changes(results, doc: dict) -> list:
    """The model files and engine versions that differ from the baseline's."""
    out = []
    models = doc.get("models") or {}
    for r in results:
        before = models.get(r.model)
        if before and before.get("sha256") and r.card.get("sha256") and before["sha256"] != r.card["sha256"]:
            out.append(f"model {r.model} changed since the baseline (file {r.card.get('file')}, sha256 "
                       f"{before['sha256'][:12]} -> {r.card['sha256'][:12]})")
    old_versions, now = doc.get("versions") or {}, versions()
    for name in sorted(set(old_versions) & set(now)):
        if old_versions[name] != now[name]:
            out.append(f"{name} {old_versions[name]} -> {now[name]} since the baseline")
    return out


def _e(x) -> str:
    return "none" if x is None else ("nan" if isinstance(x, float) and math.isnan(x) else f"{x:.2e}")
