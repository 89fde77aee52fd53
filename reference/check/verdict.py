"""Who is out of line, and why: statuses by the votes of the witnesses, causes by ablation.

Witnesses are not all independent: a canonical build shares nedyn's
reading of the file, so it confirms nedyn's algorithms but never its parsing. Each
engine declares what each of its modes witnesses (``Engine.witnesses``): native loads,
the toolbox's own reading of a DH table and published figures witness the parsing too.
"""

from __future__ import annotations

import dataclasses

from .. import registry
from ..base import PARSING, Ablation

READING = Ablation("the engine's own reading of the file differs from nedyn's (its canonical build, "
                   "from nedyn's Robot, agrees)", {}, "canonical", None, "reading")
VARIANTS = (Ablation("the engine models no motor inertia or friction (agrees with robot.rigid_body())",
                     {}, None, "rigid_body", "engine"),
            Ablation("the engine includes friction (agrees with the robot itself)", {}, None, "robot", "engine"))


def witnesses_parsing(record) -> bool:
    """Whether the record's engine and mode read the file independently of nedyn."""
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
        if r.status == "unsupported" or not r.disagrees:
            out.append(r)
            continue
        if (r.evidence or {}).get("not finite") == "nedyn":     # no witness can vouch for a nan
            out.append(dataclasses.replace(r, status="nedyn-fails"))
            continue
        if _decisive(r):
            out.append(dataclasses.replace(r, status="nedyn-fails", cause=r.cause or f"nedyn disagrees with "
                                           f"the {r.engine} figures"))
            continue
        agreeing = [o for o in records if o is not r and o.status != "unsupported" and not o.disagrees]
        # a canonical disagreement is about algorithms: any agreeing engine outvotes it; a native
        # one may be about parsing: only an independent witness can
        voters = agreeing if r.mode == "canonical" else [o for o in agreeing if witnesses_parsing(o)]
        evidence = dict(r.evidence or {})
        evidence["witnesses agreeing with nedyn"] = sorted(f"{o.engine} {o.mode}" for o in voters)
        # a cause in the engine's conventions exonerates nedyn; a difference of readings does not
        if voters or evidence.get("explains") == "engine":
            status = "engine-outlier"
        else:
            status = "nedyn-fails"
        out.append(dataclasses.replace(r, status=status, cause=r.cause or "unexplained", evidence=evidence))
    return out


def _decisive(record) -> bool:
    try:
        return registry.engine_class(record.engine).decisive
    except ValueError:
        return False
