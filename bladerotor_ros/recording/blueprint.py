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
"""The layout a recording opens with (the default blueprint) and links to a moment in it.

:func:`build_blueprint` lays out the views; given the time of the first alarm, the time
panel is paused with a time selection around the alarm.  A blueprint holds no time cursor:
``viewer.py`` links to the alarm (a ``#when=`` fragment).
"""

from __future__ import annotations

import math
from typing import Sequence

from .layout import (
    BTT_TIMELINE,
    ENTITY_PATHS,
    INDICATOR_GROUPS,
    RAW_CHANNELS,
    SPECTRUM_CHANNELS,
    SPEED_TIMELINE,
    TIMELINE,
)
from .sdk import require_rerun, rr, rrb

__all__ = ['ALARM_WINDOW_S', 'build_blueprint']

#: Time selection around the first alarm: this long before it and after it (s).
ALARM_WINDOW_S = (3.0, 2.0)


def build_blueprint(spectrum_channels: Sequence[str] = SPECTRUM_CHANNELS,
                    indicator_names: Sequence[str] = (),
                    orbit_window_s: float = 0.25,
                    alarm_s: float | None = None) -> 'rrb.Blueprint':
    """Return the layout the recording opens with.

    Left column: time series (lateral x and y, torsion, speed, ground truth and crack
    indicators) and a state timeline (rig truth against detector state).  Middle: the
    rolling order spectra (one tab per channel, aero orders blue, crack orders red) and the
    waterfall, with the Bode (1x amplitude and phase lag; against speed with the
    ``speed_rpm`` timeline selected) and polar tabs beside it.  Right: the 3D rotor, the
    shaft orbit.  Bottom, the full width: the event log, so that the alarm's explanation
    is readable.

    Parameters
    ----------
    spectrum_channels : sequence of str
        Channels with an order-spectrum tab.
    indicator_names : sequence of str
        Not needed for the layout (the indicator view shows ``monitor/indicators/**``);
        accepted so that callers may pass what they log.
    orbit_window_s : float
        Time window of the orbit view before the time cursor (s).
    alarm_s : float or None
        Simulation time of the first alarm (s): the time panel opens paused, with
        :data:`ALARM_WINDOW_S` around it selected.  None: the viewer's default (follow).

    Returns
    -------
    rerun.blueprint.Blueprint
    """
    require_rerun()
    past = rrb.VisibleTimeRange(TIMELINE, start=rrb.TimeRangeBoundary.infinite(),
                                end=rrb.TimeRangeBoundary.cursor_relative())
    recent = rrb.VisibleTimeRange(
        TIMELINE, start=rrb.TimeRangeBoundary.cursor_relative(seconds=-float(orbit_window_s)),
        end=rrb.TimeRangeBoundary.cursor_relative())
    series = rrb.Vertical(
        _sensor_view('Lateral x, y (m)', ('x', 'y')),
        rrb.Tabs(
            _sensor_view('Torsion angle (rad)', ('torsion_angle',)),
            _sensor_view('Torsion rate (rad/s)', ('torsion_rate',)),
            _sensor_view('Speed (rad/s)', ('speed',)),
        ),
        rrb.Horizontal(*(_indicator_view(group) for group in INDICATOR_GROUPS)),
        rrb.Tabs(
            rrb.StateTimelineView(name='Crack (truth) vs detector', origin='/',
                                  contents=[ENTITY_PATHS['truth_crack'],
                                            ENTITY_PATHS['detector_state'],
                                            ENTITY_PATHS['btt_flagged']]),
            rrb.TimeSeriesView(name='Ground truth: crack depth a/h', origin='/',
                               contents=[f"{ENTITY_PATHS['truth']}/crack_depth_ratio"],
                               plot_legend=rrb.PlotLegend(visible=False)),
            rrb.TimeSeriesView(name='Ground truth: speed (rpm)', origin='/',
                               contents=[f"{ENTITY_PATHS['truth']}/speed_rpm"],
                               plot_legend=rrb.PlotLegend(visible=False)),
        ),
        row_shares=[1.9, 1.1, 4.3, 2.2],
    )
    spectrum_tabs = [
        rrb.BarChartView(name=f'Order spectrum {ch}', origin=f"{ENTITY_PATHS['spectrum']}/{ch}",
                         plot_legend=rrb.PlotLegend(visible=False))
        for ch in spectrum_channels]
    waterfall_tabs = [
        rrb.Spatial3DView(
            name=f'Waterfall {ch} (order, time, dB)',
            origin=f"{ENTITY_PATHS['waterfall']}/{ch}", time_ranges=past,
            eye_controls=rrb.EyeControls3D(position=(20.0, -22.0, 18.0),
                                           look_target=(20.0, 4.0, 2.0),
                                           eye_up=(0.0, 0.0, 1.0)))
        for ch in spectrum_channels]
    bode = ENTITY_PATHS['bode']
    transient_tabs = [
        rrb.TimeSeriesView(name=f'Bode 1x amplitude (um; timeline {SPEED_TIMELINE})',
                           origin=f'{bode}/amplitude'),
        rrb.TimeSeriesView(name=f'Bode 1x phase lag (deg; timeline {SPEED_TIMELINE})',
                           origin=f'{bode}/phase_lag'),
        rrb.Spatial2DView(name='Polar 1x (um, lag clockwise from the top)',
                          origin=ENTITY_PATHS['polar'], time_ranges=past),
    ]
    btt_tabs = [
        rrb.TimeSeriesView(name=f'BTT tip deflection per blade (um; timeline {BTT_TIMELINE} '
                                f'or {SPEED_TIMELINE})', origin='/',
                           contents=[f"{ENTITY_PATHS['btt_deflection']}/**",
                                     f"{ENTITY_PATHS['btt_resonance']}/**"]),
        rrb.TimeSeriesView(name='BTT monitor: static deflection per blade (um)',
                           origin=f"{ENTITY_PATHS['btt_blades']}/static_deflection"),
        rrb.TimeSeriesView(name='BTT monitor: static change z per blade',
                           origin=f"{ENTITY_PATHS['btt_blades']}/static_z"),
        rrb.BarChartView(name='BTT static deflection change per blade (|z|)',
                         origin=ENTITY_PATHS['btt_static_z'],
                         plot_legend=rrb.PlotLegend(visible=False)),
        rrb.TextLogView(name='BTT resonances and crack decision',
                        origin=ENTITY_PATHS['btt_events'],
                        columns=rrb.TextLogColumns(timeline_columns=[TIMELINE],
                                                   text_log_columns=['loglevel', 'body'])),
    ]
    spectra = rrb.Vertical(rrb.Tabs(*spectrum_tabs),
                           rrb.Tabs(*waterfall_tabs, *transient_tabs, *btt_tabs))
    rotor = rrb.Vertical(
        rrb.Spatial3DView(name='Rotor (deflection exaggerated)', origin='/',
                          contents=['rotor/**', 'stator/**'],
                          eye_controls=rrb.EyeControls3D(position=(0.0, -0.45, 0.35),
                                                         look_target=(0.0, 0.0, 0.0),
                                                         eye_up=(0.0, 0.0, 1.0))),
        rrb.Spatial2DView(name='Shaft orbit (um, y up)', origin=ENTITY_PATHS['orbit'],
                          time_ranges=recent),
        row_shares=[3, 2],
    )
    events = rrb.TextLogView(
        name='Events', origin='/', contents=[ENTITY_PATHS['events'], ENTITY_PATHS['rig_events']],
        columns=rrb.TextLogColumns(timeline_columns=[TIMELINE],
                                   text_log_columns=['loglevel', 'body']))
    return rrb.Blueprint(
        rrb.Vertical(rrb.Horizontal(series, spectra, rotor, column_shares=[4, 3, 3]), events,
                     row_shares=[2.75, 1.25]),
        _time_panel(alarm_s),
        rrb.SelectionPanel(state='collapsed'),
        rrb.BlueprintPanel(state='collapsed'),
        auto_views=False,
    )


