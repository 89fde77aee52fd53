"""Who is out of line, and why: statuses by the votes of the witnesses, causes by ablation.

Witnesses are not all independent: a canonical build shares nedyn's
reading of the file, so it confirms nedyn's algorithms but never its parsing. Each
engine declares what each of its modes witnesses (``Engine.witnesses``): native loads,
the toolbox's and the Euler-Lagrange witness's own readings of a DH table and published
figures witness the parsing too.

The statuses (``STATUSES``), for an engine's record of one quantity of one model:

- ``agree``: within the engine's budget.
- ``unsupported``: the engine cannot answer (its reason is the cause).
- ``engine-outlier``: the engine disagrees, and either a witness that can vouch for
  nedyn agrees with it, or an ablation found a convention of the engine that explains it.
- ``not-published-model``: nedyn misses a published figure, but the file's own
  independent readings agree with nedyn: the file is not the published model.
- ``witnesses-disagree``: no witness agrees with nedyn, and those that disagree say
  different things: nobody is blamed, someone must look.
- ``nedyn-fails``: the witnesses that disagree with nedyn agree with each other (or only
  one answers), or nedyn's own answer is not finite, or it misses a published figure.
"""

from __future__ import annotations

import dataclasses

from .. import registry
from ..base import PARSING, Ablation
from .compare import IDENTITY_ENGINE, SHARED_READING

AGREE, UNSUPPORTED, OUTLIER = "agree", "unsupported", "engine-outlier"
NOT_PUBLISHED, CONTRADICTED, FAILS = "not-published-model", "witnesses-disagree", "nedyn-fails"
#: every status, from the best to the worst: in a baseline, a status that moves right regresses
STATUSES = (AGREE, UNSUPPORTED, OUTLIER, NOT_PUBLISHED, CONTRADICTED, FAILS)
#: the statuses that fail the gate: nedyn is wrong, the file is not what it claims to be, or
#: the witnesses cannot tell (someone must look)
GATE_FAILS = frozenset({NOT_PUBLISHED, CONTRADICTED, FAILS})
UNEXPLAINED = "unexplained"
ENGINE = "engine"

READING = Ablation("the engine's own reading of the file differs from nedyn's (its canonical build, "
                   "from nedyn's Robot, agrees)", {}, "canonical", None, "reading")
VARIANTS = (Ablation("the engine models no motor inertia or friction (agrees with robot.rigid_body())",
                     {}, None, "rigid_body", "engine"),
            Ablation("the engine includes friction (agrees with the robot itself)", {}, None, "robot", "engine"))


def witnesses_parsing(record) -> bool:
    """Whether the record's engine and mode read the file independently of nedyn (not a
    build that shares nedyn's reading: MuJoCo's of an MJCF file, ``SHARED_READING``)."""
    if SHARED_READING in (record.evidence or {}):
        return False
    try:
        engine = registry.engine_class(record.engine)
    except ValueError:           # an engine no longer registered: no vote on parsing
        return False
    return PARSING in engine.witnesses.get(record.mode, ())


def ablations(engine, robot, mode: str) -> list:
    """The known causes to try on a disagreeing instance, in order: the engine's own
    (``Engine.ablations``: what it does to this file, naming the links), then a native load
    against the engine's canonical build (the readings differ, for a reason not known),
    and comparing with another nedyn variant. A success explains "engine" (a convention
    of the engine) or "reading" (the engine and nedyn read the file differently: which one
    is right, only the independent witnesses can tell)."""
    own = [a if a.mode else a._replace(mode=mode) for a in engine.ablations(robot, mode)]
    reading = [READING] if mode == "native" and "canonical" in engine.modes else []
    return own + reading + [a._replace(mode=mode) for a in VARIANTS]


def decide(records: list) -> list:
    """Statuses of the records of one model and quantity (records that agree stay 'agree')."""
    out = []
    for r in records:
        if r.status == UNSUPPORTED or not r.disagrees:
            out.append(r)
        elif (r.evidence or {}).get("not finite") == "nedyn":     # no witness can vouch for a nan
            out.append(dataclasses.replace(r, status=FAILS))
        elif _decisive(r):
            out.append(_against_figures(r, records))
        else:
            out.append(_weighed(r, records))
    return out


