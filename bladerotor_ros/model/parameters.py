# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Typed parameter tables: :class:`ParameterSpec`, :func:`parameter` and :class:`ParameterSet`.

A table of settings (the rig's :class:`~bladerotor_ros.model.config.RigConfig`, the
monitor's :class:`~bladerotor_ros.analysis.monitor_config.MonitorConfig`, the node settings
of :mod:`bladerotor_ros.wire.node_parameters`) is one frozen dataclass whose fields are the
parameters, each declared once with its type and its spec::

    @parameter_table
    class RigConfig(ParameterSet):
        blade_count: int = parameter(default=5, minimum=2, maximum=64,
                                     description='Number of moving blades N_d',
                                     structural=True, group='geometry')

Why the dataclass is the table: a name is written once, an editor and a reader see every
setting as a typed attribute (``cfg.blade_count`` is an ``int``, no ``__getattr__`` lookup),
and the :class:`ParameterSpec` tuple (``RigConfig.PARAMETERS``) that the ROS descriptors, the
CLI options and the params-file checks read is derived from the fields, in their order.
:class:`ParameterSet` gives every table the same behaviour: ``Table(mapping)`` validates
each value with its spec, refuses an unknown (or renamed, :data:`RENAMED_PARAMETERS`) name,
then runs the table's cross-parameter rules (:meth:`ParameterSet.check_relations`).

:func:`bounded` is the argparse ``type`` of command-line options that are not parameters of
a table; :func:`flag_of` names the command-line flag of a parameter (every layer's options
follow it).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, ClassVar, Iterable, Mapping, TypeVar

__all__ = [
    'ConfigError', 'ParameterSet', 'ParameterSpec', 'RENAMED_PARAMETERS', 'bounded', 'flag_of',
    'parameter', 'parameter_table', 'unknown_parameter_message',
]


class ConfigError(ValueError):
    """A configuration value or file that is refused; the message names the parameter."""


@dataclasses.dataclass(frozen=True, kw_only=True)
class ParameterSpec:
    """One setting: name, default, type and allowed range, unit, meaning.

    ``structural`` settings change the size of the model (it is rebuilt when they
    change); the others take effect at the next step of a running simulation.
    """

    name: str
    default: Any
    kind: type
    minimum: float | None = None
    maximum: float | None = None
    unit: str = ''
    description: str = ''
    structural: bool = False
    group: str = 'model'
    #: What 0 means for a setting that also allows 0 below ``minimum`` (``'off'``); '' if
    #: 0 is only allowed inside the range.
    zero_means: str = ''
    #: Type of the items of a list setting (``kind`` is ``list``): ``int`` (blade indices)
    #: or ``float`` (probe angles); the range applies to each item.
    item_kind: type = int

    @property
    def lowest(self) -> float | None:
        """Return the lowest allowed value: 0 if :attr:`zero_means` is set, else the minimum."""
        return 0 if self.zero_means and self.minimum is not None else self.minimum

    def describe_range(self) -> str:
        """Return the allowed range as text, e.g. ``0 <= x <= 0.9``, ``0 (off) or ...``."""
        if self.kind is bool:
            return 'true or false'
        if self.kind is str:
            return 'a string'
        low = '' if self.minimum is None else f'{_fmt(self.minimum)} <= '
        high = '' if self.maximum is None else f' <= {_fmt(self.maximum)}'
        what = 'integers' if self.kind is int or (self.kind is list and self.item_kind is int) \
            else 'values'
        if not low and not high:
            return f'any {what}'
        zero = f'0 ({self.zero_means}) or ' if self.zero_means else ''
        return f'{zero}{low}{self.name}{high}'

    def validate(self, value: Any) -> Any:
        """Return ``value`` converted to this parameter's type, or raise ConfigError."""
        if self.kind is bool:
            if not isinstance(value, bool):
                raise ConfigError(f'{self.name}={value!r} must be true or false')
            return value
        if self.kind is str:
            if not isinstance(value, str):
                raise ConfigError(f'{self.name}={value!r} must be a string')
            return value
        if self.kind is list:  # a list of integers (blade indices) or numbers (angles)
            return self._validate_list(value)
        if self.kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                if isinstance(value, float) and value.is_integer():
                    value = int(value)
                else:
                    raise ConfigError(f'{self.name}={value!r} must be an integer')
            self._check_range(value)
            return int(value)
        # float
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f'{self.name}={value!r} must be a number')
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f'{self.name}={value!r} must be finite')
        self._check_range(value)
        return value

    def parse_argument(self, text: str) -> Any:
        """Parse and validate a command-line value of this setting (an argparse ``type``).

        Raises
        ------
        argparse.ArgumentTypeError
            Naming the parameter, the value and its range (argparse adds the flag).
        """
        import argparse

        try:
            value = int(text) if self.kind is int or (
                self.kind is list and self.item_kind is int) else float(text)
        except ValueError:
            value = text
        try:
            return self.validate(value)
        except ConfigError as exc:
            message = str(exc)
            if 'allowed' not in message:
                message += f': allowed {self.describe_range()}' + (
                    f' ({self.unit})' if self.unit else '')
            raise argparse.ArgumentTypeError(message) from None

    def _validate_list(self, value: Any) -> list:
        numbers = (int,) if self.item_kind is int else (int, float)
        if isinstance(value, numbers) and not isinstance(value, bool):
            value = [value]
        if not isinstance(value, (list, tuple)) or not all(
                isinstance(v, numbers) and not isinstance(v, bool) for v in value):
            raise ConfigError(f'{self.name}={value!r} must be a list of '
                              + ('integers' if self.item_kind is int else 'numbers'))
        items = [self.item_kind(v) for v in value]
        for v in items:
            if not math.isfinite(v):
                raise ConfigError(f'{self.name}={value!r} must hold finite numbers')
            self._check_range(v, shown=value)
        return items

    def _check_range(self, value: float, shown: Any = None) -> None:
        shown = value if shown is None else shown
        if self.zero_means and value == 0:
            return
        if (self.minimum is not None and value < self.minimum) or (
                self.maximum is not None and value > self.maximum):
            raise ConfigError(
                f'{self.name}={shown!r} is out of range: allowed {self.describe_range()}'
                + (f' ({self.unit})' if self.unit else ''))


