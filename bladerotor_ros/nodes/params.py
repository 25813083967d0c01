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
"""ROS parameters from :class:`~bladerotor_ros.model.parameters.ParameterSpec` tables (node glue).

* :func:`descriptor_for` builds a ``ParameterDescriptor`` (description ending with the unit,
  allowed range as text and as ``floating_point_range``/``integer_range``).
* :class:`SpecParameters` declares one ROS parameter per spec, reads the values once into a
  validated object (a ``RigConfig`` for the rig), and routes every later set-request through
  the same validator: a refused change returns ``SetParametersResult(successful=False,
  reason=<the ConfigError text>)`` and the node keeps its old values.
* :func:`run_node` is the ``main`` body shared by the nodes: ``rclpy.init`` as a context,
  spin, clean exit on SIGINT/SIGTERM, exit status 2 with one line for a refused start-up
  configuration.  It spins rclpy's ``EventsExecutor`` (less CPU per message) and falls back
  to ``SingleThreadedExecutor`` where that does not exist; :func:`make_executor`.
  ``--help`` (before ``--ros-args``) prints the usage and the node's parameter table
  (:func:`node_help`) and exits 0 without touching ROS; a params file that does not exist
  or does not parse is refused with one line and status 2 before rclpy starts.

No exception escapes a set-parameters callback: a ConfigError is refused with its text, any
other exception (from the model build, say) is refused with its type and one-line reason,
and the node keeps its old values.

rclpy checks a descriptor's numeric range before any callback, so for a plain out-of-range
number in a set-request the reason is rclpy's (``Parameter crack_depth_ratio out of range
Min: 0.0, Max: 0.9, value: 1.2``); at start-up the overrides are checked against the specs
first, so the one line is the spec's.  Every descriptor is dynamically typed, so wrong types,
integer values for float settings, list entries, relations between settings and the
scenario syntax are refused with the ConfigError text (naming the parameter).
"""

from __future__ import annotations

from array import array
import os
import sys
from typing import Any, Callable, Iterable, Mapping, Sequence

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
import rclpy
from rclpy.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterException,
)
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from bladerotor_ros.model.config import PARAMETERS, RigConfig
from bladerotor_ros.model.parameters import (
    ConfigError,
    ParameterSpec,
    unknown_parameter_message,
)
from bladerotor_ros.model.params_file import read_yaml
from bladerotor_ros.wire.node_parameters import check_params_file

from . import stop as node_stop

__all__ = ['EXECUTOR_ENV', 'SpecParameters', 'config_from_values', 'descriptor_for',
           'make_executor', 'node_help', 'normalise_value', 'one_line', 'run_node',
           'split_values']

#: Environment variable that picks the executor of :func:`run_node`: ``events`` (default) or
#: ``single`` (rclpy's SingleThreadedExecutor).
EXECUTOR_ENV = 'BLADEROTOR_EXECUTOR'
EXECUTOR_CHOICES = ('events', 'single')
#: :func:`run_node` returns to Python at least this often (s): rclpy's EventsExecutor.spin()
#: does not return on SIGINT/SIGTERM (Kilted wheels), a loop of spin_once() does.
SPIN_POLL_S = 0.1
#: Errors of the executor itself in a row after which :func:`run_node` gives up (status 1).
MAX_EXECUTOR_ERRORS = 100


def one_line(exc: BaseException) -> str:
    """Return ``'<ExceptionType>: <first line of the message>'`` (the type alone if empty)."""
    text = str(exc).strip().splitlines()
    return f'{type(exc).__name__}: {text[0]}' if text else type(exc).__name__


def node_help(prog: str, summary: str, specs: Sequence[ParameterSpec]) -> str:
    """Return the ``--help`` text of a node: usage and one line per parameter.

    Each parameter line gives the name, the type, the default, the allowed range and the
    unit, then the description, all from the specs (the same table the node declares).
    """
    lines = [f'usage: {prog} [--help] [--ros-args [-p NAME:=VALUE]... '
             '[--params-file FILE] [-r __ns:=/NAMESPACE]]', '', summary.strip(), '',
             'parameters (name, type, default, allowed range, unit):']
    width = max((len(spec.name) for spec in specs), default=0)
    for spec in specs:
        default = spec.default
        if isinstance(default, bool):
            default = str(default).lower()
        elif isinstance(default, str):
            default = repr(default)
        unit = f' [{spec.unit}]' if spec.unit else ''
        lines.append(f'  {spec.name:<{width}}  {spec.kind.__name__}, default {default}, '
                     f'{spec.describe_range()}{unit}')
        lines.append(f'  {"":<{width}}  {spec.description}')
    return '\n'.join(lines) + '\n'


