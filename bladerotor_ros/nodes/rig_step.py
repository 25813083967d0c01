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
"""One turn of the rig's stepping thread, without rclpy: step, check, record, status.

* :func:`step_with_snapshots` steps a block and takes the rotor snapshots inside it;
* :func:`check_finite` refuses a block or snapshot with NaN/inf (nothing non-finite is
  published);
* :class:`StepRecord` is what one turn of the thread produced, ready to publish;
* :func:`rig_status` is the level and message of the rig's ``/diagnostics`` status, naming
  the cause of a WARN or ERROR.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus
import numpy as np

from ..simulation import RigSimulator, SensorBlock, SimulationError

__all__ = ['StepRecord', 'check_finite', 'rig_status', 'step_with_snapshots', 'time_msg']


def step_with_snapshots(sim: RigSimulator, sample_count: int, snapshot_interval: int
                        ) -> tuple[SensorBlock, list[tuple[int, dict[str, Any]]]]:
    """Step ``sample_count`` samples and take the snapshots that fall inside the block.

    A snapshot is taken at every sample index ``i`` with ``i % snapshot_interval == 0`` and
    ``start <= i < start + sample_count``: the simulator is stepped up to ``i`` and
    :meth:`RigSimulator.snapshot` gives the state at the time of sample ``i``.  The sensor
    stream does not depend on where the block is cut, so the block equals
    ``sim.step(sample_count)``.  (Only the ground truth's ``crack_open_fraction``, a mean
    over the last ``step``, then covers the last piece of a cut block.)

    Parameters
    ----------
    sim : RigSimulator
    sample_count : int
        Samples in the block, >= 1.
    snapshot_interval : int
        Samples between snapshots; 0 = no snapshots.

    Returns
    -------
    block : SensorBlock
        The ``sample_count`` samples.
    snapshots : list of (int, dict)
        ``(sample_index, snapshot)`` in increasing index order.
    """
    start = sim.sample_index
    if snapshot_interval <= 0:
        return sim.step(sample_count), []
    end = start + sample_count
    first = -(-start // snapshot_interval) * snapshot_interval
    snapshots = []
    pieces = []
    for index in range(first, end, snapshot_interval):
        if index > sim.sample_index:
            pieces.append(sim.step(index - sim.sample_index).data)
        snapshots.append((index, sim.snapshot()))
    if not pieces:
        return sim.step(end - sim.sample_index), snapshots
    if end > sim.sample_index:
        pieces.append(sim.step(end - sim.sample_index).data)
    return SensorBlock(start, sim.config.sample_rate, np.concatenate(pieces)), snapshots


def time_msg(sample_index: int, fs_hz: float) -> Time:
    """Return the ROS time of sample ``sample_index`` at ``fs_hz``."""
    nanoseconds = int(round(sample_index * 1e9 / fs_hz))
    return Time(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def check_finite(block: SensorBlock, snapshots: list[tuple[int, dict[str, Any]]]) -> None:
    """Raise SimulationError if a sample or a snapshot value is NaN or infinite."""
    if not np.isfinite(block.data).all():
        bad = int(np.flatnonzero(~np.isfinite(block.data).all(axis=1))[0])
        raise SimulationError(f'non-finite sample at index {block.start_index + bad} '
                              f'(t={(block.start_index + bad) / block.sample_rate:.6f} s)')
    for index, snapshot in snapshots:
        for key in ('blade_tip_deflection', 'disk_center', 'shaft_angle', 'torsion_angle'):
            if not np.isfinite(np.asarray(snapshot[key], dtype=float)).all():
                raise SimulationError(f'non-finite {key} in the snapshot at index {index}')


@dataclasses.dataclass(frozen=True)
class StepRecord:
    """One turn of the stepping thread: the block stepped, with what it needs to go out.

    Attributes
    ----------
    block : SensorBlock
    snapshots : list of (int, dict)
        Rotor snapshots inside the block (:func:`step_with_snapshots`).
    settings : RigSettings
        The settings the block was stepped with.
    generation : int
        The reset count when it was stepped (a reset since then drops the block).
    step_s : float
        Wall-clock time the stepping took (s).
    """

    block: SensorBlock
    snapshots: list
    settings: Any  # RigSettings
    generation: int
    step_s: float

    @property
    def end_index(self) -> int:
        """Return the index of the first sample after the block."""
        return self.block.start_index + len(self.block.data)


def rig_status(window: dict[str, float], achieved: float, target: float, fault: str | None,
               waiting: str | None, capacity_warning: str | None) -> tuple[bytes, str]:
    """Return the (level, message) of the rig's /diagnostics status, naming the cause.

    Parameters
    ----------
    window : dict
        :meth:`PacingStats.take_window` of the last period.
    achieved, target : float
        Achieved and target real-time factor (-).
    fault, waiting, capacity_warning : str or None
        Why the rig stopped, what it waits for, why it cannot keep real time.
    """
    if fault:
        return DiagnosticStatus.ERROR, (f'simulation stopped: {fault}; ~/reset or a parameter '
                                        'change restarts it')
    if waiting:
        return DiagnosticStatus.OK, f'not stepping yet: {waiting}'
    if target > 0 and (window['overruns'] or window['resyncs']):
        text = (f'cannot keep up: {window["overruns"]} overrun(s) in the last period (blocks '
                f'published more than one block period late, max lag '
                f'{1e3 * window["max_lag_s"]:.1f} ms)')
        if window['resyncs']:
            text += f', {window["resyncs"]} resync(s) (schedule re-anchored)'
        return DiagnosticStatus.WARN, text + f'; achieved RTF {achieved:.2f}, target {target:g}'
    if target > 0 and window['blocks'] >= 3 and achieved < 0.9 * target:
        return DiagnosticStatus.WARN, (f'cannot keep up: achieved RTF {achieved:.2f} < target '
                                       f'{target:g} without overruns (stepping too slow)')
    if capacity_warning:
        return DiagnosticStatus.WARN, capacity_warning
    if target > 0:
        return DiagnosticStatus.OK, f'running: achieved RTF {achieved:.2f} (target {target:g})'
    return DiagnosticStatus.OK, f'running as fast as possible: achieved RTF {achieved:.2f}'