def _fmt(x: float) -> str:
    return f'{x:g}'


#: Old name -> the names that replaced it, for every parameter that was renamed.  An old
#: name is refused with its new names wherever names are read (the tables, params files).
RENAMED_PARAMETERS: dict[str, tuple[str, ...]] = {
    'noise_std': ('probe_noise_m', 'torsion_noise_rad'),
    'min_speed': ('min_speed_rad_s',),
}


def unknown_parameter_message(name: str, allowed: Iterable[str]) -> str | None:
    """Return the one line for a renamed ``name`` whose new names are in ``allowed``, or None.

    Examples
    --------
    >>> unknown_parameter_message('noise_std', ['probe_noise_m', 'torsion_noise_rad'])
    'noise_std was renamed: use probe_noise_m, torsion_noise_rad'
    """
    allowed = set(allowed)
    new = [n for n in RENAMED_PARAMETERS.get(name, ()) if n in allowed]
    if not new:
        return None
    return f'{name} was renamed: use ' + ', '.join(new)


#: Python annotation (as text, ``from __future__ import annotations``) -> ParameterSpec.kind.
_KINDS: dict[str, tuple[type, type]] = {
    'int': (int, int), 'float': (float, int), 'bool': (bool, int), 'str': (str, int),
    'list[int]': (list, int), 'list[float]': (list, float)}
_SPEC_KEY = 'bladerotor_ros.parameter'


def parameter(*, default: Any, minimum: float | None = None, maximum: float | None = None,
              unit: str = '', description: str = '', structural: bool = False,
              group: str = 'model', zero_means: str = '') -> Any:
    """Declare one field of a :func:`parameter_table` class: its spec, but for name and type.

    The name is the field's, the type its annotation (``int``, ``float``, ``bool``, ``str``,
    ``list[int]`` or ``list[float]``); the other arguments are those of :class:`ParameterSpec`.
    """
    return dataclasses.field(metadata={_SPEC_KEY: dict(
        default=default, minimum=minimum, maximum=maximum, unit=unit, description=description,
        structural=structural, group=group, zero_means=zero_means)})


