# Copyright 2026 The bladerotor_ros authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.
"""The numba cache of the stepper's compiled loops: is it built, build it, where it came from.

numba compiles :func:`.crack_kernel.crack_kernel` (a crack) and
:func:`.crack_kernel.modal_rows` (a healthy segment with free modes: a speed change, a ramp)
at their first call, seconds of CPU that hold the interpreter lock, or loads them from its
cache (``cache=True``: next to the module in ``__pycache__``, else numba's user-wide cache
directory, ``NUMBA_CACHE_DIR`` overrides both; an edit of the source, or its modification
time, makes the entries stale).  :func:`build` compiles both by stepping the model through
both paths: ``scripts/install.sh`` runs it (:data:`BUILD_CODE`), and the rig node runs it in
a helper process when :func:`cache_state` says the cache is not built, so that the compile
does not slow the rig's own stepping.  Without numba, or with ``NUMBA_DISABLE_JIT``, there
is nothing to compile or cache.
"""

from __future__ import annotations

import copy
import os
import time
from typing import Literal

from .btt_kernel import periodic_arrivals, solve_arrivals, window_scratch
from .config import RigConfig
from .crack_kernel import crack_kernel, HAVE_NUMBA, modal_rows
from .segment import CRACK_SUBSTEPS
from .simulation import RigSimulator

__all__ = ['BUILD_CODE', 'CacheState', 'LOOPS', 'WARM_UP_CRACK_DEPTH', 'build', 'cache_state',
           'exercise', 'jit_enabled', 'origin']

#: Crack depth the compile steps when the configured model has no crack (-).
WARM_UP_CRACK_DEPTH = 0.2
#: Speed step (rpm) that gives a healthy segment free modes (:func:`.crack_kernel.modal_rows`).
_SPEED_STEP_RPM = 60.0
#: The one-liner that builds the cache in a process of its own (install step, rig helper).
BUILD_CODE = 'from bladerotor_ros.model.kernel_cache import build; build()'

CacheState = Literal['built', 'not built', 'no jit']
#: The loops whose cache :func:`cache_state` checks: the crack kernel (with the BTT's
#: arrivals solved inside it, ``btt_kernel.solve_ready``, compiled into it), the free modes'
#: rows, and the BTT's loops called from Python on the cracked and the periodic paths only,
#: and on the deferred one (``bladerotor simulate``: the arrivals solved after the kernel).
LOOPS = (crack_kernel, modal_rows, window_scratch, periodic_arrivals, solve_arrivals)


def jit_enabled() -> bool:
    """Return True if numba compiles the loops (installed and not ``NUMBA_DISABLE_JIT``)."""
    return HAVE_NUMBA and os.environ.get('NUMBA_DISABLE_JIT', '0') in ('', '0')


def cache_state() -> CacheState:
    """Return ``'built'`` if numba's cache holds an entry for both loops' current source.

    ``'no jit'`` without numba (nothing to compile).  Reads numba's own index files
    (``FunctionCache``; not a public API of numba: if it is not there, ``'not built'``, so
    that the caller compiles rather than trusts).  An entry of another CPU or signature
    still counts as built; the first call then compiles, as it would without the check.
    """
    if not jit_enabled():
        return 'no jit'
    try:
        built = all(function._cache._cache_file._load_index()
                    for function in LOOPS)
    except (AttributeError, OSError, EOFError, ValueError):  # another numba, a broken index
        return 'not built'
    return 'built' if built else 'not built'


def exercise(sim: RigSimulator) -> RigSimulator:
    """Step a copy of ``sim`` through both compiled loops; return the copy (cracked).

    A crack (the configured one, else depth :data:`WARM_UP_CRACK_DEPTH`) calls
    ``crack_kernel`` (and the BTT's ``window_scratch``; stepped deferred, as ``bladerotor
    simulate`` does, its ``solve_arrivals`` after the kernel); a healthy rotor from its start the
    BTT's ``periodic_arrivals``; switching the copy to a healthy rotor at another speed leaves
    it free modes, which ``modal_rows`` evaluates (a step of :data:`_SPEED_STEP_RPM`, down
    unless the speed is below two steps, so it stays in the speed's range).  Raises whatever
    the model raises.
    """
    config = sim.config
    speed = config.speed_rpm
    healthy = copy.deepcopy(sim)
    # a step (speed_ramp_rate 0): at the drive's rate limit the change is a ramp of ~1 s,
    # whose healthy segments have no free modes before it ends, and modal_rows was never
    # compiled: the cache never counted as built, every start compiled it in the rig
    healthy.apply(config.replace(crack_depth_ratio=0.0, speed_ramp_rate=0.0, speed_rpm=(
        speed - _SPEED_STEP_RPM if speed >= 2 * _SPEED_STEP_RPM else speed + _SPEED_STEP_RPM)))
    healthy.step(2 * CRACK_SUBSTEPS)
    # a healthy rotor from its start is in the periodic state (the BTT's periodic_arrivals)
    RigSimulator(config.replace(crack_depth_ratio=0.0)).step(2 * CRACK_SUBSTEPS)
    cracked = copy.deepcopy(sim)
    if config.crack_depth_ratio <= 0:
        cracked.apply(config.replace(crack_depth_ratio=WARM_UP_CRACK_DEPTH))
    cracked.step(2 * CRACK_SUBSTEPS)
    RigSimulator(cracked.config, deferred=True).step(2 * CRACK_SUBSTEPS)
    return cracked


def build() -> float:
    """Compile both loops into numba's cache (an install step); return the seconds taken.

    Without numba it only steps the model.  See the module docstring for where the cache is.
    """
    start = time.perf_counter()
    exercise(RigSimulator(RigConfig.from_mapping({})))
    return time.perf_counter() - start


def origin() -> str:
    """Return where this process's ``crack_kernel`` came from, once it has been called.

    ``'loaded from its cache'`` or ``'compiled'`` (numba's own counts of the dispatcher,
    ``crack_kernel.stats``), ``'plain Python'`` without numba or with ``NUMBA_DISABLE_JIT``,
    ``'not called yet'`` before the first cracked step.
    """
    stats = getattr(crack_kernel, 'stats', None)
    if stats is None or not jit_enabled():
        return 'plain Python'
    if stats.cache_misses:
        return 'compiled'
    if stats.cache_hits:
        return 'loaded from its cache'
    return 'not called yet'
