# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""numba's ``njit`` for the compiled loops, or a stand-in that leaves them plain Python.

One place for both kernel modules (:mod:`.crack_kernel`, :mod:`.btt_kernel`), which call each
other's loops.  Without numba (or with ``NUMBA_DISABLE_JIT``) the same functions run as
plain Python (same results, slower).
"""

try:  # numba turns the per-sample loops into machine code (benchmarks/bench_physics.py)
    from numba import njit
    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised where numba is absent
    HAVE_NUMBA = False

    def njit(*args, **kwargs):
        """Stand-in decorator: run the kernel as plain Python (same results, slower)."""
        if args and callable(args[0]):
            return args[0]
        return lambda f: f

__all__ = ['HAVE_NUMBA', 'drop_stale_cache', 'njit']


def drop_stale_cache(dispatcher, *sources: str) -> bool:
    """Empty ``dispatcher``'s numba cache if a file of the loops it calls is newer than it.

    numba stamps a cache entry with the source file of the cached function only: a cached
    loop that calls a compiled loop of another file (the crack kernel calls the BTT's
    :func:`.btt_kernel.solve_ready`) keeps the callee's old machine code after an edit of
    that file, silently.  Call at import: if one of ``sources`` (paths) changed after the
    cache's index was written, the index is emptied (numba's own ``flush``), so the next
    call compiles and saves it anew.  Returns True if it did; False without numba's cache
    (plain Python, no index yet, another numba without these internals).
    """
    import os
    try:
        cache = dispatcher._cache
        built = os.stat(cache._cache_file._index_path).st_mtime
    except (AttributeError, OSError):
        return False
    if not any(os.stat(source).st_mtime > built for source in sources):
        return False
    cache.flush()
    return True
