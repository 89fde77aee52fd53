"""Models nedyn loads by name: the built-in DH files, the example-robot-data URDFs, and the
MJCF models of the dm_control suite and of gymnasium's MuJoCo environments.

The collections (``COLLECTIONS``) are the files of installed wheels, found through their
distributions: example-robot-data's robots (``pip install nedyn[robots]``), and
(``pip install nedyn[mjcf-models]``) the XML files of dm_control's ``suite`` folder
and of gymnasium's ``envs/mujoco/assets`` (the files their environments load; the
included ``suite/common`` files are not models). Nothing is downloaded. A collection
that is not installed has no names.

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


@dataclasses.dataclass(frozen=True)
class Collection:
    """Model files of an installed distribution: those matching pattern in its folder
    (relative to where the distribution is installed), named relative to ``named_from``."""

    distribution: str
    folder: str
    pattern: str        # "**/*.urdf" (every subfolder) or "*.xml" (the folder itself)
    named_from: str     # the folder the files' relative paths start from
    #: a short name an earlier rank has keeps its file: the built-in models are rank 0, and
    #: example-robot-data's "quadruped" stays its own when dm_control ships one too
    rank: int


COLLECTIONS = (
    Collection(ERD, ERD_ROBOTS, "**/*.urdf", ERD_ROBOTS, 1),
    Collection("dm-control", "dm_control/suite", "*.xml", "", 2),
    Collection("gymnasium", "gymnasium/envs/mujoco/assets", "*.xml", "", 2),
)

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
    licence: str = "MIT"    # the licence of the distribution that ships it (nedyn's own: MIT)

    @property
    def format(self) -> str:
        """"dh", "urdf" or "mjcf", by the file's suffix."""
        return {".toml": "dh", ".urdf": "urdf"}.get(self.path.suffix.lower(), "mjcf")

    @property
    def mobile(self) -> str | None:
        """The kind of mobile robot it is ("quadruped", "biped", "humanoid", "flying"), or None."""
        if self.origin == "nedyn" or self.name in NOT_MOBILE or self.format == "mjcf":   # an MJCF says its base
            return None
        return MOBILE.get(self.relative.split("/")[0])


def installed_folder(distribution: str, folder: str) -> Path | None:
    """A folder of an installed distribution, or None (not installed, or no such folder)."""
    try:
        found = Path(str(importlib.metadata.distribution(distribution).locate_file(folder)))
    except importlib.metadata.PackageNotFoundError:
        return None
    return found if found.is_dir() else None


def erd_robots_dir() -> Path | None:
    """The robots folder of the installed example-robot-data wheel, or None."""
    return installed_folder(ERD, ERD_ROBOTS)


def licence(distribution: str) -> str:
    """The licence an installed distribution declares (License-Expression, else License)."""
    metadata = importlib.metadata.metadata(distribution)
    return metadata.get("License-Expression") or metadata.get("License") or "unknown"


def _short(path: Path) -> str:
    stem = path.stem
    return stem[: -len("_robot")] if stem.endswith("_robot") else stem


def _package(relative: str) -> str:
    top = relative.split("/")[0]
    return top[: -len("_description")] if top.endswith("_description") else top


def _candidates() -> list:
    """(path, origin, relative, licence, rank) for every file that can have a name."""
    out = []
    models = resources.files("nedyn.models")
    for entry in sorted(models.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            out.append((Path(str(entry)), "nedyn", f"models/{entry.name}", "MIT", 0))
    for collection in COLLECTIONS:
        folder = installed_folder(collection.distribution, collection.folder)
        if folder is None:
            continue
        root = Path(str(importlib.metadata.distribution(collection.distribution).locate_file(collection.named_from)))
        origin = f"{collection.distribution} {importlib.metadata.version(collection.distribution)}"
        for path in sorted(folder.glob(collection.pattern)):
            out.append((path, origin, path.relative_to(root).as_posix(), licence(collection.distribution),
                        collection.rank))
    return out


@functools.cache
def catalogue() -> dict:
    """Every model known by name: name -> Entry, sorted by name."""
    by_short = defaultdict(list)
    for path, origin, relative, licence_, rank in _candidates():
        by_short[_short(path)].append((path, origin, relative, licence_, rank))
    named = {}
    for short, group in by_short.items():
        first = min(rank for *_, rank in group)
        keeps = [k for k, (*_, rank) in enumerate(group) if rank == first]
        if len(keeps) == 1:                 # the earliest collection keeps the short name
            names = [short if k == keeps[0] else f"{_package(rel)}_{short}" for k, (_, _, rel, _, _) in
                     enumerate(group)]
        else:
            names = [f"{_package(rel)}_{short}" for _, _, rel, _, _ in group]
            if len(set(names)) < len(names):
                names = [path.stem if names.count(n) > 1 else n for n, (path, *_) in zip(names, group)]
        for name, (path, origin, relative, licence_, _) in zip(names, group):
            named[name] = Entry(name, path, origin, relative, licence_)
    return dict(sorted(named.items(), key=lambda item: item[0].lower()))
