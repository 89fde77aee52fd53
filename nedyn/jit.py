"""numba, optional: the decorators that let one Python source serve both NE drivers.

- ``jitable``: a function stays a plain Python function (numpy arrays in, numpy arrays
  out: the batch driver) and can also be called from compiled code, where numba compiles
  the same source for scalars (numba's ``register_jitable``). Without numba it does
  nothing.
- ``compiled(*modules)``: numba's ``njit`` with an on-disk cache whose freshness depends
  on the source of every module the compiled function calls into, not only on its own
  file (numba's default, which would keep a stale kernel after an edit of vec3.py).

``AVAILABLE`` is False when numba is not installed or NEDYN_NUMBA=0; then only the
batch driver exists.
"""

from __future__ import annotations

import os

try:
    if os.environ.get("NEDYN_NUMBA", "1") == "0":
        raise ImportError("NEDYN_NUMBA=0")
    import numba
    from numba.extending import register_jitable
except ImportError:
    numba = None

AVAILABLE = numba is not None


def jitable(fn):
    """Mark fn as callable from compiled code (a no-op without numba)."""
    return register_jitable(fn) if AVAILABLE else fn


def compiled(*modules):
    """njit with a disk cache invalidated by an edit of the function's file or of modules."""

    def decorate(fn):
        fn._nedyn_sources = tuple(m.__file__ for m in modules) + (fn.__code__.co_filename,)
        return numba.njit(cache=_install_locator())(fn)

    return decorate


def _install_locator() -> bool:
    """Put a cache locator in front of numba's, for functions made by ``compiled``: the
    stamp is that of all their source files. False (no disk cache) if numba's internals
    have moved."""
    try:
        from numba.core import caching
    except ImportError:
        return False
    impl = getattr(caching, "CacheImpl", None)
    base = getattr(caching, "InTreeCacheLocator", None)
    if impl is None or base is None or not hasattr(impl, "_locator_classes"):
        return False
    if any(getattr(cls, "_nedyn", False) for cls in impl._locator_classes):
        return True

    class SourcesLocator(base):
        _nedyn = True

        @classmethod
        def from_function(cls, py_func, py_file):
            if not hasattr(py_func, "_nedyn_sources"):
                return None
            self = super().from_function(py_func, py_file)
            if self is not None:
                self._sources = py_func._nedyn_sources
            return self

        def get_source_stamp(self):
            stats = [os.stat(path) for path in self._sources]
            return tuple((path, st.st_mtime, st.st_size) for path, st in zip(self._sources, stats))

    impl._locator_classes = [SourcesLocator] + list(impl._locator_classes)
    return True
