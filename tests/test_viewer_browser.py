"""
The served web viewer in a real headless browser: it renders the recording, not a blank page.

Needs Debian's chromium (``scripts/bootstrap.sh`` installs it as root unless
HESA_BROWSER_TESTS=0); skipped with the reason when no chromium is on PATH. The viewer renders
with WebGL2 on SwiftShader (no GPU here).
"""

import os
import socket
import tempfile

from hesa_twin_pkg.core import load_parameters, simulate_periodic
from hesa_twin_pkg.core.catalogue import STUDY_DUTY_CYCLES
from hesa_twin_pkg.core.design import design_row
from hesa_viewer_pkg.core import browser, offline, recording
import pytest

pytestmark = pytest.mark.skipif(
    browser.find_chromium() is None,
    reason="no chromium on PATH (scripts/bootstrap.sh installs Debian's chromium as root; "
           'HESA_BROWSER_TESTS=0 turns that off)')

#: The twin's series colour in views.log_styles: the force and displacement curves of the
#: Loops tab are drawn in it; the viewer's own UI has no pixel near it (an empty recording
#: served the same way gives 0 such pixels, this one about 1400: checked by hand, Chromium 156).
TWIN_BLUE = (31, 119, 180)


def _free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def _chromium_scratch():
    return {n for n in os.listdir(tempfile.gettempdir())
            if n.startswith(('org.chromium.', 'hesa-chromium-'))}


def test_served_viewer_renders_the_recording(tmp_path):
    scratch_before = _chromium_scratch()
    params = load_parameters()
    series = simulate_periodic(params, design_row(params), STUDY_DUTY_CYCLES['C2'],
                               samples_per_period=400)
    rec = recording.open_recording(serve=True, grpc_port=_free_port(), web_port=_free_port())
    try:
        offline.log_twin_periods(rec.stream, series, periods=4,
                                 bound_ns_per_m=params.damping_bound_ns_per_m)
        rec.stream.flush()
        png = browser.screenshot(rec.web_url, tmp_path / 'viewer.png',
                                 log_path=tmp_path / 'chromium.log')
    finally:
        rec.close()
    assert (tmp_path / 'viewer.png').read_bytes() == png
    std, colours, light = browser.image_stats(png)
    # the viewer's UI (not the dark loading page: std ~6, ~300 colours, no light pixels)
    assert browser.looks_rendered(png), (std, colours, light)
    # ... showing the recording: the twin's curves in the colour they were logged with
    blue = browser.color_pixels(png, TWIN_BLUE)
    assert blue > 300, blue
    # Chromium's scratch went with its profile, and the profile with every Chromium process:
    # neither is left in the temporary folder
    assert _chromium_scratch() <= scratch_before