class ParameterSet:
    """Base of a validated, immutable set of settings (a :func:`parameter_table` class).

    ``Table()`` gives the defaults, ``Table(mapping)`` validates a mapping of names to values
    (names not given keep their defaults), ``table.replace(name=value)`` a changed copy.

    Raises
    ------
    ConfigError
        For an unknown or renamed name, a refused value or a broken cross-parameter rule;
        the message names the parameter, the value and the allowed range.
    """

    #: The table's specs, in field order (set by :func:`parameter_table`).
    PARAMETERS: ClassVar[tuple[ParameterSpec, ...]] = ()
    #: Name -> spec of :attr:`PARAMETERS`.
    PARAMETERS_BY_NAME: ClassVar[dict[str, ParameterSpec]] = {}

    def __init__(self, values: Mapping[str, Any] | None = None) -> None:
        values = {} if values is None else values
        by_name = self.PARAMETERS_BY_NAME
        unknown = sorted(set(values) - set(by_name))
        if unknown:
            raise ConfigError(unknown_parameter_message(unknown[0], by_name) or (
                f'unknown parameter {unknown[0]!r}: allowed names are '
                + ', '.join(sorted(by_name))))
        merged = {spec.name: spec.validate(values.get(spec.name, spec.default))
                  for spec in self.PARAMETERS}
        self.check_relations(merged)
        for name, value in merged.items():
            object.__setattr__(self, name, value)
        object.__setattr__(self, '_values', merged)

    @classmethod
    def from_mapping(cls: type[_T], mapping: Mapping[str, Any]) -> _T:
        """Return a set from a mapping of parameter names to values."""
        return cls(dict(mapping))

    def check_relations(self, values: Mapping[str, Any]) -> None:
        """Refuse values that break a rule between settings (raise ConfigError); none here."""

    @property
    def values(self) -> Mapping[str, Any]:
        """Return name -> value of every setting, in table order (do not modify)."""
        return self._values

    def replace(self: _T, **changes: Any) -> _T:
        """Return a copy with ``changes`` applied (validated).

        Only the changed values and the cross-parameter rules are checked again (the others
        were validated when ``self`` was made): a scenario's speed ramp replaces the speed
        every tick, and validating every setting cost more than the tick's samples.
        """
        new = dict(self._values)
        new.update(changes)
        if set(changes) - set(self.PARAMETERS_BY_NAME):
            return type(self)(new)   # refused with the unknown-name message
        for spec in self.PARAMETERS:
            if spec.name in changes:
                new[spec.name] = spec.validate(changes[spec.name])
        self.check_relations(new)
        copy = object.__new__(type(self))
        # the instance's dict at once (what object.__setattr__ per field does, frozen or
        # not): 58 calls of it were 60 us, ~10 % of a ramp's model update
        copy.__dict__.update(new)
        copy.__dict__['_values'] = new
        return copy

    def to_dict(self) -> dict[str, Any]:
        """Return the values as a plain dict (JSON-serialisable; lists copied)."""
        return {k: (list(v) if isinstance(v, list) else v) for k, v in self._values.items()}

    def structural_change(self, other: ParameterSet) -> bool:
        """Return True when ``other`` differs from self in a structural setting."""
        return any(self._values[p.name] != other.values[p.name]
                   for p in self.PARAMETERS if p.structural)


_T = TypeVar('_T', bound=ParameterSet)


def parameter_table(cls: type[_T]) -> type[_T]:
    """Make ``cls`` (a :class:`ParameterSet`) a frozen dataclass and derive its specs.

    Every field must be declared with :func:`parameter`; ``cls.PARAMETERS`` and
    ``cls.PARAMETERS_BY_NAME`` are built from the fields, in order.
    """
    cls = dataclasses.dataclass(frozen=True, init=False)(cls)
    specs = []
    for field in dataclasses.fields(cls):
        if _SPEC_KEY not in field.metadata:
            raise TypeError(f'{cls.__name__}.{field.name} is not declared with parameter()')
        kind, item = _KINDS[field.type if isinstance(field.type, str) else field.type.__name__]
        specs.append(ParameterSpec(name=field.name, kind=kind, item_kind=item,
                                   **field.metadata[_SPEC_KEY]))
    cls.PARAMETERS = tuple(specs)
    cls.PARAMETERS_BY_NAME = {p.name: p for p in specs}
    return cls


def flag_of(name: str) -> str:
    """Return the command-line flag of parameter ``name``: ``blade_count`` -> ``--blade-count``."""
    return '--' + name.replace('_', '-')


def bounded(name: str, kind: type, low: float, high: float, unit: str = '',
            low_open: bool = False) -> Callable[[str], Any]:
    """Return an argparse ``type`` for a number in ``[low, high]`` (``(low, high]``).

    For command-line options that are not parameters of the table (durations, limits,
    ports of a tool); the refusal names ``name``, the value and the rule.
    """
    import argparse

    rule = f'{low:g} {"<" if low_open else "<="} {name} <= {high:g}' + (
        f' ({unit})' if unit else '')

    def convert(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f'{name}={text!r} is not {"an integer" if kind is int else "a number"}: '
                f'allowed {rule}') from None
        ok = math.isfinite(value) and (value > low if low_open else value >= low) and \
            value <= high
        if not ok:
            raise argparse.ArgumentTypeError(f'{name}={value!r} is out of range: allowed {rule}')
        return value
    convert.__name__ = name
    return convert
