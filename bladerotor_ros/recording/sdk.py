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
"""The one import of rerun: the optional rerun-sdk, its version pin and the errors.

Every other module of the package takes ``rr``, ``rrb`` and ``pa`` from here, so the
package imports without rerun installed (they are None then, and :func:`require_rerun`
raises :class:`RecordingUnavailable` with the install command).
"""

from __future__ import annotations

import sys
from typing import Callable

try:  # rerun is optional: everything else in the package runs without it
    import pyarrow as pa  # a dependency of rerun-sdk
    import rerun as rr
    import rerun.blueprint as rrb
except ImportError:  # pragma: no cover - exercised only without rerun installed
    pa = None
    rr = None
    rrb = None

__all__ = ['RERUN_PIN', 'RecordingError', 'RecordingUnavailable', 'check_version',
           'default_warn', 'pa', 'path_part', 'require_rerun', 'rerun_available', 'rr', 'rrb']

#: rerun-sdk release series the package is written against (see setup.py ``record``).
RERUN_PIN = '0.41'


class RecordingError(RuntimeError):
    """The recording could not be opened (the message names the option and the cause)."""


class RecordingUnavailable(RecordingError):
    """rerun-sdk is not installed (the message gives the install command)."""


def rerun_available() -> bool:
    """Return True when rerun-sdk can be imported."""
    return rr is not None


def require_rerun() -> None:
    """Raise :class:`RecordingUnavailable` (with the install command) without rerun-sdk."""
    if rr is None:
        raise RecordingUnavailable(
            f'recording needs rerun-sdk {RERUN_PIN}: pip install "rerun-sdk=={RERUN_PIN}.*"')


def check_version(warn: Callable[[str], None]) -> None:
    """Warn (once per call) when the installed rerun-sdk is not of the pinned series."""
    version = getattr(rr, '__version__', '?')
    if not version.startswith(RERUN_PIN + '.'):
        warn(f'rerun-sdk {version} is installed, the recordings are written for '
             f'rerun-sdk=={RERUN_PIN}.*; install it with: pip install "rerun-sdk=={RERUN_PIN}.*"')


def default_warn(message: str) -> None:
    """Print a recording warning on stderr."""
    print(f'[bladerotor recording] WARNING: {message}', file=sys.stderr, flush=True)


def path_part(name: str) -> str:
    """Return ``name`` escaped as one part of an entity path."""
    return rr.escape_entity_path_part(str(name)) if rr is not None else str(name)
