"""DH tables for the engines that read them themselves (the toolbox, the Euler-Lagrange
witness): the rows of a robot's DH file, read with tomllib rather than nedyn's reader,
or of the DHTable that a robot built in code carries (no independent reading then)."""

from __future__ import annotations

import dataclasses
import tomllib

from nedyn.dh import DHTable


def has_dh_table(robot) -> bool:
    """Whether the robot comes from a DH file (``.toml``) or a DHTable built in code."""
    return bool(robot.path and str(robot.path).endswith(".toml")) or isinstance(robot.description, DHTable)


def dh_rows(robot) -> tuple:
    """(convention, the joint rows as dicts, whether they come from the file) of a robot
    with a DH table (``has_dh_table``). Reading the file raises what tomllib and open
    raise: the file may have changed since nedyn read it."""
    if robot.path and str(robot.path).endswith(".toml"):
        with open(robot.path, "rb") as f:
            doc = tomllib.load(f)
        return doc["convention"], doc["joints"], True
    table = robot.description
    if not isinstance(table, DHTable):
        raise ValueError(f"{robot.name!r} has no DH table")
    return table.convention, [dataclasses.asdict(j) for j in table.joints], False
