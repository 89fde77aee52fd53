"""The cases of a check: each model read once, with its sampled states, card and lint.

A Case is built in the main process and handed to every engine process (forked, so it
is not copied through a pipe), to the verdict, the results and the report; nothing
downstream reads the model file again.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os

import numpy as np

import nedyn
from nedyn.catalogue import catalogue

from .config import tags
from .sampling import States, sample


@dataclasses.dataclass(frozen=True, eq=False)
class Case:
    """One model as a check sees it."""

    label: str          # the name a user checks it by: its catalogue name, else the robot's name
    spec: str           # what was asked for: a catalogue name or a path
    robot: nedyn.Robot
    states: States      # the sampled states (reproducible from the seed)
    samples: int
    seed: int

    @property
    def card(self) -> dict:
        """What the JSON and the report say of the model."""
        robot = self.robot
        with np.errstate(over="ignore"):         # absurd masses sum to inf: say so, do not warn
            mass = float(robot.mass.sum() + (robot.root_mass if robot.floating else 0.0))   # a free root moves too
        card = {"name": robot.name, "spec": self.spec, "file": str(robot.path) if robot.path else None,
                "sha256": fingerprint(robot.path), "joints": robot.n, "types": robot.joint_summary,
                "shape": "chain" if robot.is_chain else "tree", "mass": mass, "source": robot.source,
                **({"base": "floating", "root_mass": robot.root_mass} if robot.floating else {}),
                "format": model_format(robot),
                **({"xacro_args": expansion.args} if (expansion := getattr(robot.description, "expansion", None))
                   and expansion.args else {})}
        return {**card, "tags": sorted(tags(card))}

    @property
    def lint(self) -> list:
        return list(self.robot.lint)


def model_format(robot) -> str | None:
    """The format the model was read from: "dh", "urdf", "xacro", "mjcf" (None: built in code)."""
    from ..urdf_text import file_format

    if getattr(robot.description, "expansion", None) is not None:
        return "xacro"
    return file_format(robot)


def fingerprint(path) -> str | None:
    """The SHA-256 of a model file (None for a robot built in code): a baseline says when
    the file changed rather than nedyn."""
    if not path:
        return None
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def unique_labels(cases: list) -> list:
    """The cases with labels that tell them apart. A catalogue model keeps its short name
    and a file its robot's name, unless another case has the same label (three
    pybullet_data files all named "physics", two different arm.urdf): then each such file is
    labelled by its robot name and the shortest end of its path that no other one shares,
    "physics (cube.urdf)", "arm (left/arm.urdf)". The same file twice is refused."""
    files = [os.path.realpath(c.robot.path) if c.robot.path else None for c in cases]
    seen = {}
    for case, file in zip(cases, files):
        key = (file or case.spec, case.robot.base_type)       # a file may be checked fixed and floating
        if key in seen:
            raise ValueError(f"model {case.spec!r} is given twice (as {seen[key]!r} too)")
        seen[key] = case.spec
    by_label = {}
    for k, case in enumerate(cases):
        by_label.setdefault(case.label, []).append(k)
    out = list(cases)
    for label, ks in by_label.items():
        if len(ks) < 2:
            continue
        paths = {k: files[k] for k in ks if files[k] and split_spec(cases[k].spec)[0] not in catalogue()}
        for k, path in paths.items():
            parts = path.split(os.sep)
            others = [p.split(os.sep) for j, p in paths.items() if j != k]
            depth = next(d for d in range(1, len(parts) + 1) if all(o[-d:] != parts[-d:] for o in others))
            out[k] = dataclasses.replace(cases[k], label=f"{label} ({'/'.join(parts[-depth:])})")
    return out


FLOATING_SUFFIX = "@floating"
FIXED_SUFFIX = "@fixed"        # an MJCF file's free joint welded (its file floats it)


def split_spec(spec, base: str | None = None) -> tuple:
    """(model, base) of a spec: "talos_reduced@floating" is talos_reduced with a floating
    base and "humanoid_CMU@fixed" with a fixed one, whatever ``base`` says; otherwise
    ``base`` (None: as the file says, ``nedyn.load``)."""
    text = str(spec)
    for suffix, kind in ((FLOATING_SUFFIX, "floating"), (FIXED_SUFFIX, "fixed")):
        if text.endswith(suffix):
            return text[: -len(suffix)], kind
    return text, base


def build_case(spec, samples: int, seed: int, base: str | None = None, **file_options) -> Case:
    """The case of a model name or path, its base fixed, floating or as the file says
    (``split_spec``); a floating case is labelled "NAME@floating" and seeded by that label,
    and an MJCF whose free joint is welded "NAME@fixed". file_options: a xacro file's args
    and package_path (``nedyn.load``). Raises nedyn.ModelError for a model that cannot be read."""
    model, base = split_spec(spec, base)
    robot = nedyn.load(model, base=base, **file_options)
    label = model if model in catalogue() else robot.name
    welded = getattr(robot.description, "free_welded", False)
    if robot.floating or welded:
        suffix = FLOATING_SUFFIX if robot.floating else FIXED_SUFFIX
        label += suffix
        spec = model + suffix
    return Case(label, str(spec), robot, sample(robot, samples, seed, label if robot.floating else None), samples,
                seed)


def default_cases(samples: int, seed: int, bases: tuple = ("fixed", "floating")) -> list:
    """A case for every catalogue model nedyn loads (the built-in DH models, every
    example-robot-data URDF and the MJCF models), its base fixed, and a second with its base
    floating for the mobile ones (legged, humanoid, flying: ``Entry.mobile``); an MJCF model
    has one case, with the base its file gives (floating with a free joint). The files nedyn
    refuses (``nedyn models`` lists them) are left out. bases: which of the two kinds of case."""
    cases = []
    for name, entry in catalogue().items():
        kinds = [None] if entry.format == "mjcf" else [b for b in ("fixed", "floating") if b == "fixed" or entry.mobile]
        for base in kinds:
            try:
                case = build_case(name, samples, seed, base)
            except nedyn.ModelError:
                continue
            if case.robot.base_type in bases:
                cases.append(case)
    return unique_labels(cases)
