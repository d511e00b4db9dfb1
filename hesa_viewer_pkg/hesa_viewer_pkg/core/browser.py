"""
Screenshots of the served web viewer with headless Chromium (no GPU, no display).

Chromium is driven over the DevTools protocol on a pipe (``--remote-debugging-pipe``: JSON
messages separated by NUL bytes on file descriptors 3 and 4), so nothing beyond the Python
standard library and the browser is needed. Without a GPU the viewer's wgpu falls back to
WebGL2 on SwiftShader (``--use-angle=swiftshader --enable-unsafe-swiftshader``); the viewer
then shows "Software rasterizer" in its top bar and renders every view.

The page's ``load`` event comes long before the viewer draws (the wasm bundle compiles and
shaders link after it), so :func:`screenshot` polls screenshots until the image looks like
the viewer's UI (:func:`looks_rendered`) and stays so, instead of waiting a fixed time.
"""

import base64
import json
import os
from pathlib import Path
import select
import shutil
import subprocess
import tempfile
import time

import numpy as np

from .processes import stop_process_group

#: Flags for a headless software-rendered WebGL2 context (checked with Chromium 156).
SOFTWARE_GL_FLAGS = ('--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader')


class BrowserError(RuntimeError):
    """Chromium is missing, died, or the page did not render in time; the message says why."""


def find_chromium():
    """Return the path of a Chromium executable (Debian's ``chromium`` first), or None."""
    for name in ('chromium', 'chromium-browser', 'google-chrome', 'chrome'):
        path = shutil.which(name)
        if path:
            return path
    return None


def image_stats(png):
    """Return (grey standard deviation, distinct colours, light-pixel share) of PNG bytes."""
    from io import BytesIO
    from PIL import Image
    img = np.asarray(Image.open(BytesIO(png)).convert('RGB'), dtype=np.int32)
    grey = img.mean(axis=2)
    packed = (img[..., 0] << 16) | (img[..., 1] << 8) | img[..., 2]
    return float(grey.std()), int(np.unique(packed).size), float(np.mean(grey > 200))


def color_pixels(png, rgb, tolerance=24):
    """Return how many pixels of PNG bytes lie within ``tolerance`` (per channel) of ``rgb``."""
    from io import BytesIO
    from PIL import Image
    img = np.asarray(Image.open(BytesIO(png)).convert('RGB'), dtype=np.int32)
    return int(np.sum(np.all(np.abs(img - np.asarray(rgb)) <= tolerance, axis=2)))


def changed_share(png_a, png_b):
    """Return the share of pixels that differ between two PNGs of the same size."""
    from io import BytesIO
    from PIL import Image
    a = np.asarray(Image.open(BytesIO(png_a)).convert('RGB'))
    b = np.asarray(Image.open(BytesIO(png_b)).convert('RGB'))
    if a.shape != b.shape:
        return 1.0
    return float(np.mean(np.any(a != b, axis=2)))


def looks_rendered(png):
    """
    Return True when a screenshot shows the viewer's UI, not a blank or loading page.

    The loading page is a dark page with one line of text (grey std about 3, a few hundred
    colours); the viewer's UI has light side panels, text and plots (std above 40, thousands
    of colours, more than a tenth of the pixels light).
    """
    std, colours, light = image_stats(png)
    return std > 25.0 and colours > 500 and light > 0.10


