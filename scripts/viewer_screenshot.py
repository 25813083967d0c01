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
"""Screenshot rerun's web viewer in headless Chromium, over the DevTools protocol.

Usage (system Python with ``python3-websocket``, Chromium at /usr/bin/chromium)::

    rerun --serve-web demo.rrd --bind 127.0.0.1 --port 9877 --web-viewer-port 9091 &
    python3 scripts/viewer_screenshot.py 'URL' doc/demo_screenshot.png --wait 300

It opens URL (e.g. the ``viewer at the alarm:`` link ``bladerotor demo`` prints) at
1920x1080, saves a screenshot every ``--every`` seconds (the same file, overwritten, so a
slow load can be watched) until ``--wait`` seconds have passed, and prints the page's
console messages (the viewer logs its warnings there).  Software rendering (SwiftShader)
on a loaded machine takes minutes to compile the viewer and ingest a recording.
"""

from __future__ import annotations

import argparse
import base64
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

import websocket  # python3-websocket

CHROMIUM_FLAGS = (
    '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync',
    '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--window-size=1920,1080',
)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


class _Page:
    """One DevTools page session: send commands, collect console messages."""

    def __init__(self, ws_url: str) -> None:
        self.ws = websocket.create_connection(ws_url, timeout=600)
        self.next_id = 0

    def call(self, method: str, **params: object) -> dict:
        self.next_id += 1
        self.ws.send(json.dumps({'id': self.next_id, 'method': method, 'params': params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get('id') == self.next_id:
                if 'error' in msg:
                    print(f'{method}: {msg["error"]}', file=sys.stderr)
                return msg.get('result', {})
            _print_event(msg)


def _print_event(msg: dict) -> None:
    method = msg.get('method')
    if method == 'Runtime.consoleAPICalled':
        args = msg['params'].get('args', [])
        text = ' '.join(str(a.get('value', a.get('description', ''))) for a in args)
        if msg['params'].get('type') != 'debug':
            print(f'console.{msg["params"].get("type")}: {text[:400]}', file=sys.stderr)
    elif method == 'Log.entryAdded':
        entry = msg['params']['entry']
        print(f'log.{entry.get("level")}: {entry.get("text", "")[:400]}', file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('url')
    parser.add_argument('out')
    parser.add_argument('--wait', type=float, default=300.0, help='seconds until the last shot')
    parser.add_argument('--every', type=float, default=30.0, help='seconds between shots')
    parser.add_argument('--chromium', default='/usr/bin/chromium')
    args = parser.parse_args(argv)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(128 + signal.SIGTERM))  # -> finally
    port = _free_port()
    profile = tempfile.mkdtemp(prefix='viewer-shot-')
    browser = subprocess.Popen(
        [args.chromium, *CHROMIUM_FLAGS, f'--user-data-dir={profile}',
         f'--remote-debugging-port={port}', 'about:blank'],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(600):
            try:
                with urllib.request.urlopen(f'http://127.0.0.1:{port}/json') as r:
                    pages = [p for p in json.load(r) if p.get('type') == 'page']
                if pages:
                    break
            except OSError:
                pass
            time.sleep(0.1)
        page = _Page(pages[0]['webSocketDebuggerUrl'])
        page.call('Runtime.enable')
        page.call('Log.enable')
        page.call('Emulation.setDeviceMetricsOverride', width=1920, height=1080,
                  deviceScaleFactor=1, mobile=False)
        page.call('Page.navigate', url=args.url)
        start = time.monotonic()
        while True:
            elapsed = time.monotonic() - start
            shot = page.call('Page.captureScreenshot', format='png')
            if 'data' in shot:
                tmp = f'{args.out}.tmp.png'
                with open(tmp, 'wb') as f:
                    f.write(base64.b64decode(shot['data']))
                os.replace(tmp, args.out)
                print(f'{elapsed:.0f} s: {args.out}', file=sys.stderr, flush=True)
            if elapsed >= args.wait:
                break
            deadline = time.monotonic() + min(args.every, max(0.0, args.wait - elapsed))
            page.ws.settimeout(1.0)
            while time.monotonic() < deadline:
                try:
                    _print_event(json.loads(page.ws.recv()))
                except websocket.WebSocketTimeoutException:
                    pass
            page.ws.settimeout(600)
        return 0
    finally:
        browser.terminate()
        browser.wait(timeout=30)
        shutil.rmtree(profile, ignore_errors=True)


if __name__ == '__main__':
    sys.exit(main())
