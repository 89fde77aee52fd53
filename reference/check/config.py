"""The configuration of ``nedyn check``: the ``[tool.nedyn.check]`` table of the
``pyproject.toml`` in the working directory, or of the file ``--config FILE`` names (a
TOML file with that table, or with its keys at the top level). Command-line options
override it.

    [tool.nedyn.check]
    models = ["ur*", "puma560", "tag:prismatic"]   # names, globs, tags ("tag:NAME")
    exclude = ["*@floating"]
    engines = ["pinocchio", "mujoco", "rtb"]
    mode = "both"                                  # native | canonical | both
    samples = 8
    seed = 0
    baseline = "baselines/default.json"            # the gate's, for the configured model set
    error_growth = 10                              # a regression: an error grown this many times

    [[tool.nedyn.check.budgets]]                   # a budget of one's own, with the reason
    engine = "pybullet"
    model = "alex_*"
    budget = 1e-8
    reason = "PyBullet's numerical diagonalisation on these inertias: 4.5e-9 seen"

    [[tool.nedyn.check.accepted]]                  # a reviewed disagreement: shown, not failing
    model = "romeo"
    engine = "pybullet"
    mode = "native"
    quantity = "*"
    cause = "PyBullet gives links"                 # a part of the record's cause
    reason = "reviewed: the URDF leaves the links without <inertial>"

Tags come from the model card: ``dh`` or ``urdf`` (the file), ``chain`` or ``tree``,
``prismatic`` (a prismatic joint), ``fixed`` or ``floating`` (the base); the format's tags are
``dh``, ``urdf``, ``xacro`` and ``mjcf``.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import os
import tomllib

from .verdict import GATE_FAILS

MODES = ("native", "canonical", "both")
#: the tags a model card has (``tags``)
TAGS = ("dh", "urdf", "xacro", "mjcf", "chain", "tree", "prismatic", "fixed", "floating")
#: a regression: an error that grew this many times (and past GROWTH_FLOOR of its budget)
ERROR_GROWTH = 10.0
#: errors below this fraction of the budget are rounding: their growth is no regression
GROWTH_FLOOR = 1e-3
_KEYS = {"models", "exclude", "engines", "mode", "samples", "seed", "base", "baseline", "error_growth", "budgets",
         "accepted"}
_RULE_KEYS = ("model", "engine", "mode", "quantity")


@dataclasses.dataclass(frozen=True)
class Rule:
    """A budget override or an accepted disagreement: globs on model, engine, mode and
    quantity ("*" where not given), a budget or a part of the cause, and the reason."""

    model: str = "*"
    engine: str = "*"
    mode: str = "*"
    quantity: str = "*"
    budget: float | None = None
    cause: str | None = None
    reason: str = ""

    def matches(self, record) -> bool:
        return all(fnmatch.fnmatchcase(getattr(record, key), getattr(self, key)) for key in _RULE_KEYS)

    def __str__(self) -> str:
        where = "/".join(getattr(self, key) for key in _RULE_KEYS)
        return where + (f" (cause containing {self.cause!r})" if self.cause else "")


@dataclasses.dataclass(frozen=True)
class Config:
    """What the configuration says; None where it says nothing."""

    source: str | None = None       # the file it came from
    models: tuple = ()
    exclude: tuple = ()
    engines: tuple | None = None
    mode: str | None = None
    samples: int | None = None
    seed: int | None = None
    base: str | None = None
    baseline: str | None = None     # resolved against the file's folder
    error_growth: float = ERROR_GROWTH
    budgets: tuple = ()
    accepted: tuple = ()

    # -- the model set ---------------------------------------------------------------

    def selects(self, label: str, card: dict) -> bool:
        """Whether the model (its label and card) is in the configured set."""
        included = not self.models or any(_pattern_matches(p, label, card) for p in self.models)
        return included and not any(_pattern_matches(p, label, card) for p in self.exclude)

    # -- budgets and accepted disagreements ------------------------------------------

    def budget_for(self, record):
        """The first budget override matching the record, or None."""
        return next((rule for rule in self.budgets if rule.matches(record)), None)

    def acceptance_of(self, record):
        """The accepted disagreement that covers the record (it fails the gate or disagrees,
        and its cause contains the rule's), or None."""
        if record.status == "unsupported" or not (record.status in GATE_FAILS or record.disagrees):
            return None
        return next((rule for rule in self.accepted
                     if rule.matches(record) and (rule.cause is None or rule.cause in (record.cause or ""))), None)


def tags(card: dict) -> set:
    """The tags of a model card: dh/urdf/xacro/mjcf (the file's format), chain/tree,
    prismatic, fixed/floating."""
    path = str(card.get("file") or card.get("spec") or "").lower()      # a card of format 4 has no format
    kind = card.get("format") or ("dh" if path.endswith(".toml") else "xacro" if path.endswith(".xacro") else
                                  "mjcf" if path.endswith((".xml", ".mjcf")) else "urdf")
    out = {kind, card.get("shape", ""), card.get("base", "fixed")}
    if any(part.endswith("P") for part in (card.get("types") or "").split()):       # "5R 1P"
        out.add("prismatic")
    return out - {""}


def _pattern_matches(pattern: str, label: str, card: dict) -> bool:
    if pattern.startswith("tag:"):
        return pattern[4:] in tags(card)
    return fnmatch.fnmatchcase(label, pattern)


def load(path: str | None = None, folder: str = ".") -> Config:
    """The configuration in path (``--config``), or in folder's pyproject.toml when it has
    a ``[tool.nedyn.check]`` table, or none. ValueError (one line naming the file, the key
    and the value) for a file that cannot be read or a key that is wrong."""
    if path is None:
        candidate = os.path.join(folder, "pyproject.toml")
        if not os.path.isfile(candidate):
            return Config()
        table = _read(candidate).get("tool", {}).get("nedyn", {}).get("check")
        return Config() if table is None else _config(table, candidate)
    doc = _read(path)
    table = doc.get("tool", {}).get("nedyn", {}).get("check", doc) if isinstance(doc.get("tool"), dict) else doc
    return _config(table, path)


def _read(path: str) -> dict:
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except OSError as e:
        raise ValueError(f"--config {path}: cannot read: {e.strerror}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: not TOML ({e})") from None


def _config(table, where: str) -> Config:
    def bad(key, value, want):
        return ValueError(f"{where}: [tool.nedyn.check] {key} = {value!r}: {want}")

    if not isinstance(table, dict):
        raise ValueError(f"{where}: [tool.nedyn.check] is not a table")
    unknown = sorted(set(table) - _KEYS)
    if unknown:
        raise ValueError(f"{where}: [tool.nedyn.check] has no key {unknown[0]!r} (keys: {', '.join(sorted(_KEYS))})")
    out = {}
    for key in ("models", "exclude", "engines"):
        if key in table:
            value = table[key]
            if not (isinstance(value, list) and all(isinstance(x, str) and x for x in value)):
                raise bad(key, value, "a list of names")
            unknown_tags = [x for x in value if x.startswith("tag:") and x[4:] not in TAGS] if key != "engines" else []
            if unknown_tags:
                raise bad(key, value, f"no tag {unknown_tags[0][4:]!r} (tags: {', '.join(TAGS)})")
            out[key] = tuple(value)
    if "mode" in table and table["mode"] not in MODES:
        raise bad("mode", table["mode"], f"one of {', '.join(MODES)}")
    if "base" in table and table["base"] not in ("fixed", "floating"):
        raise bad("base", table["base"], "fixed or floating")
    for key, least in (("samples", 1), ("seed", 0)):
        if key in table and not (isinstance(table[key], int) and not isinstance(table[key], bool)
                                 and table[key] >= least):
            raise bad(key, table[key], f"an integer >= {least}")
    if "error_growth" in table and not (isinstance(table["error_growth"], (int, float))
                                        and not isinstance(table["error_growth"], bool) and table["error_growth"] > 1):
        raise bad("error_growth", table["error_growth"], "a number > 1")
    if "baseline" in table:
        if not (isinstance(table["baseline"], str) and table["baseline"]):
            raise bad("baseline", table["baseline"], "a file name")
        out["baseline"] = os.path.join(os.path.dirname(os.path.abspath(where)), table["baseline"])
    budgets = tuple(_rule(entry, where, "budgets", k) for k, entry in enumerate(table.get("budgets", [])))
    accepted = tuple(_rule(entry, where, "accepted", k) for k, entry in enumerate(table.get("accepted", [])))
    return Config(source=where, budgets=budgets, accepted=accepted,
                  **{k: table[k] for k in ("mode", "samples", "seed", "base", "error_growth") if k in table}, **out)


def _rule(entry, where: str, kind: str, k: int) -> Rule:
    name = f"{where}: [[tool.nedyn.check.{kind}]] entry {k + 1}"
    if not isinstance(entry, dict):
        raise ValueError(f"{name} is not a table")
    allowed = set(_RULE_KEYS) | {"reason", "budget" if kind == "budgets" else "cause"}
    unknown = sorted(set(entry) - allowed)
    if unknown:
        raise ValueError(f"{name} has no key {unknown[0]!r} (keys: {', '.join(sorted(allowed))})")
    for key in [*_RULE_KEYS, "reason", "cause"]:
        if key in entry and not (isinstance(entry[key], str) and entry[key]):
            raise ValueError(f"{name}: {key} = {entry[key]!r}: a non-empty string")
    if not entry.get("reason"):
        raise ValueError(f"{name} has no reason: say why the team accepts it")
    if kind == "budgets":
        budget = entry.get("budget")
        if not (isinstance(budget, (int, float)) and not isinstance(budget, bool) and 0 < budget < 1):
            raise ValueError(f"{name}: budget = {budget!r}: a number between 0 and 1")
    return Rule(**{key: entry[key] for key in entry})


# -- applied to a model's records ------------------------------------------------------

#: the evidence keys the configuration adds to a record
BUDGET_OVERRIDE, ACCEPTED = "budget override", "accepted"


def with_budgets(records: list, config: "Config | None") -> list:
    """The records with the configured budgets (before the verdict): each matching
    record's budget replaced, and the reason in its evidence."""
    if config is None or not config.budgets:
        return records
    out = []
    for r in records:
        rule = config.budget_for(r) if r.status != "unsupported" else None
        if rule is not None:
            r = dataclasses.replace(r, budget=rule.budget, evidence={
                **(r.evidence or {}), BUDGET_OVERRIDE: f"{r.budget:.0e} -> {rule.budget:.0e} ({rule}): {rule.reason}"})
        out.append(r)
    return out


def with_acceptance(records: list, config: "Config | None") -> list:
    """The records with the accepted disagreements marked (after the verdict): the status
    stays, the evidence says which rule accepts it and why; such a record fails no gate."""
    if config is None or not config.accepted:
        return records
    out = []
    for r in records:
        rule = config.acceptance_of(r)
        if rule is not None:
            r = dataclasses.replace(r, evidence={**(r.evidence or {}), ACCEPTED: f"{rule}: {rule.reason}"})
        out.append(r)
    return out


def accepted(record) -> bool:
    """Whether the record is a disagreement the configuration accepts."""
    return ACCEPTED in (record.evidence or {})


def stale(config: "Config | None", records: list) -> list:
    """The accepted disagreements that no record of the run matches any more, among those
    whose model the run checked."""
    if config is None:
        return []
    used = {r.evidence[ACCEPTED] for r in records if accepted(r)}
    checked = {r.model for r in records}
    return [rule for rule in config.accepted if f"{rule}: {rule.reason}" not in used
            and any(fnmatch.fnmatchcase(model, rule.model) for model in checked)]