def _wants_help(argv: Sequence[str]) -> bool:
    """Return True if ``-h``/``--help`` comes before any ``--ros-args`` section."""
    for arg in argv:
        if arg == '--ros-args':
            return False
        if arg in ('-h', '--help'):
            return True
    return False


def _params_file_problem(argv: Sequence[str]) -> str | None:
    """Return one line on the first ``--params-file`` of ``argv`` that is refused, or None.

    Checks existence, size, encoding and YAML syntax as
    :func:`bladerotor_ros.model.params_file.read_yaml` does for the CLI (at most 1 MiB, no
    aliases): rcl would raise a 20-line RCLError, or expand an alias bomb.  Then the keys, as
    ``bladerotor_launch`` and ``simulate --config`` check them
    (:func:`bladerotor_ros.wire.node_parameters.check_params_file`): a key no node of the
    package declares (in a ``/**`` section), or not the node's (in a ``rig``, ``monitor`` or
    ``recorder`` section), is refused naming the key, the file and the closest name; a
    renamed key with its new names.  ROS would ignore it silently.
    """
    for flag, path in zip(argv, argv[1:]):
        if flag != '--params-file':
            continue
        if not os.path.isfile(path):
            return f'--params-file {path}: no such file'
        try:
            check_params_file(read_yaml(path, what='--params-file'), path)
        except ConfigError as exc:
            return str(exc)
    return None


def descriptor_for(spec: ParameterSpec, enforce_range: bool = True) -> ParameterDescriptor:
    """Return the ROS ParameterDescriptor of one spec.

    Every setting uses ``dynamic_typing``: rclpy's own type check would refuse a wrong type
    with a reason that does not name the parameter, so the spec's validator does it (one
    line naming the parameter, the value and the rule).  So ``ros2 param set /rig speed_rpm
    3000`` (an integer on the command line) and ``speed_rpm: 3000`` in YAML are accepted
    and converted; a list setting accepts a single integer the same way.

    Parameters
    ----------
    spec : ParameterSpec
    enforce_range : bool
        Put the range into ``floating_point_range``/``integer_range`` (enforced by rclpy and
        shown by ``ros2 param describe``); it is always in ``additional_constraints``.
    """
    unit = spec.unit if spec.unit else '-'
    description = f'{spec.description} ({unit})'
    if spec.structural:
        description += '; structural: a change rebuilds the model'
    descriptor = ParameterDescriptor(name=spec.name, description=description,
                                     additional_constraints=spec.describe_range())
    if spec.kind is float:
        descriptor.type = ParameterType.PARAMETER_DOUBLE
        descriptor.dynamic_typing = True
        if enforce_range and spec.minimum is not None and spec.maximum is not None:
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=float(spec.lowest), to_value=float(spec.maximum), step=0.0)]
    elif spec.kind is int:
        descriptor.type = ParameterType.PARAMETER_INTEGER
        descriptor.dynamic_typing = True
        if enforce_range and spec.minimum is not None and spec.maximum is not None:
            descriptor.integer_range = [IntegerRange(
                from_value=int(spec.lowest), to_value=int(spec.maximum), step=1)]
    elif spec.kind is bool:
        descriptor.type = ParameterType.PARAMETER_BOOL
        descriptor.dynamic_typing = True
    elif spec.kind is str:
        descriptor.type = ParameterType.PARAMETER_STRING
        descriptor.dynamic_typing = True
    elif spec.kind is list:
        descriptor.type = (ParameterType.PARAMETER_INTEGER_ARRAY if spec.item_kind is int
                           else ParameterType.PARAMETER_DOUBLE_ARRAY)
        descriptor.dynamic_typing = True
    return descriptor


def normalise_value(value: Any) -> Any:
    """Return a parameter value as plain Python (``array('q')`` and tuples become lists)."""
    if isinstance(value, (array, tuple)):
        return list(value)
    return value


