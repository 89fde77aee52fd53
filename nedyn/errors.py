"""Errors raised by nedyn."""


class ModelError(ValueError):
    """A robot description that cannot be loaded.

    The message names the file, the element (joint, link or key) and the value
    that is wrong, for example::

        models/bad.toml: joint 2 ('elbow'): key 'mass': must be >= 0, got -1.0
    """


def element(kind: str, name: str | None) -> str:
    """How a file's element is named in messages: "joint 'elbow'", or "<joint>" without a name."""
    return f"{kind} {name!r}" if name is not None else f"<{kind}>"


def where(path, element: str | None = None, line: int | None = None, key: str | None = None) -> str:
    """The prefix of every ModelError message: the file, the element (and its line), the key:
    "robot.urdf: joint 'elbow' (line 20)", "arm.toml: joint 2 ('elbow'): key 'mass'"."""
    text = str(path)
    if element:
        text += f": {element}" + (f" (line {line})" if line else "")
    if key:
        text += f": key {key!r}"
    return text
