# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The analysis's JSON files: learned baselines read and written (one place for both kinds)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from bladerotor_ros.common.outputs import atomic_path
from bladerotor_ros.model.parameters import ConfigError

__all__ = ['read_json_file', 'write_json_file']


def read_json_file(path: str | Path, name: str) -> Any:
    """Return the JSON document in ``path``.

    Raises
    ------
    ConfigError
        One line naming the parameter ``name`` and ``path`` if the file cannot be read or
        is not JSON.
    """
    try:
        return json.loads(Path(path).read_text())
    except OSError as exc:
        raise ConfigError(f'{name}={str(path)!r} cannot be read: {exc.strerror}') from None
    except json.JSONDecodeError as exc:
        raise ConfigError(f'{name}={str(path)!r} is not JSON: {exc.msg}') from None
    except UnicodeDecodeError:
        raise ConfigError(f'{name}={str(path)!r} is not JSON: not UTF-8 text') from None


def write_json_file(path: str | Path, data: Any, name: str) -> None:
    """Write ``data`` as JSON to ``path`` atomically (:func:`.outputs.atomic_path`)."""
    with atomic_path(path, name) as tmp:
        tmp.write_text(json.dumps(data, indent=1) + '\n')