def split_values(values: Mapping[str, Any],
                 model_names: Iterable[str] = tuple(p.name for p in PARAMETERS)
                 ) -> tuple[dict[str, Any], dict[str, Any]]:
    """Return ``(model_values, other_values)`` split by name."""
    model_names = set(model_names)
    model = {k: v for k, v in values.items() if k in model_names}
    other = {k: v for k, v in values.items() if k not in model_names}
    return model, other


def config_from_values(values: Mapping[str, Any]) -> RigConfig:
    """Return the RigConfig of the model settings in ``values`` (others are ignored)."""
    model, _ = split_values(values)
    return RigConfig.from_mapping(model)


class SpecParameters:
    """Declare ROS parameters from specs and validate every change with one function.

    Parameters
    ----------
    node : rclpy.node.Node
    specs : sequence of ParameterSpec
        One ROS parameter each; ``spec.validate`` converts each value.
    validate : callable, optional
        ``validate(values) -> state`` for the complete set of converted values (a dict
        name -> value); raises ConfigError to refuse.  Default: return the dict.
    apply : callable, optional
        ``apply(old_state, new_state, changed_names)`` called from the set-request once
        ``validate`` accepted it; may raise ConfigError to refuse (it must then leave the
        old state in force).  Runs in the on-set callback so that a refusal reaches the
        caller as ``SetParametersResult.reason``.
    enforce_range : bool
        See :func:`descriptor_for`.

    Raises
    ------
    ConfigError
        If the declared values (defaults and parameter overrides, e.g. a params file) are
        refused, or an override names a renamed parameter; from rclpy:
        InvalidParameterValueException (range) and InvalidParameterTypeException.
    """

    def __init__(self, node: Node, specs: Sequence[ParameterSpec],
                 validate: Callable[[dict[str, Any]], Any] | None = None,
                 apply: Callable[[Any, Any, frozenset[str]], None] | None = None,
                 enforce_range: bool = True) -> None:
        self._node = node
        self._specs = {spec.name: spec for spec in specs}
        self._validate = validate if validate is not None else dict
        self._apply = apply
        overrides = getattr(node, '_parameter_overrides', {})
        for name in overrides:  # ROS would ignore an old name silently
            renamed = unknown_parameter_message(name, self._specs)
            if renamed:
                raise ConfigError(renamed)
        for spec in specs:  # the spec's one line, rather than rclpy's range exception
            if spec.name in overrides:
                spec.validate(normalise_value(overrides[spec.name].value))
        declared = node.declare_parameters('', [
            (spec.name, _declared_default(spec), descriptor_for(spec, enforce_range))
            for spec in specs])
        self._values = self._convert({p.name: p.value for p in declared})
        self._state = self._validate(dict(self._values))
        # store the converted values with their declared type (e.g. speed_rpm: 3000 in YAML
        # becomes the double 3000.0), so that `ros2 param get` shows what is in force
        retyped = [Parameter(p.name, value=self._values[p.name]) for p in declared
                   if _retype_needed(p.value, self._values[p.name])]
        if retyped:
            node.set_parameters(retyped)
        if hasattr(node, 'add_pre_set_parameters_callback'):  # not on Humble
            node.add_pre_set_parameters_callback(self._pre_set_parameters_callback)
        node.add_on_set_parameters_callback(self._on_set_parameters_callback)

    @property
    def values(self) -> dict[str, Any]:
        """Current converted values, as a copy."""
        return dict(self._values)

    @property
    def state(self) -> Any:
        """What ``validate`` made of the current values (e.g. a RigConfig)."""
        return self._state

    def _convert(self, raw: Mapping[str, Any]) -> dict[str, Any]:
        return {name: self._specs[name].validate(normalise_value(value))
                for name, value in raw.items()}

    def _pre_set_parameters_callback(self, parameters: list[Parameter]) -> list[Parameter]:
        """Convert an integer for a float setting (and an integer for a list) before checks."""
        out = []
        for p in parameters:
            spec = self._specs.get(p.name)
            if spec is not None and p.type_ != Parameter.Type.NOT_SET:
                try:
                    value = spec.validate(normalise_value(p.value))
                except Exception:  # noqa: B902 - refused by the on-set callback, with reason
                    value = None  # refused later by the on-set callback, with the reason
                if value is not None and _retype_needed(p.value, value):
                    p = Parameter(p.name, value=value)
            out.append(p)
        return out

    def _on_set_parameters_callback(self, parameters: list[Parameter]) -> SetParametersResult:
        raw = {p.name: p.value for p in parameters if p.name in self._specs}
        if not raw:
            return SetParametersResult(successful=True)
        for p in parameters:
            if p.name in raw and p.type_ == Parameter.Type.NOT_SET:
                return SetParametersResult(successful=False,
                                           reason=f'{p.name} cannot be undeclared')
            if p.name == 'use_sim_time' and p.type_ != Parameter.Type.BOOL:
                # rclpy's time source refuses it after us: refuse before applying anything
                return SetParametersResult(successful=False,
                                           reason=f'use_sim_time={p.value!r} must be true or '
                                                  'false')
        try:
            changes = self._convert(raw)
            candidate = dict(self._values)
            candidate.update(changes)
            state = self._validate(candidate)
            changed = frozenset(k for k, v in changes.items() if self._values[k] != v)
            if self._apply is not None and changed:
                self._apply(self._state, state, changed)
        except ConfigError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        except Exception as exc:  # noqa: B902 - no exception may escape into rclpy
            shown = ', '.join(f'{k}={v!r}' for k, v in raw.items())
            return SetParametersResult(successful=False,
                                       reason=f'{shown} refused: {one_line(exc)}')
        self._values, self._state = candidate, state
        return SetParametersResult(successful=True)


