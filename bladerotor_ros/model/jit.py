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

__all__ = ['HAVE_NUMBA', 'njit']