def _time_panel(alarm_s: float | None) -> 'rrb.TimePanel':
    """Return the time panel: on the alarm (paused, a selection around it) when there is one."""
    if alarm_s is None or not math.isfinite(alarm_s):
        return rrb.TimePanel(timeline=TIMELINE)
    before, after = ALARM_WINDOW_S
    selection = rrb.components.AbsoluteTimeRange(
        min=rr.TimeInt(nanos=round(max(0.0, alarm_s - before) * 1e9)),
        max=rr.TimeInt(nanos=round((alarm_s + after) * 1e9)))
    return rrb.TimePanel(timeline=TIMELINE, play_state='paused', time_selection=selection)


def _indicator_view(group: str) -> 'rrb.TimeSeriesView':
    """Return the time series view of one group of crack indicators, with its legend.

    One view per group (``layout.INDICATOR_GROUPS``): all ten indicators of the paper's
    rotor in one view gave a legend taller than the view, which rerun clips.
    """
    return rrb.TimeSeriesView(
        name=f'Crack indicators, {group} (dB over baseline)',
        origin=f"{ENTITY_PATHS['indicators']}/{group}",
        plot_legend=rrb.PlotLegend(corner='LeftTop', visible=True))


def _sensor_view(name: str, channels: Sequence[str]) -> 'rrb.TimeSeriesView':
    """Return a time series view of ``rig/sensors`` that draws only ``channels``.

    The five channels are five series of one entity (one time column for all, half the
    bytes); the view hides the others with a ``SeriesLines:visible_series`` override.  Its
    legend is off: it would list the hidden series too, greyed out, and the view's name
    says what it draws (x is blue, y orange).
    """
    sensors = ENTITY_PATHS['sensors']
    visible = [ch in channels for ch, _unit in RAW_CHANNELS]
    return rrb.TimeSeriesView(
        name=name, origin=sensors, contents=['$origin'],
        plot_legend=rrb.PlotLegend(visible=False),
        overrides={f'/{sensors}': rr.SeriesLines.from_fields(visible_series=visible)})