def _retype_needed(raw: Any, converted: Any) -> bool:
    """Return True when ``converted`` has another ROS type than ``raw`` (3000 -> 3000.0)."""
    if isinstance(converted, float):
        return not isinstance(raw, float)
    if isinstance(converted, int) and not isinstance(converted, bool):
        return isinstance(raw, bool) or not isinstance(raw, int)
    if isinstance(converted, list):  # [1, 2] for a list of numbers becomes [1.0, 2.0]
        return not isinstance(raw, (list, array, tuple)) or any(
            type(a) is not type(b) for a, b in zip(raw, converted))
    return False


def _declared_default(spec: ParameterSpec) -> Any:
    if spec.kind is list:
        return list(spec.default)
    return spec.default


def _executor_choice(choice: str | None = None) -> str:
    if choice is None:
        choice = os.environ.get(EXECUTOR_ENV, '').strip().lower() or 'events'
    if choice not in EXECUTOR_CHOICES:
        raise ValueError(f'{EXECUTOR_ENV}={choice!r} is not one of {", ".join(EXECUTOR_CHOICES)}')
    return choice


def make_executor(choice: str | None = None) -> tuple[Executor, str]:
    """Return ``(executor, name)``: rclpy's EventsExecutor if available, else single-threaded.

    ``rclpy.experimental.EventsExecutor`` (Jazzy and newer) dispatches ready entities from
    C++ instead of rebuilding a wait set in Python for every message; the monitor at RTF 1
    uses about a fifth less CPU with it.  It is not in Humble, and a failure to build it
    falls back too.

    Parameters
    ----------
    choice : {'events', 'single'}, optional
        Default: the environment variable ``BLADEROTOR_EXECUTOR``, else ``'events'``.

    Raises
    ------
    ValueError
        If ``choice`` (or the environment variable) is not one of the choices.
    """
    if _executor_choice(choice) == 'events':
        try:
            from rclpy.experimental import EventsExecutor
            return EventsExecutor(), 'events'
        except (ImportError, AttributeError, RuntimeError):
            pass  # Humble, or the C++ extension is missing: the Python executor works everywhere
    return SingleThreadedExecutor(), 'single'


def _spin(executor: Executor, node: Node) -> None:
    """Spin ``executor`` until rclpy shuts down; an error of the executor itself is survived.

    The node's callbacks catch their own errors; what reaches here is rclpy's (the
    experimental EventsExecutor once raised ``RuntimeError: Unable to convert call argument
    '0' to Python object`` for one event under load).  It is logged with its reason and the
    spinning goes on; after :data:`MAX_EXECUTOR_ERRORS` in a row it is raised.
    """
    errors = 0
    while rclpy.ok() and not node_stop.requested():
        try:
            executor.spin_once(timeout_sec=SPIN_POLL_S)
            errors = 0
        except ExternalShutdownException:
            raise
        except Exception as exc:  # noqa: B902 - one bad event must not stop the node
            if not rclpy.ok():
                raise
            errors += 1
            if errors >= MAX_EXECUTOR_ERRORS:
                raise
            node.get_logger().error(f'executor error, event dropped ({one_line(exc)})',
                                    throttle_duration_sec=5.0)


