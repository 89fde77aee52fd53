"""Native libraries that print on the process's stdout and stderr (PyBullet prints its
build time when imported, and warnings such as "axis of motion not a unit axis" for axes
unit to 1e-16): keep them off the harness's output. Their errors still arrive, as
exceptions."""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys

_LIBC = ctypes.CDLL(None)


@contextlib.contextmanager
def silenced():
    """File descriptors 1 and 2 go to /dev/null inside the block (C code included)."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    try:
        with open(os.devnull, "w") as null:
            for fd in saved:
                os.dup2(null.fileno(), fd)
            yield
    finally:
        _LIBC.fflush(None)      # what C buffered goes to /dev/null, not to our output at exit
        for fd, copy in saved.items():
            os.dup2(copy, fd)
            os.close(copy)
