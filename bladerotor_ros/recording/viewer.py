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
"""Open a recording in rerun's viewer at a moment, e.g. its first alarm.

rerun 0.41 puts the time cursor where a URL's ``#when=`` fragment says (and selects its
``time_selection``) only for a *segment of a dataset* on a catalog server
(``rerun+http://HOST:PORT/dataset/<id>?segment_id=<id>#when=...``).  For a served file
(``rerun --serve-web FILE.rrd``: a ``.../proxy`` URL) and for a file path the viewer drops
the fragment, and no blueprint field holds the time cursor (re_viewer's
``load_data_source`` and ``TimePanel``).  So :class:`ServedRecording` serves the file as a
one-segment dataset with rerun's own server (``rerun server -d``), registers the alarm
blueprint as the dataset's default (the layout of ``build_blueprint``, time panel paused,
the selection around the alarm) and returns the segment URL with the fragment.

Run it with ``python -m bladerotor_ros.recording demo.rrd`` (what ``bladerotor demo``
prints): it serves until Ctrl-C, hosts the web viewer and prints both links.
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import tempfile
from typing import Any, Sequence
from urllib.parse import quote

from .blueprint import ALARM_WINDOW_S, build_blueprint
from .layout import APPLICATION_ID, ENTITY_PATHS, SPECTRUM_CHANNELS, TIMELINE
from .sdk import require_rerun

__all__ = ['ServedRecording', 'alarm_url', 'first_alarm_s', 'segment_fragment', 'web_viewer_url']

#: Name of the one dataset the server holds.
DATASET_NAME = 'bladerotor'


def segment_fragment(time_s: float) -> str:
    """Return the URL fragment that puts the cursor on ``time_s`` (s) and selects around it.

    rerun's own format (``DatasetEntry.segment_url``): durations as ``+<s>s`` (to the ms),
    the selection :data:`ALARM_WINDOW_S` around the time.

    Examples
    --------
    >>> segment_fragment(9.434)
    '#when=sim_time@+9.434s&time_selection=sim_time@+6.434s..+11.434s'
    >>> segment_fragment(1.5)
    '#when=sim_time@+1.500s&time_selection=sim_time@+0.000s..+3.500s'
    """
    if not (math.isfinite(time_s) and time_s >= 0):
        raise ValueError(f'time_s={time_s!r} must be a finite time >= 0 (s)')
    before, after = ALARM_WINDOW_S
    start, end = max(0.0, time_s - before), time_s + after
    return (f'#when={TIMELINE}@+{time_s:.3f}s'
            f'&time_selection={TIMELINE}@+{start:.3f}s..+{end:.3f}s')


def web_viewer_url(data_url: str, web_port: int, host: str = '127.0.0.1') -> str:
    """Return the web viewer's page (``http://host:web_port/?url=...``) opening ``data_url``."""
    return f'http://{host}:{int(web_port)}/?url={quote(data_url, safe="")}'


def alarm_url(time_s: float, data_url: str, web_port: int | None = None,
              host: str = '127.0.0.1') -> str:
    """Return ``data_url`` (a dataset segment's) opening at ``time_s`` (s), e.g. the alarm.

    With ``web_port``, the web viewer's page around it (:func:`web_viewer_url`).  The
    fragment works for a dataset segment only (:class:`ServedRecording` makes one); rerun
    0.41 ignores it in a ``.../proxy`` URL or a file path.

    Examples
    --------
    >>> alarm_url(9.434, 'rerun+http://127.0.0.1:51234/dataset/D?segment_id=S')
    'rerun+http://127.0.0.1:51234/dataset/D?segment_id=S#when=sim_time@+9.434s&time_selection=sim_time@+6.434s..+11.434s'
    """
    url = data_url.split('#', 1)[0] + segment_fragment(time_s)
    return url if web_port is None else web_viewer_url(url, web_port, host)