def run_node(node_factory: Callable[[], Node], args: list[str] | None = None,
             specs: Sequence[ParameterSpec] = (), prog: str = '', summary: str = '') -> int:
    """Create and spin a node; return the process exit status.

    ``--help`` (before ``--ros-args``) prints :func:`node_help` of ``prog``, ``summary`` and
    ``specs`` and returns 0 without touching ROS.  A params file that does not exist or does
    not parse, and any error of rclpy's argument parsing, is one line and status 2.

    SIGINT and SIGTERM end the node cleanly with status 0, also when they arrive while the
    node is being built (it ends once built).  In a node process the handlers of
    :mod:`.stop` are in place from the first instant and stay the only ones (rclpy is
    started without its own): a signal before ROS starts exits 0 at once; later it ends the
    spinning, and the node, the executor and then the context are stopped in that order from
    this thread; a second one while the node stops changes nothing.  rclpy's handlers would
    shut the context down from their own thread while the executor may still be registering
    the node's entities; the EventsExecutor then keeps callbacks it no longer tracks and
    aborts the process when it is destroyed ("Destroying callback manager with callbacks
    remaining", status -6, seen in about 1 of 15 double Ctrl-Cs).  Elsewhere (tests)
    rclpy's handlers are used.  A refused
    configuration at start-up is logged as one line and returns 2.  The node's
    ``shutdown()`` method, if any, is called, and the executor is shut down, before the node
    is destroyed; if ``shutdown()`` returns threads it could not stop, a node process ends
    at once after that (:func:`.stop.exit_now`).  The executor is :func:`make_executor`'s
    (``BLADEROTOR_EXECUTOR``); it is spun with ``spin_once(SPIN_POLL_S)`` in a loop,
    because the EventsExecutor's ``spin()`` would not return on a signal.
    """
    argv = list(sys.argv[1:] if args is None else args)
    if _wants_help(argv):
        print(node_help(prog or os.path.basename(sys.argv[0]), summary, specs), end='',
              flush=True)
        return 0
    try:
        choice = _executor_choice()
    except ValueError as exc:
        print(f'[ERROR] refused configuration: {exc}', file=sys.stderr, flush=True)
        return 2
    problem = _params_file_problem(argv)
    context = None
    if problem is None:
        node_stop.enter_ros()  # from here a signal only counts; run_node stops (see .stop)
        try:
            # the stop handlers alone act on a signal (see the docstring)
            options = ({'signal_handler_options': SignalHandlerOptions.NO}
                       if node_stop.installed() else {})
            # an InitContextManager on Jazzy and newer, None on Humble
            context = rclpy.init(args=args, **options)
        except Exception as exc:  # noqa: B902 - RCLError on bad --ros-args
            problem = str(exc).split(', at /')[0].strip() or type(exc).__name__
    if problem is not None:
        print(f'[ERROR] refused configuration: {problem}', file=sys.stderr, flush=True)
        return 2
    node = None
    executor = None
    status = 0
    left = None
    try:
        # before the node: a signal may come at any time
        executor, _ = make_executor(choice)
        if not node_stop.requested():
            node = node_factory()
            executor.add_node(node)
            _spin(executor, node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ConfigError, InvalidParameterValueException, InvalidParameterTypeException,
            ParameterException) as exc:
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f'[ERROR] refused configuration: {text}', file=sys.stderr, flush=True)
        status = 2
    except Exception:  # noqa: B902 - after a signal rclpy raises RCLError from any call
        if rclpy.ok():
            raise
    finally:
        node_stop.ignore_from_now()  # a second signal while stopping: finish quietly
        try:
            if node is not None:
                stop = getattr(node, 'shutdown', None)
                if callable(stop):
                    left = stop()
            if executor is not None:
                # the EventsExecutor holds the node's entities: release them before the node
                executor.shutdown()
            if node is not None:
                node.destroy_node()
        except KeyboardInterrupt:  # a second Ctrl-C while stopping: finish quietly
            pass
        finally:
            if context is not None and hasattr(context, '__exit__'):
                context.__exit__(None, None, None)
            else:
                rclpy.try_shutdown()
    if left:
        # a thread that cannot be stopped (numba compiling): the interpreter's finalisation
        # with it running can abort the process; end it now, streams flushed
        node_stop.exit_now(status)
    return status
