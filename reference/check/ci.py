"""Outputs for CI systems: a JUnit XML file (one testcase per record) and a Markdown
summary (for a CI step summary or a pull-request comment)."""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET

from .config import accepted
from .output import faults, gate_failures, records_of
from .verdict import GATE_FAILS, STATUSES, UNEXPLAINED

#: how many records of each kind the Markdown summary lists
LISTED = 20


def _number(x) -> str:
    return "" if x is None else ("nan" if isinstance(x, float) and math.isnan(x) else repr(float(x)))


def junit(results, comparison=None) -> str:
    """JUnit XML: a testsuite per model, a testcase per record (classname the model, name
    engine/mode/quantity). A record that fails the gate, or regressed against the baseline,
    is a failure with its numbers; an unsupported one is skipped with its reason; each
    testcase carries status, errors, budget, worst state and cause as properties. What
    regressed without a record of this run (a record that vanished, a baseline that matches
    nothing) is a failing testcase of the testsuite "baseline"."""
    regressed = {}
    for sentence in (comparison.regressed if comparison is not None else ()):
        key, _, what = sentence.partition(": ")
        regressed[key] = what
    failing = {r.key for r in gate_failures(results)}
    root = ET.Element("testsuites", name="nedyn check")
    totals = {"tests": 0, "failures": 0, "skipped": 0}
    for result in results:
        suite = ET.SubElement(root, "testsuite", name=result.model)
        counts = {"tests": 0, "failures": 0, "skipped": 0}
        for r in result.records:
            counts["tests"] += 1
            case = ET.SubElement(suite, "testcase", classname=r.model, name=f"{r.engine}/{r.mode}/{r.quantity}")
            properties = ET.SubElement(case, "properties")
            for name, value in (("status", r.status), ("max_rel_err", _number(r.max_rel_err)),
                                ("max_abs_err", _number(r.max_abs_err)), ("budget", _number(r.budget)),
                                ("worst_state", r.worst_state or ""), ("worst_joint", r.worst_joint or ""),
                                ("cause", r.cause or ""), ("accepted", "yes" if accepted(r) else "no")):
                ET.SubElement(properties, "property", name=name, value=str(value))
            if r.key in failing or r.key in regressed:
                counts["failures"] += 1
                why = regressed.get(r.key) or f"{r.status}: {r.max_rel_err:.3e} > budget {r.budget:.0e}"
                failure = ET.SubElement(case, "failure", message=f"{r.key}: {why}", type=r.status)
                failure.text = (f"{r.key}: {r.status}, error {_number(r.max_rel_err)} (budget {_number(r.budget)}) "
                                f"at {r.worst_state}, {r.worst_joint}; cause: {r.cause}; evidence: {r.evidence}")
            elif r.status == "unsupported":
                counts["skipped"] += 1
                ET.SubElement(case, "skipped", message=r.cause or "unsupported")
        for key, value in counts.items():
            suite.set(key, str(value))
            totals[key] += value
        suite.set("errors", "0")
    # what regressed without a record of this run (one that vanished, a baseline matching
    # nothing): a failing testcase each, so that the JUnit file fails as the exit status does
    keys = {r.key for r in records_of(results)}
    orphans = [(key, what) for key, what in regressed.items() if key not in keys]
    if orphans:
        suite = ET.SubElement(root, "testsuite", name="baseline", tests=str(len(orphans)),
                              failures=str(len(orphans)), skipped="0", errors="0")
        for key, what in orphans:
            case = ET.SubElement(suite, "testcase", classname="baseline", name=key)
            ET.SubElement(case, "failure", message=f"{key}: {what}" if what else key, type="regressed")
        totals["tests"] += len(orphans)
        totals["failures"] += len(orphans)
    for key, value in totals.items():
        root.set(key, str(value))
    root.set("errors", "0")
    ET.indent(root)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def summary_markdown(results, command: list, comparison=None, report: str | None = None,
                     where: str | None = None, strict: bool = False) -> str:
    """The Markdown summary: the verdict, counts by status, the records that fail the gate,
    the regressions and new outliers against the baseline, and a link to the report
    (relative to where the summary is written)."""
    records = records_of(results)
    failing = gate_failures(results)
    regressed = list(comparison.regressed) if comparison is not None else []
    broken = faults(results) if strict else []
    verdict = "fails the gate" if failing or regressed or broken else "passes the gate"
    counts = {s: sum(r.status == s for r in records) for s in STATUSES}
    lines = [f"## nedyn check: {len(results)} models, {len(records)} comparisons: {verdict}", "",
             "| " + " | ".join(counts) + " | unexplained |", "|" + "---|" * (len(counts) + 1),
             "| " + " | ".join(str(v) for v in counts.values()) + " | "
             + str(sum(r.cause == UNEXPLAINED and r.status not in ("agree", "unsupported") for r in records)) + " |",
             "", f"Command: `{' '.join(command)}`"]
    if report:
        index = os.path.join(report, "index.html")
        link = os.path.relpath(index, os.path.dirname(os.path.abspath(where))) if where else index
        lines += ["", f"Report: [{index}]({link})"]
    if failing:
        lines += ["", f"### Failing the gate ({len(failing)})", "",
                  "| record | status | error | budget | where | cause |", "|---|---|---|---|---|---|"]
        lines += [f"| {_cell(r.key)} | {r.status} | {_number(r.max_rel_err)} | {r.budget:.0e} | "
                  f"{_cell(r.worst_state)}, {_cell(r.worst_joint)} | {_cell(r.cause)} |" for r in failing[:LISTED]]
        if len(failing) > LISTED:
            lines.append(f"\n... and {len(failing) - LISTED} more")
    if broken:
        lines += ["", f"### Engine faults ({len(broken)}, --strict)", ""]
        lines += [f"- {engine} on {model}: {_cell(why)}" for model, engine, why in broken[:LISTED]]
    if comparison is not None:
        lines += ["", "### Since the baseline", "",
                  f"{comparison.matched} records matched, {len(comparison.new)} new, {len(comparison.vanished)} "
                  f"vanished, {len(regressed)} regressed, {len(comparison.improved)} improved."]
        lines += [f"- {_cell(c)}" for c in comparison.changed]
        if regressed:
            lines += ["", "Regressed:", ""] + [f"- {_cell(r)}" for r in regressed[:LISTED]]
        outliers = [r for r in records if r.status == "engine-outlier" and any(
            s.startswith(r.key + ": status") for s in [*comparison.regressed, *comparison.accepted])]
        outliers += [r for r in records if r.status not in ("agree", "unsupported") and r.key in comparison.new]
        if outliers:
            lines += ["", "New outliers:", ""] + [f"- {_cell(r.key)}: {_cell(r.cause)}" for r in outliers[:LISTED]]
        if comparison.improved:
            lines += ["", "Improved (`--update-baseline` takes them in):", ""]
            lines += [f"- {_cell(r)}" for r in comparison.improved[:LISTED]]
    taken = [r for r in records if accepted(r) and r.status in GATE_FAILS]
    if taken:
        lines += ["", f"Accepted by the configuration, not failing: {len(taken)} records."]
    return "\n".join(lines) + "\n"