def first_alarm_s(rrd_path: str | os.PathLike) -> float | None:
    """Return the sim time (s) of the first ``[ALARM]`` event of a recording, or None."""
    require_rerun()
    from rerun.chunk import RrdReader
    first = None
    path = f"/{ENTITY_PATHS['events']}"
    for chunk in RrdReader(str(rrd_path)).store().stream():
        if chunk.entity_path != path or chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        times = batch.column(TIMELINE).cast('int64').to_pylist()
        for t_ns, text in zip(times, batch.column('TextLog:text').to_pylist()):
            text = text[0] if isinstance(text, list) else text
            if '[ALARM]' in str(text) and (first is None or t_ns < first):
                first = t_ns
    return None if first is None else first * 1e-9


class ServedRecording:
    """One recording served as a dataset segment by ``rerun server``, opened at a time.

    Parameters
    ----------
    rrd_path : path
        The recording.
    time_s : float
        Sim time (s) to open at: the cursor there, :data:`ALARM_WINDOW_S` around it selected.
    port : int
        Port of the catalog server (rerun's default 51234).
    host : str
        Address it listens on.
    spectrum_channels : sequence of str or None
        Spectrum tabs of the registered blueprint (default: the recorder's).
    """

    def __init__(self, rrd_path: str | os.PathLike, time_s: float, *, port: int = 51234,
                 host: str = '127.0.0.1', spectrum_channels: Sequence[str] | None = None
                 ) -> None:
        require_rerun()
        self.rrd_path = Path(rrd_path).resolve()
        if not self.rrd_path.is_file():
            raise FileNotFoundError(f'rrd={str(rrd_path)!r} is not a file')
        self.fragment = segment_fragment(time_s)
        self.time_s = float(time_s)
        self.host, self.port = host, int(port)
        self.spectrum_channels = spectrum_channels
        self.catalog_url = f'rerun+http://{host}:{self.port}'
        self.url: str | None = None  # the segment URL with the fragment
        self._dir = tempfile.mkdtemp(prefix='bladerotor-view-')
        self._server: subprocess.Popen | None = None

    def start(self, timeout_s: float = 120.0) -> str:
        """Start the server, register the blueprint; return the segment URL (``self.url``)."""
        data = Path(self._dir, 'data')
        data.mkdir()
        try:  # the server skips symbolic links: a hard link, else a copy
            os.link(self.rrd_path, data / self.rrd_path.name)
        except OSError:
            shutil.copy2(self.rrd_path, data / self.rrd_path.name)
        log = open(Path(self._dir, 'server.log'), 'wb')
        self._server = subprocess.Popen(
            [sys.executable, '-m', 'rerun_cli', 'server', '-d', f'{DATASET_NAME}={data}',
             '--host', self.host, '-p', str(self.port)],
            stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            start_new_session=True)  # rerun_cli runs the binary as a child: stop the group
        log.close()
        dataset = self._wait_for_dataset(timeout_s)
        segment = dataset.segment_ids()[0]
        self._register_blueprint(dataset)
        self.url = alarm_url(self.time_s, dataset.segment_url(segment))
        return self.url

    def _wait_for_dataset(self, timeout_s: float) -> Any:
        """Return the server's dataset once it lists its segment (the file is loaded)."""
        import time

        from rerun_bindings import CatalogClientInternal  # rerun.catalog needs datafusion
        deadline = time.monotonic() + timeout_s
        while True:
            if self._server.poll() is not None:
                raise RuntimeError(f'rerun server exited with {self._server.returncode} '
                                   f'(port {self.port} in use?): {self._server_log()}')
            try:
                client = CatalogClientInternal(self.catalog_url)
                for dataset in client.datasets(False):
                    if dataset.entry_details().name == DATASET_NAME and dataset.segment_ids():
                        return dataset
            except Exception:  # noqa: BLE001 - not listening yet
                pass
            if time.monotonic() > deadline:
                raise RuntimeError(f'rerun server at {self.catalog_url} did not list '
                                   f'{self.rrd_path.name} within {timeout_s:g} s: '
                                   f'{self._server_log()}')
            time.sleep(0.2)

    def _register_blueprint(self, dataset: Any) -> None:
        """Make the alarm blueprint the dataset's default layout."""
        channels = self.spectrum_channels or SPECTRUM_CHANNELS
        path = Path(self._dir, 'alarm.rbl')
        build_blueprint(channels, alarm_s=self.time_s).save(APPLICATION_ID, str(path))
        blueprints = dataset.blueprint_dataset()
        ids = blueprints.register([path.as_uri()], recording_layers=['base'],
                                  on_duplicate='replace', object_store_config=None).wait(60)
        dataset.set_default_blueprint_segment_id(ids[0])

    def _server_log(self) -> str:
        try:
            text = Path(self._dir, 'server.log').read_text(errors='replace')
        except OSError:
            return ''
        return ' '.join(text.strip().splitlines()[-3:])[-400:]

    def close(self) -> None:
        """Stop the server and remove its directory."""
        if self._server is not None:
            _stop_group(self._server)
            self._server = None
        shutil.rmtree(self._dir, ignore_errors=True)

    def __enter__(self) -> 'ServedRecording':
        self.start()
        return self

    def __exit__(self, *exc_info: Any) -> None:
        self.close()