class _Pipe:
    """The DevTools protocol over Chromium's debugging pipe (requests and their answers)."""

    def __init__(self, proc, write_fd, read_fd):
        self.proc, self.write_fd, self.read_fd = proc, write_fd, read_fd
        self.buffer = b''
        self.next_id = 0

    def call(self, method, params=None, session=None, timeout_s=60.0):
        self.next_id += 1
        msg = {'id': self.next_id, 'method': method, 'params': params or {}}
        if session:
            msg['sessionId'] = session
        try:
            os.write(self.write_fd, json.dumps(msg).encode() + b'\0')
        except BrokenPipeError:
            raise BrowserError('chromium exited (code %s)' % self.proc.poll()) from None
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            while b'\0' in self.buffer:
                line, self.buffer = self.buffer.split(b'\0', 1)
                answer = json.loads(line)
                if answer.get('id') == self.next_id:
                    if 'error' in answer:
                        raise BrowserError('%s: %s' % (method, answer['error']))
                    return answer.get('result', {})
            ready, _, _ = select.select([self.read_fd], [], [], 0.5)
            if ready:
                chunk = os.read(self.read_fd, 1 << 20)
                if not chunk:
                    raise BrowserError('chromium closed its debugging pipe (code %s)'
                                       % self.proc.poll())
                self.buffer += chunk
        raise BrowserError('no answer to %s within %.0f s' % (method, timeout_s))


def screenshot(url, path, size=(1280, 800), timeout_s=90.0, settle_s=3.0, chromium=None,
               flags=SOFTWARE_GL_FLAGS, log_path=None):
    """
    Open ``url`` in headless Chromium and write a PNG of the rendered viewer to ``path``.

    Polls until :func:`looks_rendered`, then until two screenshots ``settle_s`` apart are
    equal (the data stream in after the UI) or ``timeout_s`` is reached, and saves the last
    one (written to a temporary name, then renamed). Raises BrowserError when Chromium is
    missing or the page does not render within ``timeout_s``. Returns the PNG bytes.
    """
    exe = chromium or find_chromium()
    if exe is None:
        raise BrowserError('no chromium executable on PATH')
    to_child, from_parent = os.pipe()
    to_parent, from_child = os.pipe()

    def child_fds():   # Chromium reads requests on fd 3 and writes answers on fd 4
        a, b = os.dup(to_child), os.dup(from_child)
        os.dup2(a, 3)
        os.dup2(b, 4)

    profile = tempfile.mkdtemp(prefix='hesa-chromium-')
    log = open(log_path or os.devnull, 'wb')
    args = [exe, '--headless=new', '--no-sandbox', '--remote-debugging-pipe',
            '--no-first-run', '--no-default-browser-check', '--disable-extensions',
            '--user-data-dir=%s' % profile, '--window-size=%d,%d' % size] + list(flags) + [
        'about:blank']
    # TMPDIR in the profile: Chromium's singleton socket folder (org.chromium.Chromium.*),
    # which a terminated Chromium leaves in /tmp, goes with the profile
    env = dict(os.environ, TMPDIR=profile)
    proc = subprocess.Popen(args, preexec_fn=child_fds, stdin=subprocess.DEVNULL, stdout=log,
                            stderr=subprocess.STDOUT, close_fds=False, start_new_session=True,
                            env=env)
    os.close(to_child)
    os.close(from_child)
    try:
        pipe = _Pipe(proc, from_parent, to_parent)
        target = pipe.call('Target.createTarget', {'url': 'about:blank'})['targetId']
        session = pipe.call('Target.attachToTarget', {'targetId': target,
                                                      'flatten': True})['sessionId']
        pipe.call('Page.enable', session=session)
        pipe.call('Emulation.setDeviceMetricsOverride', {
            'width': size[0], 'height': size[1], 'deviceScaleFactor': 1, 'mobile': False},
            session=session)
        pipe.call('Page.navigate', {'url': url}, session=session)
        end = time.monotonic() + timeout_s
        png = b''

        def capture():
            return base64.b64decode(pipe.call('Page.captureScreenshot', {'format': 'png'},
                                              session=session)['data'])

        while time.monotonic() < end:
            time.sleep(1.0)
            png = capture()
            if looks_rendered(png):
                break
        else:
            std, colours, light = image_stats(png) if png else (0.0, 0, 0.0)
            raise BrowserError('the viewer did not render within %.0f s (last screenshot: '
                               'grey std %.1f, %d colours, %.0f %% light)'
                               % (timeout_s, std, colours, 100 * light))
        # the data stream in after the UI: wait until two screenshots settle_s apart agree
        # but for counters (latency, FPS); a recording that keeps moving is taken as it is
        # at the deadline
        while time.monotonic() < end:
            time.sleep(settle_s)
            last, png = png, capture()
            if changed_share(last, png) < 0.002:
                break
        from hesa_twin_pkg.core.paths import atomic_output
        with atomic_output(path, suffix='.png') as tmp:
            tmp.write_bytes(png)
        return png
    finally:
        os.close(from_parent)
        os.close(to_parent)
        # its helpers (renderer, GPU, network service) are in its session and may outlive
        # it for a moment, writing into the profile: the whole group ends before the removal
        stop_process_group(proc, grace_s=10.0)
        log.close()
        shutil.rmtree(profile, ignore_errors=True)


