"""Models nedyn loads by name: the built-in DH files and the example-robot-data URDFs.

A short name is the file name without its suffix and without a trailing ``_robot``
(``ur5_robot.urdf`` is ``ur5``). Where several files would get the same short name,
each takes its package folder as a prefix, without ``_description`` (``anymal.urdf``
of ``anymal_b_simple_description`` is ``anymal_b_simple_anymal``); where that still
collides (two files of one package), each keeps its full file name (``ur3.urdf`` and
``ur3_robot.urdf`` of ``ur_description`` are ``ur3`` and ``ur3_robot``).

example-robot-data is found through its installed distribution; without it only the
built-in models have names.

Mobile robots (``Entry.mobile``: legged, humanoid or flying, the robots whose users run
them with a free base) are decided per example-robot-data package from what the robot
is, as its description says (``MOBILE``): the quadrupeds, bipeds, humanoids and aerial
robots. Wheeled bases (PR2, TIAGo: their SRDFs declare a planar joint), arms, hands,
pendulums and the Alex upper body on its stand are not. Every SRDF of the wheel that
declares a floating virtual joint, or gives a free flyer's "root_joint" in a pose,
belongs to a package marked mobile (tests/library/test_catalogue.py checks it).
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.metadata
from collections import defaultdict
from importlib import resources
from pathlib import Path

ERD = "example-robot-data"
ERD_ROBOTS = "cmeel.prefix/share/example-robot-data/robots"

# example-robot-data package -> what kind of mobile robot it holds
MOBILE = {
    "a1_description": "quadruped", "anymal_b_simple_description": "quadruped",
    "anymal_c_simple_description": "quadruped", "b1_description": "quadruped", "go1_description": "quadruped",
    "go2_description": "quadruped", "hyq_description": "quadruped", "laikago_description": "quadruped",
    "quadruped_description": "quadruped", "solo_description": "quadruped", "centauro_description": "quadruped",
    "bolt_description": "biped", "alexander_description": "biped", "cassie_description": "biped",
    "g1_description": "humanoid", "human_description": "humanoid", "icub_description": "humanoid",
    "romeo_description": "humanoid", "simple_humanoid_description": "humanoid", "talos_data": "humanoid",
    "borinot_description": "flying", "hextilt_description": "flying", "hector_description": "flying",
    "iris_description": "flying",
}
# models of a mobile package that are not mobile themselves
NOT_MOBILE = {"talos_left_arm": "an arm of TALOS on its own"}


@dataclasses.dataclass(frozen=True)
class Entry:
    """A model known by name: its file, where it comes from and its path there."""

    name: str
    path: Path
    origin: str        # "nedyn" or "example-robot-data <version>"
    relative: str      # the file relative to its collection, e.g. ur_description/urdf/ur5_robot.urdf

    @property
    def mobile(self) -> str | None:
        """The kind of mobile robot it is ("quadruped", "biped", "humanoid", "flying"), or None."""
        if self.origin == "nedyn" or self.name in NOT_MOBILE:
            return None
        return MOBILE.get(self.relative.split("/")[0])


def erd_robots_dir() -> Path | None:
    """The robots folder of the installed example-robot-data wheel, or None."""
    try:
        folder = Path(str(importlib.metadata.distribution(ERD).locate_file(ERD_ROBOTS)))
    except importlib.metadata.PackageNotFoundError:
        return None
    return folder if folder.is_dir() else None


def _short(path: Path) -> str:
    stem = path.stem
    return stem[: -len("_robot")] if stem.endswith("_robot") else stem


def _package(relative: str) -> str:
    top = relative.split("/")[0]
    return top[: -len("_description")] if top.endswith("_description") else top


def _candidates() -> list:
    """(path, origin, relative) for every file that can have a name."""
    out = []
    models = resources.files("nedyn.models")
    for entry in sorted(models.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            out.append((Path(str(entry)), "nedyn", f"models/{entry.name}"))
    folder = erd_robots_dir()
    if folder is not None:
        origin = f"{ERD} {importlib.metadata.version(ERD)}"
        for path in sorted(folder.rglob("*.urdf")):
            out.append((path, origin, path.relative_to(folder).as_posix()))
    return out


@functools.cache
def catalogue() -> dict:
    """Every model known by name: name -> Entry, sorted by name."""
    by_short = defaultdict(list)
    for path, origin, relative in _candidates():
        by_short[_short(path)].append((path, origin, relative))
    named = {}
    for short, group in by_short.items():
        if len(group) == 1:
            names = [short]
        else:
            names = [f"{_package(rel)}_{short}" for _, _, rel in group]
            if len(set(names)) < len(names):
                names = [path.stem if names.count(n) > 1 else n for n, (path, _, _) in zip(names, group)]
        for name, (path, origin, relative) in zip(names, group):
            named[name] = Entry(name, path, origin, relative)
    return dict(sorted(named.items(), key=lambda item: item[0].lower()))