def _stop_group(process: subprocess.Popen, timeout_s: float = 10.0) -> None:
    """Stop ``process`` and every process of its group (its own session), and wait for them.

    ``python -m rerun_cli`` runs the ``rerun`` binary as a child: the group is gone only
    when that child, which holds the port, is gone too.
    """
    import time
    for sig in (signal.SIGTERM, signal.SIGKILL):
        deadline = time.monotonic() + timeout_s
        try:
            os.killpg(process.pid, sig)
        except ProcessLookupError:
            break
        while time.monotonic() < deadline:
            process.poll()  # reap the leader, so that the group can vanish
            try:
                os.killpg(process.pid, 0)
            except ProcessLookupError:
                process.wait()
                return
            time.sleep(0.05)
    process.wait()


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m bladerotor_ros.recording FILE.rrd [--at S]``: serve it at the alarm."""
    parser = argparse.ArgumentParser(
        prog='python -m bladerotor_ros.recording',
        description='Serve a recording so that rerun\'s viewer opens it at its first alarm '
                    '(or --at S): time cursor there, a time selection around it.')
    parser.add_argument('rrd', help='the recording (.rrd)')
    parser.add_argument('--at', type=float, default=None, metavar='S',
                        help='sim time to open at (s; default: the first [ALARM] event)')
    parser.add_argument('--port', type=int, default=51234, help='catalog server port (51234)')
    parser.add_argument('--web-port', type=int, default=9090,
                        help='port of the web viewer (9090); 0: no web viewer')
    args = parser.parse_args(argv)
    if not os.path.isfile(args.rrd):
        parser.error(f'rrd={args.rrd!r} is not a file')
    for name in ('port', 'web_port'):
        value = getattr(args, name)
        if not (0 if name == 'web_port' else 1) <= value <= 65535:
            parser.error(f'{name.replace("_", "-")}={value!r} is out of range: allowed '
                         f'{0 if name == "web_port" else 1} <= {name.replace("_", "-")} '
                         '<= 65535')
    time_s = args.at if args.at is not None else first_alarm_s(args.rrd)
    if time_s is None:
        parser.error(f'rrd={args.rrd!r} holds no [ALARM] event: give the time with --at S')
    if not (math.isfinite(time_s) and time_s >= 0):
        parser.error(f'at={time_s!r} is out of range: allowed at >= 0 (s)')
    served = ServedRecording(args.rrd, time_s, port=args.port)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(128 + signal.SIGTERM))
    try:
        url = served.start()
        print(f'native viewer: rerun {url!r}', flush=True)
        if args.web_port:
            import rerun as rr
            rr.serve_web_viewer(web_port=args.web_port, open_browser=False)
            print(f'web viewer:    {web_viewer_url(url, args.web_port)}', flush=True)
        print('serving until Ctrl-C', flush=True)
        try:
            served._server.wait()
        except KeyboardInterrupt:
            pass
        return 0
    except KeyboardInterrupt:
        return 128 + signal.SIGINT
    except RuntimeError as exc:
        print(f'{parser.prog}: error: {exc}', file=sys.stderr)
        return 1
    finally:
        served.close()