#: The timeline each tab's screenshot is taken on (the swarm is logged on ``iteration``).
TAB_TIMELINES = {'Loops': 'sim_time', 'Time series': 'sim_time', 'Optimizer': 'iteration',
                 'k-fold': 'iteration', 'Design space': 'sim_time'}


def view_screenshots(rrd, out_dir, tabs=None, size=(1280, 800), timeout_s=120.0, log=print):
    """
    Write one PNG per blueprint tab of a recording (``<out_dir>/<tab>.png``); return paths.

    Each tab is served on its own: ``rerun --serve-web --bind 127.0.0.1 RRD TAB.rbl``, the
    ``.rbl`` being :func:`views.blueprint` with that tab active and its timeline
    (:data:`TAB_TIMELINES`) selected (a blueprint file loaded beside a recording of the same
    application becomes its active blueprint).
    """
    from . import views
    from .recording import free_port, rerun_executable, stop_server, wait_for_port
    exe = rerun_executable()
    if exe is None:
        raise BrowserError('the rerun executable of rerun-sdk was not found')
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    with tempfile.TemporaryDirectory(prefix='hesa-shots-') as tmp:
        for tab in tabs or views.TABS:
            rbl = Path(tmp) / ('tab%d.rbl' % views.TABS.index(tab))
            views.blueprint(active_tab=views.TABS.index(tab),
                            timeline=TAB_TIMELINES.get(tab)).save(views.APPLICATION_ID, rbl)
            grpc, web = free_port(), free_port()
            proc = subprocess.Popen(
                [exe, '--serve-web', '--bind', '127.0.0.1', '--port', str(grpc),
                 '--web-viewer-port', str(web), str(rrd), str(rbl)],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL, start_new_session=True,
                env=dict(os.environ, RERUN_ANALYTICS='false'))
            try:
                if not (wait_for_port(grpc, proc=proc) and wait_for_port(web, proc=proc)):
                    raise BrowserError('rerun --serve-web did not start for %s' % rrd)
                url = 'http://127.0.0.1:%d/?url=rerun%%2Bhttp%%3A%%2F%%2F127.0.0.1%%3A%d' \
                      '%%2Fproxy' % (web, grpc)
                name = tab.lower().replace(' ', '_').replace('-', '') + '.png'
                for attempt in (1, 2):   # a software-rendered page crashes now and then
                    try:
                        screenshot(url, out_dir / name, size=size, timeout_s=timeout_s)
                        break
                    except BrowserError as err:
                        if attempt == 2:
                            raise
                        log('%s: %s; once more' % (tab, err))
                paths.append(out_dir / name)
                log('%s: %s' % (tab, out_dir / name))
            finally:
                stop_server(proc)
    return paths


def main(argv=None):
    """``python -m hesa_viewer_pkg.core.browser RRD --output DIR``: a PNG per view."""
    import argparse
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument('rrd')
    parser.add_argument('--output', required=True)
    parser.add_argument('--tab', action='append', help='only these tabs (default: all)')
    args = parser.parse_args(argv)
    view_screenshots(args.rrd, args.output, tabs=args.tab)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