def _answering(records: list, r) -> list:
    return [o for o in records if o is not r and o.status != UNSUPPORTED and o.engine != IDENTITY_ENGINE]


def _voters(r, records: list) -> list:
    """The records that agree with nedyn and can outvote r: any engine for a canonical
    disagreement (it is about algorithms); for a native one (it may be about parsing),
    only an engine that read the file itself."""
    agreeing = [o for o in _answering(records, r) if not o.disagrees]
    return agreeing if r.mode == "canonical" else [o for o in agreeing if witnesses_parsing(o)]


def _accusers(r, records: list) -> list:
    """The other witnesses of r's kind that disagree with nedyn for no convention of their own."""
    found = [o for o in _answering(records, r) if o.disagrees and not _decisive(o)
             and (o.evidence or {}).get("explains") != "engine"]
    return found if r.mode == "canonical" else [o for o in found if witnesses_parsing(o)]


def _weighed(r, records: list):
    """An engine's disagreement weighed against the other witnesses: outvoted by one that
    agrees with nedyn, or excused by a convention of the engine (an outlier); else nedyn
    fails if the witnesses that disagree with it agree among themselves, and the record
    says the witnesses contradict each other if they do not."""
    evidence = dict(r.evidence or {})
    voters = _voters(r, records)
    evidence["witnesses agreeing with nedyn"] = sorted(_who(o) for o in voters)
    if voters or evidence.get("explains") == ENGINE:
        return dataclasses.replace(r, status=OUTLIER, cause=r.cause or UNEXPLAINED, evidence=evidence)
    against = sorted([r] + _accusers(r, records), key=_who)
    contradictions = []
    for k, a in enumerate(against):
        for b in against[k + 1:]:
            apart = a.deviation.distance(b.deviation) if a.deviation and b.deviation else None
            if apart is not None and apart > max(a.budget, b.budget):
                contradictions.append((apart, a, b))
    if contradictions:
        apart, a, b = max(contradictions, key=lambda c: c[0])
        evidence["witnesses contradicting each other"] = [f"{_who(a)} vs {_who(b)}: {d:.2g}"
                                                          for d, a, b in sorted(contradictions, key=lambda c: -c[0])]
        cause = (f"the witnesses contradict each other and none agrees with nedyn: {_who(a)} and {_who(b)} "
                 f"differ by {apart:.2g} (budget {max(a.budget, b.budget):.0e})")
        return dataclasses.replace(r, status=CONTRADICTED, cause=cause if r.cause is None else f"{cause}; {r.cause}",
                                   evidence=evidence)
    if len(against) > 1:
        evidence["witnesses agreeing with each other against nedyn"] = sorted(_who(o) for o in against)
    return dataclasses.replace(r, status=FAILS, cause=r.cause or UNEXPLAINED, evidence=evidence)


def _against_figures(r, records: list):
    """A published figure nedyn misses fails nedyn, unless the file's own independent
    readings agree with nedyn: then the file is not the published model."""
    readers = [o for o in _answering(records, r) if not o.disagrees and witnesses_parsing(o) and not _decisive(o)]
    if not readers:
        return dataclasses.replace(r, status=FAILS, cause=r.cause or f"nedyn disagrees with the {r.engine} figures")
    names = ", ".join(sorted(_who(o) for o in readers))
    return dataclasses.replace(
        r, status=NOT_PUBLISHED, evidence={**(r.evidence or {}), "independent readings agreeing with nedyn":
                                           sorted(_who(o) for o in readers)},
        cause=f"the file is not the published model: its independent readings ({names}) agree with nedyn, and "
              f"the {r.engine} figures differ from all of them")


def _who(record) -> str:
    return f"{record.engine} {record.mode}"


def _decisive(record) -> bool:
    try:
        return registry.engine_class(record.engine).decisive
    except ValueError:
        return False
