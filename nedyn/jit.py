"""numba, optional: the decorators that let one Python source serve both NE drivers.

- ``jitable``: a function stays a plain Python function (numpy arrays in, numpy arrays
  out: the batch driver) and can also be called from compiled code, where numba compiles
  the same source for scalars (numba's ``register_jitable``). Without numba it does
  nothing.
- ``compiled(*modules, **options)``: numba's ``njit`` (with options such as nogil) with
  an on-disk cache whose freshness depends on the source of every module the compiled
  function calls into, not only on its own file (numba's default, which would keep a
  stale kernel after an edit of vec3.py).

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


#: every function marked ``jitable``, in order: numba names compiled code by module and
#: qualified name (plus a per-process counter), so two of one name could be linked in
#: place of each other (``newton_euler._specialise``); a test keeps the names distinct
JITABLE: list = []


def jitable(fn=None, *, inline: bool = False):
    """Mark fn as callable from compiled code (a no-op without numba): ``@jitable``, or
    ``@jitable(inline=True)`` for a function whose compiled code must be one piece with
    everything it calls: numba's ``forceinline`` (LLVM's alwaysinline), which the
    functions it calls inherit. A loop over states calling the NE steps is then one
    function without calls, in which constants the caller passes (a joint type, a
    variant) remove every branch, and which LLVM vectorises (by itself, LLVM does not
    inline functions as large as the steps)."""
    if fn is None:
        return lambda f: jitable(f, inline=inline)
    JITABLE.append(fn)
    if not AVAILABLE:
        return fn
    return register_jitable(forceinline=True)(fn) if inline else register_jitable(fn)


def compiled(*modules, **options):
    """njit with a disk cache invalidated by an edit of the function's file or of modules
    (every module whose jitable functions it calls, directly or not); options go to njit
    (e.g. nogil=True)."""

    def decorate(fn):
        # this file too: how jitable compiles (inlining) is part of the compiled code
        fn._nedyn_sources = tuple(m.__file__ for m in modules) + (fn.__code__.co_filename, __file__)
        return numba.njit(cache=_install_locator(), **options)(fn)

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
