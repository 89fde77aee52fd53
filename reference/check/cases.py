"""The cases of a check: each model read once, with its sampled states, card and lint.

A Case is built in the main process and handed to every engine process (forked, so it
is not copied through a pipe), to the verdict, the results and the report; nothing
downstream reads the model file again.
"""

from __future__ import annotations

import dataclasses

import numpy as np

import nedyn
from nedyn.catalogue import catalogue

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
            mass = float(robot.mass.sum())
        return {"name": robot.name, "spec": self.spec, "joints": robot.n, "types": robot.joint_summary,
                "shape": "chain" if robot.is_chain else "tree", "mass": mass,
                "source": robot.source}

    @property
    def lint(self) -> list:
        return list(self.robot.lint)


def build_case(spec, samples: int, seed: int) -> Case:
    """The case of a model name or path. Raises nedyn.ModelError for a model that cannot be read."""
    robot = nedyn.load(spec)
    label = str(spec) if str(spec) in catalogue() else robot.name
    return Case(label, str(spec), robot, sample(robot, samples, seed), samples, seed)


def default_cases(samples: int, seed: int) -> list:
    """A case for every catalogue model nedyn loads (the built-in DH models and every
    example-robot-data URDF); the files nedyn refuses (``nedyn models`` lists them) are left out."""
    cases = []
    for name in catalogue():
        try:
            cases.append(build_case(name, samples, seed))
        except nedyn.ModelError:
            continue
    return cases
